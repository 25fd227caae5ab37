/* libcompsched-mpi: one rank's part of a schedule on an MPI communicator
 * (compsched/mpi.h).  The data a rank holds is the simulator's: a dense
 * buffer of the storage format over [0, P) and the sorted runs of its
 * active pixels.  Taking in the image, packing, blending and decoding the
 * final pieces call the compositing kernel (kernel/kernel.h) as
 * simulator/simulate.c does with a single window [0, P), which is why the
 * images agree bit for bit (the simulator's windows do not change bits).
 *
 * This library calls those step functions in libcompsched.so, through its
 * private tier (core/core.h): create and calibrate first check that the
 * libcompsched.so loaded is the revision this library was compiled with,
 * since the kernel's structs cross between the two.  A program sees only
 * the cs_mpi_ functions here and libcompsched's public API.
 *
 * Choices made here: create copies the rank's program (ranges, partners,
 * blend records) out of the schedule and reserves every buffer for its
 * worst case (a message of r pixels can carry r runs; a record of r pixels
 * makes at most ceil(r / 2) runs), so that composite allocates nothing and
 * cannot fail in the middle of an exchange but by an MPI error; the price
 * is memory of about 1.5 times the largest message a rank sends and
 * receives per partner slot.  Errors found before the
 * exchange are agreed on with one MPI_Allreduce per call (a few
 * microseconds), so that no rank enters an exchange its partners left. */
#include <limits.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <compsched/mpi.h>

#include "core.h"
#include "kernel.h"
#include "private.h"

/* Tags, on the compositor's own communicator: stage i uses tag i; the
 * gather uses the one after the last stage. */

struct range {
	int32_t peer;
	int64_t begin, end;
};

/* A partner of one stage: its ranges (into the stage's list), their pixels,
 * and the buffer slot its message uses. */
struct link {
	int32_t peer;
	size_t first, count;
	int64_t pixels;
	bool in_place; /* sends: no range meets the rank's own records of the stage */
	/* of the last composite: when the send was posted or the receive was
	 * in hand (MPI_Wtime), and its bytes */
	double at;
	int64_t bytes;
};

struct record {
	int64_t begin, end;
	size_t first, count; /* into the stage's source ranks */
};

struct stage {
	struct range *out, *in;
	size_t nout, nin;
	struct link *sl, *rl;
	size_t nsl, nrl;
	struct record *rec;
	size_t nrec;
	int32_t *src_rank; /* the records' sources, front to back */
};

struct slot {
	uint8_t *buf;
	size_t cap;
};

struct cs_mpi {
	MPI_Comm comm; /* the compositor's duplicate */
	int me, n;
	struct cs_mpi_options opt;
	size_t bpp;
	float opaque;
	int64_t W, H, P;
	int32_t nstages;
	struct stage *st;
	/* the data this rank holds: cur, in the caller's image until the
	 * rank's first blend record writes held (load), then held */
	uint8_t *held;
	const uint8_t *cur;
	struct cs_runs runs;
	struct cs_blend_scratch scratch;
	/* buffers, reserved for every stage at create */
	struct slot *sbuf, *rbuf;
	size_t max_sl, max_rl, max_rec, max_src;
	MPI_Request *req;
	int32_t *link_of; /* rank -> receive link of the current stage, -1 */
	bool *arrived, *done;
	struct cs_runs *rec_runs;
	struct cs_source *src;
	/* final pieces: every rank's (for the gather), and this rank's */
	struct cs_piece *all;
	size_t nall;
	MPI_Request *greq; /* one per piece */
	struct cs_mpi_piece *mine;
	size_t nmine;
	float *out; /* this rank's pieces as float32, when the format is not */
	bool composited;
	/* figures of the last call */
	struct cs_mpi_stage_time *times;
	struct cs_rank_time *timeline; /* nstages + 1: the stages, then the gather */
	bool blended;                  /* a record of the current stage was blended */
	double t_load, t_gather;
	int64_t allocations;
	/* the scratch's capacities, to count the blends' growth */
	size_t sc_caps[2];
};

struct cs_mpi_options cs_mpi_options_default(void)
{
	return (struct cs_mpi_options){CS_RGBA32F, 0, 0, false};
}

enum cs_status cs__mpi_check_abi(int rank, struct cs_err *err)
{
	const char *running = cs__private_abi();
	if (strcmp(running, CS__PRIVATE_ABI_STRING) == 0)
		return CS_OK;
	return cs__fail(err, CS_EDEPENDENCY,
	                "rank %d: libcompsched-mpi was built for %s, but the libcompsched.so "
	                "loaded is %s: install the two from one build",
	                rank, CS__PRIVATE_ABI_STRING, running);
}

static enum cs_status mpi_fail(const cs_mpi *c, int rc, const char *what, struct cs_err *err)
{
	char s[MPI_MAX_ERROR_STRING];
	int len = 0;
	MPI_Error_string(rc, s, &len);
	return cs__fail(err, CS_EIO, "rank %d: %s failed: %s", c->me, what, s);
}

/* Every rank learns whether any failed; all return the lowest failing
 * rank's status and message.  st is this rank's, its message in *err. */
static enum cs_status agree(MPI_Comm comm, int me, int n, enum cs_status st, const struct cs_err *mine,
                            struct cs_err *err)
{
	int who = st != CS_OK ? me : n, first = n;
	if (MPI_Allreduce(&who, &first, 1, MPI_INT, MPI_MIN, comm) != MPI_SUCCESS)
		return cs__fail(err, CS_EIO, "rank %d: MPI_Allreduce failed", me);
	if (first == n)
		return CS_OK;
	struct {
		int status;
		char msg[CS_ERR_MSG_SIZE];
	} m = {0, {0}};
	if (me == first) {
		m.status = (int)st;
		snprintf(m.msg, sizeof m.msg, "%s", mine->msg);
	}
	MPI_Bcast(&m, (int)sizeof m, MPI_BYTE, first, comm);
	return cs__fail(err, (enum cs_status)m.status, "%s", m.msg);
}

