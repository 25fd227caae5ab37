/* The rank programs: per stage and rank, the positions of the rank's sends
 * (by destination, then begin), receives (by source, then begin) and blend
 * records (by begin), in compressed-sparse-row form over the stage's record
 * arrays, and the rank's partner counts.  Built once, by cs__finish, for
 * every schedule the planner or the loader makes; validation, the cost
 * model, the simulator, the executors and the canonical order read it, so
 * that no consumer re-sorts the records by rank.
 *
 * The orders come from stable counting sorts on the rank keys (O(records +
 * N) a pass), the least significant key first; only a run of one pair of
 * ranks whose begins are out of order (a hand-written file) is sorted by
 * begin.  Records naming a rank outside 0..N-1 are left out: such a file
 * fails validation, which checks the ranks before it reads the index. */
#include <stdlib.h>
#include <string.h>

#include "internal.h"

struct by_begin {
	int64_t begin;
	size_t at;
};

static int cmp_by_begin(const void *x, const void *y)
{
	const struct by_begin *a = x, *b = y;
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
	struct by_begin *v = malloc(n * sizeof *v);
	if (!v)
		return false;
	for (size_t i = 0; i < n; i++) {
		memcpy(&v[i].begin, base + at[i] * stride, sizeof v[i].begin);
		v[i].at = at[i];
	}
	qsort(v, n, sizeof *v, cmp_by_begin);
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
	/* ranks past the last valid record keep the end offset */
	return true;
}

/* A slice keeps its own rank's lists only (N offsets a stage would be most
 * of a slice): off becomes 3 x 2 offsets, partners 2. */
static bool compact(struct cs_stage_program *p, int32_t r, int32_t n, size_t nm)
{
	const size_t n1 = (size_t)n + 1, q = (size_t)r;
	size_t off[6], total = 0;
	const size_t *from[3];
	for (int k = 0; k < 3; k++) {
		const size_t a = p->off[(size_t)k * n1 + q], b = p->off[(size_t)k * n1 + q + 1];
		from[k] = p->at + (k == 0 ? 0 : k == 1 ? nm : 2 * nm) + a;
		off[2 * k] = total;
		total += b - a;
		off[2 * k + 1] = total;
	}
	size_t *at = malloc((total ? total : 1) * sizeof *at), *o = malloc(sizeof off);
	uint32_t *partners = malloc(2 * sizeof *partners);
	if (!at || !o || !partners) {
		free(at);
		free(o);
		free(partners);
		return false;
	}
	for (int k = 0; k < 3; k++)
		memcpy(at + off[2 * k], from[k], (off[2 * k + 1] - off[2 * k]) * sizeof *at);
	memcpy(o, off, sizeof off);
	partners[0] = p->partners[q];
	partners[1] = p->partners[(size_t)n + q];
	cs__program_free(p);
	*p = (struct cs_stage_program){o, at, partners};
	return true;
}

bool cs__program_build(cs_schedule *s, int32_t stage)
{
	struct cs_stage_data *st = &s->stages[stage - 1];
	struct cs_stage_program *p = &st->prog;
	cs__program_free(p);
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
		for (int32_t r = 0; r < n && ok; r++)
			ok = order_run(at + off[r], off[r + 1] - off[r], (const char *)&b[0].begin, sizeof *b);
	}
	free(tmp);
	if (ok && s->slice >= 0)
		ok = compact(p, s->slice, n, nm);
	if (!ok)
		cs__program_free(p);
	return ok;
}

void cs__program_free(struct cs_stage_program *p)
{
	free(p->off);
	free(p->at);
	free(p->partners);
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
