/* The schedule model: builder, canonical order, accessors. */
#include <stdlib.h>
#include <string.h>

#include "internal.h"

cs_schedule *cs__schedule_blank(void)
{
	cs_schedule *s = calloc(1, sizeof *s);
	if (!s)
		return NULL;
	s->slice = -1;
	cs__vec_init(&s->final, sizeof(struct cs_piece));
	cs__vec_init(&s->nodes, sizeof(struct cs_tree_node));
	return s;
}

bool cs__set_header(cs_schedule *s, const char *algorithm, int32_t nranks, int64_t width,
                    int64_t height, const int32_t *order, int32_t slice, int32_t depth)
{
	size_t alen = strlen(algorithm);
	char *name = malloc(alen + 1);
	int32_t *ord = slice < 0 ? malloc((size_t)nranks * sizeof *ord) : NULL;
	if (!name || (slice < 0 && !ord)) {
		free(name);
		free(ord);
		return false;
	}
	memcpy(name, algorithm, alen + 1);
	for (int32_t i = 0; ord && i < nranks; i++)
		ord[i] = order ? order[i] : i;
	free(s->algorithm);
	free(s->order);
	s->algorithm = name;
	s->order = ord;
	s->nranks = nranks;
	s->width = width;
	s->height = height;
	s->pixels = width * height;
	s->slice = slice;
	s->depth = slice < 0 ? 0 : depth;
	return true;
}

cs_schedule *cs__schedule_new(const char *algorithm, int32_t nranks, int64_t width, int64_t height,
                              const int32_t *order)
{
	cs_schedule *s = cs__schedule_blank();
	if (s && !cs__set_header(s, algorithm, nranks, width, height, order, -1, 0)) {
		cs_schedule_free(s);
		return NULL;
	}
	return s;
}

void cs_schedule_free(cs_schedule *s)
{
	if (!s)
		return;
	for (int32_t i = 0; i < s->nstages; i++) {
		cs__vec_free(&s->stages[i].groups);
		cs__vec_free(&s->stages[i].messages);
		cs__vec_free(&s->stages[i].blends);
		cs__program_free(&s->stages[i].prog);
	}
	free(s->stages);
	cs__vec_free(&s->final);
	cs__vec_free(&s->nodes);
	cs__arena_free(&s->arena);
	free(s->foff);
	free(s->fat);
	free(s->algorithm);
	free(s->order);
	free(s);
}

static void init_stage(struct cs_stage_data *st)
{
	cs__vec_init(&st->groups, sizeof(struct cs_group));
	cs__vec_init(&st->messages, sizeof(struct cs_message));
	cs__vec_init(&st->blends, sizeof(struct cs_blend));
}

void cs__set_stages(cs_schedule *s, int32_t nstages)
{
	if (nstages <= 0)
		return;
	s->stages = calloc((size_t)nstages, sizeof *s->stages);
	if (!s->stages) {
		s->oom = true;
		return;
	}
	s->nstages = s->stages_cap = nstages;
	for (int32_t i = 0; i < nstages; i++)
		init_stage(&s->stages[i]);
}

int32_t cs__add_stage(cs_schedule *s)
{
	if (s->nstages == INT32_MAX) {
		s->oom = true;
		return 0;
	}
	if (s->nstages == s->stages_cap) {
		/* doubling: a file's stage count is known only at its end */
		int32_t cap = s->stages_cap > INT32_MAX / 2 ? INT32_MAX
		            : s->stages_cap ? 2 * s->stages_cap : 8;
		struct cs_stage_data *grown = realloc(s->stages, (size_t)cap * sizeof *grown);
		if (!grown) {
			s->oom = true;
			return 0;
		}
		s->stages = grown;
		s->stages_cap = cap;
	}
	struct cs_stage_data *st = &s->stages[s->nstages];
	memset(st, 0, sizeof *st);
	init_stage(st);
	return ++s->nstages;
}

static struct cs_stage_data *stage_at(cs_schedule *s, int32_t stage)
{
	if (stage < 1 || stage > s->nstages) {
		s->bug = true; /* reported by cs__finish, never ignored */
		return NULL;
	}
	return &s->stages[stage - 1];
}