static bool grow(void **p, size_t *cap, size_t need, size_t elem)
{
	if (need <= *cap)
		return true;
	void *q = realloc(*p, need * elem);
	if (!q)
		return false;
	*p = q;
	*cap = need;
	return true;
}

/* ---- create ---------------------------------------------------------- */

static enum cs_status check_schedule(const cs_schedule *s, int me, int n,
                                     const struct cs_mpi_options *o, struct cs_err *err)
{
	if (!s)
		return cs__fail(err, CS_EINVAL, "rank %d: no schedule", me);
	if (cs_schedule_ranks(s) != n)
		return cs__fail(err, CS_EINVAL,
		                "rank %d: the schedule has %d ranks, the communicator %d", me,
		                (int)cs_schedule_ranks(s), n);
	const int32_t sr = cs_schedule_slice_rank(s);
	if (sr >= 0 && sr != me)
		return cs__fail(err, CS_EINVAL, "rank %d: given rank %d's slice", me, (int)sr);
	if (o->format != CS_RGBA32F && o->format != CS_RGBA16F && o->format != CS_RGBA8)
		return cs__fail(err, CS_EINVAL, "rank %d: unknown format %d", me, (int)o->format);
	if (!(o->blank_alpha >= 0 && o->blank_alpha < 1) || !(o->opaque_alpha >= 0 && o->opaque_alpha < 1))
		return cs__fail(err, CS_EINVAL, "rank %d: skip thresholds must lie in [0, 1)", me);
	const int64_t p = cs_schedule_pixels(s);
	/* run offsets are 32-bit, as in the simulator's windows */
	if (p > ((int64_t)1 << 30))
		return cs__fail(err, CS_ELIMIT, "%lld pixels: the MPI compositor takes at most 2^30",
		                (long long)p);
	/* a message's worst case (every pixel its own run) must fit an int count */
	const int64_t worst = cs__wire_bytes(p, p, cs_format_bytes(o->format));
	if (worst > INT_MAX)
		return cs__fail(err, CS_ELIMIT,
		                "%lld pixels of %s need messages of up to %lld bytes, beyond MPI's int "
		                "counts",
		                (long long)p, cs_format_name(o->format), (long long)worst);
	return CS_OK;
}

/* Ranges grouped by peer (they come in (peer, begin) order). */
static bool make_links(const struct range *r, size_t n, struct link **out, size_t *nl)
{
	size_t k = 0;
	for (size_t i = 0; i < n; i++)
		k += i == 0 || r[i].peer != r[i - 1].peer;
	*nl = 0;
	*out = calloc(k ? k : 1, sizeof **out);
	if (!*out)
		return false;
	for (size_t i = 0; i < n;) {
		size_t j = i;
		int64_t px = 0;
		for (; j < n && r[j].peer == r[i].peer; j++)
			px += r[j].end - r[j].begin;
		(*out)[(*nl)++] = (struct link){.peer = r[i].peer, .first = i, .count = j - i, .pixels = px};
		i = j;
	}
	return true;
}

/* Copy stage i's program of this rank out of the schedule. */
static bool copy_stage(const cs_schedule *s, int32_t i, int me, struct stage *t)
{
	size_t count;
	const struct cs_message *m = cs_schedule_messages(s, i, &count);
	const struct cs_blend *b = cs_schedule_blends(s, i, &count);
	const struct cs_rank_stage p = cs_schedule_rank(s, i, me);
	t->out = calloc(p.nsends ? p.nsends : 1, sizeof *t->out);
	t->in = calloc(p.nrecvs ? p.nrecvs : 1, sizeof *t->in);
	t->rec = calloc(p.nblends ? p.nblends : 1, sizeof *t->rec);
	size_t nsrc = 0;
	for (size_t k = 0; k < p.nblends; k++)
		nsrc += b[p.blends[k]].nsources;
	t->src_rank = calloc(nsrc ? nsrc : 1, sizeof *t->src_rank);
	if (!t->out || !t->in || !t->rec || !t->src_rank)
		return false;
	for (size_t k = 0; k < p.nsends; k++)
		t->out[k] = (struct range){m[p.sends[k]].dst, m[p.sends[k]].begin, m[p.sends[k]].end};
	for (size_t k = 0; k < p.nrecvs; k++)
		t->in[k] = (struct range){m[p.recvs[k]].src, m[p.recvs[k]].begin, m[p.recvs[k]].end};
	t->nout = p.nsends;
	t->nin = p.nrecvs;
	size_t at = 0;
	for (size_t k = 0; k < p.nblends; k++) {
		const struct cs_blend *x = &b[p.blends[k]];
		t->rec[k] = (struct record){x->begin, x->end, at, x->nsources};
		memcpy(t->src_rank + at, x->sources, x->nsources * sizeof *x->sources);
		at += x->nsources;
	}
	t->nrec = p.nblends;
	if (!make_links(t->out, t->nout, &t->sl, &t->nsl) || !make_links(t->in, t->nin, &t->rl, &t->nrl))
		return false;
	/* a message carries the pre-stage data: it may be read in place only
	 * if none of the rank's records of the stage writes into its ranges
	 * while it is in flight */
	for (size_t k = 0; k < t->nsl; k++) {
		bool clear = true;
		for (size_t x = t->sl[k].first; clear && x < t->sl[k].first + t->sl[k].count; x++)
			for (size_t q = 0; clear && q < t->nrec; q++)
				clear = !cs__ranges_meet(t->out[x].begin, t->out[x].end, t->rec[q].begin, t->rec[q].end);
		t->sl[k].in_place = clear;
	}
	return true;
}

