/* The rank programs: per stage and rank, the positions of the rank's sends
 * (by destination, then begin), receives (by source, then begin) and blend
 * records (by begin), in compressed-sparse-row form over the stage's record
 * arrays, and the rank's partner counts.  Built once, by cs__finish, for
 * every schedule the planner or the loader makes; validation, the cost
 * model, the simulator, the executors and the canonical order read it, so
 * that no consumer re-sorts the records by rank.  Whole schedules also
 * index each rank's group entries and final pieces, which cutting a slice
 * reads; a slice's own program holds its rank's lists only.
 *
 * The orders come from stable counting sorts on the rank keys (O(records +
 * N) a pass), the least significant key first; only a run of one pair of
 * ranks whose begins are out of order (a hand-written file) is sorted by
 * begin.  Records naming a rank outside 0..N-1 are left out: the loader
 * refuses them, so only a planner bug brings one, and validation, which
 * checks the ranks before it reads the index, names it. */
#include <stdlib.h>
#include <string.h>

#include "internal.h"

/* A record's position keyed by (peer, begin), for the sorts that cannot
 * count: a run's begins out of order, and a slice's few records. */
struct keyed {
	int64_t peer, begin;
	size_t at;
};

static int cmp_keyed(const void *x, const void *y)
{
	const struct keyed *a = x, *b = y;
	if (a->peer != b->peer)
		return a->peer < b->peer ? -1 : 1;
	if (a->begin != b->begin)
		return a->begin < b->begin ? -1 : 1;
	return (a->at > b->at) - (a->at < b->at);
}

/* Sort at[0..n) by the begins of the records they name (begin of record i
 * at base + i * stride), when they are not in order already. */
static bool order_run(size_t *at, size_t n, const char *base, size_t stride)
{
	int64_t prev = INT64_MIN, b;
	bool sorted = true;
	for (size_t i = 0; i < n && sorted; i++) {
		memcpy(&b, base + at[i] * stride, sizeof b);
		sorted = b >= prev;
		prev = b;
	}
	if (sorted)
		return true;
	struct keyed *v = malloc(n * sizeof *v);
	if (!v)
		return false;
	for (size_t i = 0; i < n; i++) {
		v[i] = (struct keyed){0, 0, at[i]};
		memcpy(&v[i].begin, base + at[i] * stride, sizeof v[i].begin);
	}
	qsort(v, n, sizeof *v, cmp_keyed);
	for (size_t i = 0; i < n; i++)
		at[i] = v[i].at;
	free(v);
	return true;
}

/* Stable counting sort of in[0..n) by key(in[i]) in 0..nkeys-1 into out;
 * off (nkeys + 1) receives the buckets' offsets. */
#define KEY_SORT(name, type, field)                                                     \
	static void name(const type *r, const size_t *in, size_t n, int32_t nkeys,          \
	                 size_t *off, size_t *out)                                          \
	{                                                                                   \
		memset(off, 0, ((size_t)nkeys + 1) * sizeof *off);                              \
		for (size_t i = 0; i < n; i++)                                                  \
			off[r[in[i]].field + 1]++;                                                  \
		for (int32_t k = 0; k < nkeys; k++)                                             \
			off[k + 1] += off[k];                                                       \
		for (size_t i = 0; i < n; i++)                                                  \
			out[off[r[in[i]].field]++] = in[i];                                         \
		memmove(off + 1, off, (size_t)nkeys * sizeof *off);                             \
		off[0] = 0;                                                                     \
	}
KEY_SORT(by_src, struct cs_message, src)
KEY_SORT(by_dst, struct cs_message, dst)
KEY_SORT(by_rank, struct cs_blend, rank)

static bool valid_rank(int32_t r, int32_t n) { return r >= 0 && r < n; }

/* The send (key = src, then dst) or receive (dst, then src) lists of a
 * stage: off gets N + 1 offsets, at the positions, partners the number of
 * distinct second keys of each rank. */
