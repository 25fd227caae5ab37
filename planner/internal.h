/* Library-internal declarations shared by the planner files: the schedule
 * representation, the builder the algorithms and the JSON loader fill in,
 * and the algorithm interface table.  Not installed, and included by the
 * planner's files only (tests/test_cli.c checks): the layers above reach the
 * planner through its public headers and planner_tier.h.  The errors and
 * containers every layer uses are the core's (core.h). */
#ifndef COMPSCHED_INTERNAL_H
#define COMPSCHED_INTERNAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <compsched/planner.h>
#include <compsched/schedule.h>

#include "core.h"
#include "planner_tier.h"


/* A stage's rank programs (program.c; cs_schedule_rank reads them): off
 * holds 3 (N + 1) offsets into at (sends, receives, blends), at the record
 * positions (nm sends, nm receives, nb blends), partners 2N counts (distinct
 * destinations, then sources, of each rank).  All NULL until built. */
struct cs_stage_program {
	size_t *off, *at;
	uint32_t *partners;
	/* whole schedules only (slice.c reads them): each rank's group entries,
	 * goff N + 1 offsets into gent, an entry (group << 32) | position */
	size_t *goff;
	uint64_t *gent;
};

struct cs_stage_data {
	struct cs__vec groups;   /* struct cs_group */
	struct cs__vec messages; /* struct cs_message */
	struct cs__vec blends;   /* struct cs_blend */
	struct cs_stage_program prog;
};

/* Build (again) stage `stage`'s rank programs from its records; false when
 * out of memory (the stage then has none). */
bool cs__program_build(cs_schedule *s, int32_t stage);
void cs__program_free(struct cs_stage_program *p);
/* The final pieces by rank (whole schedules); false when out of memory. */
bool cs__final_index(cs_schedule *s);

struct cs_schedule {
	char *algorithm;
	int32_t nranks;
	int64_t width, height, pixels;
	int32_t *order;
	int32_t nstages, stages_cap;
	struct cs_stage_data *stages;
	struct cs__vec final;    /* struct cs_piece */
	struct cs__vec nodes;    /* struct cs_tree_node */
	uint32_t root;
	struct cs__arena arena;
	bool oom;               /* sticky: a builder call ran out of memory */
	bool bug;               /* sticky: a builder call named a stage that is not there */
	/* A slice (slice.c): the rank it is of, or -1 for a whole schedule;
	 * a slice has no order (NULL) but its rank's depth in it, and no tree. */
	int32_t slice, depth;
	/* whole schedules: each rank's final pieces, foff N + 1 offsets into
	 * fat, positions in `final` (program.c) */
	size_t *foff, *fat;
	struct cs_parameters params; /* zero unless the planner or a file set them */
	/* set while cs__plan_stream() plans it: messages and blends go there */
	const struct cs__plan_sink *sink;
};

/* Builder.  Calls never fail individually: an allocation failure sets
 * s->oom, a call for a stage that does not exist (a planner bug) s->bug,
 * and cs__finish() reports them, which keeps algorithm code linear. */
cs_schedule *cs__schedule_new(const char *algorithm, int32_t nranks, int64_t width, int64_t height,
                              const int32_t *order);
/* An empty schedule without a header, for the loader, which may meet the
 * records before the header fields (JSON objects are unordered); then
 * cs__set_header() gives it one (false when out of memory): order NULL is
 * the identity, and slice >= 0 makes it that rank's slice (no order). */
cs_schedule *cs__schedule_blank(void);
bool cs__set_header(cs_schedule *s, const char *algorithm, int32_t nranks, int64_t width,
                    int64_t height, const int32_t *order, int32_t slice, int32_t depth);
/* A slice of rank `rank` at depth `depth`, empty (slice.c). */
cs_schedule *cs__slice_new(const char *algorithm, int32_t nranks, int64_t width, int64_t height,
                           int32_t rank, int32_t depth);
void cs__set_stages(cs_schedule *s, int32_t nstages);
/* Append one empty stage; returns its number (from 1), or 0 (and s->oom). */
int32_t cs__add_stage(cs_schedule *s);
void cs__add_group(cs_schedule *s, int32_t stage, uint32_t size, const int32_t *ranks,
                   const struct cs_range *ranges);
void cs__add_message(cs_schedule *s, int32_t stage, int32_t src, int32_t dst, int64_t begin,
                     int64_t end);
void cs__add_blend(cs_schedule *s, int32_t stage, int32_t rank, int64_t begin, int64_t end,
                   uint32_t nsources, const int32_t *sources);
void cs__add_final(cs_schedule *s, int32_t rank, int64_t begin, int64_t end);
/* Returns the new node's index. */
uint32_t cs__add_leaf(cs_schedule *s, int32_t rank);
uint32_t cs__add_node(cs_schedule *s, int32_t stage, int32_t group, uint32_t nchildren,
                      const uint32_t *children);
