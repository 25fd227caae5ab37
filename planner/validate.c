/* The schedule validator: a symbolic run of the schedule.
 *
 * Instead of pixels, every rank holds segments [b, e) tagged with the run of
 * layers (depth positions lo..hi) already composited into them.  Before
 * stage 1 a rank holds [0, P) tagged with its own depth.  A message may only
 * read a segment the sender holds; a blend may only read what its rank held
 * or received; its sources, front to back, must be consecutive runs (over is
 * associative but not commutative, so only adjacent layers may combine, in
 * order); and each final piece must carry all N layers.  Every rule of
 * schedule.h is checked, and an error names the field by its JSON path. */
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

struct seg {
	int64_t b, e;
	int32_t lo, hi;
};

/* A range keyed by two ranks, for sorting messages and blend inputs. */
struct span {
	int32_t a, c;
	int64_t b, e;
	size_t index;
	int32_t aux;
};

struct holdings {
	size_t *off; /* N+1 offsets into seg */
	struct seg *seg;
	size_t nseg;
};

struct vstate {
	const cs_schedule *s;
	struct cs_err *err;
	int32_t n;
	int64_t p;
	int32_t *depth;
	struct holdings cur, next;
	int32_t *group_of;     /* per rank: group index in this stage, or -1 */
	int32_t *group_stamp;  /* stage number when group_of was set */
	int32_t *blend_stamp;  /* stage number when the rank had a blend record */
	size_t *count;         /* N+1 counters for count_refs */
	uint64_t *src_stamp;   /* per rank: the last blend (numbered across stages) listing it */
	uint64_t blend_serial;
};

#define FAIL(v, ...) cs__fail((v)->err, CS_EINVALID, __VA_ARGS__)

static int cmp_begin(const void *x, const void *y)
{
	const struct span *a = x, *b = y;
	return (a->b > b->b) - (a->b < b->b);
}

static int cmp_seg_begin(const void *x, const void *y)
{
	const struct span *a = x, *b = y;
	if (a->a != b->a)
		return a->a < b->a ? -1 : 1;
	return (a->b > b->b) - (a->b < b->b);
}

/* A message or blend input keyed by (a, c) = (receiving rank, sending
 * rank) and begin; its end is read from the record (index i of an array
 * of records `stride` bytes apart whose end field is at `end`), which keeps
 * these indexes at 24 bytes: for a million-message stage they stay within
 * the heap instead of fresh pages, whose faults cost more than the checks. */
struct ref {
	int32_t a, c;
	int64_t b;
	uint32_t i, j;
};

struct ends {
	const char *base; /* address of record 0's end field */
	size_t stride;
};

static int64_t end_of(const struct ends *e, const struct ref *r)
{
	int64_t v;
	memcpy(&v, e->base + r->i * e->stride, sizeof v);
	return v;
}

/* Stable counting sort of v[0..n) on field a (by_a) or c, ranks 0..nkeys-1. */
static void count_refs(struct ref *v, struct ref *tmp, size_t n, int32_t nkeys, size_t *count,
                       bool by_a)
{
	memset(count, 0, ((size_t)nkeys + 1) * sizeof *count);
	for (size_t i = 0; i < n; i++)
		count[(by_a ? v[i].a : v[i].c) + 1]++;
	for (int32_t k = 0; k < nkeys; k++)
		count[k + 1] += count[k];
	for (size_t i = 0; i < n; i++)
		tmp[count[by_a ? v[i].a : v[i].c]++] = v[i];
	memcpy(v, tmp, n * sizeof *v);
}

/* Is every range of x covered by the union of y's ranges with the same key
 * (a, c)?  Both sorted by (a, c, b); one linear merge.  Returns the index in
 * x of the first range that is not, with *gap its first uncovered pixel, or
 * nx. */
static size_t uncovered(const struct ref *x, size_t nx, const struct ends *xe, const struct ref *y,
                        size_t ny, const struct ends *ye, int64_t *gap)
{
	size_t j = 0;
	for (size_t i = 0; i < nx; i++) {
		const struct ref *s = &x[i];
		const int64_t e = end_of(xe, s);
		while (j < ny && (y[j].a < s->a ||
		                  (y[j].a == s->a && (y[j].c < s->c ||
		                                      (y[j].c == s->c && end_of(ye, &y[j]) <= s->b)))))
			j++;
		int64_t cur = s->b;
		for (size_t k = j; k < ny && y[k].a == s->a && y[k].c == s->c && cur < e; k++) {
			if (y[k].b > cur)
				break;
			int64_t ke = end_of(ye, &y[k]);
			if (ke > cur)
				cur = ke;
		}
		if (cur < e) {
			*gap = cur;
			return i;
		}
	}
	return nx;
}

enum query { Q_OK, Q_GAP, Q_MIXED };

/* What rank r holds over [b, e): one run lo..hi throughout, a gap (*at is
 * its first pixel), or several runs. */