static size_t worst_message(const cs_mpi *c, int64_t pixels)
{
	return (size_t)cs__wire_bytes(pixels, pixels, c->bpp);
}

/* The final pieces of every rank: a slice lists its own only, so each rank
 * contributes its own and all gather them (the root of a gather is chosen
 * at the call).  Agreed on: on failure every rank returns the same. */
static enum cs_status share_pieces(cs_mpi *c, const cs_schedule *s, struct cs_err *err)
{
	struct cs_err mine = {CS_OK, {0}};
	size_t nf;
	const struct cs_piece *f = cs_schedule_final(s, &nf);
	size_t my = 0;
	int64_t my_px = 0;
	for (size_t i = 0; i < nf; i++)
		if (f[i].rank == c->me) {
			my++;
			my_px += f[i].end - f[i].begin;
		}
	int64_t *flat = malloc((my ? my : 1) * 2 * sizeof *flat), *every = NULL;
	int *counts = malloc((size_t)c->n * sizeof *counts), *displs = malloc((size_t)c->n * sizeof *displs);
	c->mine = calloc(my ? my : 1, sizeof *c->mine);
	if (c->opt.format != CS_RGBA32F && my_px)
		c->out = malloc((size_t)my_px * 4 * sizeof *c->out);
	enum cs_status st = CS_OK;
	if (!flat || !counts || !displs || !c->mine || (c->opt.format != CS_RGBA32F && my_px && !c->out))
		st = cs__fail(&mine, CS_ENOMEM, "rank %d: out of memory", c->me);
	st = agree(c->comm, c->me, c->n, st, &mine, err);
	if (st == CS_OK) {
		for (size_t i = 0; i < nf; i++)
			if (f[i].rank == c->me) {
				flat[2 * c->nmine] = f[i].begin;
				flat[2 * c->nmine + 1] = f[i].end;
				c->mine[c->nmine++] = (struct cs_mpi_piece){f[i].begin, f[i].end, NULL};
			}
		int cnt = (int)(2 * my);
		MPI_Allgather(&cnt, 1, MPI_INT, counts, 1, MPI_INT, c->comm);
		int64_t total = 0;
		for (int r = 0; r < c->n; r++) {
			displs[r] = (int)total;
			total += counts[r];
		}
		every = malloc((size_t)(total ? total : 1) * sizeof *every);
		c->all = calloc((size_t)(total / 2 + 1), sizeof *c->all);
		c->greq = calloc((size_t)(total / 2 + 1), sizeof *c->greq);
		if (!every || !c->all || !c->greq)
			st = cs__fail(&mine, CS_ENOMEM, "rank %d: out of memory", c->me);
		st = agree(c->comm, c->me, c->n, st, &mine, err);
		if (st == CS_OK) {
			MPI_Allgatherv(flat, cnt, MPI_INT64_T, every, counts, displs, MPI_INT64_T, c->comm);
			for (int r = 0; r < c->n; r++)
				for (int k = displs[r]; k < displs[r] + counts[r]; k += 2)
					c->all[c->nall++] = (struct cs_piece){r, every[k], every[k + 1]};
		}
	}
	free(every);
	free(flat);
	free(counts);
	free(displs);
	return st;
}

/* Buffers for every stage's worst case: message slots by link index, the
 * records' run lists by record index, the held runs and the blend scratch. */
static bool reserve(cs_mpi *c)
{
	for (int32_t i = 0; i < c->nstages; i++) {
		const struct stage *t = &c->st[i];
		c->max_sl = t->nsl > c->max_sl ? t->nsl : c->max_sl;
		c->max_rl = t->nrl > c->max_rl ? t->nrl : c->max_rl;
		c->max_rec = t->nrec > c->max_rec ? t->nrec : c->max_rec;
		for (size_t k = 0; k < t->nrec; k++) {
			const size_t ns = t->rec[k].count;
			c->max_src = ns > c->max_src ? ns : c->max_src;
		}
	}
	c->sbuf = calloc(c->max_sl ? c->max_sl : 1, sizeof *c->sbuf);
	c->rbuf = calloc(c->max_rl ? c->max_rl : 1, sizeof *c->rbuf);
	c->req = calloc(c->max_sl + c->max_rl + 1, sizeof *c->req);
	c->arrived = calloc(c->max_rl + 1, sizeof *c->arrived);
	c->done = calloc(c->max_rec + 1, sizeof *c->done);
	c->rec_runs = calloc(c->max_rec + 1, sizeof *c->rec_runs);
	c->src = calloc(c->max_src + 1, sizeof *c->src);
	c->link_of = malloc((size_t)c->n * sizeof *c->link_of);
	c->held = malloc((size_t)c->P * c->bpp);
	if (!c->sbuf || !c->rbuf || !c->req || !c->arrived || !c->done || !c->rec_runs || !c->src ||
	    !c->link_of || !c->held)
		return false;
	for (int i = 0; i < c->n; i++)
		c->link_of[i] = -1;
	/* touched now, so that no composite pays the first-touch page faults */
	memset(c->held, 0, (size_t)c->P * c->bpp);
	for (int32_t i = 0; i < c->nstages; i++) {
		const struct stage *t = &c->st[i];
		for (size_t k = 0; k < t->nsl; k++)
			if (!grow((void **)&c->sbuf[k].buf, &c->sbuf[k].cap, worst_message(c, t->sl[k].pixels), 1))
				return false;
		for (size_t k = 0; k < t->nrl; k++)
			if (!grow((void **)&c->rbuf[k].buf, &c->rbuf[k].cap, worst_message(c, t->rl[k].pixels), 1))
				return false;
		for (size_t k = 0; k < t->nrec; k++)
			if (!cs__runs_reserve(&c->rec_runs[k], (size_t)(t->rec[k].end - t->rec[k].begin + 1) / 2 + 1))
				return false;
	}
	const size_t half = (size_t)(c->P + 1) / 2 + 1;
	return cs__runs_reserve(&c->runs, half) && cs__blend_scratch_reserve(&c->scratch, c->max_src);
}

