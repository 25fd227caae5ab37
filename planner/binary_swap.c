/* Binary swap: Ma, Painter, Hansen and Krogh, IEEE CG&A 14(4), 1994, as the
 * 2-3 swap paper describes it in section 3.1.
 *
 * N = 2^K ranks, K stages.  At stage i the groups are runs of 2^i
 * depth-consecutive ranks; a rank pairs with the rank whose depth position
 * differs in bit i-1, both halve their common piece, and the front one (bit
 * clear) keeps the lower half.  After i stages the rank at depth position s
 * owns piece bitrev_i(s) of 2^i, the order the 2-3 swap paper's Algorithm 2
 * produces when every merge is of equal halves; this is what makes 2-3 swap
 * reduce to binary swap, and the tests hold both to it.
 *
 * The core also serves padded and reduced binary swap: slots beyond `nreal`
 * are empty, and an empty slot's work is done by the rank in slot_rank. */
#include <stdlib.h>

#include "algorithm.h"

static void core(cs_schedule *s, int32_t first_stage, int32_t levels, int32_t done, int64_t nreal,
                 const int32_t *slot_rank, const uint32_t *slot_node, struct cs_range *ranges,
                 int32_t *ranks, uint32_t *nodes, struct cs_piece *pieces)
{
	const int64_t p = s->pixels;
	/* nodes[b] is the tree node of block b at the current level */
	for (int64_t b = 0; b < ((nreal + ((int64_t)1 << done) - 1) >> done); b++)
		nodes[b] = slot_node[b];
	for (int32_t i = done + 1; i <= levels; i++) {
		const int32_t stage = first_stage + i - done - 1;
		const int64_t size = (int64_t)1 << i, half = size >> 1;
		for (int64_t start = 0; start < nreal; start += size) {
			for (int64_t k = 0; k < size; k++) {
				ranks[k] = slot_rank[start + cs__bitrev(k, i)];
				ranges[k] = cs__piece(k, size, p);
			}
			/* the group's index in its stage: telescoping runs several
			 * blocks through here at the same stages */
			const int32_t group = (int32_t)s->stages[stage - 1].groups.len;
			cs__add_group(s, stage, (uint32_t)size, ranks, ranges);
			const bool right = start + half < nreal;
			uint32_t kids[2] = {nodes[start >> (i - 1)], right ? nodes[(start >> (i - 1)) + 1] : 0};
			nodes[start >> i] = cs__add_node(s, stage, group, right ? 2 : 1, kids);
			if (!right)
				continue; /* nothing behind: the front half keeps its pieces */
			for (int64_t o = 0; o < half; o++) {
				/* front slot start+o and back slot start+o+half share their
				 * old piece; they split it into pieces ka and ka+1 */
				const int64_t ka = 2 * cs__bitrev(o, i - 1);
				const int32_t src[2] = {slot_rank[start + o], slot_rank[start + o + half]};
				const struct cs_range lo = cs__piece(ka, size, p), hi = cs__piece(ka + 1, size, p);
				if (lo.begin < lo.end) {
					cs__add_message(s, stage, src[1], src[0], lo.begin, lo.end);
					cs__add_blend(s, stage, src[0], lo.begin, lo.end, 2, src);
				}
				if (hi.begin < hi.end) {
					cs__add_message(s, stage, src[0], src[1], hi.begin, hi.end);
					cs__add_blend(s, stage, src[1], hi.begin, hi.end, 2, src);
				}
			}
		}
	}
	const int64_t size = (int64_t)1 << levels;
	for (int64_t k = 0; k < size; k++) {
		struct cs_range piece = cs__piece(k, size, p);
		if (pieces)
			pieces[k] = (struct cs_piece){slot_rank[cs__bitrev(k, levels)], piece.begin, piece.end};
		else if (piece.begin < piece.end)
			cs__add_final(s, slot_rank[cs__bitrev(k, levels)], piece.begin, piece.end);
	}
}

static enum cs_status supports(int32_t n, struct cs_err *err)
{
	if ((n & (n - 1)) == 0)
		return CS_OK;
	return cs__fail(err, CS_EUNSUPPORTED,
	                "binary-swap needs a power-of-two rank count, got %d; for any N use "
	                "2-3-swap, reduced-binary-swap, padded-binary-swap or direct-send",
	                (int)n);
}

enum cs_status cs__binary_swap_plan(cs_schedule *s, int32_t levels, int32_t done, int64_t nreal,
                                    int32_t first_stage, const int32_t *slot_rank,
                                    const uint32_t *slot_node, struct cs_piece *pieces,
                                    struct cs_err *err)
{
	const size_t size = (size_t)1 << levels;
	struct cs_range *ranges = malloc(size * sizeof *ranges);
	int32_t *ranks = malloc(size * sizeof *ranks);
	uint32_t *nodes = malloc(size * sizeof *nodes);
	enum cs_status st = CS_OK;
	if (ranges && ranks && nodes)
		core(s, first_stage, levels, done, nreal, slot_rank, slot_node, ranges, ranks, nodes, pieces);
	else
		st = cs__fail(err, CS_ENOMEM, "out of memory planning %d ranks", (int)s->nranks);
	free(ranges);
	free(ranks);
	free(nodes);
	return st;
}

static enum cs_status plan(cs_schedule *s, const struct cs_plan_params *params, struct cs_err *err)
{
	(void)params;
	const int32_t n = s->nranks, k = cs__log2_floor(n);
	uint32_t *leaf = malloc((size_t)n * sizeof *leaf);
	if (!leaf)
		return cs__fail(err, CS_ENOMEM, "out of memory planning %d ranks", (int)n);
	for (int32_t i = 0; i < n; i++)
		leaf[i] = cs__add_leaf(s, s->order[i]);
	cs__set_stages(s, k);
	enum cs_status st = cs__binary_swap_plan(s, k, 0, n, 1, s->order, leaf, NULL, err);
	free(leaf);
	return st;
}

const struct cs_algorithm cs_algo_binary_swap = {
	.name = "binary-swap",
	.summary = "binary swap (Ma et al. 1994): pairs swap halves, N a power of two, log2 N stages",
	.supports = supports,
	.plan = plan,
};