static enum query query(const struct holdings *h, int32_t r, int64_t b, int64_t e, int32_t *lo,
                        int32_t *hi, int64_t *at)
{
	const struct seg *v = h->seg + h->off[r];
	size_t n = h->off[r + 1] - h->off[r], l = 0, u = n;
	while (l < u) {
		size_t mid = l + (u - l) / 2;
		if (v[mid].e <= b)
			l = mid + 1;
		else
			u = mid;
	}
	*at = b;
	if (l == n || v[l].b > b)
		return Q_GAP;
	*lo = v[l].lo;
	*hi = v[l].hi;
	int64_t cur = v[l].e;
	for (size_t i = l + 1; i < n && cur < e; i++) {
		if (v[i].b != cur) {
			*at = cur;
			return Q_GAP;
		}
		if (v[i].lo != *lo || v[i].hi != *hi)
			return Q_MIXED;
		cur = v[i].e;
	}
	*at = cur;
	return cur < e ? Q_GAP : Q_OK;
}

static enum cs_status describe_hold(struct vstate *v, enum query q, const char *path, int32_t r,
                                    int64_t b, int64_t e, int64_t at, const char *when)
{
	if (q == Q_GAP)
		return FAIL(v, "%s: rank %d holds no data at pixel %" PRId64 " of [%" PRId64 ", %" PRId64
		               ") %s", path, (int)r, at, b, e, when);
	return FAIL(v, "%s: rank %d's data over [%" PRId64 ", %" PRId64
	               ") mixes differently composited parts %s; split the range", path, (int)r, b, e,
	            when);
}

/* The checks below take the JSON path as a printf format and arguments, and
 * format it only when the check fails: validation runs over millions of
 * records, and formatting every path dominated its time. */

static enum cs_status check_range(struct vstate *v, int64_t b, int64_t e, bool allow_empty,
                                  const char *fmt, ...) CS_PRINTF(5, 6);
static enum cs_status check_range(struct vstate *v, int64_t b, int64_t e, bool allow_empty,
                                  const char *fmt, ...)
{
	if (b >= 0 && e <= v->p && (allow_empty ? e >= b : e > b))
		return CS_OK;
	char path[160];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(path, sizeof path, fmt, ap);
	va_end(ap);
	if (b < 0)
		return FAIL(v, "%s.begin: %" PRId64 " < 0", path, b);
	if (e > v->p)
		return FAIL(v, "%s.end: %" PRId64 " > pixels", path, e);
	return FAIL(v, "%s: range [%" PRId64 ", %" PRId64 ") is %s", path, b, e,
	            e < b ? "reversed" : "empty");
}

static enum cs_status check_rank(struct vstate *v, int32_t r, const char *fmt, ...)
	CS_PRINTF(3, 4);
static enum cs_status check_rank(struct vstate *v, int32_t r, const char *fmt, ...)
{
	if (r >= 0 && r < v->n)
		return CS_OK;
	char path[160];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(path, sizeof path, fmt, ap);
	va_end(ap);
	return FAIL(v, "%s: rank %d is outside 0..%d", path, (int)r, (int)v->n - 1);
}

static enum cs_status check_groups(struct vstate *v, int32_t stage, struct span **granges,
                                   size_t *ngr)
{
	const int32_t si = stage - 1;
	size_t ng;
	const struct cs_group *g = cs_schedule_groups(v->s, stage, &ng);
	size_t total = 0;
	for (size_t i = 0; i < ng; i++)
		total += g[i].size;
	struct span *gr = malloc((total ? total : 1) * sizeof *gr);
	if (!gr)
		return cs__fail(v->err, CS_ENOMEM, "out of memory validating");
	size_t k = 0;
	enum cs_status st = CS_OK;
	for (size_t i = 0; i < ng && st == CS_OK; i++) {
		if (g[i].size == 0) {
			st = FAIL(v, "stages[%d].groups[%zu].order: empty group", (int)si, i);
			break;
		}
		size_t first = k;
		for (uint32_t j = 0; j < g[i].size && st == CS_OK; j++) {
			const int32_t r = g[i].ranks[j];
			if ((st = check_rank(v, r, "stages[%d].groups[%zu].order[%u]", (int)si, i, j)) !=
			    CS_OK)
				break;
			if (v->group_stamp[r] == stage && v->group_of[r] != (int32_t)i) {
				st = FAIL(v, "stages[%d].groups[%zu].order[%u]: rank %d is also in groups[%d]",
				          (int)si, i, j, (int)r, (int)v->group_of[r]);
				break;
			}
			v->group_stamp[r] = stage;
			v->group_of[r] = (int32_t)i;
			if ((st = check_range(v, g[i].ranges[j].begin, g[i].ranges[j].end, true,
			                      "stages[%d].groups[%zu].ranges[%u]", (int)si, i, j)) != CS_OK)
				break;
			if (g[i].ranges[j].begin < g[i].ranges[j].end)
				gr[k++] = (struct span){r, 0, g[i].ranges[j].begin, g[i].ranges[j].end, j, 0};
		}
		if (st != CS_OK)
			break;
		/* the pieces of one group are disjoint */
		bool sorted = true;
		for (size_t a = first + 1; a < k && sorted; a++)
			sorted = gr[a - 1].b <= gr[a].b;
		if (!sorted)
			qsort(gr + first, k - first, sizeof *gr, cmp_begin);
		for (size_t a = first + 1; a < k; a++)
			if (gr[a].b < gr[a - 1].e) {
				st = FAIL(v, "stages[%d].groups[%zu].ranges[%zu]: overlaps ranges[%zu]", (int)si,
				          i, gr[a].index, gr[a - 1].index);
				break;
			}
	}
	if (st != CS_OK) {
		free(gr);
		return st;
	}
	qsort(gr, k, sizeof *gr, cmp_seg_begin);
	*granges = gr;
	*ngr = k;
	return CS_OK;
}

