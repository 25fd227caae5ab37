/* The binary compositing tree, the baseline every compositing paper starts
 * from (e.g. Ma et al. 1994, section 2; IceT's "tree" strategy).  At stage
 * i, depth-adjacent pairs of surviving ranks merge: the back one sends its
 * whole image to the front one, which blends the two and survives; the
 * sender is done.  ceil(log2 N) stages; half the busy ranks go idle each
 * stage, so the image crosses the network log2 N times through one rank.
 *
 * Details we chose: the front rank of a pair survives (so the final image
 * lands on the frontmost rank, order[0]); an odd rank out at a stage waits
 * for the next one without a group of its own; the retiring sender's group
 * entry has an empty range (it still holds its stale layer, which nothing
 * reads again, as in reduced binary swap). */
#include <stdlib.h>

#include "algorithm.h"

static enum cs_status plan(cs_schedule *s, const struct cs_plan_params *params, struct cs_err *err)
{
	(void)params;
	const int32_t n = s->nranks;
	const int64_t p = s->pixels;
	int32_t *alive = malloc((size_t)n * sizeof *alive);
	uint32_t *node = malloc((size_t)n * sizeof *node);
	if (!alive || !node) {
		free(alive);
		free(node);
		return cs__fail(err, CS_ENOMEM, "out of memory planning %d ranks", (int)n);
	}
	for (int32_t t = 0; t < n; t++) {
		alive[t] = s->order[t];
		node[t] = cs__add_leaf(s, s->order[t]);
	}
	const int32_t stages = cs__log2_ceil(n);
	cs__set_stages(s, stages);
	int32_t m = n;
	for (int32_t stage = 1; stage <= stages; stage++) {
		int32_t k = 0, group = 0;
		for (int32_t j = 0; j < m; j += 2) {
			if (j + 1 == m) { /* the odd one out waits */
				alive[k] = alive[j];
				node[k++] = node[j];
				continue;
			}
			const int32_t pair[2] = {alive[j], alive[j + 1]};
			const struct cs_range ranges[2] = {{0, p}, {0, 0}};
			cs__add_group(s, stage, 2, pair, ranges);
			cs__add_message(s, stage, pair[1], pair[0], 0, p);
			cs__add_blend(s, stage, pair[0], 0, p, 2, pair);
			const uint32_t kids[2] = {node[j], node[j + 1]};
			node[k] = cs__add_node(s, stage, group++, 2, kids);
			alive[k++] = pair[0];
		}
		m = k;
	}
	cs__add_final(s, alive[0], 0, p);
	free(alive);
	free(node);
	return CS_OK;
}

static void bound(int32_t n, const struct cs_plan_params *p, int64_t *messages, int64_t *sources)
{
	(void)p;
	*messages = n - 1;
	*sources = 2 * (int64_t)(n - 1);
}

const struct cs_algorithm cs_algo_tree = {
	.name = "tree",
	.summary = "binary compositing tree: pairs merge whole images, ceil(log2 N) stages",
	.supports = NULL,
	.plan = plan,
	.bound = bound,
};