enum cs_status cs_mpi_create(MPI_Comm comm, const cs_schedule *s, const struct cs_mpi_options *options,
                             cs_mpi **out, struct cs_err *err)
{
	struct cs_err mine = {CS_OK, {0}};
	int me = 0, n = 0;
	*out = NULL;
	MPI_Comm_rank(comm, &me);
	MPI_Comm_size(comm, &n);
	const struct cs_mpi_options o = options ? *options : cs_mpi_options_default();
	enum cs_status st = cs__mpi_check_abi(me, &mine);
	if (st == CS_OK)
		st = check_schedule(s, me, n, &o, &mine);
	cs_mpi *c = NULL;
	if (st == CS_OK && !(c = calloc(1, sizeof *c)))
		st = cs__fail(&mine, CS_ENOMEM, "rank %d: out of memory", me);
	st = agree(comm, me, n, st, &mine, err);
	if (st != CS_OK) {
		free(c);
		return st;
	}
	c->me = me;
	c->n = n;
	c->opt = o;
	c->bpp = cs_format_bytes(o.format);
	c->opaque = cs__opaque_cut(o.opaque_alpha);
	c->W = cs_schedule_width(s);
	c->H = cs_schedule_height(s);
	c->P = cs_schedule_pixels(s);
	c->nstages = cs_schedule_stages(s);
	if (MPI_Comm_dup(comm, &c->comm) != MPI_SUCCESS) {
		free(c);
		return cs__fail(err, CS_EIO, "rank %d: MPI_Comm_dup failed", me);
	}
	/* from here c is whole enough for cs_mpi_free */
	st = share_pieces(c, s, err);
	if (st != CS_OK) {
		cs_mpi_free(c);
		return st;
	}
	c->st = calloc(c->nstages ? (size_t)c->nstages : 1, sizeof *c->st);
	c->times = calloc(c->nstages ? (size_t)c->nstages : 1, sizeof *c->times);
	c->timeline = calloc((size_t)c->nstages + 1, sizeof *c->timeline);
	bool ok = c->st && c->times && c->timeline;
	for (int32_t i = 0; ok && i < c->nstages; i++)
		ok = copy_stage(s, i + 1, me, &c->st[i]);
	ok = ok && reserve(c);
	if (!ok)
		st = cs__fail(&mine, CS_ENOMEM, "rank %d: out of memory for the compositor's buffers (%lld pixels)",
		              me, (long long)c->P);
	st = agree(c->comm, me, n, st, &mine, err);
	if (st != CS_OK) {
		cs_mpi_free(c);
		return st;
	}
	c->sc_caps[0] = cs__blend_scratch_size(&c->scratch);
	c->sc_caps[1] = c->runs.cap;
	*out = c;
	return CS_OK;
}

void cs_mpi_free(cs_mpi *c)
{
	if (!c)
		return;
	for (int32_t i = 0; c->st && i < c->nstages; i++) {
		struct stage *t = &c->st[i];
		free(t->out);
		free(t->in);
		free(t->sl);
		free(t->rl);
		free(t->rec);
		free(t->src_rank);
	}
	free(c->st);
	for (size_t k = 0; c->sbuf && k < c->max_sl; k++)
		free(c->sbuf[k].buf);
	for (size_t k = 0; c->rbuf && k < c->max_rl; k++)
		free(c->rbuf[k].buf);
	for (size_t k = 0; c->rec_runs && k <= c->max_rec; k++)
		cs__runs_free(&c->rec_runs[k]);
	free(c->sbuf);
	free(c->rbuf);
	free(c->req);
	free(c->arrived);
	free(c->done);
	free(c->rec_runs);
	free(c->src);
	free(c->link_of);
	free(c->held);
	cs__runs_free(&c->runs);
	cs__blend_scratch_free(&c->scratch);
	free(c->all);
	free(c->greq);
	free(c->mine);
	free(c->out);
	free(c->times);
	free(c->timeline);
	if (c->comm != MPI_COMM_NULL && c->comm != 0)
		MPI_Comm_free(&c->comm);
	free(c);
}

/* ---- taking in the image --------------------------------------------- */

static float alpha_at(enum cs_format f, const uint8_t *px)
{
	switch (f) {
	case CS_RGBA32F: {
		float a;
		memcpy(&a, px + 12, sizeof a);
		return a;
	}
	case CS_RGBA16F: {
		uint16_t h;
		memcpy(&h, px + 6, sizeof h);
		return cs__half_to_float(h);
	}
	case CS_RGBA8:
		return (float)px[3] / 255.0f;
	}
	return 0;
}

static inline float float_alpha(const uint8_t *row, size_t x)
{
	float a;
	memcpy(&a, row + 16 * x + 12, sizeof a);
	return a;
}

static enum cs_status check_image(const cs_mpi *c, const struct cs_mpi_image *im, struct cs_err *err)
{
	if (!im || !im->pixels)
		return cs__fail(err, CS_EINVAL, "rank %d: no image", c->me);
	if (im->format != CS_RGBA32F && im->format != CS_RGBA16F && im->format != CS_RGBA8)
		return cs__fail(err, CS_EINVAL, "rank %d: unknown image format %d", c->me, (int)im->format);
	if (im->stride != 0 && im->stride < c->W)
		return cs__fail(err, CS_EINVAL, "rank %d: row stride %lld is below the width %lld", c->me,
		                (long long)im->stride, (long long)c->W);
	if (im->rectangle && !(0 <= im->x0 && im->x0 <= im->x1 && im->x1 <= c->W && 0 <= im->y0 &&
	                im->y0 <= im->y1 && im->y1 <= c->H))
		return cs__fail(err, CS_EINVAL,
		                "rank %d: active rectangle [%lld, %lld) x [%lld, %lld) is not inside the "
		                "%lldx%lld image",
		                c->me, (long long)im->x0, (long long)im->x1, (long long)im->y0,
		                (long long)im->y1, (long long)c->W, (long long)c->H);
	return CS_OK;
}