static bool in_group(const struct vstate *v, int32_t r, int32_t stage)
{
	return v->group_stamp[r] == stage;
}

/* One stage's records, and the orders its checks share (check_stage()). */
struct stage_check {
	struct vstate *v;
	int32_t stage, si; /* from 1; from 0, as the JSON paths count */
	const struct cs_message *m;
	const struct cs_blend *bl;
	size_t nm, nb, ngr;
	struct span *gr; /* the groups' pieces by rank (check_groups()) */
	struct span *bs; /* each blend's rank, layers and range */
	struct ref *ms;  /* the messages by (dst, src, begin) */
	struct ref *uses; /* the blends' uses of other ranks' data */
	struct ends mend, bend;
};

/* Messages read what the sender held before the stage, from a rank of a
 * group to another, and two between the same pair do not overlap. */
static enum cs_status check_messages(struct stage_check *c)
{
	struct vstate *v = c->v;
	const int32_t stage = c->stage, si = c->si;
	const struct cs_message *m = c->m;
	const size_t nm = c->nm;
	struct ref *ms = c->ms;
	const struct ends mend = c->mend;
	char path[128];
	enum cs_status st = CS_OK;
	for (size_t i = 0; i < nm; i++) {
#define MPATH "stages[%d].messages[%zu]", (int)si, i
		if ((st = check_rank(v, m[i].src, "stages[%d].messages[%zu].src", (int)si, i)) != CS_OK ||
		    (st = check_rank(v, m[i].dst, "stages[%d].messages[%zu].dst", (int)si, i)) != CS_OK ||
		    (st = check_range(v, m[i].begin, m[i].end, false, MPATH)) != CS_OK)
			return st;
		if (m[i].src == m[i].dst) {
			st = FAIL(v, "stages[%d].messages[%zu]: rank %d sends to itself", (int)si, i,
			          (int)m[i].src);
			return st;
		}
		if (!in_group(v, m[i].src, stage) || !in_group(v, m[i].dst, stage)) {
			st = FAIL(v, "stages[%d].messages[%zu]: rank %d is in no group of stage %d", (int)si, i,
			          (int)(in_group(v, m[i].src, stage) ? m[i].dst : m[i].src), (int)stage);
			return st;
		}
		int32_t lo, hi;
		int64_t at;
		enum query q = query(&v->cur, m[i].src, m[i].begin, m[i].end, &lo, &hi, &at);
		if (q == Q_GAP) {
			snprintf(path, sizeof path, MPATH);
			st = describe_hold(v, q, path, m[i].src, m[i].begin, m[i].end, at,
			                   "before the stage, so it cannot send it");
			return st;
		}
#undef MPATH
	}
	/* the messages by (dst, src, begin): the receivers' programs, in rank
	 * order (every rank is in range now) */
	{
		const struct cs_rank_stage p0 = cs_schedule_rank(v->s, stage, 0);
		for (size_t k = 0; k < nm; k++) {
			const struct cs_message *x = &m[p0.recvs[k]];
			ms[k] = (struct ref){x->dst, x->src, x->begin, (uint32_t)p0.recvs[k], 0};
		}
	}
	for (size_t i = 1; i < nm; i++)
		if (ms[i].a == ms[i - 1].a && ms[i].c == ms[i - 1].c && ms[i].b < end_of(&mend, &ms[i - 1])) {
			uint32_t x = ms[i].i, y = ms[i - 1].i;
			st = FAIL(v, "stages[%d].messages[%u]: overlaps messages[%u] (same src and dst)",
			          (int)si, x > y ? x : y, x > y ? y : x);
			return st;
		}

	return st;
}

/* Blends read the rank's own data or what arrived from the source: each
 * source held the range before the stage, once, the sources consecutive
 * layers front to back. */
