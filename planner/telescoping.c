/* Telescoping binary swap: Moreland, Kendall, Peterka and Huang, "An Image
 * Compositing Solution at Scale", SC11 (IceT's binary swap for any N).
 *
 * N = 2^k + R with 2^k the largest power of two <= N.  The front 2^k ranks
 * (depth positions 0..2^k-1) run binary swap; the R ranks behind them
 * composite their own layers recursively in the same way, all blocks from
 * stage 1 at once; once a block is done, its pieces, coarser than the
 * bigger block's (it has fewer ranks), are sent to the owners of the
 * matching pieces of the block in front, which blend them behind their own.
 * Every piece of a 2^k block nests in exactly one piece of a smaller
 * power-of-two block (pieces are floor(qP/2^j)), so each owner receives one
 * message and blends two sources.  ceil(log2 N) stages.
 *
 * Details we chose: the power-of-two block is in front and the remainder
 * behind (the paper's figure has it so; depth order is what matters); the
 * telescoping message goes at the stage after the front block's last, so a
 * small remainder waits idle meanwhile; the remainder's ranks appear in that
 * stage's group with empty ranges, retiring. */
#include <stdlib.h>

#include "algorithm.h"

struct block {
	struct cs_piece *pieces; /* 2^j pieces, in piece order */
	int64_t npieces;
	uint32_t root;
	int32_t stages;
};

/* Composite depth positions [lo, lo + n) into *out (pieces allocated by the
 * caller, n of them at least). */
static enum cs_status tele(cs_schedule *s, int64_t lo, int64_t n, const uint32_t *leaf,
                           struct block *out, struct cs_err *err)
{
	const int32_t k = cs__log2_floor(n);
	const int64_t m = (int64_t)1 << k;
	if (k == 0) {
		out->pieces[0] = (struct cs_piece){s->order[lo], 0, s->pixels};
		out->npieces = 1;
		out->root = leaf[lo];
		out->stages = 0;
	} else {
		enum cs_status st = cs__binary_swap_plan(s, k, 0, m, 1, s->order + lo, leaf + lo, out->pieces, err);
		if (st)
			return st;
		out->npieces = m;
		out->root = (uint32_t)(s->nodes.len - 1);
		out->stages = k;
	}
	if (m == n)
		return CS_OK;
	struct block back = {malloc((size_t)(n - m) * sizeof *back.pieces), 0, 0, 0};
	int32_t *ranks = malloc((size_t)(m + n - m) * sizeof *ranks);
	struct cs_range *ranges = malloc((size_t)n * sizeof *ranges);
	enum cs_status st = CS_OK;
	if (!back.pieces || !ranks || !ranges) {
		st = cs__fail(err, CS_ENOMEM, "out of memory planning %d ranks", (int)s->nranks);
		goto done;
	}
	if ((st = tele(s, lo + m, n - m, leaf, &back, err)))
		goto done;
	/* back.stages <= k: a remainder below 2^k needs at most k stages */
	const int32_t stage = k + 1;
	size_t ng = 0;
	for (int64_t q = 0; q < m; q++) {
		ranks[ng] = out->pieces[q].rank;
		ranges[ng++] = (struct cs_range){out->pieces[q].begin, out->pieces[q].end};
	}
	for (int64_t q = 0; q < back.npieces; q++) {
		ranks[ng] = back.pieces[q].rank;
		ranges[ng++] = (struct cs_range){0, 0};
	}
	const int32_t group = (int32_t)s->stages[stage - 1].groups.len;
	cs__add_group(s, stage, (uint32_t)ng, ranks, ranges);
	const uint32_t kids[2] = {out->root, back.root};
	out->root = cs__add_node(s, stage, group, 2, kids);
	const int64_t per = m / back.npieces; /* front pieces per back piece */
	for (int64_t q = 0; q < m; q++) {
		const struct cs_piece *f = &out->pieces[q], *b = &back.pieces[q / per];
		if (f->begin == f->end)
			continue;
		const int32_t src[2] = {f->rank, b->rank};
		cs__add_message(s, stage, b->rank, f->rank, f->begin, f->end);
		cs__add_blend(s, stage, f->rank, f->begin, f->end, 2, src);
	}
	out->stages = stage;
done:
	free(back.pieces);
	free(ranks);
	free(ranges);
	return st;
}

static enum cs_status plan(cs_schedule *s, const struct cs_plan_params *params, struct cs_err *err)
{
	(void)params;
	const int32_t n = s->nranks;
	const int32_t stages = cs__log2_ceil(n);
	uint32_t *leaf = malloc((size_t)n * sizeof *leaf);
	struct block top = {malloc((size_t)n * sizeof *top.pieces), 0, 0, 0};
	enum cs_status st = CS_OK;
	if (!leaf || !top.pieces) {
		st = cs__fail(err, CS_ENOMEM, "out of memory planning %d ranks", (int)n);
	} else {
		for (int32_t t = 0; t < n; t++)
			leaf[t] = cs__add_leaf(s, s->order[t]);
		cs__set_stages(s, stages);
		st = tele(s, 0, n, leaf, &top, err);
		for (int64_t q = 0; !st && q < top.npieces; q++)
			if (top.pieces[q].begin < top.pieces[q].end)
				cs__add_final(s, top.pieces[q].rank, top.pieces[q].begin, top.pieces[q].end);
	}
	free(leaf);
	free(top.pieces);
	return st;
}

const struct cs_algorithm cs_algo_telescoping = {
	.name = "telescoping-binary-swap",
	.summary = "telescoping binary swap (Moreland et al. 2011): binary swap on 2^k, the rest "
	           "telescopes in",
	.supports = NULL,
	.plan = plan,
};