/* Sort every record list into canonical order (messages by src, dst,
 * begin; blends by rank, begin: the rank programs' orders; final by begin)
 * and merge contiguous records that differ only in their range.  The planner calls it so that
 * output is deterministic whatever order an algorithm emitted in; the
 * loader does not, so a file's order survives a round trip. */
void cs__canonicalize(cs_schedule *s);
/* Report a builder's failure, else build the rank programs. */
enum cs_status cs__finish(cs_schedule *s, struct cs_err *err);

/* Piece k of [0, P) split among M: [floor(kP/M), floor((k+1)P/M)), computed
 * without 128-bit products (k*rem < M^2 <= 2^40). */
static inline int64_t cs__cut(int64_t k, int64_t m, int64_t p)
{
	return k * (p / m) + (k * (p % m)) / m;
}
static inline struct cs_range cs__piece(int64_t k, int64_t m, int64_t p)
{
	struct cs_range r = {cs__cut(k, m, p), cs__cut(k + 1, m, p)};
	return r;
}

/* The interface every algorithm file implements: IceT's one-signature
 * strategy table, adapted to emit data instead of sending pixels. */
struct cs_algorithm {
	const char *name;
	const char *summary;
	/* NULL when any N >= 1 works; else CS_OK or CS_EUNSUPPORTED with a
	 * message naming the alternatives. */
	enum cs_status (*supports)(int32_t nranks, struct cs_err *err);
	/* Fill s (created with the right N, P and order) with stages, tree and
	 * final ownership; p carries the algorithm's own parameters (radix-k's
	 * factors).  The caller canonicalizes and finishes. */
	enum cs_status (*plan)(cs_schedule *s, const struct cs_plan_params *p, struct cs_err *err);
	/* Upper bounds of the messages and blend sources plan() emits for N
	 * ranks, without planning; NULL for the log-depth algorithms, whose
	 * generic bound (planner.c) holds.  The every-N tests hold plans to it. */
	void (*bound)(int32_t n, const struct cs_plan_params *p, int64_t *messages, int64_t *sources);
};

extern const struct cs_algorithm cs_algo_two_three_swap;
extern const struct cs_algorithm cs_algo_binary_swap;
extern const struct cs_algorithm cs_algo_reduced_binary_swap;
extern const struct cs_algorithm cs_algo_padded_binary_swap;
extern const struct cs_algorithm cs_algo_direct_send;
extern const struct cs_algorithm cs_algo_radix_k;
extern const struct cs_algorithm cs_algo_tree;
extern const struct cs_algorithm cs_algo_telescoping;
extern const struct cs_algorithm cs_algo_234_swap;


/* One direct-send exchange among k ranks (direct_send.c; radix-k's rounds
 * are one per group): owner[j] receives part j from every other member and
 * blends all k layers, front to back as layers[0..k) lists them (the same
 * k ranks).  Empty parts are skipped.  The caller canonicalizes. */
void cs__direct_send_round(cs_schedule *s, int32_t stage, uint32_t k, const int32_t *owner,
                           const struct cs_range *parts, const int32_t *layers);

/* Binary swap's image-piece index for depth slot `slot` after `level`
 * halvings: the low `level` bits of slot, reversed.  Shared by the three
 * binary-swap variants, which differ only in which slots hold ranks. */
static inline int64_t cs__bitrev(int64_t slot, int32_t level)
{
	int64_t r = 0;
	for (int32_t b = 0; b < level; b++)
		r = (r << 1) | ((slot >> b) & 1);
	return r;
}


/* Binary swap over 2^levels depth slots, of which the first `nreal` hold
 * data, as stages first_stage..first_stage+levels-done-1 (already allocated
 * with cs__set_stages).  slot_rank[s] is the rank that does slot s's work
 * (for an empty slot, the rank standing in for it).  The first `done`
 * levels have already happened elsewhere (234 swap's eliminations): the
 * slots then hold the pieces those levels leave, and slot_node[b] is the tree
 * node of block b of 2^done slots; with done = 0, of each real slot.  Adds the groups, messages, blends, tree nodes above the
 * slots (the last one added is the block's root), and the final ownership,
 * or, when pieces is not NULL, writes the 2^levels pieces there instead
 * (telescoping sends them on).  Shared by the binary-swap variants
 * (binary_swap.c). */
enum cs_status cs__binary_swap_plan(cs_schedule *s, int32_t levels, int32_t done, int64_t nreal,
                                    int32_t first_stage, const int32_t *slot_rank,
                                    const uint32_t *slot_node, struct cs_piece *pieces,
                                    struct cs_err *err);

#endif