/* The image's active runs, what the simulator's load_window makes of a
 * layer read, and its pixels: borrowed where they lie when the caller's
 * buffer is already what the rank would hold (the storage format, rows
 * back to back, and not the dense baseline of a rectangle, whose outside
 * must read as zeros), as IceT wraps the renderer's buffer; otherwise
 * copied or converted into the held buffer.  Borrowing saves a copy of the
 * whole image per frame; nothing is ever written into the caller's. */
static enum cs_status load(cs_mpi *c, const struct cs_mpi_image *im, struct cs_err *err)
{
	const bool whole = !im->rectangle;
	const int64_t x0 = whole ? 0 : im->x0, x1 = whole ? c->W : im->x1;
	const int64_t y0 = whole ? 0 : im->y0, y1 = whole ? c->H : im->y1;
	const int64_t stride = im->stride ? im->stride : c->W;
	const size_t ibpp = cs_format_bytes(im->format);
	const enum cs_format f = c->opt.format;
	const float eps = (float)c->opt.blank_alpha;
	const bool dense = c->opt.dense;
	const bool borrow = im->format == f && (stride == c->W || c->H == 1) && !(dense && !whole);
	c->cur = borrow ? (const uint8_t *)im->pixels : c->held;
	c->runs.n = 0;
	if (dense) {
		/* every pixel active; those outside the rectangle zero */
		if (x1 - x0 < c->W || y1 - y0 < c->H)
			memset(c->held, 0, (size_t)c->P * c->bpp);
		cs__runs_append(&c->runs, 0, (uint32_t)c->P);
	}
	float tmp[4 * 256];
	for (int64_t y = y0; y < y1; y++) {
		const uint8_t *row = (const uint8_t *)im->pixels + ((size_t)(y * stride + x0)) * ibpp;
		const size_t at = (size_t)(y * c->W + x0), w = (size_t)(x1 - x0);
		uint8_t *dst = c->held + at * c->bpp;
		if (borrow) {
			/* read where it lies */
		} else if (im->format == f) {
			memcpy(dst, row, w * c->bpp);
		} else {
			for (size_t x = 0; x < w; x += 256) {
				const size_t k = w - x < 256 ? w - x : 256;
				if (im->format == CS_RGBA32F)
					memcpy(tmp, row + x * ibpp, k * 16);
				else
					cs__decode(im->format, tmp, row + x * ibpp, k);
				cs__encode(f, dst + x * c->bpp, tmp, k);
			}
		}
		/* the caller's value decides, as the simulator's runs come from the
		 * float32 layer before it is encoded; a run is appended once, at
		 * its end */
		size_t start = SIZE_MAX;
		for (size_t x = 0; x < w; x++) {
			const float a = im->format == CS_RGBA32F ? float_alpha(row, x)
			                                         : alpha_at(im->format, row + x * ibpp);
			if (!(a >= 0 && a <= 1))
				return cs__fail(err, CS_EINVAL, "rank %d: pixel (%lld, %lld): alpha %g outside [0, 1]",
				                c->me, (long long)(x0 + (int64_t)x), (long long)y, (double)a);
			const bool on = cs__pixel_active(a, eps);
			if (on && start == SIZE_MAX)
				start = x;
			else if (!on && start != SIZE_MAX) {
				if (!dense)
					cs__runs_append(&c->runs, (uint32_t)(at + start), (uint32_t)(at + x));
				start = SIZE_MAX;
			}
		}
		if (start != SIZE_MAX && !dense)
			cs__runs_append(&c->runs, (uint32_t)(at + start), (uint32_t)(at + w));
	}
	return CS_OK;
}

/* ---- the exchange ---------------------------------------------------- */

static inline struct cs_run clip(const struct cs_run *r, uint32_t b, uint32_t e)
{
	return (struct cs_run){r->b > b ? r->b : b, r->e < e ? r->e : e};
}

/* The held runs a link's ranges clip to, in order: the one walk that
 * count_runs(), pack() and send_in_place() share. */
struct walk {
	size_t i, j; /* the range, and the run within it; j SIZE_MAX: seek it */
	uint32_t b, e;
};

static struct walk walk_start(const struct link *L)
{
	return (struct walk){L->first, SIZE_MAX, 0, 0};
}

static bool walk_next(const cs_mpi *c, const struct stage *t, const struct link *L, struct walk *w,
                      struct cs_run *r)
{
	while (w->i < L->first + L->count) {
		if (w->j == SIZE_MAX) {
			w->b = (uint32_t)t->out[w->i].begin;
			w->e = (uint32_t)t->out[w->i].end;
			w->j = cs__runs_seek(c->runs.v, c->runs.n, w->b);
		}
		if (w->j < c->runs.n && c->runs.v[w->j].b < w->e) {
			*r = clip(&c->runs.v[w->j++], w->b, w->e);
			return true;
		}
		w->i++;
		w->j = SIZE_MAX;
	}
	return false;
}

/* The held runs a link's ranges clip to, counted up to `most` + 1. */
static size_t count_runs(const cs_mpi *c, const struct stage *t, const struct link *L, size_t most)
{
	size_t nr = 0;
	struct cs_run r;
	for (struct walk w = walk_start(L); nr <= most && walk_next(c, t, L, &w, &r);)
		nr++;
	return nr;
}