static void *arena_copy(cs_schedule *s, const void *src, size_t bytes)
{
	void *p = cs__arena_alloc(&s->arena, bytes);
	if (!p) {
		s->oom = true;
		return NULL;
	}
	if (bytes)
		memcpy(p, src, bytes);
	return p;
}

void cs__add_group(cs_schedule *s, int32_t stage, uint32_t size, const int32_t *ranks,
                   const struct cs_range *ranges)
{
	struct cs_stage_data *st = stage_at(s, stage);
	if (!st)
		return;
	struct cs_group *g = cs__vec_push(&st->groups);
	if (!g) {
		s->oom = true;
		return;
	}
	g->size = size;
	g->ranks = arena_copy(s, ranks, size * sizeof *ranks);
	g->ranges = arena_copy(s, ranges, size * sizeof *ranges);
}

void cs__add_message(cs_schedule *s, int32_t stage, int32_t src, int32_t dst, int64_t begin,
                     int64_t end)
{
	struct cs_stage_data *st = stage_at(s, stage);
	if (!st)
		return;
	if (s->sink) {
		s->sink->message(s->sink->ctx, stage, src, dst, begin, end);
		return;
	}
	struct cs_message *m = cs__vec_push(&st->messages);
	if (!m) {
		s->oom = true;
		return;
	}
	*m = (struct cs_message){src, dst, begin, end};
}

void cs__add_blend(cs_schedule *s, int32_t stage, int32_t rank, int64_t begin, int64_t end,
                   uint32_t nsources, const int32_t *sources)
{
	struct cs_stage_data *st = stage_at(s, stage);
	if (!st)
		return;
	if (s->sink) {
		s->sink->blend(s->sink->ctx, stage, rank, begin, end, nsources);
		return;
	}
	struct cs_blend *b = cs__vec_push(&st->blends);
	if (!b) {
		s->oom = true;
		return;
	}
	*b = (struct cs_blend){rank, nsources, begin, end,
	                       arena_copy(s, sources, nsources * sizeof *sources)};
}

void cs__add_final(cs_schedule *s, int32_t rank, int64_t begin, int64_t end)
{
	struct cs_piece *p = cs__vec_push(&s->final);
	if (!p) {
		s->oom = true;
		return;
	}
	*p = (struct cs_piece){rank, begin, end};
}

uint32_t cs__add_leaf(cs_schedule *s, int32_t rank)
{
	uint32_t i = cs__add_node(s, 0, -1, 0, NULL);
	if (i != UINT32_MAX)
		((struct cs_tree_node *)s->nodes.data)[i].rank = rank;
	return i;
}

uint32_t cs__add_node(cs_schedule *s, int32_t stage, int32_t group, uint32_t nchildren,
                      const uint32_t *children)
{
	struct cs_tree_node *n = cs__vec_push(&s->nodes);
	if (!n) {
		s->oom = true;
		return UINT32_MAX;
	}
	*n = (struct cs_tree_node){stage, group, -1, nchildren,
	                           arena_copy(s, children, nchildren * sizeof *children)};
	s->root = (uint32_t)(s->nodes.len - 1); /* the last node added is the root */
	return s->root;
}

static bool same_sources(const struct cs_blend *x, const struct cs_blend *y)
{
	return x->nsources == y->nsources &&
	       memcmp(x->sources, y->sources, x->nsources * sizeof *x->sources) == 0;
}

/* v = the n records of `elem` bytes at positions at[0..n) of v. */
static void permute(void *v, const size_t *at, size_t n, size_t elem, char *tmp)
{
	for (size_t i = 0; i < n; i++)
		memcpy(tmp + i * elem, (const char *)v + at[i] * elem, elem);
	memcpy(v, tmp, n * elem);
}

static int cmp_piece(const void *a, const void *b)
{
	const struct cs_piece *x = a, *y = b;
	return (x->begin > y->begin) - (x->begin < y->begin);
}

