/* The simulator: a schedule executed window by window on in-memory ranks.
 *
 * Compositing is independent per pixel, so a schedule restricted to a
 * window [w0, w1) of pixels (every range intersected with it) is itself a
 * schedule.  For each window the N ranks' partial images are read (only
 * their active runs), composited serially in float64 as the reference, and
 * then run through every stage: first each message copies the active spans
 * of its sender's pre-stage data into a packed buffer (the wire), then each
 * blend record folds its sources (cs__blend, the per-rank step an MPI
 * executor shares).  Memory is N x window x bytes per pixel, twice (held
 * data and the stage's messages), whatever P is.
 *
 * Messages are packed in (dst, src, begin) order, so the messages one rank
 * receives from one partner sit side by side: a blend source that several
 * messages cover (the validator allows it) is one contiguous packed span. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "internal.h"
#include "bound.h"
#include "layers.h"
#include "step.h"

struct cs_sim_result {
	int64_t w, h;
	int32_t n, nstages;
	float *image;
	struct cs_sim_stage *stage;
	struct cs_sim_rank *rank; /* nstages x n */
	struct cs_sim_error error[3];
	bool have[3];
	double bound_ratio, bound_max;
	int64_t depth;
	int32_t levels;
	int64_t window, windows;
	double t_total, t_ref;
};

/* memset through a volatile pointer: the compiler turns malloc + memset(0)
 * into calloc, which maps zero pages without touching them, and touching
 * them is the point (see where the buffers are allocated). */
static void *(*volatile touch)(void *, int, size_t) = memset;