/* Pack one link's ranges from the held data: [uint64 nruns][runs][pixels],
 * sized by a first pass so the pixels are copied once, straight into the
 * buffer MPI sends (on shared memory every copy is core time the ranks
 * share: BENCHMARKS.md, the here platform). */
static size_t pack(cs_mpi *c, const struct stage *t, const struct link *L, uint8_t *buf, int64_t *active)
{
	size_t nr = 0;
	struct cs_run r;
	*active = 0;
	for (struct walk w = walk_start(L); walk_next(c, t, L, &w, &r); nr++)
		*active += r.e - r.b;
	const uint64_t nr64 = nr;
	memcpy(buf, &nr64, CS_WIRE_COUNT_BYTES);
	uint8_t *run_out = buf + CS_WIRE_COUNT_BYTES, *px_out = run_out + nr * sizeof(struct cs_run);
	for (struct walk w = walk_start(L); walk_next(c, t, L, &w, &r);) {
		const size_t len = (size_t)(r.e - r.b) * c->bpp;
		memcpy(run_out, &r, sizeof r);
		run_out += sizeof r;
		memcpy(px_out, c->cur + (size_t)r.b * c->bpp, len);
		px_out += len;
	}
	return (size_t)cs__wire_bytes((int64_t)nr, *active, c->bpp);
}

/* The message pack() would build, sent without copying its pixels: the
 * count and runs written to hdr, the pixels described where they are by
 * an hindexed datatype (addresses from MPI_BOTTOM), freed once posted (MPI
 * keeps it until the send completes). */
static int send_in_place(cs_mpi *c, const struct stage *t, const struct link *L, uint8_t *hdr,
                         int32_t stage, MPI_Request *req, size_t *bytes, int64_t *active)
{
	MPI_Aint disp[CS_IN_PLACE_RUNS + 1];
	int len[CS_IN_PLACE_RUNS + 1];
	size_t nr = 0;
	*active = 0;
	uint8_t *run_out = hdr + CS_WIRE_COUNT_BYTES;
	struct cs_run r;
	/* the caller counted at most CS_IN_PLACE_RUNS */
	for (struct walk w = walk_start(L); walk_next(c, t, L, &w, &r); nr++) {
		memcpy(run_out, &r, sizeof r);
		run_out += sizeof r;
		MPI_Get_address(c->cur + (size_t)r.b * c->bpp, &disp[nr + 1]);
		len[nr + 1] = (int)((size_t)(r.e - r.b) * c->bpp);
		*active += r.e - r.b;
	}
	const uint64_t nr64 = nr;
	memcpy(hdr, &nr64, CS_WIRE_COUNT_BYTES);
	MPI_Get_address(hdr, &disp[0]);
	len[0] = (int)(CS_WIRE_COUNT_BYTES + nr * sizeof(struct cs_run));
	*bytes = (size_t)cs__wire_bytes((int64_t)nr, *active, c->bpp);
	MPI_Datatype type;
	int rc = MPI_Type_create_hindexed((int)nr + 1, len, disp, MPI_BYTE, &type);
	if (rc == MPI_SUCCESS)
		rc = MPI_Type_commit(&type);
	if (rc == MPI_SUCCESS) {
		rc = MPI_Isend(MPI_BOTTOM, 1, type, L->peer, stage, c->comm, req);
		MPI_Type_free(&type);
	}
	return rc;
}

static void count_growth(cs_mpi *c)
{
	const size_t caps[2] = {cs__blend_scratch_size(&c->scratch), c->runs.cap};
	for (int k = 0; k < 2; k++)
		if (caps[k] != c->sc_caps[k]) {
			c->allocations++;
			c->sc_caps[k] = caps[k];
		}
}

static enum cs_status blend_ready(cs_mpi *c, const struct stage *t, int32_t stage,
                                  struct cs_mpi_stage_time *tm, struct cs_err *err)
{
	for (size_t i = 0; i < t->nrec; i++) {
		if (c->done[i])
			continue;
		const struct record *r = &t->rec[i];
		const int32_t *srcs = t->src_rank + r->first;
		bool ready = true;
		for (size_t j = 0; j < r->count && ready; j++)
			if (srcs[j] != c->me)
				ready = c->link_of[srcs[j]] >= 0 && c->arrived[c->link_of[srcs[j]]];
		if (!ready)
			continue;
		for (size_t j = 0; j < r->count; j++) {
			if (srcs[j] == c->me) {
				c->src[j] = (struct cs_source){c->runs.v, c->runs.n, c->cur, false};
				continue;
			}
			const uint8_t *buf = c->rbuf[c->link_of[srcs[j]]].buf;
			uint64_t nr;
			memcpy(&nr, buf, CS_WIRE_COUNT_BYTES);
			/* the buffer is malloc'd, so the runs after the 8-byte count are
			 * aligned for struct cs_run */
			c->src[j] = (struct cs_source){(const struct cs_run *)(const void *)(buf + CS_WIRE_COUNT_BYTES), nr,
			                               buf + CS_WIRE_COUNT_BYTES + nr * sizeof(struct cs_run), true};
		}
		const double t0 = MPI_Wtime();
		struct cs_rank_time *tl = &c->timeline[stage - 1];
		if (!c->blended) {
			tl->blend_start = t0;
			c->blended = true;
		}
		struct cs_blend_count cnt = {0, 0};
		c->rec_runs[i].n = 0;
		const size_t cap = c->rec_runs[i].cap;
		enum cs_status s = cs__blend(c->opt.format, c->src, r->count, (uint32_t)r->begin,
		                             (uint32_t)r->end, c->held, &c->rec_runs[i], c->opaque,
		                             &c->scratch, &cnt);
		tl->blend_end = MPI_Wtime();
		tm->blend += tl->blend_end - t0;
		count_growth(c);
		c->allocations += c->rec_runs[i].cap != cap;
		if (s != CS_OK)
			return cs__fail(err, s, "rank %d: out of memory blending at stage %d", c->me, (int)stage);
		c->done[i] = true;
	}
	return CS_OK;
}

