/* 234 swap: binary swap with the "234 scheduling" of Nonaka, Ono and
 * Fujita (HPCS 2015; RIKEN's 234Compositor), in the form Sandia's
 * miniGraphics ships as BinarySwap234Schedule.
 *
 * With 2^K <= N < 2^(K+1), the N ranks are cut into 2^(K-1) depth-
 * consecutive groups of 2, 3 or 4, each of which ends its first step as two
 * ranks holding the two halves of its composite: 2^K ranks, which then run
 * binary swap's levels 2..K.  N - 2^K groups must shed a rank; while that
 * is at most 2^(K-1) they are 3-groups and the rest pairs, beyond it every
 * group has 3 or 4 ranks (N - 2^K - 2^(K-1) 4-groups).
 *  - pair (a, b): binary swap's first level;
 *  - 3-2 elimination (a, b, c): a keeps the front half and b the back
 *    half, as in the pair, and c sends each of them its half, so a blends
 *    a, b, c on [0, P/2) and b on [P/2, P) in one stage;
 *  - 4-2 elimination (a, b, c, d): (a, b) and (c, d) swap halves, then c
 *    hands its half to a and d its half to b.  The hand-over reads what
 *    the swap produced, so in this model it is a stage of its own: the
 *    schedule has K + 1 stages when there are 4-groups and K otherwise.
 *    In that second stage only 4-groups work; the others, which execute
 *    without a barrier, simply go on to binary swap's level 2.
 *
 * Details we chose, as miniGraphics does: groups of 4 come first in depth
 * order, then 3-groups, then pairs; the survivors are each group's two
 * front ranks.  The halves are binary swap's own pieces 0 and 1 of 2
 * (cs__piece), so a power-of-two N gives binary swap's schedule byte for
 * byte, and the tests hold it to that. */
#include <stdlib.h>

#include "algorithm.h"

/* One group's first step at stage 1 (and 2 for a 4-group); returns its tree
 * node, whose subtree holds the group's ranks. */
static uint32_t eliminate(cs_schedule *s, const int32_t *r, const uint32_t *leaf, int32_t size)
{
	const int64_t p = s->pixels;
	const struct cs_range lo = cs__piece(0, 2, p), hi = cs__piece(1, 2, p), none = {0, 0};
	/* the pair swaps of the first stage: (a, b) always, (c, d) in a 4-group;
	 * in a 3-group c joins (a, b)'s blends */
	const int32_t swaps = size == 4 ? 2 : 1;
	uint32_t node[2];
	for (int32_t q = 0; q < swaps; q++) {
		const int32_t *x = r + 2 * q;
		const int32_t width = size == 3 ? 3 : 2;
		const int32_t group = (int32_t)s->stages[0].groups.len;
		const struct cs_range ranges[3] = {lo, hi, none};
		cs__add_group(s, 1, (uint32_t)width, x, ranges);
		if (lo.begin < lo.end) {
			for (int32_t j = 1; j < width; j++)
				cs__add_message(s, 1, x[j], x[0], lo.begin, lo.end);
			cs__add_blend(s, 1, x[0], lo.begin, lo.end, (uint32_t)width, x);
		}
		if (hi.begin < hi.end) {
			for (int32_t j = 0; j < width; j++)
				if (j != 1)
					cs__add_message(s, 1, x[j], x[1], hi.begin, hi.end);
			cs__add_blend(s, 1, x[1], hi.begin, hi.end, (uint32_t)width, x);
		}
		node[q] = cs__add_node(s, 1, group, (uint32_t)width, leaf + 2 * q);
	}
	if (size != 4)
		return node[0];
	/* 4-2 elimination's hand-over: (c, d)'s halves go behind (a, b)'s */
	const int32_t group = (int32_t)s->stages[1].groups.len;
	const struct cs_range ranges[4] = {lo, hi, none, none};
	cs__add_group(s, 2, 4, r, ranges);
	const struct cs_range half[2] = {lo, hi};
	for (int32_t j = 0; j < 2; j++)
		if (half[j].begin < half[j].end) {
			const int32_t src[2] = {r[j], r[j + 2]};
			cs__add_message(s, 2, r[j + 2], r[j], half[j].begin, half[j].end);
			cs__add_blend(s, 2, r[j], half[j].begin, half[j].end, 2, src);
		}
	return cs__add_node(s, 2, group, 2, node);
}

static enum cs_status plan(cs_schedule *s, const struct cs_plan_params *params, struct cs_err *err)
{
	(void)params;
	const int32_t n = s->nranks, k = cs__log2_floor(n);
	if (n == 1) {
		cs__add_leaf(s, s->order[0]);
		cs__add_final(s, s->order[0], 0, s->pixels);
		return CS_OK;
	}
	const int32_t base = (int32_t)1 << k, groups = base / 2, extra = n - base;
	const int32_t n4 = extra > groups ? extra - groups : 0, n3 = extra - 2 * n4;
	int32_t *rank = malloc((size_t)base * sizeof *rank);
	uint32_t *node = malloc((size_t)groups * sizeof *node);
	uint32_t *leaf = malloc((size_t)n * sizeof *leaf);
	if (!rank || !node || !leaf) {
		free(rank);
		free(node);
		free(leaf);
		return cs__fail(err, CS_ENOMEM, "out of memory planning %d ranks", (int)n);
	}
	/* leaves first, as binary swap numbers its tree */
	for (int32_t i = 0; i < n; i++)
		leaf[i] = cs__add_leaf(s, s->order[i]);
	const int32_t handover = n4 > 0 ? 1 : 0;
	cs__set_stages(s, k + handover);
	for (int32_t g = 0, at = 0; g < groups; g++) {
		const int32_t size = g < n4 ? 4 : g < n4 + n3 ? 3 : 2;
		node[g] = eliminate(s, s->order + at, leaf + at, size);
		rank[2 * g] = s->order[at];
		rank[2 * g + 1] = s->order[at + 1];
		at += size;
	}
	/* binary swap's level 1 is the groups' first step; levels 2..K follow
	 * the hand-over stage, if any */
	enum cs_status st = cs__binary_swap_plan(s, k, 1, base, 2 + handover, rank, node, NULL, err);
	free(rank);
	free(node);
	free(leaf);
	return st;
}

const struct cs_algorithm cs_algo_234_swap = {
	.name = "234-swap",
	.summary = "234 swap (Nonaka et al. 2015, 234Compositor): groups of 2, 3 or 4 ranks leave "
	           "2^floor(log2 N) half-image holders, then binary swap",
	.supports = NULL,
	.plan = plan,
};
