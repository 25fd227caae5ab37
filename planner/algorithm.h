/* The algorithms' side of the planner: the one signature every algorithm
 * file implements (IceT's strategy table), the table's entries, and the
 * helpers several algorithms share (pieces of a range, binary swap's
 * levels, a direct-send round).  Not installed; the algorithm files and
 * planner.c include it. */
#ifndef COMPSCHED_ALGORITHM_H
#define COMPSCHED_ALGORITHM_H

#include "internal.h"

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