static enum cs_status run_stage(cs_mpi *c, int32_t stage, struct cs_err *err)
{
	const struct stage *t = &c->st[stage - 1];
	struct cs_mpi_stage_time *tm = &c->times[stage - 1];
	*tm = (struct cs_mpi_stage_time){0};
	const double t0 = MPI_Wtime();
	struct cs_rank_time *tl = &c->timeline[stage - 1];
	*tl = (struct cs_rank_time){t0, t0, t0, t0, t0, 0, t0};
	c->blended = false;
	for (size_t i = 0; i < t->nrec; i++)
		c->done[i] = false;
	/* receives first, each into its slot's worst-case buffer */
	for (size_t i = 0; i < t->nrl; i++) {
		const struct link *L = &t->rl[i];
		c->arrived[i] = false;
		c->link_of[L->peer] = (int32_t)i;
		int rc = MPI_Irecv(c->rbuf[i].buf, (int)worst_message(c, L->pixels), MPI_BYTE, L->peer, stage,
		                   c->comm, &c->req[i]);
		if (rc != MPI_SUCCESS)
			return mpi_fail(c, rc, "MPI_Irecv", err);
	}
	/* then the sends, of the data held before the stage: in place when
	 * its pixels lie in a few runs, packed otherwise */
	for (size_t i = 0; i < t->nsl; i++) {
		int64_t active;
		int rc;
		const bool in_place = t->sl[i].in_place;
		const size_t nr = in_place ? count_runs(c, t, &t->sl[i], CS_IN_PLACE_RUNS) : 0;
		if (!cs__wire_packed((int64_t)nr, in_place)) {
			size_t bytes;
			t->sl[i].at = MPI_Wtime();
			rc = send_in_place(c, t, &t->sl[i], c->sbuf[i].buf, stage, &c->req[t->nrl + i], &bytes,
			                   &active);
			tm->bytes_sent += (int64_t)bytes;
			t->sl[i].bytes = (int64_t)bytes;
		} else {
			const size_t bytes = pack(c, t, &t->sl[i], c->sbuf[i].buf, &active);
			tm->bytes_sent += (int64_t)bytes;
			t->sl[i].bytes = (int64_t)bytes;
			t->sl[i].at = MPI_Wtime();
			rc = MPI_Isend(c->sbuf[i].buf, (int)bytes, MPI_BYTE, t->sl[i].peer, stage, c->comm,
			               &c->req[t->nrl + i]);
		}
		tm->pixels_sent += active;
		tm->messages_sent++;
		if (rc != MPI_SUCCESS)
			return mpi_fail(c, rc, "MPI_Isend", err);
	}
	/* records with no remote source, then each as its last source lands */
	enum cs_status s = blend_ready(c, t, stage, tm, err);
	for (size_t left = t->nrl; left > 0 && s == CS_OK; left--) {
		int idx;
		MPI_Status ms;
		int rc = MPI_Waitany((int)t->nrl, c->req, &idx, &ms);
		if (rc != MPI_SUCCESS)
			return mpi_fail(c, rc, "MPI_Waitany", err);
		int got = 0;
		MPI_Get_count(&ms, MPI_BYTE, &got);
		tm->bytes_received += got;
		t->rl[idx].at = tl->recv_end = MPI_Wtime();
		t->rl[idx].bytes = got;
		c->arrived[idx] = true;
		s = blend_ready(c, t, stage, tm, err);
	}
	if (s != CS_OK)
		return s;
	int rc = t->nsl ? MPI_Waitall((int)t->nsl, c->req + t->nrl, MPI_STATUSES_IGNORE) : MPI_SUCCESS;
	if (rc != MPI_SUCCESS)
		return mpi_fail(c, rc, "MPI_Waitall", err);
	/* MPI says when all sends are done, not when each was */
	if (t->nsl)
		tl->send_end = MPI_Wtime();
	for (size_t i = 0; i < t->nrl; i++)
		c->link_of[t->rl[i].peer] = -1;
	/* a rank with records holds exactly what they produced, in begin order */
	if (t->nrec) {
		c->runs.n = 0;
		for (size_t i = 0; i < t->nrec; i++) {
			if (!c->done[i])
				return cs__fail(err, CS_EINVALID,
				                "rank %d: stage %d: a blend record's sources never arrived", c->me,
				                (int)stage);
			for (size_t k = 0; k < c->rec_runs[i].n; k++)
				cs__runs_append(&c->runs, c->rec_runs[i].v[k].b, c->rec_runs[i].v[k].e);
		}
		c->cur = c->held;
	}
	tl->end = MPI_Wtime();
	tl->blend_busy = tm->blend;
	tm->exchange = tl->end - t0 - tm->blend;
	return CS_OK;
}

/* This rank's pieces as float32, blank pixels zero: in place in the held
 * buffer for rgba32f (the gaps between runs cleared; a rank that never
 * blended, whose data is still the caller's, copies it there first),
 * decoded otherwise. */
