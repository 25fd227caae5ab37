/* 2-3 swap: Yu, Wang and Ma, "Massively Parallel Volume Rendering Using 2-3
 * Swap Image Compositing", SC08, section 3.3.
 *
 * The tree is Algorithm 1 (CONSTRUCTCOMPOSITINGTREE(root, N, K-1) with
 * 2^(K-1) <= N < 2^K) and the assignment orders are Algorithm 2, as written.
 * At stage i the groups are the tree nodes of level d = i; a group of M ranks
 * splits [0, P) into M pieces in its assignment order, and each rank sends to
 * every rank of the other children the overlap of its old piece with that
 * rank's new piece.
 *
 * Details the paper leaves open, and what we chose:
 *  - Leaves are depth positions.  The paper numbers processors in
 *    compositing order; with a user's visibility order, leaf j (procid j+1)
 *    is the rank order[j], so every subtree is a contiguous run of layers and
 *    children left to right are front to back.  With the default order, rank
 *    r is the paper's processor r+1.
 *  - "Merge interleavingly" takes one entry of each list in turn.  Sibling
 *    lists differ in length by at most one and the longer one is placed
 *    first (Algorithm 2, lines 7 and 18), so only the first list can have an
 *    entry left over, and it goes last.
 *  - Pieces are [floor(kP/M), floor((k+1)P/M)); when P < M some are empty and
 *    produce no message and no blend. */
#include <stdlib.h>

#include "algorithm.h"

struct node {
	int32_t d, n;        /* Algorithm 1's arguments at this node */
	int32_t nchild;
	int32_t child[3];
	int32_t *list;       /* node_list: ranks in assignment order */
	int32_t len;
	int32_t level_index; /* position among the nodes of its level = group index */
	uint32_t tree;       /* index in the schedule's tree */
};

struct tts {
	cs_schedule *s;
	struct node *nodes;
	int32_t nnodes;
	int32_t procid;      /* Algorithm 1's global, counting from 0 */
	int32_t *pool;       /* storage for every node_list */
	size_t pool_used;
	int32_t **levels;    /* node indices per level, left to right */
	int32_t *level_len;
};

/* Algorithm 1.  Nodes are created in pre-order with children left to right,
 * so each level's nodes are met left to right. */
static int32_t construct(struct tts *t, int32_t n, int32_t d)
{
	int32_t id = t->nnodes++;
	struct node *x = &t->nodes[id];
	x->d = d;
	x->n = n;
	x->nchild = 0;
	x->level_index = t->level_len[d]++;
	t->levels[d][x->level_index] = id;
	if (d == 0) {
		/* lines 2-3: a leaf takes the next processor in compositing order */
		x->list = t->pool + t->pool_used++;
		x->list[0] = t->s->order[t->procid++];
		x->len = 1;
		return id;
	}
	int32_t sizes[3];
	int32_t l = n / 2, r = n - n / 2; /* lines 5-6 */
	if (r < ((int32_t)1 << d)) {      /* line 7 */
		sizes[0] = l;
		sizes[1] = r;
		x->nchild = 2;
	} else { /* lines 12-14; n mod 3 == 2 cannot occur (section 3.3) */
		sizes[0] = sizes[1] = n / 3;
		sizes[2] = (n + 2) / 3;
		x->nchild = 3;
	}
	for (int32_t c = 0; c < x->nchild; c++) {
		int32_t cid = construct(t, sizes[c], d - 1);
		t->nodes[id].child[c] = cid;
	}
	return id;
}

/* Algorithm 2, post-order. */
static void assign_order(struct tts *t, int32_t id)
{
	struct node *x = &t->nodes[id];
	if (x->nchild == 0)
		return;
	for (int32_t c = 0; c < x->nchild; c++)
		assign_order(t, x->child[c]);
	const struct node *l = &t->nodes[x->child[0]];
	const struct node *r = &t->nodes[x->child[x->nchild - 1]];
	const struct node *seq[3];
	if (x->nchild == 2) { /* lines 7-12 */
		seq[0] = r->len > l->len ? r : l;
		seq[1] = r->len > l->len ? l : r;
	} else { /* lines 18-24 */
		const struct node *m = &t->nodes[x->child[1]];
		seq[0] = r->len > l->len ? r : l;
		seq[1] = r->len > l->len ? l : m;
		seq[2] = r->len > l->len ? m : r;
	}
	x->list = t->pool + t->pool_used;
	x->len = 0;
	for (int32_t j = 0; j < seq[0]->len; j++)
		for (int32_t c = 0; c < x->nchild; c++)
			if (j < seq[c]->len)
				x->list[x->len++] = seq[c]->list[j];
	t->pool_used += (size_t)x->len;
}

/* Smallest k with bound[k + 1] > at, for the m pieces delimited by the
 * nondecreasing bound[0..m]. */
static int32_t piece_index(const int64_t *bound, int32_t m, int64_t at)
{
	int32_t lo = 0, hi = m - 1;
	while (lo < hi) {
		int32_t mid = lo + (hi - lo) / 2;
		if (bound[mid + 1] > at)
			hi = mid;
		else
			lo = mid + 1;
	}
	return lo;
}

/* One group of stage `stage`: its pieces, the messages into it and the
 * blends.  `bound` is scratch for the parent's and children's piece
 * boundaries, precomputed so the sweeps below do no division. */