void cs__canonicalize(cs_schedule *s)
{
	size_t most = 0;
	for (int32_t i = 0; i < s->nstages; i++) {
		size_t m = s->stages[i].messages.len, b = s->stages[i].blends.len;
		most = m > most ? m : most;
		most = b > most ? b : most;
	}
	size_t elem = sizeof(struct cs_message) > sizeof(struct cs_blend) ? sizeof(struct cs_message)
	                                                                   : sizeof(struct cs_blend);
	char *tmp = malloc((most ? most : 1) * elem);
	if (!tmp) {
		s->oom = true;
		return;
	}
	for (int32_t i = 0; i < s->nstages && !s->oom; i++) {
		/* The canonical order is the rank programs' own: rank 0's lists
		 * start the whole stage's (src, dst, begin) and (rank, begin)
		 * orders.  A planner names only ranks in range, so every record
		 * is in them. */
		if (!cs__program_build(s, i + 1)) {
			s->oom = true;
			break;
		}
		const struct cs_rank_stage r0 = cs_schedule_rank(s, i + 1, 0),
		                           rl = cs_schedule_rank(s, i + 1, s->nranks - 1);
		struct cs__vec *mv = &s->stages[i].messages;
		if ((size_t)(rl.sends + rl.nsends - r0.sends) != mv->len ||
		    (size_t)(rl.blends + rl.nblends - r0.blends) != s->stages[i].blends.len) {
			/* a rank out of range: left as emitted, for validation to name */
			cs__program_free(&s->stages[i].prog);
			continue;
		}
		struct cs_message *m = mv->data;
		const size_t nm0 = mv->len, nb0 = s->stages[i].blends.len;
		permute(m, r0.sends, mv->len, sizeof *m, tmp);
		size_t k = 0;
		for (size_t j = 0; j < mv->len; j++) {
			if (k > 0 && m[k - 1].src == m[j].src && m[k - 1].dst == m[j].dst &&
			    m[k - 1].end == m[j].begin)
				m[k - 1].end = m[j].end;
			else
				m[k++] = m[j];
		}
		mv->len = k;

		struct cs__vec *bv = &s->stages[i].blends;
		struct cs_blend *b = bv->data;
		permute(b, r0.blends, bv->len, sizeof *b, tmp);
		k = 0;
		for (size_t j = 0; j < bv->len; j++) {
			if (k > 0 && b[k - 1].rank == b[j].rank && b[k - 1].end == b[j].begin &&
			    same_sources(&b[k - 1], &b[j]))
				b[k - 1].end = b[j].end;
			else
				b[k++] = b[j];
		}
		bv->len = k;
		struct cs_stage_program *p = &s->stages[i].prog;
		if (mv->len != nm0 || bv->len != nb0) {
			cs__program_free(p); /* records merged: cs__finish rebuilds */
			continue;
		}
		/* Nothing merged: the records moved to their send (and blend)
		 * list positions, so those lists become 0, 1, 2, ... and the
		 * receive lists follow the move; no second build. */
		size_t *moved_to = (size_t *)(void *)tmp;
		for (size_t q = 0; q < nm0; q++)
			moved_to[p->at[q]] = q;
		for (size_t q = 0; q < nm0; q++) {
			p->at[nm0 + q] = moved_to[p->at[nm0 + q]];
			p->at[q] = q;
		}
		for (size_t q = 0; q < nb0; q++)
			p->at[2 * nm0 + q] = q;
	}
	free(tmp);
	struct cs_piece *f = s->final.data;
	if (s->final.len > 1)
		qsort(f, s->final.len, sizeof *f, cmp_piece);
	size_t k = 0;
	for (size_t j = 0; j < s->final.len; j++) {
		if (k > 0 && f[k - 1].rank == f[j].rank && f[k - 1].end == f[j].begin)
			f[k - 1].end = f[j].end;
		else
			f[k++] = f[j];
	}
	s->final.len = k;
}

enum cs_status cs__finish(cs_schedule *s, struct cs_err *err)
{
	if (s->bug)
		return cs__fail(err, CS_EINTERNAL,
		                "internal error: %s wrote a record for a stage outside 1..%d (please "
		                "report this)",
		                s->algorithm ? s->algorithm : "the reader", (int)s->nstages);
	if (s->oom)
		return cs__fail(err, CS_ENOMEM, "out of memory while building the schedule");
	for (int32_t i = 0; i < s->nstages; i++)
		if (!s->stages[i].prog.off && !cs__program_build(s, i + 1))
			return cs__fail(err, CS_ENOMEM, "out of memory indexing stage %d by rank", (int)i + 1);
	if (s->slice < 0 && !cs__final_index(s))
		return cs__fail(err, CS_ENOMEM, "out of memory indexing the final pieces by rank");
	return CS_OK;
}

