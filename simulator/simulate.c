/* The simulator: a schedule executed window by window on in-memory ranks.
 *
 * Compositing is independent per pixel, so a schedule restricted to a
 * window [w0, w1) of pixels (every range intersected with it) is itself a
 * schedule.  For each window the ranks' partial images are read (only
 * their active runs), composited serially in float64 as the reference, and
 * then run through every stage: first each message finds the active spans
 * of its sender's pre-stage data (their runs; its pixels stay where the
 * sender holds them, as the pool a stage reads is not written until the
 * next), then each blend record folds its sources (cs__blend_at, the
 * per-rank step an MPI executor shares) straight into the pool the stage
 * writes.  Counting a traffic (cs_traffic_compute) moves the runs alone
 * (cs__blend_runs) unless an opaque cut makes the counts depend on alpha.
 *
 * A rank holds its data packed (its active runs and their pixels, one
 * after another, in a pool a stage reads and another it writes), and a
 * window touches only the ranks that hold something in it: their messages,
 * the records of the ranks those reach, their final pieces.  So work and
 * memory follow the active pixels and the messages that carry them, not N
 * x window (at N = 65536 a brick's footprint is a few thousand pixels of a
 * 2048^2 image, and a stage's "blend" was mostly walking 65536 empty
 * ranks).  The windows are as large as the budget allows for the active
 * pixels the scene's footprints bound (every pixel, for images in files or
 * memory, whose footprints are not known).
 *
 * Messages are indexed in (dst, src, begin) order, so the messages one
 * rank receives from one partner sit side by side: a blend source that
 * several messages cover (the validator allows it, their ranges
 * consecutive) is one contiguous span of runs and of the sender's pixels;
 * a message whose sender holds nothing in the window is an empty source. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core.h"
#include "planner_tier.h"
#include "bound.h"
#include "layers.h"
#include "kernel.h"
#include "traffic.h"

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

struct stage_ix {
	const struct cs_message *m;
	size_t nm;
	const struct cs_blend *b;
	size_t nb;
	/* the rank programs' orders, owned by the schedule: messages by
	 * (dst, src, begin), blends by (rank, begin) */
	const size_t *mi;
	int64_t worst_pixels, worst_blend;
};