static void emit_node(struct tts *t, const struct node *x, int32_t stage, int32_t *child_of,
                      struct cs_range *ranges, int64_t *bound)
{
	cs_schedule *s = t->s;
	const int64_t p = s->pixels;
	const int32_t m = x->len;
	int64_t *pb = bound, *cb[3];
	const struct node *ch[3];
	for (int32_t k = 0; k <= m; k++)
		pb[k] = cs__cut(k, m, p);
	for (int32_t k = 0; k < m; k++)
		ranges[k] = (struct cs_range){pb[k], pb[k + 1]};
	cs__add_group(s, stage, (uint32_t)m, x->list, ranges);

	int64_t *next_bound = pb + m + 1;
	for (int32_t c = 0; c < x->nchild; c++) {
		ch[c] = &t->nodes[x->child[c]];
		cb[c] = next_bound;
		next_bound += ch[c]->len + 1;
		for (int32_t k = 0; k <= ch[c]->len; k++)
			cb[c][k] = cs__cut(k, ch[c]->len, p);
		for (int32_t k = 0; k < ch[c]->len; k++)
			child_of[ch[c]->list[k]] = c;
	}

	/* Messages: the overlap of each old piece with the other children's new
	 * pieces. */
	for (int32_t c = 0; c < x->nchild; c++) {
		for (int32_t k = 0; k < ch[c]->len; k++) {
			const int64_t ob = cb[c][k], oe = cb[c][k + 1];
			if (ob == oe)
				continue;
			for (int32_t j = piece_index(pb, m, ob); j < m && pb[j] < oe; j++) {
				if (child_of[x->list[j]] == c || pb[j] == pb[j + 1])
					continue;
				cs__add_message(s, stage, ch[c]->list[k], x->list[j], pb[j] > ob ? pb[j] : ob,
				                pb[j + 1] < oe ? pb[j + 1] : oe);
			}
		}
	}

	/* Blends: each new piece cut where any child's old pieces change
	 * holder, one source per child, children left to right = front to back. */
	for (int32_t j = 0; j < m; j++) {
		const int64_t nb = pb[j], ne = pb[j + 1];
		if (nb == ne)
			continue;
		int32_t at[3];
		for (int32_t c = 0; c < x->nchild; c++)
			at[c] = piece_index(cb[c], ch[c]->len, nb);
		for (int64_t cur = nb; cur < ne;) {
			int32_t src[3];
			int64_t next = ne;
			for (int32_t c = 0; c < x->nchild; c++) {
				while (cb[c][at[c] + 1] <= cur)
					at[c]++;
				src[c] = ch[c]->list[at[c]];
				if (cb[c][at[c] + 1] < next)
					next = cb[c][at[c] + 1];
			}
			cs__add_blend(s, stage, x->list[j], cur, next, (uint32_t)x->nchild, src);
			cur = next;
		}
	}
}

static uint32_t emit_tree(struct tts *t, int32_t id)
{
	struct node *x = &t->nodes[id];
	if (x->nchild == 0)
		return x->tree = cs__add_leaf(t->s, x->list[0]);
	uint32_t kids[3];
	for (int32_t c = 0; c < x->nchild; c++)
		kids[c] = emit_tree(t, x->child[c]);
	return x->tree = cs__add_node(t->s, x->d, x->level_index, (uint32_t)x->nchild, kids);
}

static enum cs_status plan(cs_schedule *s, const struct cs_plan_params *params, struct cs_err *err)
{
	(void)params;
	const int32_t n = s->nranks;
	const int32_t depth = cs__log2_floor(n); /* K - 1 */
	struct tts t = {.s = s};
	enum cs_status st = CS_OK;
	t.nodes = malloc(2 * (size_t)n * sizeof *t.nodes);
	t.pool = malloc((size_t)n * (size_t)(depth + 1) * sizeof *t.pool);
	t.levels = calloc((size_t)depth + 1, sizeof *t.levels);
	t.level_len = calloc((size_t)depth + 1, sizeof *t.level_len);
	int32_t *child_of = malloc((size_t)n * sizeof *child_of);
	struct cs_range *ranges = malloc((size_t)n * sizeof *ranges);
	int64_t *bound = malloc((2 * (size_t)n + 4) * sizeof *bound);
	bool ok = t.nodes && t.pool && t.levels && t.level_len && child_of && ranges && bound;
	for (int32_t d = 0; ok && d <= depth; d++)
		ok = (t.levels[d] = malloc((size_t)n * sizeof **t.levels)) != NULL;
	if (!ok) {
		st = cs__fail(err, CS_ENOMEM, "out of memory planning %d ranks", (int)n);
		goto out;
	}
	int32_t root = construct(&t, n, depth);
	assign_order(&t, root);

	cs__set_stages(s, depth);
	for (int32_t d = 1; d <= depth; d++)
		for (int32_t i = 0; i < t.level_len[d]; i++)
			emit_node(&t, &t.nodes[t.levels[d][i]], d, child_of, ranges, bound);
	emit_tree(&t, root);
	const struct node *r = &t.nodes[root];
	for (int32_t k = 0; k < r->len; k++) {
		struct cs_range piece = cs__piece(k, r->len, s->pixels);
		if (piece.begin < piece.end)
			cs__add_final(s, r->list[k], piece.begin, piece.end);
	}
out:
	for (int32_t d = 0; t.levels && d <= depth; d++)
		free(t.levels[d]);
	free(t.levels);
	free(t.level_len);
	free(t.nodes);
	free(t.pool);
	free(child_of);
	free(ranges);
	free(bound);
	return st;
}

const struct cs_algorithm cs_algo_two_three_swap = {
	.name = "2-3-swap",
	.summary = "2-3 swap (Yu, Wang, Ma, SC08): groups of 2 and 3, any N, floor(log2 N) stages",
	.supports = NULL,
	.plan = plan,
};