static enum cs_status check_blends(struct stage_check *c)
{
	struct vstate *v = c->v;
	const int32_t stage = c->stage, si = c->si;
	const struct cs_blend *bl = c->bl;
	const size_t nb = c->nb;
	struct span *bs = c->bs;
	enum cs_status st = CS_OK;
	for (size_t i = 0; i < nb; i++) {
		const struct cs_blend *b = &bl[i];
#define BPATH "stages[%d].blends[%zu]", (int)si, i
		if ((st = check_rank(v, b->rank, "stages[%d].blends[%zu].rank", (int)si, i)) != CS_OK ||
		    (st = check_range(v, b->begin, b->end, false, BPATH)) != CS_OK)
			return st;
		if (!in_group(v, b->rank, stage)) {
			st = FAIL(v, "stages[%d].blends[%zu].rank: rank %d is in no group of stage %d",
			          (int)si, i, (int)b->rank, (int)stage);
			return st;
		}
		if (b->nsources == 0) {
			st = FAIL(v, "stages[%d].blends[%zu].sources: empty", (int)si, i);
			return st;
		}
		int32_t run_lo = 0, run_hi = 0;
		const uint64_t serial = ++v->blend_serial;
		for (uint32_t j = 0; j < b->nsources; j++) {
			const int32_t src = b->sources[j];
#define SPATH "stages[%d].blends[%zu].sources[%u]", (int)si, i, j
			if ((st = check_rank(v, src, SPATH)) != CS_OK)
				return st;
			char sub[160];
			if (v->src_stamp[src] == serial) {
				snprintf(sub, sizeof sub, SPATH);
				st = FAIL(v, "%s: rank %d is listed twice", sub, (int)src);
				return st;
			}
			v->src_stamp[src] = serial;
			int32_t lo, hi;
			int64_t at;
			enum query q = query(&v->cur, src, b->begin, b->end, &lo, &hi, &at);
			if (q != Q_OK) {
				snprintf(sub, sizeof sub, SPATH);
				st = describe_hold(v, q, sub, src, b->begin, b->end, at, "before the stage");
				return st;
			}
			if (j == 0) {
				run_lo = lo;
			} else if (lo != run_hi + 1) {
				snprintf(sub, sizeof sub, SPATH);
				st = FAIL(v, "%s: rank %d brings layers %d..%d but the sources before it end at "
				             "layer %d; sources must be consecutive layers, front to back",
				          sub, (int)src, (int)lo, (int)hi, (int)run_hi);
				return st;
			}
			run_hi = hi;
#undef SPATH
		}
#undef BPATH
		bs[i] = (struct span){b->rank, run_lo, b->begin, b->end, i, run_hi};
		v->blend_stamp[b->rank] = stage;
	}

	return st;
}

/* Every pixel a blend takes from another rank arrived in a message of
 * this stage, and every pixel sent is blended by its receiver.  The
 * uses of other ranks' data by (rank, src, begin): read in the blend
 * programs' (rank, begin) order, then two stable counting passes, by
 * src and then by rank. */
static enum cs_status check_coverage(struct stage_check *c)
{
	struct vstate *v = c->v;
	const int32_t stage = c->stage, si = c->si;
	const struct cs_blend *bl = c->bl;
	const size_t nm = c->nm, nb = c->nb;
	struct ref *ms = c->ms, *uses = c->uses;
	const struct ends mend = c->mend, bend = c->bend;
	size_t nuses = 0;
	enum cs_status st = CS_OK;
	{
		const struct cs_rank_stage p0 = cs_schedule_rank(v->s, stage, 0);
		for (size_t k = 0; k < nb; k++) {
			const struct cs_blend *b = &bl[p0.blends[k]];
			for (uint32_t j = 0; j < b->nsources; j++)
				if (b->sources[j] != b->rank)
					uses[nuses++] = (struct ref){b->rank, b->sources[j], b->begin,
					                             (uint32_t)p0.blends[k], j};
		}
	}
	{
		struct ref *tmp = malloc((nuses ? nuses : 1) * sizeof *tmp);
		if (!tmp) {
			st = cs__fail(v->err, CS_ENOMEM, "out of memory validating");
			return st;
		}
		count_refs(uses, tmp, nuses, v->n, v->count, false);
		count_refs(uses, tmp, nuses, v->n, v->count, true);
		free(tmp);
	}
	{
		int64_t gap;
		size_t i = uncovered(uses, nuses, &bend, ms, nm, &mend, &gap);
		if (i < nuses) {
			st = FAIL(v, "stages[%d].blends[%u].sources[%u]: no message of stage %d brings rank "
			             "%d's pixel %" PRId64 " to rank %d", (int)si, uses[i].i, uses[i].j,
			          (int)stage, (int)uses[i].c, gap, (int)uses[i].a);
			return st;
		}
		i = uncovered(ms, nm, &mend, uses, nuses, &bend, &gap);
		if (i < nm) {
			st = FAIL(v, "stages[%d].messages[%u]: pixel %" PRId64
			             " reaches rank %d but no blend of stage %d uses it",
			          (int)si, ms[i].i, gap, (int)ms[i].a, (int)stage);
			return st;
		}
	}

	return st;
}

/* After the stage: blend results replace a rank's data, others keep it;
 * two blends of one rank do not overlap. */
