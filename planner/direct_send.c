/* Direct send: Neumann, IEEE CG&A 14(4), 1994, as the 2-3 swap paper
 * describes it in sections 3.1 and 4.2.  One stage: rank p owns piece p of
 * [0, P) split N ways, every other rank sends it that piece, and it blends
 * all N layers in visibility order.  N = 1 needs no stage.
 *
 * Details we chose: pieces follow rank numbers (not depth), as the paper's
 * "the processor responsible for compositing that image partition" leaves
 * the assignment free and rank order is what direct-send codes use. */
#include <stdlib.h>

#include "algorithm.h"

void cs__direct_send_round(cs_schedule *s, int32_t stage, uint32_t k, const int32_t *owner,
                           const struct cs_range *parts, const int32_t *layers)
{
	if (s->sink && s->sink->round) {
		s->sink->round(s->sink->ctx, stage, k, owner, parts, layers);
		return;
	}
	for (uint32_t j = 0; j < k; j++) {
		if (parts[j].begin == parts[j].end)
			continue;
		for (uint32_t m = 0; m < k; m++)
			if (layers[m] != owner[j])
				cs__add_message(s, stage, layers[m], owner[j], parts[j].begin, parts[j].end);
		cs__add_blend(s, stage, owner[j], parts[j].begin, parts[j].end, k, layers);
	}
}

static enum cs_status plan(cs_schedule *s, const struct cs_plan_params *params, struct cs_err *err)
{
	(void)params;
	const int32_t n = s->nranks;
	const int64_t p = s->pixels;
	if (n == 1) {
		cs__add_leaf(s, s->order[0]);
		cs__add_final(s, s->order[0], 0, p);
		return CS_OK;
	}
	int32_t *ranks = malloc((size_t)n * sizeof *ranks);
	uint32_t *leaf = malloc((size_t)n * sizeof *leaf);
	struct cs_range *ranges = malloc((size_t)n * sizeof *ranges);
	if (!ranks || !leaf || !ranges) {
		free(ranks);
		free(leaf);
		free(ranges);
		return cs__fail(err, CS_ENOMEM, "out of memory planning %d ranks", (int)n);
	}
	cs__set_stages(s, 1);
	for (int32_t r = 0; r < n; r++) {
		ranks[r] = r;
		ranges[r] = cs__piece(r, n, p);
		leaf[r] = cs__add_leaf(s, s->order[r]);
	}
	cs__add_group(s, 1, (uint32_t)n, ranks, ranges);
	cs__direct_send_round(s, 1, (uint32_t)n, ranks, ranges, s->order);
	for (int32_t dst = 0; dst < n; dst++)
		if (ranges[dst].begin != ranges[dst].end)
			cs__add_final(s, dst, ranges[dst].begin, ranges[dst].end);
	cs__add_node(s, 1, 0, (uint32_t)n, leaf);
	free(ranks);
	free(leaf);
	free(ranges);
	return CS_OK;
}

static void bound(int32_t n, const struct cs_plan_params *p, int64_t *messages, int64_t *sources)
{
	(void)p;
	*messages = (int64_t)n * (n - 1);
	*sources = (int64_t)n * n;
}

const struct cs_algorithm cs_algo_direct_send = {
	.name = "direct-send",
	.summary = "direct send (Neumann 1994): one stage, every rank sends piece p to rank p",
	.supports = NULL,
	.plan = plan,
	.bound = bound,
};