static bool message_lists(const struct cs_message *m, size_t nm, int32_t n, bool sends,
                          size_t *off, size_t *at, uint32_t *partners, size_t *tmp, size_t *tmp2)
{
	size_t k = 0;
	for (size_t i = 0; i < nm; i++)
		if (valid_rank(m[i].src, n) && valid_rank(m[i].dst, n))
			tmp[k++] = i;
	/* the second key first, then the first: stable, so (first, second,
	 * the records' own order) */
	(sends ? by_dst : by_src)(m, tmp, k, n, off, tmp2);
	(sends ? by_src : by_dst)(m, tmp2, k, n, off, at);
	for (int32_t r = 0; r < n; r++) {
		uint32_t np = 0;
		for (size_t i = off[r]; i < off[r + 1];) {
			const int32_t peer = sends ? m[at[i]].dst : m[at[i]].src;
			size_t j = i;
			while (j < off[r + 1] && (sends ? m[at[j]].dst : m[at[j]].src) == peer)
				j++;
			if (!order_run(at + i, j - i, (const char *)&m[0].begin, sizeof *m))
				return false;
			np++;
			i = j;
		}
		partners[r] = np;
	}
	return true;
}

/* A slice's program, in O(its records log its records): no N-sized arrays,
 * which would be most of a slice.  off: 3 x 2 offsets, partners 2. */
static bool slice_program(const cs_schedule *s, const struct cs_stage_data *st,
                          struct cs_stage_program *p)
{
	const int32_t r = s->slice;
	const size_t nm = st->messages.len, nb = st->blends.len;
	const struct cs_message *m = st->messages.data;
	const struct cs_blend *b = st->blends.data;
	struct keyed *k = malloc((nm + nb ? nm + nb : 1) * sizeof *k);
	p->off = malloc(6 * sizeof *p->off);
	p->at = malloc((nm + nb ? nm + nb : 1) * sizeof *p->at);
	p->partners = malloc(2 * sizeof *p->partners);
	if (!k || !p->off || !p->at || !p->partners) {
		free(k);
		return false;
	}
	size_t n = 0;
	for (int dir = 0; dir < 3; dir++) {
		const size_t from = n;
		if (dir < 2) {
			for (size_t i = 0; i < nm; i++)
				if ((dir == 0 ? m[i].src : m[i].dst) == r)
					k[n++] = (struct keyed){dir == 0 ? m[i].dst : m[i].src, m[i].begin, i};
		} else {
			for (size_t i = 0; i < nb; i++)
				if (b[i].rank == r)
					k[n++] = (struct keyed){0, b[i].begin, i};
		}
		qsort(k + from, n - from, sizeof *k, cmp_keyed);
		uint32_t peers = 0;
		for (size_t i = from; i < n; i++) {
			p->at[i] = k[i].at;
			peers += i == from || k[i].peer != k[i - 1].peer;
		}
		p->off[2 * dir] = from;
		p->off[2 * dir + 1] = n;
		if (dir < 2)
			p->partners[dir] = peers;
	}
	free(k);
	return true;
}

/* Each rank's group entries of one stage, by group then position. */
static bool group_entries(const struct cs_stage_data *st, int32_t n, struct cs_stage_program *p)
{
	const struct cs_group *g = st->groups.data;
	size_t total = 0;
	for (size_t i = 0; i < st->groups.len; i++)
		total += g[i].size;
	p->goff = calloc((size_t)n + 1, sizeof *p->goff);
	p->gent = malloc((total ? total : 1) * sizeof *p->gent);
	if (!p->goff || !p->gent)
		return false;
	for (size_t i = 0; i < st->groups.len; i++)
		for (uint32_t j = 0; j < g[i].size; j++)
			if (valid_rank(g[i].ranks[j], n))
				p->goff[g[i].ranks[j] + 1]++;
	for (int32_t r = 0; r < n; r++)
		p->goff[r + 1] += p->goff[r];
	for (size_t i = 0; i < st->groups.len; i++)
		for (uint32_t j = 0; j < g[i].size; j++)
			if (valid_rank(g[i].ranks[j], n))
				p->gent[p->goff[g[i].ranks[j]]++] = (uint64_t)i << 32 | j;
	memmove(p->goff + 1, p->goff, (size_t)n * sizeof *p->goff);
	p->goff[0] = 0;
	return true;
}

bool cs__final_index(cs_schedule *s)
{
	free(s->foff);
	free(s->fat);
	s->fat = NULL;
	const size_t nf = s->final.len, n = (size_t)s->nranks;
	const struct cs_piece *f = s->final.data;
	s->foff = calloc(n + 1, sizeof *s->foff);
	s->fat = malloc((nf ? nf : 1) * sizeof *s->fat);
	if (!s->foff || !s->fat)
		return false;
	for (size_t i = 0; i < nf; i++)
		if (valid_rank(f[i].rank, s->nranks))
			s->foff[f[i].rank + 1]++;
	for (size_t r = 0; r < n; r++)
		s->foff[r + 1] += s->foff[r];
	for (size_t i = 0; i < nf; i++)
		if (valid_rank(f[i].rank, s->nranks))
			s->fat[s->foff[f[i].rank]++] = i;
	memmove(s->foff + 1, s->foff, n * sizeof *s->foff);
	s->foff[0] = 0;
	return true;
}

