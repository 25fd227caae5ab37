/* Padded binary swap: the second extension of binary swap in the 2-3 swap
 * paper, section 3.1: "the binary compositing tree with K + 1 levels ...
 * complete (with 2^K leaf nodes) but not full", for 2^(K-1) < N < 2^K.
 *
 * Binary swap runs on 2^K depth slots; slots 0..N-1 hold the ranks in
 * visibility order and the rest are empty (a blank image: "over" with it is
 * the identity, so nothing is sent from or blended with an empty slot).
 * Details we chose: an empty slot's share of the image must still be owned
 * by someone, so it is done by the rank its empty subtree merges into: for
 * an empty slot s, take the largest aligned empty block containing s, of
 * size 2^h; s is played by whoever plays s - 2^h in the sibling block.
 * This gives the paper's worst case exactly: at N = 2^(K-1) + 1 the last
 * rank idles until the last stage, then trades with all 2^(K-1) others and
 * composites half of the final image. */
#include <stdlib.h>

#include "algorithm.h"

static enum cs_status plan(cs_schedule *s, const struct cs_plan_params *params, struct cs_err *err)
{
	(void)params;
	const int32_t n = s->nranks;
	const int32_t k = cs__log2_ceil(n);
	const int64_t slots = (int64_t)1 << k;
	int32_t *rank = malloc((size_t)slots * sizeof *rank);
	uint32_t *node = malloc((size_t)n * sizeof *node);
	if (!rank || !node) {
		free(rank);
		free(node);
		return cs__fail(err, CS_ENOMEM, "out of memory planning %d ranks", (int)n);
	}
	for (int64_t slot = 0; slot < slots; slot++) {
		if (slot < n) {
			rank[slot] = s->order[slot];
			node[slot] = cs__add_leaf(s, rank[slot]);
			continue;
		}
		int32_t h = 0;
		while (((slot >> (h + 1)) << (h + 1)) >= n)
			h++;
		rank[slot] = rank[slot - ((int64_t)1 << h)];
	}
	cs__set_stages(s, k);
	enum cs_status st = cs__binary_swap_plan(s, k, 0, n, 1, rank, node, NULL, err);
	free(rank);
	free(node);
	return st;
}

const struct cs_algorithm cs_algo_padded_binary_swap = {
	.name = "padded-binary-swap",
	.summary = "padded binary swap (SC08 section 3.1): binary swap on a complete but not full "
	           "tree of 2^ceil(log2 N) slots",
	.supports = NULL,
	.plan = plan,
};