static enum cs_status apply_blends(struct stage_check *c)
{
	struct vstate *v = c->v;
	const int32_t stage = c->stage, si = c->si;
	const size_t nb = c->nb;
	struct span *bs = c->bs;
	enum cs_status st = CS_OK;
	{
		struct span *order = malloc((nb ? nb : 1) * sizeof *order);
		if (!order) {
			st = cs__fail(v->err, CS_ENOMEM, "out of memory validating");
			return st;
		}
		{
			/* by (rank, begin): the blend programs */
			const struct cs_rank_stage p0 = cs_schedule_rank(v->s, stage, 0);
			for (size_t j = 0; j < nb; j++)
				order[j] = bs[p0.blends[j]]; /* rank 0's list starts them all */
		}
		for (size_t i = 1; i < nb; i++)
			if (order[i].a == order[i - 1].a && order[i].b < order[i - 1].e) {
				size_t x = order[i].index, y = order[i - 1].index;
				st = FAIL(v, "stages[%d].blends[%zu]: overlaps blends[%zu] (same rank %d)",
				          (int)si, x > y ? x : y, x > y ? y : x, (int)order[i].a);
				free(order);
				return st;
			}
		size_t total = 0;
		for (int32_t r = 0; r < v->n; r++)
			total += v->blend_stamp[r] == stage ? 0 : v->cur.off[r + 1] - v->cur.off[r];
		total += nb;
		struct seg *ns = malloc((total ? total : 1) * sizeof *ns);
		if (!ns) {
			free(order);
			st = cs__fail(v->err, CS_ENOMEM, "out of memory validating");
			return st;
		}
		size_t k = 0, bi = 0;
		for (int32_t r = 0; r < v->n; r++) {
			v->next.off[r] = k;
			if (v->blend_stamp[r] == stage) {
				for (; bi < nb && order[bi].a == r; bi++)
					ns[k++] = (struct seg){order[bi].b, order[bi].e, order[bi].c, order[bi].aux};
			} else {
				size_t cnt = v->cur.off[r + 1] - v->cur.off[r];
				memcpy(ns + k, v->cur.seg + v->cur.off[r], cnt * sizeof *ns);
				k += cnt;
			}
		}
		v->next.off[v->n] = k;
		free(order);
		free(v->cur.seg);
		v->cur.seg = ns;
		v->cur.nseg = k;
		size_t *t = v->cur.off;
		v->cur.off = v->next.off;
		v->next.off = t;
	}

	return st;
}

/* Groups agree with the data: a rank's pieces are exactly what it holds. */
static enum cs_status check_group_pieces(struct stage_check *c)
{
	struct vstate *v = c->v;
	const int32_t stage = c->stage, si = c->si;
	const struct span *gr = c->gr;
	const size_t ngr = c->ngr;
	enum cs_status st = CS_OK;
	{
		size_t gi = 0;
		for (int32_t r = 0; r < v->n; r++) {
			if (!in_group(v, r, stage))
				continue;
			const struct seg *hs = v->cur.seg + v->cur.off[r];
			size_t nh = v->cur.off[r + 1] - v->cur.off[r], hi = 0;
			while (gi < ngr && gr[gi].a < r)
				gi++;
			const size_t g0 = gi;
			while (gi < ngr && gr[gi].a == r)
				gi++;
			if (g0 == gi) { /* only empty pieces: the rank retires */
				if (v->blend_stamp[r] == stage) {
					st = FAIL(v, "stages[%d].groups[%d]: rank %d has an empty piece but blends "
					             "in stage %d", (int)si, (int)v->group_of[r], (int)r, (int)stage);
					return st;
				}
				continue;
			}
			/* walk both as merged interval lists */
			size_t gj = g0;
			while (gj < gi || hi < nh) {
				int64_t gb = gj < gi ? gr[gj].b : -1, ge = gb;
				while (gj < gi && gr[gj].b == ge)
					ge = gr[gj++].e;
				int64_t hb = hi < nh ? hs[hi].b : -1, he = hb;
				while (hi < nh && hs[hi].b == he)
					he = hs[hi++].e;
				if (gb != hb || ge != he) {
					st = FAIL(v, "stages[%d].groups[%d]: rank %d's pieces do not match what its "
					             "blends leave it holding (%s [%" PRId64 ", %" PRId64 "))",
					          (int)si, (int)v->group_of[r], (int)r,
					          gb < 0 ? "it also holds" : "piece", gb < 0 ? hb : gb,
					          gb < 0 ? he : ge);
					return st;
				}
			}
		}
	}
	return st;
}

/* One stage, rule by rule, on the holdings before it; on success v->cur
 * holds what the ranks hold after it. */
static enum cs_status check_stage(struct vstate *v, int32_t stage)
{
	struct stage_check c = {.v = v, .stage = stage, .si = stage - 1};
	c.m = cs_schedule_messages(v->s, stage, &c.nm);
	c.bl = cs_schedule_blends(v->s, stage, &c.nb);
	c.mend = (struct ends){c.m ? (const char *)&c.m[0].end : NULL, sizeof *c.m};
	c.bend = (struct ends){c.bl ? (const char *)&c.bl[0].end : NULL, sizeof *c.bl};
	if (c.nm > UINT32_MAX || c.nb > UINT32_MAX)
		return cs__fail(v->err, CS_ELIMIT, "stages[%d]: more than 2^32 records in one stage",
		                (int)c.si);
	enum cs_status st = check_groups(v, stage, &c.gr, &c.ngr);
	if (st != CS_OK)
		return st;
	size_t nsrc = 0;
	for (size_t i = 0; i < c.nb; i++)
		nsrc += c.bl[i].nsources;
	c.ms = malloc((c.nm ? c.nm : 1) * sizeof *c.ms);
	c.bs = malloc((c.nb ? c.nb : 1) * sizeof *c.bs);
	c.uses = malloc((nsrc ? nsrc : 1) * sizeof *c.uses);
	if (!c.ms || !c.bs || !c.uses)
		st = cs__fail(v->err, CS_ENOMEM, "out of memory validating");
	if (st == CS_OK)
		st = check_messages(&c);
	if (st == CS_OK)
		st = check_blends(&c);
	if (st == CS_OK)
		st = check_coverage(&c);
	if (st == CS_OK)
		st = apply_blends(&c);
	if (st == CS_OK)
		st = check_group_pieces(&c);
	free(c.gr);
	free(c.ms);
	free(c.bs);
	free(c.uses);
	return st;
}