const size_t *cs__schedule_final_of(const cs_schedule *s, int32_t rank, size_t *count)
{
	*count = 0;
	if (!s->foff || !valid_rank(rank, s->nranks))
		return NULL;
	*count = s->foff[rank + 1] - s->foff[rank];
	return s->fat + s->foff[rank];
}

bool cs__program_build(cs_schedule *s, int32_t stage)
{
	struct cs_stage_data *st = &s->stages[stage - 1];
	struct cs_stage_program *p = &st->prog;
	cs__program_free(p);
	if (s->slice >= 0) {
		if (slice_program(s, st, p))
			return true;
		cs__program_free(p);
		return false;
	}
	const int32_t n = s->nranks;
	const size_t nm = st->messages.len, nb = st->blends.len, n1 = (size_t)n + 1;
	const struct cs_message *m = st->messages.data;
	const struct cs_blend *b = st->blends.data;
	size_t most = nm > nb ? nm : nb;
	p->off = malloc(3 * n1 * sizeof *p->off);
	p->at = malloc((2 * nm + nb ? 2 * nm + nb : 1) * sizeof *p->at);
	p->partners = malloc((n ? 2 * (size_t)n : 1) * sizeof *p->partners);
	size_t *tmp = malloc((most ? 2 * most : 1) * sizeof *tmp);
	bool ok = p->off && p->at && p->partners && tmp;
	if (ok)
		ok = message_lists(m, nm, n, true, p->off, p->at, p->partners, tmp, tmp + most) &&
		     message_lists(m, nm, n, false, p->off + n1, p->at + nm, p->partners + n, tmp,
		                   tmp + most);
	if (ok) {
		size_t k = 0;
		for (size_t i = 0; i < nb; i++)
			if (valid_rank(b[i].rank, n))
				tmp[k++] = i;
		size_t *off = p->off + 2 * n1, *at = p->at + 2 * nm;
		by_rank(b, tmp, k, n, off, at);
		for (int32_t r = 0; r < n && ok && k; r++)
			ok = order_run(at + off[r], off[r + 1] - off[r], (const char *)&b[0].begin, sizeof *b);
	}
	free(tmp);
	if (ok)
		ok = group_entries(st, n, p);
	if (!ok)
		cs__program_free(p);
	return ok;
}

void cs__program_free(struct cs_stage_program *p)
{
	free(p->off);
	free(p->at);
	free(p->partners);
	free(p->goff);
	free(p->gent);
	*p = (struct cs_stage_program){0};
}

struct cs_rank_stage cs_schedule_rank(const cs_schedule *s, int32_t stage, int32_t rank)
{
	struct cs_rank_stage out = {0};
	if (!s || stage < 1 || stage > s->nstages || rank < 0 || rank >= s->nranks)
		return out;
	const struct cs_stage_data *st = &s->stages[stage - 1];
	const struct cs_stage_program *p = &st->prog;
	if (!p->off)
		return out;
	if (s->slice >= 0) { /* a slice knows its own rank's program only */
		if (rank != s->slice)
			return out;
		out.sends = p->at + p->off[0];
		out.nsends = p->off[1] - p->off[0];
		out.recvs = p->at + p->off[2];
		out.nrecvs = p->off[3] - p->off[2];
		out.blends = p->at + p->off[4];
		out.nblends = p->off[5] - p->off[4];
		out.send_partners = p->partners[0];
		out.recv_partners = p->partners[1];
		return out;
	}
	const size_t n1 = (size_t)s->nranks + 1, nm = st->messages.len, r = (size_t)rank;
	out.sends = p->at + p->off[r];
	out.nsends = p->off[r + 1] - p->off[r];
	out.recvs = p->at + nm + p->off[n1 + r];
	out.nrecvs = p->off[n1 + r + 1] - p->off[n1 + r];
	out.blends = p->at + 2 * nm + p->off[2 * n1 + r];
	out.nblends = p->off[2 * n1 + r + 1] - p->off[2 * n1 + r];
	out.send_partners = p->partners[r];
	out.recv_partners = p->partners[(size_t)s->nranks + r];
	return out;
}