const char *cs_schedule_algorithm(const cs_schedule *s) { return s->algorithm; }
int32_t cs_schedule_ranks(const cs_schedule *s) { return s->nranks; }
const struct cs_parameters *cs_schedule_parameters(const cs_schedule *s) { return &s->params; }
struct cs_parameters *cs__schedule_parameters_edit(cs_schedule *s) { return &s->params; }
int64_t cs_schedule_width(const cs_schedule *s) { return s->width; }
int64_t cs_schedule_height(const cs_schedule *s) { return s->height; }
int64_t cs_schedule_pixels(const cs_schedule *s) { return s->pixels; }
const int32_t *cs_schedule_order(const cs_schedule *s) { return s->order; }
int32_t cs_schedule_stages(const cs_schedule *s) { return s->nstages; }

static const struct cs__vec *stage_vec(const cs_schedule *s, int32_t stage, size_t which)
{
	if (stage < 1 || stage > s->nstages)
		return NULL;
	const struct cs_stage_data *st = &s->stages[stage - 1];
	return which == 0 ? &st->groups : which == 1 ? &st->messages : &st->blends;
}

#define CS_STAGE_ACCESSOR(fn, type, which)                                           \
	const type *fn(const cs_schedule *s, int32_t stage, size_t *count)               \
	{                                                                                \
		const struct cs__vec *v = stage_vec(s, stage, which);                         \
		*count = v ? v->len : 0;                                                     \
		return v ? v->data : NULL;                                                   \
	}
CS_STAGE_ACCESSOR(cs_schedule_groups, struct cs_group, 0)
CS_STAGE_ACCESSOR(cs_schedule_messages, struct cs_message, 1)
CS_STAGE_ACCESSOR(cs_schedule_blends, struct cs_blend, 2)

const struct cs_piece *cs_schedule_final(const cs_schedule *s, size_t *count)
{
	*count = s->final.len;
	return s->final.data;
}

const struct cs_tree_node *cs_schedule_tree(const cs_schedule *s, size_t *count, uint32_t *root)
{
	*count = s->nodes.len;
	if (root)
		*root = s->root;
	return s->nodes.data;
}

/* FNV-1a over 64-bit words. */
static uint64_t fnv(uint64_t h, uint64_t x)
{
	for (int i = 0; i < 8; i++) {
		h ^= (x >> (8 * i)) & 0xffu;
		h *= 0x100000001b3ULL;
	}
	return h;
}

uint64_t cs__schedule_hash(const cs_schedule *s)
{
	uint64_t h = fnv(0xcbf29ce484222325ULL, (uint64_t)s->nranks);
	h = fnv(h, (uint64_t)s->pixels);
	h = fnv(h, (uint64_t)s->nstages);
	for (int32_t i = 0; i < s->nstages; i++) {
		const struct cs_stage_data *st = &s->stages[i];
		const struct cs_message *m = st->messages.data;
		for (size_t j = 0; j < st->messages.len; j++) {
			h = fnv(h, (uint64_t)(uint32_t)m[j].src << 32 | (uint32_t)m[j].dst);
			h = fnv(h, (uint64_t)m[j].begin);
			h = fnv(h, (uint64_t)m[j].end);
		}
		const struct cs_blend *b = st->blends.data;
		for (size_t j = 0; j < st->blends.len; j++) {
			h = fnv(h, (uint64_t)(uint32_t)b[j].rank << 32 | b[j].nsources);
			h = fnv(h, (uint64_t)b[j].begin);
			h = fnv(h, (uint64_t)b[j].end);
			for (uint32_t k = 0; k < b[j].nsources; k++)
				h = fnv(h, (uint64_t)(uint32_t)b[j].sources[k]);
		}
	}
	const struct cs_piece *f = s->final.data;
	for (size_t j = 0; j < s->final.len; j++) {
		h = fnv(h, (uint64_t)(uint32_t)f[j].rank);
		h = fnv(h, (uint64_t)f[j].begin);
		h = fnv(h, (uint64_t)f[j].end);
	}
	return h;
}
