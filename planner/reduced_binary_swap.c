/* Reduced binary swap: the first extension of binary swap in the 2-3 swap
 * paper, section 3.1.  With 2^(K-1) < N < 2^K, the N - 2^(K-1) extra ranks
 * first send their whole image to a partner, then binary swap runs on the
 * 2^(K-1) ranks left: K stages in all.  A power-of-two N is plain binary
 * swap.
 *
 * Details we chose: the partner must be depth-adjacent so that the pair's
 * blend is a valid "over" of consecutive layers; we pair depth positions
 * (2j, 2j+1) for j < N - 2^(K-1), the back one sending to the front one.
 * The survivors keep their depth order, so the binary swap that follows sees
 * 2^(K-1) consecutive layers.  A sender's group entry in stage 1 has an
 * empty range: it holds nothing that later stages use. */
#include <stdlib.h>

#include "algorithm.h"

static enum cs_status plan(cs_schedule *s, const struct cs_plan_params *params, struct cs_err *err)
{
	(void)params;
	const int32_t n = s->nranks;
	const int32_t k = cs__log2_ceil(n); /* K */
	const int32_t base = (n & (n - 1)) == 0 ? n : (int32_t)1 << (k - 1);
	const int32_t extra = n - base;
	const int32_t first = extra > 0 ? 2 : 1;
	int32_t *rank = malloc((size_t)base * sizeof *rank);
	uint32_t *node = malloc((size_t)base * sizeof *node);
	if (!rank || !node) {
		free(rank);
		free(node);
		return cs__fail(err, CS_ENOMEM, "out of memory planning %d ranks", (int)n);
	}
	const int32_t levels = cs__log2_floor(base);
	cs__set_stages(s, levels + first - 1);
	const int64_t p = s->pixels;
	for (int32_t j = 0; j < base; j++) {
		if (j < extra) {
			const int32_t pair[2] = {s->order[2 * j], s->order[2 * j + 1]};
			const struct cs_range ranges[2] = {{0, p}, {0, 0}};
			cs__add_group(s, 1, 2, pair, ranges);
			cs__add_message(s, 1, pair[1], pair[0], 0, p);
			cs__add_blend(s, 1, pair[0], 0, p, 2, pair);
			uint32_t kids[2] = {cs__add_leaf(s, pair[0]), cs__add_leaf(s, pair[1])};
			rank[j] = pair[0];
			node[j] = cs__add_node(s, 1, j, 2, kids);
		} else {
			rank[j] = s->order[j + extra];
			node[j] = cs__add_leaf(s, rank[j]);
		}
	}
	enum cs_status st = cs__binary_swap_plan(s, levels, 0, base, first, rank, node, NULL, err);
	free(rank);
	free(node);
	return st;
}

const struct cs_algorithm cs_algo_reduced_binary_swap = {
	.name = "reduced-binary-swap",
	.summary = "reduced binary swap (SC08 section 3.1): extra ranks hand their image to a "
	           "neighbour, then binary swap on 2^floor(log2 N)",
	.supports = NULL,
	.plan = plan,
};