/* The tree: every node reached once, leaves in visibility order, each group
 * named by exactly one node whose subtree holds the group's ranks. */
static enum cs_status check_tree(struct vstate *v)
{
	size_t nn;
	uint32_t root;
	const struct cs_tree_node *t = cs_schedule_tree(v->s, &nn, &root);
	if (nn == 0 || root >= nn)
		return FAIL(v, "tree: missing");
	struct frame {
		uint32_t node, next;
		int32_t first_leaf;
	};
	struct frame *stack = malloc(nn * sizeof *stack);
	unsigned char *seen = calloc(nn, 1);
	size_t ngroups = 0;
	size_t *goff = malloc(((size_t)v->s->nstages + 1) * sizeof *goff);
	unsigned char *gseen = NULL;
	enum cs_status st = CS_OK;
	if (stack && goff) {
		for (int32_t i = 0; i < v->s->nstages; i++) {
			size_t c;
			cs_schedule_groups(v->s, i + 1, &c);
			goff[i] = ngroups;
			ngroups += c;
		}
		gseen = calloc(ngroups ? ngroups : 1, 1);
	}
	if (!stack || !seen || !goff || !gseen) {
		st = cs__fail(v->err, CS_ENOMEM, "out of memory validating");
		goto out;
	}
	char path[512];
	/* the JSON path of the node on top of the stack, formatted only for an
	 * error message */
#define TREE_PATH                                                                     \
	do {                                                                              \
		int len_ = snprintf(path, sizeof path, "tree");                               \
		for (size_t d_ = 1; d_ < depth && len_ < (int)sizeof path - 24; d_++)         \
			len_ += snprintf(path + len_, sizeof path - (size_t)len_, ".children[%u]", \
			                 stack[d_ - 1].next - 1);                                 \
	} while (0)
	size_t depth = 0;
	int32_t leaves = 0;
	stack[depth++] = (struct frame){root, 0, 0};
	seen[root] = 1;
	while (depth > 0) {
		struct frame *f = &stack[depth - 1];
		const struct cs_tree_node *x = &t[f->node];
		if (f->next == 0) {
			if (x->group < 0) {
				if (x->nchildren != 0 || x->stage != 0) {
					TREE_PATH;
					st = FAIL(v, "%s: a leaf has stage 0 and no children", path);
					goto out;
				}
				TREE_PATH;
				if ((st = check_rank(v, x->rank, "%s.rank", path)) != CS_OK)
					goto out;
				if (leaves >= v->n || v->s->order[leaves] != x->rank) {
					TREE_PATH;
					st = FAIL(v, "%s.rank: leaf %d is rank %d, but order[%d] is %d", path,
					          (int)leaves, (int)x->rank, (int)leaves,
					          leaves < v->n ? (int)v->s->order[leaves] : -1);
					goto out;
				}
				leaves++;
				depth--;
				continue;
			}
			if (x->stage < 1 || x->stage > v->s->nstages) {
				TREE_PATH;
				st = FAIL(v, "%s.stage: %d is outside 1..%d", path, (int)x->stage,
				          (int)v->s->nstages);
				goto out;
			}
			size_t ng;
			cs_schedule_groups(v->s, x->stage, &ng);
			if ((size_t)x->group >= ng) {
				TREE_PATH;
				st = FAIL(v, "%s.group: stage %d has no group %d", path, (int)x->stage,
				          (int)x->group);
				goto out;
			}
			if (gseen[goff[x->stage - 1] + (size_t)x->group]++) {
				TREE_PATH;
				st = FAIL(v, "%s.group: stages[%d].groups[%d] is named by two nodes", path,
				          (int)x->stage - 1, (int)x->group);
				goto out;
			}
			if (x->nchildren == 0) {
				TREE_PATH;
				st = FAIL(v, "%s.children: an internal node needs children", path);
				goto out;
			}
			f->first_leaf = leaves;
		}
		if (f->next < x->nchildren) {
			uint32_t c = x->children[f->next++];
			if (c >= nn || seen[c]) {
				TREE_PATH;
				st = FAIL(v, "%s.children[%u]: %s", path, f->next - 1,
				          c >= nn ? "no such node" : "node reached twice");
				goto out;
			}
			if (t[c].stage >= x->stage) {
				TREE_PATH;
				st = FAIL(v, "%s.children[%u].stage: %d is not below the parent's %d", path,
				          f->next - 1, (int)t[c].stage, (int)x->stage);
				goto out;
			}
			seen[c] = 1;
			stack[depth++] = (struct frame){c, 0, 0};
			continue;
		}
		/* all children done: the group's ranks lie in this subtree */
		size_t ng;
		const struct cs_group *g = cs_schedule_groups(v->s, x->stage, &ng);
		const struct cs_group *grp = &g[x->group];
		for (uint32_t j = 0; j < grp->size; j++) {
			int32_t r = grp->ranks[j];
			int32_t d = v->depth[r];
			if (d < f->first_leaf || d >= leaves) {
				TREE_PATH;
				st = FAIL(v, "stages[%d].groups[%d].order[%u]: rank %d is not a leaf under %s",
				          (int)x->stage - 1, (int)x->group, j, (int)r, path);
				goto out;
			}
		}
		depth--;
	}
	if (leaves != v->n) {
		st = FAIL(v, "tree: %d leaves for %d ranks", (int)leaves, (int)v->n);
		goto out;
	}
	for (int32_t i = 0; i < v->s->nstages; i++) {
		size_t c;
		cs_schedule_groups(v->s, i + 1, &c);
		for (size_t j = 0; j < c; j++)
			if (!gseen[goff[i] + j]) {
				st = FAIL(v, "stages[%d].groups[%zu]: no tree node names this group",
				          (int)i, j);
				goto out;
			}
	}
#undef TREE_PATH
out:
	free(stack);
	free(seen);
	free(goff);
	free(gseen);
	return st;
}

