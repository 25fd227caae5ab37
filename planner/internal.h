/* The planner's own declarations: the schedule representation and the
 * builder the algorithms and the JSON loader fill in (the algorithm table
 * and the algorithms' shared helpers are algorithm.h's).  Not installed,
 * and included by the planner's files only (tests/test_cli.c checks): the
 * layers above reach the planner through its public headers and
 * planner_tier.h.  The errors and containers every layer uses are the
 * core's (core.h). */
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

#endif