static void index_stage(const cs_schedule *s, int32_t stage, struct stage_ix *x)
{
	x->m = cs_schedule_messages(s, stage, &x->nm);
	x->b = cs_schedule_blends(s, stage, &x->nb);
	/* rank 0's lists start the whole stage's (the loader refuses ranks
	 * out of range, so every record is in them) */
	x->mi = cs_schedule_rank(s, stage, 0).recvs;
	x->worst_pixels = x->worst_blend = 0;
	for (size_t i = 0; i < x->nm; i++)
		x->worst_pixels += x->m[i].end - x->m[i].begin;
	for (size_t i = 0; i < x->nb; i++)
		x->worst_blend += (x->b[i].end - x->b[i].begin) * (int64_t)x->b[i].nsources;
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

/* A message of the stage: its runs in wire_runs, its pixels where its
 * sender holds them (data_off, a byte offset in the current pool: a
 * stage reads the pool before it and writes the next, so the sender's data
 * stays put while its receivers blend it, and nothing is copied). */
struct slot {
	uint64_t stamp;
	size_t run_off, nruns, data_off;
};

/* A rank's packed data in a pool: its runs at pool->runs.v + run_off, their
 * pixels one after another from pool->data.v + data_off. */
struct hold {
	size_t run_off, nruns, data_off;
};

struct pool {
	struct cs_runs runs;
	struct cs_bytes data;
	/* pixel offset of each run in the data (the packed index of its
	 * first pixel), so a record's own source starts at any run */
	size_t *poff;
	size_t poff_cap;
};

struct sim {
	const cs_schedule *s;
	cs_layers *layers;
	struct cs_sim_options opt;
	enum cs_format fmt;
	size_t bpp;
	int32_t n, ns;
	int64_t P, W;              /* pixels, the largest window */
	float opaque;
	struct stage_ix *ix;
	struct hold *hold;         /* n: each rank's data, in `cur` when hold_gen is gen */
	uint64_t *hold_gen, gen;   /* gen counts the pools made current */
	struct pool pools[2], *cur, *next;
	int32_t *active, nactive;  /* the ranks holding something in the window */
	int32_t *cand;             /* ranks that blend in a stage */
	uint64_t *rank_stamp;      /* per rank: taken into the stage's candidates */
	uint8_t *scratch;          /* W x bpp: a layer in the storage format, a sparse result */
	struct cs_runs out_runs;   /* their runs */
	struct cs_runs wire_runs;  /* the stage's messages' runs */
	struct slot *slot;         /* per message of the stage */
	struct cs_source *src;     /* per blend source */
	bool *src_cont; /* per blend source, counting traffic: its first run is the window before's */
	struct cs_blend_scratch blend;
	float *layer;              /* W x 4: one partial image as read */
	struct cs_runs layer_runs;
	struct cs__meter meter;    /* the float64 reference and the errors against it */
	float *seq[2];             /* W x 4 float32 sequential, f2b and b2f */
	const int32_t *order;
	int32_t *depth;            /* n: each rank's place in the order */
	/* the scene's footprints: ranks by the first row of their rectangle,
	 * for the ranks a window of rows can hold (NULL: every rank, each
	 * window) */
	int32_t *by_row;
	int64_t *row0, *row1;      /* n: first and past-last row of each rank's footprint */
	int32_t *reads;            /* the window's ranks to read, in depth order */
	uint64_t stamp;
	cs_sim_result *r;
	/* counting a traffic (cs_traffic_compute): no composite, no reference */
	cs_traffic *tr;
	uint64_t win; /* the window's index */
	/* and without the pixels: the traffic's counts are the runs' alone
	 * unless an opaque cut makes them depend on alpha (cs__blend_runs),
	 * so the pools, messages and blends then carry runs only */
	bool runs_only;
	struct cs_runs blend_runs; /* cs__blend_runs' scratch */
};

static void pool_free(struct pool *p)
{
	cs__runs_free(&p->runs);
	cs__bytes_free(&p->data);
	free(p->poff);
}

static void sim_free(struct sim *m)
{
	free(m->ix);
	free(m->hold);
	free(m->hold_gen);
	pool_free(&m->pools[0]);
	pool_free(&m->pools[1]);
	free(m->active);
	free(m->cand);
	free(m->rank_stamp);
	free(m->scratch);
	cs__runs_free(&m->out_runs);
	cs__runs_free(&m->wire_runs);
	free(m->slot);
	free(m->src);
	free(m->src_cont);
	cs__blend_scratch_free(&m->blend);
	free(m->layer);
	cs__runs_free(&m->layer_runs);
	cs__runs_free(&m->blend_runs);
	cs__meter_free(&m->meter);
	free(m->seq[0]);
	free(m->seq[1]);
	free(m->depth);
	free(m->by_row);
	free(m->row0);
	free(m->row1);
	free(m->reads);
}

/* Rank r's data in pool p, its pixels already packed in p's data from
 * data_off (or none, counting runs alone): its runs into p; false when out
 * of memory. */
static bool pool_adopt(struct sim *m, struct pool *p, uint64_t gen, int32_t r,
                       const struct cs_run *runs, size_t nruns, size_t data_off)
{
	if (!cs__runs_reserve(&p->runs, p->runs.n + nruns))
		return false;
	m->hold[r] = (struct hold){p->runs.n, nruns, data_off};
	m->hold_gen[r] = gen;
	memcpy(p->runs.v + p->runs.n, runs, nruns * sizeof *runs);
	p->runs.n += nruns;
	return true;
}

/* Append rank r's runs `runs` (of pixels at dense, indexed by offset) to
 * pool p as its data, of generation gen; false when out of memory. */
static bool pool_put(struct sim *m, struct pool *p, uint64_t gen, int32_t r,
                     const struct cs_run *runs, size_t nruns, const uint8_t *dense)
{
	const size_t data_off = p->data.n;
	if (!m->runs_only) {
		size_t px = 0;
		for (size_t i = 0; i < nruns; i++)
			px += runs[i].e - runs[i].b;
		if (!cs__bytes_reserve(&p->data, p->data.n + px * m->bpp))
			return false;
		for (size_t i = 0; i < nruns; i++) {
			const size_t len = (size_t)(runs[i].e - runs[i].b) * m->bpp;
			memcpy(p->data.v + p->data.n, dense + (size_t)runs[i].b * m->bpp, len);
			p->data.n += len;
		}
	}
	return pool_adopt(m, p, gen, r, runs, nruns, data_off);
}

/* Whether one of a record's sources holds every pixel of [b, e) (one
 * run over it): then its result is dense. */
static bool record_dense(const struct cs_source *src, size_t k, uint32_t b, uint32_t e)
{
	for (size_t j = 0; j < k; j++) {
		const size_t i = cs__runs_seek(src[j].runs, src[j].nruns, b);
		if (i < src[j].nruns && src[j].runs[i].b <= b && src[j].runs[i].e >= e)
			return true;
	}
	return false;
}

/* The runs of k sources that meet [b, e) of a window, each clipped to it:
 * what a record's blend walks (the traffic's blend_runs), less those that
 * go on a run the window before ended with (cont[j]: the windows split
 * runs the compositor holds whole). */
static int64_t record_runs(const struct cs_source *src, const bool *cont, size_t k, uint32_t b,
                           uint32_t e)
{
	int64_t n = 0;
	for (size_t j = 0; j < k; j++) {
		size_t i = cs__runs_seek(src[j].runs, src[j].nruns, b);
		if (cont[j] && i < src[j].nruns && src[j].runs[i].b == b)
			i++;
		for (; i < src[j].nruns && src[j].runs[i].b < e; i++)
			n++;
	}
	return n;
}

/* A record's result, blended at `from` (offset origin there), appended to
 * the next pool's data after the rank's earlier records': the runs it
 * appended to out_runs from n0 on, and the part of run n0 - 1 past prev_e
 * where its first run joined the one before.  from may be the pool's own
 * end (a dense result blended in place, which then does not move). */
static bool pack_result(struct sim *m, struct pool *np, const uint8_t *from, uint32_t origin,
                        size_t n0, uint32_t prev_e)
{
	const struct cs_runs *o = &m->out_runs;
	size_t px = 0;
	for (size_t i = n0 ? n0 - 1 : 0; i < o->n; i++) {
		const uint32_t pb = i < n0 ? prev_e : o->v[i].b, pe = o->v[i].e;
		px += pe > pb ? pe - pb : 0;
	}
	/* in place, the room is reserved already: no move of `from` */
	if (!cs__bytes_reserve(&np->data, np->data.n + px * m->bpp))
		return false;
	for (size_t i = n0 ? n0 - 1 : 0; i < o->n; i++) {
		const uint32_t pb = i < n0 ? prev_e : o->v[i].b, pe = o->v[i].e;
		if (pe <= pb)
			continue;
		uint8_t *to = np->data.v + np->data.n;
		const uint8_t *at = from + (size_t)(pb - origin) * m->bpp;
		if (to != at)
			memmove(to, at, (size_t)(pe - pb) * m->bpp);
		np->data.n += (size_t)(pe - pb) * m->bpp;
	}
	return true;
}

/* The packed offsets of pool p's runs (poff), once its ranks are in. */
static bool pool_index(struct sim *m, struct pool *p)
{
	if (m->runs_only)
		return true;
	if (p->poff_cap < p->runs.n) {
		size_t c = p->runs.n * 2 + 64;
		size_t *q = realloc(p->poff, c * sizeof *q);
		if (!q)
			return false;
		p->poff = q;
		p->poff_cap = c;
	}
	for (int32_t i = 0; i < m->nactive; i++) {
		const struct hold *h = &m->hold[m->active[i]];
		size_t at = h->data_off / m->bpp;
		for (size_t k = h->run_off; k < h->run_off + h->nruns; k++) {
			p->poff[k] = at;
			at += p->runs.v[k].e - p->runs.v[k].b;
		}
	}
	return true;
}

/* Rank r's data from the first run that ends after x on, as a packed
 * blend source (empty when it holds nothing in the window). */
static struct cs_source own_source(const struct sim *m, int32_t r, uint32_t x)
{
	const struct hold *h = &m->hold[r];
	const struct pool *p = m->cur;
	if (m->hold_gen[r] != m->gen)
		return (struct cs_source){NULL, 0, NULL, true};
	const size_t from = cs__runs_seek(p->runs.v + h->run_off, h->nruns, x);
	if (from >= h->nruns)
		return (struct cs_source){NULL, 0, NULL, true};
	return (struct cs_source){p->runs.v + h->run_off + from, h->nruns - from,
	                          m->runs_only ? NULL
	                                       : p->data.v + p->poff[h->run_off + from] * m->bpp,
	                          true};
}

/* Drop pixels with alpha < eps from a run list (the blank threshold). */
static bool threshold_runs(struct cs_runs *in, struct cs_runs *out, const float *rgba, float eps)
{
	out->n = 0;
	for (size_t i = 0; i < in->n; i++) {
		if (!cs__runs_reserve(out, out->n + (in->v[i].e - in->v[i].b + 1) / 2 + 1))
			return false;
		for (uint32_t x = in->v[i].b; x < in->v[i].e; x++)
			if (cs__pixel_active(rgba[4 * (size_t)x + 3], eps))
				cs__runs_append(out, x, x + 1);
	}
	return true;
}

static int cmp_i32(const void *a, const void *b)
{
	const int32_t x = *(const int32_t *)a, y = *(const int32_t *)b;
	return (x > y) - (x < y);
}

/* The ranks the window of rows [y0, y1] may hold, in depth order, into
 * m->reads; their count.  Without footprints, every rank. */
static int32_t window_ranks(struct sim *m, int64_t y0, int64_t y1)
{
	if (!m->by_row) {
		memcpy(m->reads, m->order, (size_t)m->n * sizeof *m->reads);
		return m->n;
	}
	/* by_row: ranks by their footprint's first row; those starting at or
	 * before y1 whose footprint reaches y0, by depth */
	size_t lo = 0, hi = (size_t)m->n;
	while (lo < hi) {
		size_t mid = lo + (hi - lo) / 2;
		if (m->row0[m->by_row[mid]] <= y1)
			lo = mid + 1;
		else
			hi = mid;
	}
	int32_t k = 0;
	for (size_t i = 0; i < lo; i++) {
		const int32_t r = m->by_row[i];
		if (m->row1[r] > y0)
			m->reads[k++] = m->depth[r];
	}
	qsort(m->reads, (size_t)k, sizeof *m->reads, cmp_i32);
	for (int32_t i = 0; i < k; i++)
		m->reads[i] = m->order[m->reads[i]];
	return k;
}

/* Read the window's layers, composite the float64 reference (and the
 * float32 sequential ones), and load the ranks' data into the current
 * pool. */
static enum cs_status load_window(struct sim *m, int64_t w0, int64_t w1, struct cs_err *err)
{
	const uint32_t len = (uint32_t)(w1 - w0);
	if (!m->tr)
		cs__meter_clear(&m->meter, len);
	if (m->opt.sequential) {
		memset(m->seq[0], 0, (size_t)len * 16);
		memset(m->seq[1], 0, (size_t)len * 16);
	}
	const float eps = (float)m->opt.blank_alpha;
	const int64_t wide = cs_layers_width(m->layers);
	const int32_t nread = window_ranks(m, w0 / wide, (w1 - 1) / wide);
	struct pool *p = m->cur;
	p->runs.n = p->data.n = 0;
	m->nactive = 0;
	m->gen++;
	for (int32_t i = 0; i < nread; i++) {
		const int32_t r = m->reads[i];
		float *layer = m->layer;
		m->layer_runs.n = 0;
		if (m->opt.dense)
			memset(layer, 0, (size_t)len * 16);
		enum cs_status st =
			cs__layers_read_sparse(m->layers, r, w0, w1, layer, &m->layer_runs, err);
		if (st)
			return st;
		if (!m->tr)
			cs__meter_under(&m->meter, layer, &m->layer_runs);
		if (m->opt.sequential)
			for (size_t k = 0; k < m->layer_runs.n; k++)
				for (uint32_t x = m->layer_runs.v[k].b; x < m->layer_runs.v[k].e; x++)
					cs__over(m->seq[0] + 4 * (size_t)x, m->seq[0] + 4 * (size_t)x,
					         layer + 4 * (size_t)x, 1);
		/* the rank's runs: all (dense), above the threshold, or as read */
		const struct cs_run *runs = m->layer_runs.v;
		size_t nruns = m->layer_runs.n;
		struct cs_run whole = {0, len};
		if (m->opt.dense) {
			runs = &whole;
			nruns = 1;
		} else if (eps > 0) {
			if (!threshold_runs(&m->layer_runs, &m->out_runs, layer, eps))
				return cs__fail(err, CS_ENOMEM, "out of memory");
			runs = m->out_runs.v;
			nruns = m->out_runs.n;
		}
		if (nruns == 0)
			continue;
		/* in the storage format, through the scratch */
		const uint8_t *px = (const uint8_t *)layer;
		if (m->fmt != CS_RGBA32F && !m->runs_only) {
			for (size_t k = 0; k < nruns; k++)
				cs__encode(m->fmt, m->scratch + (size_t)runs[k].b * m->bpp,
				           layer + 4 * (size_t)runs[k].b, runs[k].e - runs[k].b);
			px = m->scratch;
		}
		if (!pool_put(m, p, m->gen, r, runs, nruns, px))
			return cs__fail(err, CS_ENOMEM, "out of memory loading the window's layers");
		m->active[m->nactive++] = r;
	}
	if (m->opt.sequential) /* back to front: a second pass, farthest first */
		for (int32_t i = nread - 1; i >= 0; i--) {
			m->layer_runs.n = 0;
			enum cs_status st = cs__layers_read_sparse(m->layers, m->reads[i], w0, w1, m->layer,
			                                           &m->layer_runs, err);
			if (st)
				return st;
			for (size_t k = 0; k < m->layer_runs.n; k++)
				for (uint32_t x = m->layer_runs.v[k].b; x < m->layer_runs.v[k].e; x++)
					cs__over(m->seq[1] + 4 * (size_t)x, m->layer + 4 * (size_t)x,
					         m->seq[1] + 4 * (size_t)x, 1);
		}
	if (!pool_index(m, p))
		return cs__fail(err, CS_ENOMEM, "out of memory");
	return CS_OK;
}

/* The active pixels of rank r's data within [b, e) (window offsets) as a
 * message: its runs, clipped, appended to wire_runs; *data_off the byte
 * offset in the current pool of its first pixel (the pixels of the runs
 * follow one another there, as a packed source's must, and the messages
 * from one sender to one receiver that meet a record, consecutive ranges,
 * are one span of it).  Returns the active pixel count, -1 when out of
 * memory. */
static int64_t pack_own(struct sim *m, int32_t r, uint32_t b, uint32_t e, size_t *data_off)
{
	const struct hold *h = &m->hold[r];
	const struct pool *p = m->cur;
	const struct cs_run *runs = p->runs.v + h->run_off;
	size_t i = cs__runs_seek(runs, h->nruns, b), j = i;
	if (m->runs_only)
		*data_off = 0;
	else if (i < h->nruns) /* the pixel at b, or its next run's first */
		*data_off = (p->poff[h->run_off + i] + (runs[i].b < b ? b - runs[i].b : 0)) * m->bpp;
	else if (h->nruns) /* past r's last pixel */
		*data_off = (p->poff[h->run_off + h->nruns - 1] + runs[h->nruns - 1].e -
		             runs[h->nruns - 1].b) * m->bpp;
	else
		*data_off = h->data_off;
	while (j < h->nruns && runs[j].b < e)
		j++;
	if (!cs__runs_reserve(&m->wire_runs, m->wire_runs.n + (j - i)))
		return -1;
	int64_t active = 0;
	for (; i < j; i++) {
		uint32_t rb = runs[i].b > b ? runs[i].b : b, re = runs[i].e < e ? runs[i].e : e;
		m->wire_runs.v[m->wire_runs.n++] = (struct cs_run){rb, re};
		active += re - rb;
	}
	return active;
}

/* The first of rank r's blend records of the stage (positions in its
 * program, by begin) that ends after w0. */
static size_t first_record(const struct stage_ix *x, struct cs_rank_stage rp, int64_t w0)
{
	size_t lo = 0, hi = rp.nblends;
	while (lo < hi) {
		size_t mid = lo + (hi - lo) / 2;
		if (x->b[rp.blends[mid]].end <= w0)
			lo = mid + 1;
		else
			hi = mid;
	}
	return lo;
}

static enum cs_status run_stage(struct sim *m, int32_t stage, int64_t w0, int64_t w1,
                                struct cs_err *err)
{
	struct stage_ix *x = &m->ix[stage - 1];
	struct cs_sim_stage *ss = &m->r->stage[stage - 1];
	struct cs_sim_rank *rk = &m->r->rank[(size_t)(stage - 1) * (size_t)m->n];
	const uint64_t stamp = ++m->stamp;
	double t0 = now();

	/* The exchange: the messages of the ranks that hold something, each
	 * reading its sender's pre-stage data; their receivers will blend. */
	m->wire_runs.n = 0;
	int32_t ncand = 0;
	for (int32_t a = 0; a < m->nactive; a++) {
		const int32_t src = m->active[a];
		const struct cs_rank_stage rp = cs_schedule_rank(m->s, stage, src);
		for (size_t k = 0; k < rp.nsends; k++) {
			const size_t mpos = rp.sends[k];
			const struct cs_message *msg = &x->m[mpos];
			const int64_t b = msg->begin > w0 ? msg->begin : w0, e = msg->end < w1 ? msg->end : w1;
			if (b >= e)
				continue;
			struct slot *sl = &m->slot[mpos];
			sl->stamp = stamp;
			sl->run_off = m->wire_runs.n;
			const int64_t active =
				pack_own(m, src, (uint32_t)(b - w0), (uint32_t)(e - w0), &sl->data_off);
			if (active < 0)
				return cs__fail(err, CS_ENOMEM, "out of memory packing messages");
			sl->nruns = m->wire_runs.n - sl->run_off;
			const int64_t nr = (int64_t)sl->nruns;
			/* the piece's runs and pixels; the run count compsched-mpi
			 * puts before a link's message is not counted here */
			const int64_t bytes = cs__run_bytes(nr, active, m->bpp);
			rk[msg->src].sent_pixels += active;
			rk[msg->src].sent_bytes += bytes;
			rk[msg->dst].recv_pixels += active;
			rk[msg->dst].recv_bytes += bytes;
			ss->sent_pixels += active;
			ss->sent_bytes += bytes;
			ss->runs += nr;
			if (m->tr)
				cs__traffic_piece(m->tr, stage, mpos, m->win, w0, w1, b, e, msg->begin, msg->end,
				                  m->wire_runs.v + sl->run_off, sl->nruns, active);
			if (nr > 0 && m->rank_stamp[msg->dst] != stamp) {
				m->rank_stamp[msg->dst] = stamp;
				m->cand[ncand++] = msg->dst;
			}
		}
	}
	/* and the ranks that hold something and blend in this stage */
	for (int32_t a = 0; a < m->nactive; a++) {
		const int32_t r = m->active[a];
		if (m->rank_stamp[r] != stamp && cs_schedule_rank(m->s, stage, r).nblends) {
			m->rank_stamp[r] = stamp;
			m->cand[ncand++] = r;
		}
	}
	double t1 = now();

	/* The blends, rank by rank, into the next pool: a rank with records in
	 * this stage holds only what they produce, one without keeps its data. */
	struct pool *np = m->next;
	np->runs.n = np->data.n = 0;
	int32_t nnext = 0;
	for (int32_t c = 0; c < ncand; c++) {
		const int32_t rank = m->cand[c];
		const struct cs_rank_stage rp = cs_schedule_rank(m->s, stage, rank);
		m->out_runs.n = 0;
		const size_t data0 = np->data.n; /* the rank's result, from here */
		for (size_t ri = first_record(x, rp, w0); ri < rp.nblends; ri++) {
			const struct cs_blend *bl = &x->b[rp.blends[ri]];
			if (bl->begin >= w1)
				break;
			const int64_t b = bl->begin > w0 ? bl->begin : w0, e = bl->end < w1 ? bl->end : w1;
			const uint32_t lb = (uint32_t)(b - w0), le = (uint32_t)(e - w0);
			/* a record going on from the window before: does each
			 * source's first run go on its last one? */
			const bool on = m->tr && b > bl->begin;
			for (uint32_t k = 0; k < bl->nsources; k++) {
				const int32_t q = bl->sources[k];
				if (q == rank) {
					m->src[k] = own_source(m, rank, lb);
					if (m->tr)
						m->src_cont[k] = on && m->tr->own_open[(size_t)(stage - 1) * (size_t)m->n +
						                                       (size_t)rank] == m->win;
					continue;
				}
				size_t f = find_msg(x, rank, q, b);
				if (f >= x->nm || x->m[x->mi[f]].src != q || x->m[x->mi[f]].dst != rank ||
				    x->m[x->mi[f]].begin > b)
					return cs__fail(err, CS_EINVALID,
					                "stage %d: no message brings rank %d's pixel %lld to rank %d",
					                (int)stage, (int)q, (long long)b, (int)rank);
				const struct slot *first = &m->slot[x->mi[f]];
				if (first->stamp != stamp) {
					/* its sender holds nothing here: an empty source */
					m->src[k] = (struct cs_source){NULL, 0, NULL, true};
					continue;
				}
				/* the messages after it from q to rank meeting [b, e): their
				 * ranges follow one another (the validator's coverage), so
				 * their runs do in wire_runs and their pixels in q's data:
				 * one span */
				size_t l = f;
				while (l + 1 < x->nm && m->slot[x->mi[l + 1]].stamp == stamp &&
				       x->m[x->mi[l + 1]].dst == rank && x->m[x->mi[l + 1]].src == q &&
				       x->m[x->mi[l + 1]].begin < e) {
					if (x->m[x->mi[l + 1]].begin != x->m[x->mi[l]].end)
						return cs__fail(err, CS_EINVALID,
						                "stage %d: the messages from rank %d to rank %d leave "
						                "pixels %lld to %lld of a record out",
						                (int)stage, (int)q, (int)rank,
						                (long long)x->m[x->mi[l]].end,
						                (long long)x->m[x->mi[l + 1]].begin);
					l++;
				}
				const struct slot *last = &m->slot[x->mi[l]];
				if (m->tr)
					m->src_cont[k] =
						on && m->tr->cont[m->tr->msg_off[stage - 1] + x->mi[f]] == m->win + 1;
				m->src[k] = (struct cs_source){m->wire_runs.v + first->run_off,
				                               last->run_off + last->nruns - first->run_off,
				                               m->runs_only ? NULL
				                                            : m->cur->data.v + first->data_off,
				                               true};
			}
			if (m->tr)
				m->tr->blend_runs[m->tr->blend_off[stage - 1] + rp.blends[ri]] +=
					record_runs(m->src, m->src_cont, bl->nsources, lb, le);
			struct cs_blend_count cnt = {0, 0};
			enum cs_status st;
			if (m->runs_only) {
				st = cs__blend_runs(m->src, bl->nsources, lb, le, &m->out_runs, &m->blend_runs,
				                    &cnt);
			} else {
				/* A dense result is blended where it stays, in the next pool
				 * from lb, and never copied; a sparse one into the scratch
				 * (warm in cache, where the pool's end is not: blending
				 * there put 2-3 swap at N = 27, 512x384, bricks from 2 to
				 * 3 ms) and its active pixels then packed into the pool. */
				const size_t n0 = m->out_runs.n;
				const uint32_t prev_e = n0 ? m->out_runs.v[n0 - 1].e : 0;
				const bool dense = record_dense(m->src, bl->nsources, lb, le);
				uint8_t *out = m->scratch;
				uint32_t origin = 0;
				if (dense) {
					if (!cs__bytes_reserve(&np->data, np->data.n + (size_t)(le - lb) * m->bpp))
						return cs__fail(err, CS_ENOMEM, "out of memory blending");
					out = np->data.v + np->data.n;
					origin = lb;
				}
				st = cs__blend_at(m->fmt, m->src, bl->nsources, lb, le, out, origin,
				                  &m->out_runs, m->opaque, &m->blend, &cnt);
				if (!st && !pack_result(m, np, out, origin, n0, prev_e))
					st = CS_ENOMEM;
			}
			if (st)
				return cs__fail(err, st, "out of memory blending");
			rk[rank].blend_pixels += cnt.in_pixels;
			if (m->tr)
				m->tr->blend[m->tr->blend_off[stage - 1] + rp.blends[ri]].pixels += cnt.in_pixels;
			rk[rank].over_ops += cnt.over_ops;
			ss->blend_pixels += cnt.in_pixels;
			ss->over_ops += cnt.over_ops;
		}
		if (m->tr && m->hold_gen[rank] == m->gen && m->hold[rank].nruns) {
			/* whether its held runs reach the window's end, for its record
			 * that goes on in the next window */
			const struct hold *h = &m->hold[rank];
			if (m->cur->runs.v[h->run_off + h->nruns - 1].e == (uint32_t)(w1 - w0))
				m->tr->own_open[(size_t)(stage - 1) * (size_t)m->n + (size_t)rank] = m->win + 1;
		}
		if (m->out_runs.n) {
			if (!pool_adopt(m, np, m->gen + 1, rank, m->out_runs.v, m->out_runs.n, data0))
				return cs__fail(err, CS_ENOMEM, "out of memory blending");
			m->cand[nnext++] = rank; /* the next active ranks, in cand's front */
		}
	}
	/* the ranks that hold something and do not blend keep it */
	for (int32_t a = 0; a < m->nactive; a++) {
		const int32_t r = m->active[a];
		if (m->rank_stamp[r] == stamp)
			continue;
		const struct hold h = m->hold[r];
		const struct pool *p = m->cur;
		const size_t data_off = np->data.n;
		size_t px = 0;
		for (size_t k = 0; k < h.nruns && !m->runs_only; k++)
			px += p->runs.v[h.run_off + k].e - p->runs.v[h.run_off + k].b;
		if (px) {
			if (!cs__bytes_reserve(&np->data, np->data.n + px * m->bpp))
				return cs__fail(err, CS_ENOMEM, "out of memory");
			memcpy(np->data.v + np->data.n, p->data.v + h.data_off, px * m->bpp);
			np->data.n += px * m->bpp;
		}
		if (!pool_adopt(m, np, m->gen + 1, r, p->runs.v + h.run_off, h.nruns, data_off))
			return cs__fail(err, CS_ENOMEM, "out of memory");
		m->cand[nnext++] = r;
	}
	memcpy(m->active, m->cand, (size_t)nnext * sizeof *m->active);
	m->nactive = nnext;
	m->cur = np;
	m->next = np == &m->pools[0] ? &m->pools[1] : &m->pools[0];
	m->gen++;
	if (!pool_index(m, np))
		return cs__fail(err, CS_ENOMEM, "out of memory");
	double t2 = now();
	ss->time_exchange += t1 - t0;
	ss->time_blend += t2 - t1;
	return CS_OK;
}

/* The final pieces of the ranks that hold something, into the image. */
static void gather(struct sim *m, int64_t w0, int64_t w1)
{
	size_t nf;
	const struct cs_piece *f = cs_schedule_final(m->s, &nf);
	for (int32_t a = 0; a < m->nactive; a++) {
		const int32_t r = m->active[a];
		const struct hold *h = &m->hold[r];
		const struct cs_run *rv = m->cur->runs.v + h->run_off;
		size_t nr;
		const size_t *at = cs__schedule_final_of(m->s, r, &nr);
		for (size_t i = 0; i < nr; i++) {
			const struct cs_piece *pc = &f[at[i]];
			int64_t b = pc->begin > w0 ? pc->begin : w0, e = pc->end < w1 ? pc->end : w1;
			if (b >= e)
				continue;
			uint32_t lb = (uint32_t)(b - w0), le = (uint32_t)(e - w0);
			for (size_t k = cs__runs_seek(rv, h->nruns, lb); k < h->nruns && rv[k].b < le; k++) {
				uint32_t rb = rv[k].b > lb ? rv[k].b : lb, re = rv[k].e < le ? rv[k].e : le;
				const uint8_t *px =
					m->cur->data.v + (m->cur->poff[h->run_off + k] + (rb - rv[k].b)) * m->bpp;
				cs__decode(m->fmt, m->r->image + 4 * (size_t)(w0 + rb), px, re - rb);
			}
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

struct at_row {
	int64_t row;
	int32_t rank;
};

static int cmp_at_row(const void *a, const void *b)
{
	const struct at_row *x = a, *y = b;
	if (x->row != y->row)
		return x->row < y->row ? -1 : 1;
	return (x->rank > y->rank) - (x->rank < y->rank);
}

/* The footprints' rows, when the layers know them: by_row (ranks by first
 * row), row0, row1, and per row the pixels the footprints may hold (est,
 * H entries).  False without footprints (images in files or memory). */
static bool footprints(struct sim *m, int64_t *est, bool *oom)
{
	const int64_t H = cs_layers_height(m->layers);
	*oom = false;
	m->row0 = malloc((size_t)m->n * sizeof *m->row0);
	m->row1 = malloc((size_t)m->n * sizeof *m->row1);
	m->by_row = malloc((size_t)m->n * sizeof *m->by_row);
	if (!m->row0 || !m->row1 || !m->by_row) {
		*oom = true;
		return false;
	}
	memset(est, 0, (size_t)(H + 1) * sizeof *est);
	for (int32_t r = 0; r < m->n; r++) {
		int64_t x0, y0, x1, y1;
		if (!cs__layers_footprint(m->layers, r, &x0, &y0, &x1, &y1))
			return false;
		m->row0[r] = y0;
		m->row1[r] = y1;
		m->by_row[r] = r;
		if (y1 > y0) { /* a difference array: + width from y0, - from y1 */
			est[y0] += x1 - x0;
			est[y1] -= x1 - x0;
		}
	}
	for (int64_t y = 1; y <= H; y++)
		est[y] += est[y - 1];
	/* by first row, then rank */
	struct at_row *k = malloc((size_t)m->n * sizeof *k);
	if (!k) {
		*oom = true;
		return false;
	}
	for (int32_t r = 0; r < m->n; r++)
		k[r] = (struct at_row){m->row0[r], r};
	qsort(k, (size_t)m->n, sizeof *k, cmp_at_row);
	for (int32_t r = 0; r < m->n; r++)
		m->by_row[r] = k[r].rank;
	free(k);
	return true;
}

/* cs_simulate(), or with tr the pass that counts a traffic: the same
 * windows and stages, without the composite, the reference and the
 * sequential images. */
static enum cs_status run(const cs_schedule *s, cs_layers *layers, const struct cs_sim_options *opt,
                          cs_traffic *tr, cs_sim_result **out, struct cs_err *err)
{
	*out = NULL;
	if (cs_schedule_slice_rank(s) >= 0)
		return cs__fail(err, CS_EINVAL,
		                "the schedule is rank %d's slice; the simulator needs the whole schedule",
		                (int)cs_schedule_slice_rank(s));
	struct sim m = {.s = s, .layers = layers};
	m.opt = opt ? *opt : cs_sim_options_default();
	m.tr = tr;
	if (tr)
		m.opt.sequential = false;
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
	m.opaque = cs__opaque_cut(m.opt.opaque_alpha);
	m.runs_only = tr && m.opaque >= 1.0f;

	cs_sim_result *r = calloc(1, sizeof *r);
	if (!r)
		return cs__fail(err, CS_ENOMEM, "out of memory");
	m.r = r;
	enum cs_status st = CS_OK;
	const int64_t wide = cs_schedule_width(s), H = cs_schedule_height(s);
	int64_t *est = malloc((size_t)(H + 1) * sizeof *est);
	int64_t *bounds = NULL; /* the windows' first pixels, and P */
	size_t nwin = 0;
	if (!est) {
		st = cs__fail(err, CS_ENOMEM, "out of memory");
		goto done;
	}

	/* the stages' indexes first: the windows' size weighs the records */
	const size_t nsn = (size_t)(m.ns ? m.ns : 1);
	r->stage = calloc(nsn, sizeof *r->stage);
	m.ix = calloc(nsn, sizeof *m.ix);
	if (!r->stage || !m.ix) {
		st = cs__fail(err, CS_ENOMEM, "out of memory");
		goto done;
	}
	size_t max_m = 1, max_src = 1;
	for (int32_t i = 0; i < m.ns; i++) {
		index_stage(s, i + 1, &m.ix[i]);
		max_m = m.ix[i].nm > max_m ? m.ix[i].nm : max_m;
		for (size_t j = 0; j < m.ix[i].nb; j++)
			max_src = m.ix[i].b[j].nsources > max_src ? m.ix[i].b[j].nsources : max_src;
		r->stage[i].worst_pixels = m.ix[i].worst_pixels;
		r->stage[i].worst_bytes = m.ix[i].worst_pixels * (int64_t)m.bpp;
		r->stage[i].worst_blend_pixels = m.ix[i].worst_blend;
	}

	/* Windows.  A window's buffers are its pixels' (the layer as read, the
	 * reference, the encoding scratch, the sequential composites; a blend's
	 * scratch is a few tiles, whatever the window) and its active pixels'
	 * (held twice, as a stage reads one pool and writes the other; its
	 * messages are views of the first).  With the footprints known, windows
	 * are bands of whole rows as large as the budget allows for the pixels
	 * the footprints may hold (an upper bound: a footprint is a bounding
	 * rectangle); without (images from files or memory, --dense), every
	 * pixel of every rank may be active, and a window is what the budget
	 * allows for N of them, at least 4096 pixels so that walking the
	 * records stays small against the pixel work.  At most 2^30 pixels
	 * (32-bit run offsets).  A small default budget is the fast choice: a
	 * window's buffers then stay in cache between stages.  --window fixes
	 * the size (any window gives the same bits). */
	const int64_t budget = m.opt.memory_budget ? m.opt.memory_budget : (int64_t)64 << 20;
	const int64_t fixed = 16 + 40 + (int64_t)m.bpp + (m.opt.sequential ? 32 : 0);
	const int64_t per_active = 2 * (int64_t)m.bpp + 8;
	/* A window's active pixels: few enough that its pools stay in a core's
	 * cache between stages (1 MiB of them), unless the records walked
	 * once a window (every message and blend of the schedule) would then
	 * cost more than the pixels: then at least 4 pixels a record.
	 * Measured here (bricks, 2-3 swap): N = 64 at 1024^2 composites in
	 * half the time with 1 MiB windows than with the budget's, N = 65536
	 * at 2048^2 in twice the time. */
	int64_t records = 0;
	for (int32_t i = 0; i < m.ns; i++)
		records += (int64_t)(m.ix[i].nm + m.ix[i].nb);
	const int64_t cache_active = ((int64_t)1 << 20) / per_active;
	const int64_t act_limit = 4 * records > cache_active ? 4 * records : cache_active;
	bool oom = false;
	const bool rows = !m.opt.window && !m.opt.dense && footprints(&m, est, &oom);
	if (oom) {
		st = cs__fail(err, CS_ENOMEM, "out of memory");
		goto done;
	}
	if (!rows) {
		free(m.by_row);
		m.by_row = NULL;
	}
	bounds = malloc((size_t)(rows ? H + 2 : m.P / 4096 + 2) * sizeof *bounds);
	if (!bounds && !(m.opt.window && m.opt.window < 4096)) {
		st = cs__fail(err, CS_ENOMEM, "out of memory");
		goto done;
	}
	m.W = 0;
	if (rows) {
		for (int64_t y = 0; y < H;) {
			int64_t y1 = y + 1, act = est[y];
			while (y1 < H && (y1 + 1 - y) * wide <= ((int64_t)1 << 30) &&
			       (((y1 + 1 - y) * wide * fixed + (act + est[y1]) * per_active <= budget &&
			         act + est[y1] <= act_limit) ||
			        (y1 - y) * wide < 4096)) {
				act += est[y1];
				y1++;
			}
			bounds[nwin++] = y * wide;
			m.W = (y1 - y) * wide > m.W ? (y1 - y) * wide : m.W;
			y = y1;
		}
	} else {
		int64_t W = m.opt.window ? m.opt.window
		                         : budget / ((int64_t)m.n * per_active + fixed);
		if (!m.opt.window && W < 4096)
			W = 4096;
		if (W > ((int64_t)1 << 30))
			W = (int64_t)1 << 30;
		if (W > m.P)
			W = m.P;
		if ((double)m.n * (double)W * (double)m.bpp > 1e15) {
			st = cs__fail(err, CS_ELIMIT, "%d ranks x %lld pixels per window is beyond memory",
			              (int)m.n, (long long)W);
			goto done;
		}
		free(bounds);
		bounds = malloc((size_t)(m.P / W + 2) * sizeof *bounds);
		if (!bounds) {
			st = cs__fail(err, CS_ENOMEM, "out of memory");
			goto done;
		}
		for (int64_t w0 = 0; w0 < m.P; w0 += W)
			bounds[nwin++] = w0;
		m.W = W;
	}
	bounds[nwin] = m.P;

	r->w = wide;
	r->h = H;
	r->n = m.n;
	r->nstages = m.ns;
	r->window = m.W;
	r->rank = calloc(nsn * (size_t)m.n, sizeof *r->rank);
	/* zeroed here, so its page faults are not timed as the gather */
	if (!tr) {
		r->image = malloc((size_t)m.P * 16);
		if (r->image)
			touch(r->image, 0, (size_t)m.P * 16);
	}
	const size_t W = (size_t)m.W, n = (size_t)m.n;
	m.hold = malloc(n * sizeof *m.hold);
	m.hold_gen = calloc(n, sizeof *m.hold_gen);
	m.active = malloc(n * sizeof *m.active);
	m.cand = malloc(n * sizeof *m.cand);
	m.reads = malloc(n * sizeof *m.reads);
	m.depth = malloc(n * sizeof *m.depth);
	m.rank_stamp = calloc(n, sizeof *m.rank_stamp);
	m.layer = malloc(W * 16);
	m.scratch = malloc(W * m.bpp);
	const bool meter_ok = tr || cs__meter_init(&m.meter, (int64_t)W);
	m.order = cs_schedule_order(s);
	if (m.opt.sequential) {
		m.seq[0] = malloc(W * 16);
		m.seq[1] = malloc(W * 16);
	}
	if (!r->rank || (!tr && !r->image) || !m.hold || !m.hold_gen || !m.active ||
	    !m.cand || !m.reads || !m.depth || !m.rank_stamp || !m.layer || !m.scratch || !meter_ok ||
	    (m.opt.sequential && (!m.seq[0] || !m.seq[1])) || !cs__blend_scratch_reserve(&m.blend, max_src)) {
		st = cs__fail(err, CS_ENOMEM, "out of memory: %d ranks, %zu pixels a window", (int)m.n, W);
		goto done;
	}
	for (int32_t i = 0; i < m.n; i++)
		m.depth[m.order[i]] = i;
	m.cur = &m.pools[0];
	m.next = &m.pools[1];
	m.slot = calloc(max_m, sizeof *m.slot);
	m.src = malloc(max_src * sizeof *m.src);
	m.src_cont = calloc(max_src, sizeof *m.src_cont);
	if (!m.slot || !m.src || !m.src_cont) {
		st = cs__fail(err, CS_ENOMEM, "out of memory");
		goto done;
	}

	r->depth = cs_schedule_over_depth(s);
	r->levels = m.ns + 1;
	if (!tr)
		cs__error_bound(r->depth, r->levels, m.fmt, &m.meter);

	for (size_t wi = 0; wi < nwin; wi++) {
		const int64_t w0 = bounds[wi], w1 = bounds[wi + 1];
		double t0 = now();
		m.win = wi;
		if ((st = load_window(&m, w0, w1, err)))
			goto done;
		double t1 = now();
		r->t_ref += t1 - t0;
		for (int32_t i = 1; i <= m.ns; i++)
			if ((st = run_stage(&m, i, w0, w1, err)))
				goto done;
		if (!tr)
			gather(&m, w0, w1);
		r->t_total += now() - t1;
		r->windows++;
		if (tr)
			continue;
		bool exact = m.opt.blank_alpha == 0 && m.opt.opaque_alpha == 0;
		cs__meter_measure(&m.meter, CS_SIM_SCHEDULE, r->image + 4 * w0, w0, w1, exact);
		if (m.opt.sequential) {
			cs__meter_measure(&m.meter, CS_SIM_SEQUENTIAL_F2B, m.seq[0], w0, w1, false);
			cs__meter_measure(&m.meter, CS_SIM_SEQUENTIAL_B2F, m.seq[1], w0, w1, false);
		}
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
	free(est);
	free(bounds);
	sim_free(&m);
	if (st) {
		cs_sim_result_free(r);
		return st;
	}
	*out = r;
	return CS_OK;
}

enum cs_status cs_simulate(const cs_schedule *s, cs_layers *layers, const struct cs_sim_options *opt,
                           cs_sim_result **out, struct cs_err *err)
{
	return run(s, layers, opt, NULL, out, err);
}

enum cs_status cs_traffic_compute(const cs_schedule *s, cs_layers *layers,
                                  const struct cs_sim_options *opt, cs_traffic **out,
                                  struct cs_err *err)
{
	*out = NULL;
	const struct cs_sim_options o = opt ? *opt : cs_sim_options_default();
	if (cs_schedule_slice_rank(s) >= 0)
		return cs__fail(err, CS_EINVAL,
		                "the schedule is rank %d's slice; a traffic needs the whole schedule",
		                (int)cs_schedule_slice_rank(s));
	if (o.format != CS_RGBA32F && o.format != CS_RGBA16F && o.format != CS_RGBA8)
		return cs__fail(err, CS_EINVAL, "unknown pixel format %d", (int)o.format);
	cs_traffic *t;
	enum cs_status st = cs__traffic_layout(s, cs_format_bytes(o.format), true, &t, err);
	if (st)
		return st;
	cs_sim_result *r = NULL;
	if ((st = run(s, layers, &o, t, &r, err))) {
		cs_traffic_free(t);
		return st;
	}
	cs_sim_result_free(r);
	cs__traffic_finish(t);
	*out = t;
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