static int cmp_final(const void *x, const void *y)
{
	const struct span *a = x, *b = y;
	return (a->b > b->b) - (a->b < b->b);
}

static enum cs_status check_final(struct vstate *v)
{
	size_t nf;
	const struct cs_piece *f = cs_schedule_final(v->s, &nf);
	struct span *sorted = malloc((nf ? nf : 1) * sizeof *sorted);
	if (!sorted)
		return cs__fail(v->err, CS_ENOMEM, "out of memory validating");
	enum cs_status st = CS_OK;
	char path[64];
	for (size_t i = 0; i < nf && st == CS_OK; i++) {
		snprintf(path, sizeof path, "final[%zu]", i);
		if ((st = check_rank(v, f[i].rank, "final[%zu].rank", i)) != CS_OK ||
		    (st = check_range(v, f[i].begin, f[i].end, false, "final[%zu]", i)) != CS_OK)
			break;
		int32_t lo, hi;
		int64_t at;
		enum query q = query(&v->cur, f[i].rank, f[i].begin, f[i].end, &lo, &hi, &at);
		if (q != Q_OK)
			st = describe_hold(v, q, path, f[i].rank, f[i].begin, f[i].end, at,
			                   "after the last stage");
		else if (lo != 0 || hi != v->n - 1)
			st = FAIL(v, "%s: rank %d's pixels [%" PRId64 ", %" PRId64
			             ") hold layers %d..%d, not all of 0..%d", path, (int)f[i].rank,
			          f[i].begin, f[i].end, (int)lo, (int)hi, (int)v->n - 1);
		sorted[i] = (struct span){0, 0, f[i].begin, f[i].end, i, 0};
	}
	if (st == CS_OK) {
		qsort(sorted, nf, sizeof *sorted, cmp_final);
		int64_t cur = 0;
		for (size_t i = 0; i < nf && st == CS_OK; i++) {
			if (sorted[i].b < cur)
				st = FAIL(v, "final[%zu]: overlaps final[%zu]", sorted[i].index,
				          sorted[i - 1].index);
			else if (sorted[i].b > cur)
				st = FAIL(v, "final: pixels [%" PRId64 ", %" PRId64 ") are owned by no rank", cur,
				          sorted[i].b);
			cur = sorted[i].e;
		}
		if (st == CS_OK && cur < v->p)
			st = FAIL(v, "final: pixels [%" PRId64 ", %" PRId64 ") are owned by no rank", cur,
			          v->p);
	}
	free(sorted);
	return st;
}

/* What a slice shows alone: its records' ranges and types, and that each is
 * its rank's.  The rules across ranks held on the whole schedule it was cut
 * from (slice.c). */