static void finish_pieces(cs_mpi *c)
{
	float *o = c->out;
	const bool f32 = c->opt.format == CS_RGBA32F;
	for (size_t i = 0; i < c->nmine; i++) {
		struct cs_mpi_piece *p = &c->mine[i];
		const uint32_t lb = (uint32_t)p->begin, le = (uint32_t)p->end;
		float *dst = f32 ? (float *)(void *)(c->held + (size_t)lb * 16) : o;
		uint32_t at = lb;
		for (size_t k = cs__runs_seek(c->runs.v, c->runs.n, lb); k < c->runs.n && c->runs.v[k].b < le;
		     k++) {
			const struct cs_run r = clip(&c->runs.v[k], lb, le);
			memset(dst + 4 * (size_t)(at - lb), 0, (size_t)(r.b - at) * 16);
			if (!f32)
				cs__decode(c->opt.format, dst + 4 * (size_t)(r.b - lb),
				           c->cur + (size_t)r.b * c->bpp, r.e - r.b);
			else if (c->cur != c->held)
				memcpy(dst + 4 * (size_t)(r.b - lb), c->cur + (size_t)r.b * 16,
				       (size_t)(r.e - r.b) * 16);
			at = r.e;
		}
		memset(dst + 4 * (size_t)(at - lb), 0, (size_t)(le - at) * 16);
		p->rgba = dst;
		if (c->opt.format != CS_RGBA32F)
			o += 4 * (size_t)(le - lb);
	}
}

enum cs_status cs_mpi_composite(cs_mpi *c, const struct cs_mpi_image *image,
                                const struct cs_mpi_piece **pieces, size_t *count,
                                struct cs_err *err)
{
	struct cs_err mine = {CS_OK, {0}};
	*pieces = NULL;
	*count = 0;
	c->allocations = 0;
	c->composited = false;
	const double t0 = MPI_Wtime();
	enum cs_status st = check_image(c, image, &mine);
	if (st == CS_OK)
		st = load(c, image, &mine);
	c->t_load = MPI_Wtime() - t0;
	st = agree(c->comm, c->me, c->n, st, &mine, err);
	if (st != CS_OK)
		return st;
	for (int32_t i = 1; i <= c->nstages && st == CS_OK; i++)
		st = run_stage(c, i, err);
	if (st != CS_OK)
		return st;
	finish_pieces(c);
	c->composited = true;
	*pieces = c->mine;
	*count = c->nmine;
	return CS_OK;
}

enum cs_status cs_mpi_gather(cs_mpi *c, int root, float *image, struct cs_err *err)
{
	struct cs_err mine = {CS_OK, {0}};
	enum cs_status st = CS_OK;
	c->allocations = 0;
	const double t0 = MPI_Wtime();
	struct cs_rank_time *tl = &c->timeline[c->nstages];
	*tl = (struct cs_rank_time){t0, t0, t0, t0, t0, 0, t0};
	if (root < 0 || root >= c->n)
		st = cs__fail(&mine, CS_EINVAL, "rank %d: gather to rank %d of %d", c->me, root, c->n);
	else if (!c->composited)
		st = cs__fail(&mine, CS_EINVAL, "rank %d: gather before a successful composite", c->me);
	else if (c->me == root && !image)
		st = cs__fail(&mine, CS_EINVAL, "rank %d: the gather's root has no image", c->me);
	st = agree(c->comm, c->me, c->n, st, &mine, err);
	if (st != CS_OK)
		return st;
	const int tag = c->nstages + 1;
	MPI_Datatype px;
	MPI_Type_contiguous(16, MPI_BYTE, &px);
	MPI_Type_commit(&px);
	/* the root posts a receive for every other rank's piece; the others
	 * send theirs, in the same order */
	int nreq = 0;
	for (size_t i = 0, next = 0; i < c->nall && st == CS_OK; i++) {
		const struct cs_piece *f = &c->all[i];
		const int len = (int)(f->end - f->begin);
		int rc = MPI_SUCCESS;
		if (f->rank == c->me) {
			const float *from = c->mine[next++].rgba;
			if (c->me == root)
				memcpy(image + 4 * f->begin, from, (size_t)len * 16);
			else
				rc = MPI_Isend(from, len, px, root, tag, c->comm, &c->greq[nreq++]);
		} else if (c->me == root) {
			rc = MPI_Irecv(image + 4 * f->begin, len, px, f->rank, tag, c->comm, &c->greq[nreq++]);
		}
		if (rc != MPI_SUCCESS)
			st = mpi_fail(c, rc, "the gather", err);
	}
	if (st == CS_OK && nreq) {
		int rc = MPI_Waitall(nreq, c->greq, MPI_STATUSES_IGNORE);
		if (rc != MPI_SUCCESS)
			st = mpi_fail(c, rc, "the gather's MPI_Waitall", err);
	}
	MPI_Type_free(&px);
	tl->end = MPI_Wtime();
	/* the root's receives and everyone's sends end in the one Waitall */
	if (nreq && c->me == root)
		tl->recv_end = tl->end;
	else if (nreq)
		tl->send_end = tl->end;
	c->t_gather = tl->end - t0;
	return st;
}

const struct cs_mpi_stage_time *cs_mpi_stage_times(const cs_mpi *c, int32_t *stages)
{
	*stages = c->nstages;
	return c->times;
}

const struct cs_rank_time *cs_mpi_timeline(const cs_mpi *c, int32_t *entries)
{
	*entries = c->nstages + 1;
	return c->timeline;
}

size_t cs_mpi_messages(const cs_mpi *c, int32_t stage, bool sends, struct cs_mpi_message *out,
                       size_t cap)
{
	if (stage < 1 || stage > c->nstages)
		return 0;
	const struct stage *t = &c->st[stage - 1];
	const struct link *L = sends ? t->sl : t->rl;
	const size_t n = sends ? t->nsl : t->nrl;
	for (size_t i = 0; i < n && i < cap; i++)
		out[i] = (struct cs_mpi_message){L[i].peer, L[i].bytes, L[i].at};
	return n;
}

double cs_mpi_load_time(const cs_mpi *c) { return c->t_load; }
double cs_mpi_gather_time(const cs_mpi *c) { return c->t_gather; }
int64_t cs_mpi_allocations(const cs_mpi *c) { return c->allocations; }