static double now(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* ---- per-stage indexes, built once ------------------------------------- */

/* A record's begin and its position, for the windows' order by begin. */
struct at_begin {
	int64_t begin;
	uint32_t idx;
};

static int cmp_at_begin(const void *x, const void *y)
{
	const struct at_begin *p = x, *q = y;
	if (p->begin != q->begin)
		return p->begin < q->begin ? -1 : 1;
	return (p->idx > q->idx) - (p->idx < q->idx);
}

struct stage_ix {
	const struct cs_message *m;
	size_t nm;
	const struct cs_blend *b;
	size_t nb;
	/* the rank programs' orders, owned by the schedule: messages by
	 * (dst, src, begin), blends by (rank, begin) */
	const size_t *mi, *bi;
	/* Positions in mi and bi ordered by begin, and the longest range, so a
	 * window visits only the records that can reach it: direct send's N^2
	 * messages would otherwise be walked once per window. */
	uint32_t *mpos, *bpos;
	int64_t *mbeg, *mend, *bbeg, *bend; /* ranges by position in mi, bi */
	int64_t mlen, blen;
	int32_t *blend_ranks; /* ranks with a blend record in this stage */
	size_t nblend_ranks;
	int64_t worst_pixels, worst_blend;
};

static int cmp_u64(const void *x, const void *y)
{
	uint64_t a = *(const uint64_t *)x, b = *(const uint64_t *)y;
	return (a > b) - (a < b);
}

/* pos = the positions 0..n-1 ordered by begin[position]. */
static bool order_by_begin(size_t n, const int64_t *begin, uint32_t *pos)
{
	struct at_begin *k = malloc((n ? n : 1) * sizeof *k);
	if (!k)
		return false;
	for (size_t j = 0; j < n; j++)
		k[j] = (struct at_begin){begin[j], (uint32_t)j};
	qsort(k, n, sizeof *k, cmp_at_begin);
	for (size_t j = 0; j < n; j++)
		pos[j] = k[j].idx;
	free(k);
	return true;
}

static bool index_stage(const cs_schedule *s, int32_t nranks, int32_t stage, struct stage_ix *x)
{
	x->m = cs_schedule_messages(s, stage, &x->nm);
	x->b = cs_schedule_blends(s, stage, &x->nb);
	/* rank 0's lists start the whole stage's (the loader refuses ranks
	 * out of range, so every record is in them) */
	const struct cs_rank_stage r0 = cs_schedule_rank(s, stage, 0);
	x->mi = r0.recvs;
	x->bi = r0.blends;
	size_t nm1 = x->nm ? x->nm : 1, nb1 = x->nb ? x->nb : 1;
	x->mbeg = malloc(nm1 * sizeof(int64_t));
	x->mend = malloc(nm1 * sizeof(int64_t));
	x->bbeg = malloc(nb1 * sizeof(int64_t));
	x->bend = malloc(nb1 * sizeof(int64_t));
	x->mpos = malloc(nm1 * sizeof *x->mpos);
	x->bpos = malloc(nb1 * sizeof *x->bpos);
	x->blend_ranks = malloc((size_t)nranks * sizeof *x->blend_ranks);
	bool ok = x->mbeg && x->mend && x->bbeg && x->bend && x->mpos && x->bpos && x->blend_ranks;
	if (ok) {
		x->worst_pixels = x->worst_blend = 0;
		x->mlen = x->blen = 0;
		for (size_t i = 0; i < x->nm; i++) {
			const struct cs_message *m = &x->m[x->mi[i]];
			int64_t len = m->end - m->begin;
			x->worst_pixels += len;
			x->mlen = len > x->mlen ? len : x->mlen;
			x->mbeg[i] = m->begin;
			x->mend[i] = m->end;
		}
		ok = order_by_begin(x->nm, x->mbeg, x->mpos);
	}
	if (ok) {
		x->nblend_ranks = 0;
		for (int32_t r = 0; r < nranks; r++)
			if (cs_schedule_rank(s, stage, r).nblends)
				x->blend_ranks[x->nblend_ranks++] = r;
		for (size_t i = 0; i < x->nb; i++) {
			const struct cs_blend *b = &x->b[x->bi[i]];
			int64_t len = b->end - b->begin;
			x->worst_blend += len * (int64_t)b->nsources;
			x->blen = len > x->blen ? len : x->blen;
			x->bbeg[i] = b->begin;
			x->bend[i] = b->end;
		}
		ok = order_by_begin(x->nb, x->bbeg, x->bpos);
	}
	return ok;
}

/* The positions (in mi or bi order, ascending) of the records that meet
 * [w0, w1): those beginning in [w0 - longest, w1) and ending after w0. */
static size_t window_hits(const uint32_t *pos, size_t n, const int64_t *begin_at,
                          const int64_t *end_at, int64_t longest, int64_t w0, int64_t w1,
                          uint64_t *hits)
{
	size_t lo = 0, hi = n;
	int64_t from = w0 - longest;
	while (lo < hi) {
		size_t mid = lo + (hi - lo) / 2;
		if (begin_at[pos[mid]] < from)
			lo = mid + 1;
		else
			hi = mid;
	}
	size_t nh = 0;
	for (size_t j = lo; j < n && begin_at[pos[j]] < w1; j++)
		if (end_at[pos[j]] > w0)
			hits[nh++] = pos[j];
	qsort(hits, nh, sizeof *hits, cmp_u64);
	return nh;
}

/* First position in mi of a message dst <- src whose end is after x. */
static size_t find_msg(const struct stage_ix *x, int32_t dst, int32_t src, int64_t at)
{
	size_t lo = 0, hi = x->nm;
	while (lo < hi) {
		size_t mid = lo + (hi - lo) / 2;
		const struct cs_message *m = &x->m[x->mi[mid]];
		bool before = m->dst != dst ? m->dst < dst : m->src != src ? m->src < src : m->end <= at;
		if (before)
			lo = mid + 1;
		else
			hi = mid;
	}
	return lo;
}

/* ---- the run ----------------------------------------------------------- */

struct slot {
	uint64_t stamp;
	size_t run_off, nruns, data_off;
};

struct sim {
	const cs_schedule *s;
	cs_layers *layers;
	struct cs_sim_options opt;
	enum cs_format fmt;
	size_t bpp;
	int32_t n, ns;
	int64_t P, W;
	float opaque;
	struct stage_ix *ix;
	uint8_t *held;             /* n x W x bpp: each rank's data in this window */
	struct cs_runs *runs;      /* n: each rank's active runs */
	struct cs_runs spare;      /* swapped in as a rank's new runs */
	struct cs_runs wire_runs;  /* the stage's packed messages */
	struct cs_bytes wire_data;
	struct slot *slot;         /* per message of the stage */
	uint64_t *hits;            /* records meeting the window */
	uint64_t *rank_stamp;      /* per rank: has a record in this window */
	struct cs_source *src;     /* per blend source */
	struct cs_blend_scratch scratch;
	float *layer;              /* W x 4: one partial image as read */
	struct cs_runs layer_runs;
	struct cs__meter meter;    /* the float64 reference and the errors against it */
	float *seq[2];             /* W x 4 float32 sequential, f2b and b2f */
	const int32_t *order;
	uint64_t stamp;
	cs_sim_result *r;
};

static uint8_t *held_of(struct sim *m, int32_t rank)
{
	return m->held + (size_t)rank * (size_t)m->W * m->bpp;
}

static void sim_free(struct sim *m)
{
	if (m->ix)
		for (int32_t i = 0; i < m->ns; i++) {
			struct stage_ix *x = &m->ix[i];
			free(x->mpos);
			free(x->bpos);
			free(x->mbeg);
			free(x->mend);
			free(x->bbeg);
			free(x->bend);
			free(x->blend_ranks);
		}
	free(m->ix);
	free(m->held);
	if (m->runs)
		for (int32_t i = 0; i < m->n; i++)
			cs__runs_free(&m->runs[i]);
	free(m->runs);
	cs__runs_free(&m->spare);
	cs__runs_free(&m->wire_runs);
	cs__bytes_free(&m->wire_data);
	free(m->slot);
	free(m->hits);
	free(m->rank_stamp);
	free(m->src);
	cs__blend_scratch_free(&m->scratch);
	free(m->layer);
	cs__runs_free(&m->layer_runs);
	cs__meter_free(&m->meter);
	free(m->seq[0]);
	free(m->seq[1]);
}

/* Drop pixels with alpha < eps from a run list (the blank threshold). */
static bool threshold_runs(struct cs_runs *in, struct cs_runs *out, const float *rgba, float eps)
{
	out->n = 0;
	for (size_t i = 0; i < in->n; i++) {
		if (!cs__runs_reserve(out, out->n + (in->v[i].e - in->v[i].b + 1) / 2 + 1))
			return false;
		for (uint32_t x = in->v[i].b; x < in->v[i].e; x++)
			if (rgba[4 * (size_t)x + 3] >= eps)
				cs__runs_append(out, x, x + 1);
	}
	return true;
}

/* Read every layer of the window, composite the float64 reference (and the
 * float32 sequential ones), and load the ranks' held data. */
static enum cs_status load_window(struct sim *m, int64_t w0, int64_t w1, struct cs_err *err)
{
	uint32_t len = (uint32_t)(w1 - w0);
	cs__meter_clear(&m->meter, len);
	if (m->opt.sequential) {
		memset(m->seq[0], 0, (size_t)len * 16);
		memset(m->seq[1], 0, (size_t)len * 16);
	}
	float eps = (float)m->opt.blank_alpha;
	for (int32_t i = 0; i < m->n; i++) {
		int32_t r = m->order[i];
		/* float32 is the storage format itself: read straight into the
		 * rank's buffer and skip a copy */
		bool direct = m->fmt == CS_RGBA32F;
		float *layer = direct ? (float *)held_of(m, r) : m->layer;
		m->layer_runs.n = 0;
		if (m->opt.dense)
			memset(layer, 0, (size_t)len * 16);
		enum cs_status st =
			cs__layers_read_sparse(m->layers, r, w0, w1, layer, &m->layer_runs, err);
		if (st)
			return st;
		cs__meter_under(&m->meter, layer, &m->layer_runs);
		if (m->opt.sequential)
			for (size_t k = 0; k < m->layer_runs.n; k++)
				for (uint32_t x = m->layer_runs.v[k].b; x < m->layer_runs.v[k].e; x++)
					cs__over(m->seq[0] + 4 * (size_t)x, m->seq[0] + 4 * (size_t)x,
					         layer + 4 * (size_t)x, 1);
		struct cs_runs *rr = &m->runs[r];
		rr->n = 0;
		if (m->opt.dense) {
			if (!cs__runs_reserve(rr, 1))
				return cs__fail(err, CS_ENOMEM, "out of memory");
			rr->v[rr->n++] = (struct cs_run){0, len};
		} else if (eps > 0) {
			if (!threshold_runs(&m->layer_runs, rr, layer, eps))
				return cs__fail(err, CS_ENOMEM, "out of memory");
		} else {
			if (!cs__runs_reserve(rr, m->layer_runs.n))
				return cs__fail(err, CS_ENOMEM, "out of memory");
			memcpy(rr->v, m->layer_runs.v, m->layer_runs.n * sizeof *rr->v);
			rr->n = m->layer_runs.n;
		}
		if (direct)
			continue;
		uint8_t *h = held_of(m, r);
		for (size_t k = 0; k < rr->n; k++)
			cs__encode(m->fmt, h + (size_t)rr->v[k].b * m->bpp, layer + 4 * (size_t)rr->v[k].b,
			           rr->v[k].e - rr->v[k].b);
	}
	if (m->opt.sequential) /* back to front: a second pass, farthest first */
		for (int32_t i = m->n - 1; i >= 0; i--) {
			m->layer_runs.n = 0;
			enum cs_status st = cs__layers_read_sparse(m->layers, m->order[i], w0, w1, m->layer,
			                                           &m->layer_runs, err);
			if (st)
				return st;
			for (size_t k = 0; k < m->layer_runs.n; k++)
				for (uint32_t x = m->layer_runs.v[k].b; x < m->layer_runs.v[k].e; x++)
					cs__over(m->seq[1] + 4 * (size_t)x, m->layer + 4 * (size_t)x,
					         m->seq[1] + 4 * (size_t)x, 1);
		}
	return CS_OK;
}

static enum cs_status run_stage(struct sim *m, int32_t stage, int64_t w0, int64_t w1,
                                struct cs_err *err)
{
	struct stage_ix *x = &m->ix[stage - 1];
	struct cs_sim_stage *ss = &m->r->stage[stage - 1];
	struct cs_sim_rank *rk = &m->r->rank[(size_t)(stage - 1) * (size_t)m->n];
	uint64_t stamp = ++m->stamp;
	double t0 = now();

	/* The exchange: every message that meets the window reads its sender's
	 * pre-stage data, packed in (dst, src, begin) order. */
	m->wire_runs.n = 0;
	m->wire_data.n = 0;
	size_t nh = window_hits(x->mpos, x->nm, x->mbeg, x->mend, x->mlen, w0, w1, m->hits);
	for (size_t h = 0; h < nh; h++) {
		size_t j = (size_t)m->hits[h];
		const struct cs_message *msg = &x->m[x->mi[j]];
		int64_t b = msg->begin > w0 ? msg->begin : w0, e = msg->end < w1 ? msg->end : w1;
		size_t r0 = m->wire_runs.n;
		struct slot *sl = &m->slot[j];
		sl->stamp = stamp;
		sl->run_off = r0;
		sl->data_off = m->wire_data.n;
		const struct cs_runs *sr = &m->runs[msg->src];
		int64_t active = cs__pack(m->bpp, sr->v, sr->n, held_of(m, msg->src), (uint32_t)(b - w0),
		                          (uint32_t)(e - w0), &m->wire_runs, &m->wire_data);
		if (active < 0)
			return cs__fail(err, CS_ENOMEM, "out of memory packing messages");
		sl->nruns = m->wire_runs.n - r0;
		int64_t nr = (int64_t)sl->nruns;
		int64_t bytes = active * (int64_t)m->bpp + nr * CS_RUN_HEADER_BYTES;
		rk[msg->src].sent_pixels += active;
		rk[msg->src].sent_bytes += bytes;
		rk[msg->dst].recv_pixels += active;
		rk[msg->dst].recv_bytes += bytes;
		ss->sent_pixels += active;
		ss->sent_bytes += bytes;
		ss->runs += nr;
	}
	double t1 = now();

	/* A rank with records in this stage holds only what they produce: in
	 * this window, nothing unless one of them meets it. */
	nh = window_hits(x->bpos, x->nb, x->bbeg, x->bend, x->blen, w0, w1, m->hits);
	for (size_t h = 0; h < nh; h++)
		m->rank_stamp[x->b[x->bi[m->hits[h]]].rank] = stamp;
	for (size_t i = 0; i < x->nblend_ranks; i++)
		if (m->rank_stamp[x->blend_ranks[i]] != stamp)
			m->runs[x->blend_ranks[i]].n = 0;

	/* The blends, rank by rank; a rank's new runs replace its old ones only
	 * after all its records, which read the old ones. */
	for (size_t h = 0; h < nh;) {
		int32_t rank = x->b[x->bi[m->hits[h]]].rank;
		struct cs_runs *out = &m->spare;
		out->n = 0;
		for (; h < nh && x->b[x->bi[m->hits[h]]].rank == rank; h++) {
			const struct cs_blend *bl = &x->b[x->bi[m->hits[h]]];
			int64_t b = bl->begin > w0 ? bl->begin : w0, e = bl->end < w1 ? bl->end : w1;
			for (uint32_t k = 0; k < bl->nsources; k++) {
				int32_t q = bl->sources[k];
				if (q == rank) {
					m->src[k] = (struct cs_source){m->runs[rank].v, m->runs[rank].n,
					                               held_of(m, rank), false};
					continue;
				}
				size_t f = find_msg(x, rank, q, b);
				if (f >= x->nm || m->slot[f].stamp != stamp || x->m[x->mi[f]].src != q ||
				    x->m[x->mi[f]].dst != rank || x->m[x->mi[f]].begin > b)
					return cs__fail(err, CS_EINVALID,
					                "stage %d: no message brings rank %d's pixel %lld to rank %d",
					                (int)stage, (int)q, (long long)b, (int)rank);
				size_t l = f;
				while (l + 1 < x->nm && m->slot[l + 1].stamp == stamp &&
				       x->m[x->mi[l + 1]].dst == rank && x->m[x->mi[l + 1]].src == q &&
				       x->m[x->mi[l + 1]].begin < e)
					l++;
				size_t run_end = m->slot[l].run_off + m->slot[l].nruns;
				m->src[k] = (struct cs_source){m->wire_runs.v + m->slot[f].run_off,
				                               run_end - m->slot[f].run_off,
				                               m->wire_data.v + m->slot[f].data_off, true};
			}
			struct cs_blend_count cnt = {0, 0};
			enum cs_status st =
				cs__blend(m->fmt, m->src, bl->nsources, (uint32_t)(b - w0), (uint32_t)(e - w0),
				          held_of(m, rank), out, m->opaque, &m->scratch, &cnt);
			if (st)
				return cs__fail(err, st, "out of memory blending");
			rk[rank].blend_pixels += cnt.in_pixels;
			rk[rank].over_ops += cnt.over_ops;
			ss->blend_pixels += cnt.in_pixels;
			ss->over_ops += cnt.over_ops;
		}
		struct cs_runs t = m->runs[rank];
		m->runs[rank] = *out;
		*out = t;
	}
	double t2 = now();
	ss->time_exchange += t1 - t0;
	ss->time_blend += t2 - t1;
	return CS_OK;
}

static void gather(struct sim *m, int64_t w0, int64_t w1)
{
	size_t nf;
	const struct cs_piece *f = cs_schedule_final(m->s, &nf);
	for (size_t i = 0; i < nf; i++) {
		int64_t b = f[i].begin > w0 ? f[i].begin : w0, e = f[i].end < w1 ? f[i].end : w1;
		if (b >= e)
			continue;
		const struct cs_runs *rr = &m->runs[f[i].rank];
		const uint8_t *h = held_of(m, f[i].rank);
		uint32_t lb = (uint32_t)(b - w0), le = (uint32_t)(e - w0);
		for (size_t k = cs__runs_seek(rr->v, rr->n, lb); k < rr->n && rr->v[k].b < le; k++) {
			uint32_t rb = rr->v[k].b > lb ? rr->v[k].b : lb, re = rr->v[k].e < le ? rr->v[k].e : le;
			cs__decode(m->fmt, m->r->image + 4 * (size_t)(w0 + rb), h + (size_t)rb * m->bpp,
			           re - rb);
		}
	}
}

void cs_sim_result_free(cs_sim_result *r)
{
	if (!r)
		return;
	free(r->image);
	free(r->stage);
	free(r->rank);
	free(r);
}

enum cs_status cs_simulate(const cs_schedule *s, cs_layers *layers, const struct cs_sim_options *opt,
                           cs_sim_result **out, struct cs_err *err)
{
	*out = NULL;
	if (cs_schedule_slice_rank(s) >= 0)
		return cs__fail(err, CS_EINVAL,
		                "the schedule is rank %d's slice; the simulator needs the whole schedule",
		                (int)cs_schedule_slice_rank(s));
	struct sim m = {.s = s, .layers = layers};
	m.opt = opt ? *opt : cs_sim_options_default();
	m.fmt = m.opt.format;
	m.bpp = cs_format_bytes(m.fmt);
	m.n = cs_schedule_ranks(s);
	m.ns = cs_schedule_stages(s);
	m.P = cs_schedule_pixels(s);
	if (cs_layers_ranks(layers) != m.n || cs_layers_width(layers) != cs_schedule_width(s) ||
	    cs_layers_height(layers) != cs_schedule_height(s))
		return cs__fail(err, CS_EINVAL,
		                "the images are %d x %lldx%lld, the schedule is %d ranks x %lldx%lld",
		                (int)cs_layers_ranks(layers), (long long)cs_layers_width(layers),
		                (long long)cs_layers_height(layers), (int)m.n,
		                (long long)cs_schedule_width(s), (long long)cs_schedule_height(s));
	if (m.fmt != CS_RGBA32F && m.fmt != CS_RGBA16F && m.fmt != CS_RGBA8)
		return cs__fail(err, CS_EINVAL, "unknown pixel format %d", (int)m.fmt);
	if (!(m.opt.blank_alpha >= 0 && m.opt.blank_alpha <= 1) ||
	    !(m.opt.opaque_alpha >= 0 && m.opt.opaque_alpha <= 1))
		return cs__fail(err, CS_EINVAL, "skip thresholds must lie in [0, 1]");
	if (m.opt.window < 0 || m.opt.memory_budget < 0)
		return cs__fail(err, CS_EINVAL, "window and memory budget must not be negative");
	m.opaque = m.opt.opaque_alpha > 0 ? (float)(1.0 - m.opt.opaque_alpha) : 2.0f;

	/* Window: what the budget allows for held data and the stage's
	 * messages of N ranks plus the reference, but at least 4096 pixels so
	 * that walking the records stays small against the pixel work, and at
	 * most 2^30 (32-bit run offsets) and P.  A small default budget is the
	 * fast choice: a window's buffers then stay in cache between stages. */
	int64_t budget = m.opt.memory_budget ? m.opt.memory_budget : (int64_t)64 << 20;
	int64_t per_pixel = 2 * (int64_t)m.n * (int64_t)m.bpp + 16 + 40 + 32 + 16;
	if (m.opt.window) {
		m.W = m.opt.window;
	} else {
		m.W = budget / per_pixel;
		if (m.W < 4096)
			m.W = 4096;
	}
	if (m.W > ((int64_t)1 << 30))
		m.W = (int64_t)1 << 30;
	if (m.W > m.P)
		m.W = m.P;
	if ((double)m.n * (double)m.W * (double)m.bpp > 1e15)
		return cs__fail(err, CS_ELIMIT, "%d ranks x %lld pixels per window is beyond memory",
		                (int)m.n, (long long)m.W);

	cs_sim_result *r = calloc(1, sizeof *r);
	enum cs_status st = CS_OK;
	if (!r)
		return cs__fail(err, CS_ENOMEM, "out of memory");
	m.r = r;
	r->w = cs_schedule_width(s);
	r->h = cs_schedule_height(s);
	r->n = m.n;
	r->nstages = m.ns;
	r->window = m.W;
	size_t nsn = (size_t)(m.ns ? m.ns : 1);
	r->stage = calloc(nsn, sizeof *r->stage);
	r->rank = calloc(nsn * (size_t)m.n, sizeof *r->rank);
	/* zeroed here, so its page faults are not timed as the gather */
	r->image = malloc((size_t)m.P * 16);
	if (r->image)
		touch(r->image, 0, (size_t)m.P * 16);
	m.ix = calloc(nsn, sizeof *m.ix);
	size_t W = (size_t)m.W;
	m.held = malloc((size_t)m.n * W * m.bpp);
	m.runs = calloc((size_t)m.n, sizeof *m.runs);
	m.layer = malloc(W * 16);
	const bool meter_ok = cs__meter_init(&m.meter, (int64_t)W);
	m.order = cs_schedule_order(s);
	if (m.opt.sequential) {
		m.seq[0] = malloc(W * 16);
		m.seq[1] = malloc(W * 16);
	}
	if (!r->stage || !r->rank || !r->image || !m.ix || !m.held || !m.runs || !m.layer || !meter_ok ||
	    (m.opt.sequential && (!m.seq[0] || !m.seq[1]))) {
		st = cs__fail(err, CS_ENOMEM, "out of memory: %d ranks x %zu pixels per window", (int)m.n,
		              W);
		goto done;
	}
	size_t max_m = 1, max_b = 1, max_src = 1;
	for (int32_t i = 0; i < m.ns; i++) {
		if (!index_stage(s, m.n, i + 1, &m.ix[i])) {
			st = cs__fail(err, CS_ENOMEM, "out of memory indexing stage %d", (int)i + 1);
			goto done;
		}
		max_m = m.ix[i].nm > max_m ? m.ix[i].nm : max_m;
		max_b = m.ix[i].nb > max_b ? m.ix[i].nb : max_b;
		for (size_t j = 0; j < m.ix[i].nb; j++)
			max_src = m.ix[i].b[j].nsources > max_src ? m.ix[i].b[j].nsources : max_src;
		r->stage[i].worst_pixels = m.ix[i].worst_pixels;
		r->stage[i].worst_bytes = m.ix[i].worst_pixels * (int64_t)m.bpp;
		r->stage[i].worst_blend_pixels = m.ix[i].worst_blend;
	}
	/* Touch the buffers the budget counts (held data, the wire) once, up
	 * front: a compositor allocates them once and reuses them every frame,
	 * and on this kind of VM a first-touch page fault costs more than the
	 * pixels it holds, which would otherwise be timed as exchange or blend
	 * wherever a sparse window first reaches a page. */
	touch(m.held, 0, (size_t)m.n * W * m.bpp);
	if (!cs__bytes_reserve(&m.wire_data, (size_t)m.n * W * m.bpp) ||
	    !cs__blend_scratch_reserve(&m.scratch, W)) {
		st = cs__fail(err, CS_ENOMEM, "out of memory: %d ranks x %zu pixels per window", (int)m.n,
		              W);
		goto done;
	}
	touch(m.wire_data.v, 0, m.wire_data.cap);
	m.slot = calloc(max_m, sizeof *m.slot);
	m.hits = malloc((max_m > max_b ? max_m : max_b) * sizeof *m.hits);
	m.rank_stamp = calloc((size_t)m.n, sizeof *m.rank_stamp);
	m.src = malloc(max_src * sizeof *m.src);
	if (!m.slot || !m.src || !m.hits || !m.rank_stamp) {
		st = cs__fail(err, CS_ENOMEM, "out of memory");
		goto done;
	}

	r->depth = cs_schedule_over_depth(s);
	r->levels = m.ns + 1;
	cs__error_bound(r->depth, r->levels, m.fmt, &m.meter);

	for (int64_t w0 = 0; w0 < m.P; w0 += m.W) {
		int64_t w1 = m.P - w0 < m.W ? m.P : w0 + m.W;
		double t0 = now();
		if ((st = load_window(&m, w0, w1, err)))
			goto done;
		double t1 = now();
		r->t_ref += t1 - t0;
		for (int32_t i = 1; i <= m.ns; i++)
			if ((st = run_stage(&m, i, w0, w1, err)))
				goto done;
		gather(&m, w0, w1);
		r->t_total += now() - t1;
		bool exact = m.opt.blank_alpha == 0 && m.opt.opaque_alpha == 0;
		cs__meter_measure(&m.meter, CS_SIM_SCHEDULE, r->image + 4 * w0, w0, w1, exact);
		if (m.opt.sequential) {
			cs__meter_measure(&m.meter, CS_SIM_SEQUENTIAL_F2B, m.seq[0], w0, w1, false);
			cs__meter_measure(&m.meter, CS_SIM_SEQUENTIAL_B2F, m.seq[1], w0, w1, false);
		}
		r->windows++;
	}
	for (int k = 0; k < 3; k++) {
		r->have[k] = k == 0 || m.opt.sequential;
		const struct cs__meter *e = &m.meter;
		double rmse = sqrt(e->sq[k] / (4.0 * (double)m.P));
		r->error[k] = (struct cs_sim_error){e->maxe[k], rmse, rmse > 0 ? -20 * log10(rmse) : INFINITY,
		                                    e->maxe[k] > 0 ? e->maxp[k] : -1};
	}
	r->bound_ratio = m.meter.bound_ratio;
	r->bound_max = m.meter.bound_max;
	for (int32_t i = 0; i < m.ns; i++) {
		struct cs_sim_stage *ss = &r->stage[i];
		const struct cs_sim_rank *rk = &r->rank[(size_t)i * (size_t)m.n];
		for (int32_t q = 0; q < m.n; q++) {
			ss->max_rank_sent_bytes =
				rk[q].sent_bytes > ss->max_rank_sent_bytes ? rk[q].sent_bytes : ss->max_rank_sent_bytes;
			ss->max_rank_recv_bytes =
				rk[q].recv_bytes > ss->max_rank_recv_bytes ? rk[q].recv_bytes : ss->max_rank_recv_bytes;
			ss->max_rank_blend_pixels = rk[q].blend_pixels > ss->max_rank_blend_pixels
			                                ? rk[q].blend_pixels
			                                : ss->max_rank_blend_pixels;
		}
	}
done:
	sim_free(&m);
	if (st) {
		cs_sim_result_free(r);
		return st;
	}
	*out = r;
	return CS_OK;
}

const float *cs_sim_image(const cs_sim_result *r) { return r->image; }
int64_t cs_sim_width(const cs_sim_result *r) { return r->w; }
int64_t cs_sim_height(const cs_sim_result *r) { return r->h; }
int32_t cs_sim_stages(const cs_sim_result *r) { return r->nstages; }

const struct cs_sim_stage *cs_sim_stage_stats(const cs_sim_result *r, int32_t stage)
{
	return stage >= 1 && stage <= r->nstages ? &r->stage[stage - 1] : NULL;
}

const struct cs_sim_rank *cs_sim_rank_stats(const cs_sim_result *r, int32_t stage)
{
	return stage >= 1 && stage <= r->nstages ? &r->rank[(size_t)(stage - 1) * (size_t)r->n] : NULL;
}

const struct cs_sim_error *cs_sim_error_of(const cs_sim_result *r, enum cs_sim_image_kind kind)
{
	if ((int)kind < 0 || (int)kind > 2 || !r->have[kind])
		return NULL;
	return &r->error[kind];
}

double cs_sim_bound_ratio(const cs_sim_result *r) { return r->bound_ratio; }
double cs_sim_bound(const cs_sim_result *r) { return r->bound_max; }
int64_t cs_sim_depth(const cs_sim_result *r) { return r->depth; }
int32_t cs_sim_levels(const cs_sim_result *r) { return r->levels; }
int64_t cs_sim_window(const cs_sim_result *r) { return r->window; }
int64_t cs_sim_windows(const cs_sim_result *r) { return r->windows; }
double cs_sim_time_total(const cs_sim_result *r) { return r->t_total; }
double cs_sim_time_reference(const cs_sim_result *r) { return r->t_ref; }