static enum cs_status validate_slice(struct vstate *v)
{
	const cs_schedule *s = v->s;
	const int32_t me = s->slice;
	enum cs_status st;
	if ((st = check_rank(v, me, "slice")) != CS_OK || (st = check_rank(v, s->depth, "depth")) != CS_OK)
		return st;
	for (int32_t stage = 1; stage <= s->nstages; stage++) {
		const int si = (int)stage - 1;
		size_t ng, nm, nb;
		const struct cs_group *g = cs_schedule_groups(s, stage, &ng);
		const struct cs_message *m = cs_schedule_messages(s, stage, &nm);
		const struct cs_blend *b = cs_schedule_blends(s, stage, &nb);
		for (size_t i = 0; i < ng; i++) {
			bool mine = false;
			for (uint32_t j = 0; j < g[i].size; j++) {
				if ((st = check_rank(v, g[i].ranks[j], "stages[%d].groups[%zu].order[%u]", si, i,
				                     j)) != CS_OK ||
				    (st = check_range(v, g[i].ranges[j].begin, g[i].ranges[j].end, true,
				                      "stages[%d].groups[%zu].ranges[%u]", si, i, j)) != CS_OK)
					return st;
				mine = mine || g[i].ranks[j] == me;
			}
			if (!mine)
				return FAIL(v, "stages[%d].groups[%zu]: rank %d's slice holds a group without it",
				            si, i, (int)me);
		}
		for (size_t i = 0; i < nm; i++) {
			if ((st = check_range(v, m[i].begin, m[i].end, false, "stages[%d].messages[%zu]", si,
			                      i)) != CS_OK)
				return st;
			if (m[i].src == m[i].dst)
				return FAIL(v, "stages[%d].messages[%zu]: rank %d sends to itself", si, i,
				            (int)m[i].src);
			if (m[i].src != me && m[i].dst != me)
				return FAIL(v, "stages[%d].messages[%zu]: neither end is rank %d, whose slice it is",
				            si, i, (int)me);
		}
		for (size_t i = 0; i < nb; i++) {
			if (b[i].rank != me)
				return FAIL(v, "stages[%d].blends[%zu].rank: %d in rank %d's slice", si, i,
				            (int)b[i].rank, (int)me);
			if ((st = check_range(v, b[i].begin, b[i].end, false, "stages[%d].blends[%zu]", si,
			                      i)) != CS_OK)
				return st;
			if (b[i].nsources == 0)
				return FAIL(v, "stages[%d].blends[%zu].sources: empty", si, i);
			for (uint32_t j = 0; j < b[i].nsources; j++) {
				if ((st = check_rank(v, b[i].sources[j], "stages[%d].blends[%zu].sources[%u]", si,
				                     i, j)) != CS_OK)
					return st;
				for (uint32_t k = 0; k < j; k++)
					if (b[i].sources[k] == b[i].sources[j])
						return FAIL(v, "stages[%d].blends[%zu].sources[%u]: rank %d is listed twice",
						            si, i, j, (int)b[i].sources[j]);
			}
		}
	}
	size_t nf;
	const struct cs_piece *f = cs_schedule_final(s, &nf);
	for (size_t i = 0; i < nf; i++) {
		if (f[i].rank != me)
			return FAIL(v, "final[%zu].rank: %d in rank %d's slice", i, (int)f[i].rank, (int)me);
		if ((st = check_range(v, f[i].begin, f[i].end, false, "final[%zu]", i)) != CS_OK)
			return st;
	}
	return CS_OK;
}

enum cs_status cs_schedule_validate(const cs_schedule *s, struct cs_err *err)
{
	if (!s)
		return cs__fail(err, CS_EINVAL, "no schedule");
	struct vstate v = {.s = s, .err = err, .n = s->nranks, .p = s->pixels};
	if (v.n < 1 || v.n > CS_MAX_RANKS)
		return FAIL(&v, "ranks: %d is outside 1..%d", (int)v.n, (int)CS_MAX_RANKS);
	if (s->width < 1 || s->height < 1 || s->pixels != s->width * s->height ||
	    s->pixels > CS_MAX_PIXELS)
		return FAIL(&v, "pixels: %" PRId64 " is not width x height = %" PRId64 " x %" PRId64
		                " within 1..2^53", s->pixels, s->width, s->height);
	if (s->slice >= 0)
		return validate_slice(&v);
	const size_t n = (size_t)v.n;
	v.depth = malloc(n * sizeof *v.depth);
	v.group_of = malloc(n * sizeof *v.group_of);
	v.group_stamp = calloc(n, sizeof *v.group_stamp);
	v.blend_stamp = calloc(n, sizeof *v.blend_stamp);
	v.src_stamp = calloc(n, sizeof *v.src_stamp);
	v.count = malloc((n + 1) * sizeof *v.count);
	v.cur.off = malloc((n + 1) * sizeof *v.cur.off);
	v.next.off = malloc((n + 1) * sizeof *v.next.off);
	v.cur.seg = malloc(n * sizeof *v.cur.seg);
	enum cs_status st = CS_OK;
	if (!v.depth || !v.group_of || !v.group_stamp || !v.blend_stamp || !v.src_stamp || !v.count || !v.cur.off ||
	    !v.next.off || !v.cur.seg) {
		st = cs__fail(err, CS_ENOMEM, "out of memory validating");
		goto out;
	}
	for (size_t i = 0; i < n; i++)
		v.depth[i] = -1;
	for (int32_t i = 0; i < v.n; i++) {
		int32_t r = s->order[i];
		if (r < 0 || r >= v.n || v.depth[r] >= 0) {
			st = FAIL(&v, "order[%d]: %d is %s", (int)i, (int)r,
			          r < 0 || r >= v.n ? "not a rank" : "listed twice");
			goto out;
		}
		v.depth[r] = i;
	}
	for (int32_t r = 0; r < v.n; r++) {
		v.cur.off[r] = (size_t)r;
		v.cur.seg[r] = (struct seg){0, v.p, v.depth[r], v.depth[r]};
	}
	v.cur.off[n] = n;
	v.cur.nseg = n;
	for (int32_t stage = 1; stage <= s->nstages && st == CS_OK; stage++)
		st = check_stage(&v, stage);
	if (st == CS_OK)
		st = check_tree(&v);
	if (st == CS_OK)
		st = check_final(&v);
out:
	free(v.depth);
	free(v.group_of);
	free(v.group_stamp);
	free(v.blend_stamp);
	free(v.src_stamp);
	free(v.count);
	free(v.cur.off);
	free(v.next.off);
	free(v.cur.seg);
	return st;
}
