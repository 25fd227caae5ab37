/* One rank's part of a schedule over MPI (exec.h).  The data a rank holds
 * is the simulator's: a dense buffer of the storage format over [0, P) and
 * the sorted runs of its active pixels.  Loading, packing, blending and the
 * final decode call the same step functions in the same way as
 * simulator/simulate.c with a single window [0, P), which is why the
 * images agree bit for bit (the simulator's windows do not change bits). */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "exec.h"
#include "internal.h"
#include "layers.h"
#include "step.h"

/* Tags: stage i uses tag i; the gather uses the one after the last stage. */

struct range {
	int32_t peer;
	int64_t begin, end;
};

/* A partner of one stage: all ranges to or from it, and its buffer. */
struct link {
	int32_t peer;
	size_t first, count; /* into the stage's range list */
	int64_t pixels;
	uint8_t *buf;
	size_t cap;
	bool arrived;
};

struct exec {
	MPI_Comm comm;
	cs_layers *layers;
	struct exec_options opt;
	int me, n;
	const cs_schedule *s, *gather; /* this rank's part; the pieces to gather */
	enum cs_format fmt;
	size_t bpp;
	float opaque;
	int64_t P;
	uint8_t *held;
	struct cs_runs runs;
	struct cs_blend_scratch scratch;
	struct cs_err *err;
	/* per stage, reused */
	struct range *out, *in;
	size_t nout, nin, cap_out, cap_in;
	struct link *sl, *rl;
	size_t nsl, nrl, cap_sl, cap_rl;
	MPI_Request *req;
	size_t cap_req;
	int32_t *link_of; /* rank -> receive link index in this stage, -1 */
	const struct cs_blend **bl;
	size_t nbl, cap_bl;
	struct cs_runs *rec_runs; /* one output run list per record */
	size_t cap_rec;
	struct cs_source *src;
	size_t cap_src;
	bool *done;
};

static double now(void) { return MPI_Wtime(); }

static bool grow(void **p, size_t *cap, size_t need, size_t elem)
{
	if (need <= *cap)
		return true;
	size_t c = *cap ? *cap : 16;
	while (c < need)
		c *= 2;
	void *q = realloc(*p, c * elem);
	if (!q)
		return false;
	*p = q;
	*cap = c;
	return true;
}

static enum cs_status mpi_fail(struct exec *e, int rc, const char *what)
{
	char s[MPI_MAX_ERROR_STRING];
	int len = 0;
	MPI_Error_string(rc, s, &len);
	return cs__fail(e->err, CS_EIO, "rank %d: %s failed: %s", e->me, what, s);
}

enum cs_status exec_check(const cs_schedule *s, enum cs_format f, struct cs_err *err)
{
	const int64_t p = cs_schedule_pixels(s);
	/* run offsets are 32-bit, as in the simulator's windows */
	if (p > ((int64_t)1 << 30))
		return cs__fail(err, CS_ELIMIT, "%lld pixels: the MPI executor takes at most 2^30",
		                (long long)p);
	/* a message's worst case (every pixel its own run) must fit an int count */
	const int64_t worst = 8 + p * (int64_t)(CS_RUN_HEADER_BYTES + cs_format_bytes(f));
	if (worst > INT_MAX)
		return cs__fail(err, CS_ELIMIT,
		                "%lld pixels of %s need messages of up to %lld bytes, beyond MPI's int "
		                "counts", (long long)p, cs_format_name(f), (long long)worst);
	return CS_OK;
}

/* Load this rank's partial image as the simulator does (load_window). */
static enum cs_status load(struct exec *e, cs_layers *l, const struct exec_options *o)
{
	const size_t p = (size_t)e->P;
	float *layer = e->fmt == CS_RGBA32F ? (float *)(void *)e->held : malloc(p * 16);
	struct cs_runs lr = {0};
	enum cs_status st = CS_OK;
	if (!layer)
		return cs__fail(e->err, CS_ENOMEM, "rank %d: out of memory", e->me);
	if (o->dense)
		memset(layer, 0, p * 16);
	st = cs__layers_read_sparse(l, e->me, 0, e->P, layer, &lr, e->err);
	const float eps = (float)o->blank_alpha;
	e->runs.n = 0;
	if (st == CS_OK) {
		if (o->dense) {
			if (!cs__runs_reserve(&e->runs, 1))
				st = CS_ENOMEM;
			else
				e->runs.v[e->runs.n++] = (struct cs_run){0, (uint32_t)p};
		} else if (eps > 0) {
			for (size_t i = 0; i < lr.n && st == CS_OK; i++) {
				if (!cs__runs_reserve(&e->runs, e->runs.n + (lr.v[i].e - lr.v[i].b + 1) / 2 + 1)) {
					st = CS_ENOMEM;
					break;
				}
				for (uint32_t x = lr.v[i].b; x < lr.v[i].e; x++)
					if (layer[4 * (size_t)x + 3] >= eps)
						cs__runs_append(&e->runs, x, x + 1);
			}
		} else if (lr.n && !cs__runs_reserve(&e->runs, lr.n)) {
			st = CS_ENOMEM;
		} else {
			if (lr.n)
				memcpy(e->runs.v, lr.v, lr.n * sizeof *lr.v);
			e->runs.n = lr.n;
		}
		if (st == CS_ENOMEM)
			cs__fail(e->err, st, "rank %d: out of memory", e->me);
	}
	if (st == CS_OK && e->fmt != CS_RGBA32F)
		for (size_t k = 0; k < e->runs.n; k++)
			cs__encode(e->fmt, e->held + (size_t)e->runs.v[k].b * e->bpp,
			           layer + 4 * (size_t)e->runs.v[k].b, e->runs.v[k].e - e->runs.v[k].b);
	cs__runs_free(&lr);
	if (layer != (float *)(void *)e->held)
		free(layer);
	return st;
}

/* The stage's ranges to and from this rank, grouped into links. */
static bool index_stage(struct exec *e, int32_t stage)
{
	size_t count; /* the stage's; the program says which are this rank's */
	const struct cs_message *m = cs_schedule_messages(e->s, stage, &count);
	const struct cs_blend *b = cs_schedule_blends(e->s, stage, &count);
	/* the rank's own program: O(its records), in (peer, begin) order */
	const struct cs_rank_stage p = cs_schedule_rank(e->s, stage, e->me);
	if (!grow((void **)&e->out, &e->cap_out, p.nsends, sizeof *e->out) ||
	    !grow((void **)&e->in, &e->cap_in, p.nrecvs, sizeof *e->in) ||
	    !grow((void **)&e->bl, &e->cap_bl, p.nblends, sizeof *e->bl))
		return false;
	for (size_t i = 0; i < p.nsends; i++) {
		const struct cs_message *x = &m[p.sends[i]];
		e->out[i] = (struct range){x->dst, x->begin, x->end};
	}
	for (size_t i = 0; i < p.nrecvs; i++) {
		const struct cs_message *x = &m[p.recvs[i]];
		e->in[i] = (struct range){x->src, x->begin, x->end};
	}
	for (size_t i = 0; i < p.nblends; i++)
		e->bl[i] = &b[p.blends[i]];
	e->nout = p.nsends;
	e->nin = p.nrecvs;
	e->nbl = p.nblends;
	struct {
		struct range *r;
		size_t n;
		struct link **l;
		size_t *nl, *cap;
	} sides[2] = {{e->out, e->nout, &e->sl, &e->nsl, &e->cap_sl},
	              {e->in, e->nin, &e->rl, &e->nrl, &e->cap_rl}};
	for (int k = 0; k < 2; k++) {
		size_t old = *sides[k].cap;
		*sides[k].nl = 0;
		for (size_t i = 0; i < sides[k].n;) {
			size_t j = i;
			int64_t px = 0;
			for (; j < sides[k].n && sides[k].r[j].peer == sides[k].r[i].peer; j++)
				px += sides[k].r[j].end - sides[k].r[j].begin;
			if (!grow((void **)sides[k].l, sides[k].cap, *sides[k].nl + 1, sizeof **sides[k].l))
				return false;
			/* links keep their buffers across stages */
			if (*sides[k].cap > old)
				memset(*sides[k].l + old, 0, (*sides[k].cap - old) * sizeof **sides[k].l);
			old = *sides[k].cap;
			struct link *L = &(*sides[k].l)[(*sides[k].nl)++];
			L->peer = sides[k].r[i].peer;
			L->first = i;
			L->count = j - i;
			L->pixels = px;
			L->arrived = false;
			i = j;
		}
	}
	return true;
}

/* The part of held run i inside [b, e). */
static inline struct cs_run clip(const struct cs_run *r, uint32_t b, uint32_t e)
{
	return (struct cs_run){r->b > b ? r->b : b, r->e < e ? r->e : e};
}

/* Pack one link's ranges from the held data: [uint64 nruns][runs][pixels].
 * A first pass over the held runs sizes the message, so the pixels are
 * copied once, straight into the buffer MPI sends: on shared memory every
 * copy is core time the ranks share (BENCHMARKS.md, the here platform). */
static bool pack(struct exec *e, struct link *L, size_t *bytes, int64_t *active)
{
	size_t nr = 0;
	*active = 0;
	for (size_t i = L->first; i < L->first + L->count; i++) {
		const uint32_t b = (uint32_t)e->out[i].begin, en = (uint32_t)e->out[i].end;
		for (size_t j = cs__runs_seek(e->runs.v, e->runs.n, b); j < e->runs.n && e->runs.v[j].b < en;
		     j++, nr++) {
			const struct cs_run c = clip(&e->runs.v[j], b, en);
			*active += c.e - c.b;
		}
	}
	const size_t need = 8 + nr * sizeof(struct cs_run) + (size_t)*active * e->bpp;
	if (!grow((void **)&L->buf, &L->cap, need, 1))
		return false;
	const uint64_t nr64 = nr;
	memcpy(L->buf, &nr64, 8);
	uint8_t *run_out = L->buf + 8, *px_out = run_out + nr * sizeof(struct cs_run);
	for (size_t i = L->first; i < L->first + L->count; i++) {
		const uint32_t b = (uint32_t)e->out[i].begin, en = (uint32_t)e->out[i].end;
		for (size_t j = cs__runs_seek(e->runs.v, e->runs.n, b); j < e->runs.n && e->runs.v[j].b < en;
		     j++) {
			const struct cs_run c = clip(&e->runs.v[j], b, en);
			const size_t len = (size_t)(c.e - c.b) * e->bpp;
			memcpy(run_out, &c, sizeof c);
			run_out += sizeof c;
			memcpy(px_out, e->held + (size_t)c.b * e->bpp, len);
			px_out += len;
		}
	}
	*bytes = need;
	return true;
}

static enum cs_status blend_ready(struct exec *e, int32_t stage, struct exec_stage *st)
{
	for (size_t i = 0; i < e->nbl; i++) {
		if (e->done[i])
			continue;
		const struct cs_blend *b = e->bl[i];
		bool ready = true;
		for (uint32_t j = 0; j < b->nsources && ready; j++)
			if (b->sources[j] != e->me)
				ready = e->link_of[b->sources[j]] >= 0 && e->rl[e->link_of[b->sources[j]]].arrived;
		if (!ready)
			continue;
		if (!grow((void **)&e->src, &e->cap_src, b->nsources, sizeof *e->src))
			return cs__fail(e->err, CS_ENOMEM, "rank %d: out of memory", e->me);
		for (uint32_t j = 0; j < b->nsources; j++) {
			const int32_t q = b->sources[j];
			if (q == e->me) {
				e->src[j] = (struct cs_source){e->runs.v, e->runs.n, e->held, false};
				continue;
			}
			const uint8_t *buf = e->rl[e->link_of[q]].buf;
			uint64_t nr;
			memcpy(&nr, buf, 8);
			/* the buffer is malloc'd, so the runs after the 8-byte count
			 * are aligned for struct cs_run */
			e->src[j] = (struct cs_source){(const struct cs_run *)(const void *)(buf + 8), nr,
			                               buf + 8 + nr * sizeof(struct cs_run), true};
		}
		double t0 = now();
		struct cs_blend_count cnt = {0, 0};
		e->rec_runs[i].n = 0;
		enum cs_status s = cs__blend(e->fmt, e->src, b->nsources, (uint32_t)b->begin,
		                             (uint32_t)b->end, e->held, &e->rec_runs[i], e->opaque,
		                             &e->scratch, &cnt);
		st->t_blend += now() - t0;
		if (s != CS_OK)
			return cs__fail(e->err, s, "rank %d: out of memory blending at stage %d", e->me,
			                (int)stage);
		e->done[i] = true;
	}
	return CS_OK;
}

static enum cs_status run_stage(struct exec *e, int32_t stage, struct exec_stage *st)
{
	const double t0 = now();
	if (!index_stage(e, stage))
		return cs__fail(e->err, CS_ENOMEM, "rank %d: out of memory", e->me);
	const size_t nreq = e->nsl + e->nrl;
	const size_t old_rec = e->cap_rec;
	if (!grow((void **)&e->req, &e->cap_req, nreq ? nreq : 1, sizeof *e->req) ||
	    !grow((void **)&e->rec_runs, &e->cap_rec, e->nbl ? e->nbl : 1, sizeof *e->rec_runs))
		return cs__fail(e->err, CS_ENOMEM, "rank %d: out of memory", e->me);
	/* new run lists start empty; old ones keep their storage */
	memset(e->rec_runs + old_rec, 0, (e->cap_rec - old_rec) * sizeof *e->rec_runs);
	free(e->done);
	if (!(e->done = calloc(e->nbl ? e->nbl : 1, sizeof *e->done)))
		return cs__fail(e->err, CS_ENOMEM, "rank %d: out of memory", e->me);

	/* receives first, each into a worst-case buffer for its ranges */
	for (size_t i = 0; i < e->nrl; i++) {
		struct link *L = &e->rl[i];
		const size_t worst = 8 + (size_t)L->pixels * (CS_RUN_HEADER_BYTES + e->bpp);
		if (!grow((void **)&L->buf, &L->cap, worst, 1))
			return cs__fail(e->err, CS_ENOMEM, "rank %d: out of memory", e->me);
		e->link_of[L->peer] = (int32_t)i;
		int rc = MPI_Irecv(L->buf, (int)worst, MPI_BYTE, L->peer, stage, e->comm, &e->req[i]);
		if (rc != MPI_SUCCESS)
			return mpi_fail(e, rc, "MPI_Irecv");
	}
	/* then the sends, packed from the data held before the stage */
	for (size_t i = 0; i < e->nsl; i++) {
		struct link *L = &e->sl[i];
		size_t bytes;
		int64_t active;
		if (!pack(e, L, &bytes, &active))
			return cs__fail(e->err, CS_ENOMEM, "rank %d: out of memory packing", e->me);
		st->sent_bytes += (int64_t)bytes;
		st->sent_pixels += active;
		st->messages++;
		int rc = MPI_Isend(L->buf, (int)bytes, MPI_BYTE, L->peer, stage, e->comm,
		                   &e->req[e->nrl + i]);
		if (rc != MPI_SUCCESS)
			return mpi_fail(e, rc, "MPI_Isend");
	}
	/* records with no remote source, then each as its last source lands */
	enum cs_status s = blend_ready(e, stage, st);
	for (size_t left = e->nrl; left > 0 && s == CS_OK; left--) {
		int idx;
		MPI_Status ms;
		int rc = MPI_Waitany((int)e->nrl, e->req, &idx, &ms);
		if (rc != MPI_SUCCESS)
			return mpi_fail(e, rc, "MPI_Waitany");
		int got = 0;
		MPI_Get_count(&ms, MPI_BYTE, &got);
		st->recv_bytes += got;
		e->rl[idx].arrived = true;
		s = blend_ready(e, stage, st);
	}
	if (s != CS_OK)
		return s;
	int rc = e->nsl ? MPI_Waitall((int)e->nsl, e->req + e->nrl, MPI_STATUSES_IGNORE) : MPI_SUCCESS;
	if (rc != MPI_SUCCESS)
		return mpi_fail(e, rc, "MPI_Waitall");
	for (size_t i = 0; i < e->nrl; i++)
		e->link_of[e->rl[i].peer] = -1;
	/* a rank with records holds exactly what they produced, in begin order */
	if (e->nbl) {
		size_t total = 0;
		for (size_t i = 0; i < e->nbl; i++) {
			if (!e->done[i])
				return cs__fail(e->err, CS_EINVALID,
				                "rank %d: stage %d: a blend record's sources never arrived", e->me,
				                (int)stage);
			total += e->rec_runs[i].n;
		}
		e->runs.n = 0;
		if (!cs__runs_reserve(&e->runs, total))
			return cs__fail(e->err, CS_ENOMEM, "rank %d: out of memory", e->me);
		for (size_t i = 0; i < e->nbl; i++)
			for (size_t k = 0; k < e->rec_runs[i].n; k++)
				cs__runs_append(&e->runs, e->rec_runs[i].v[k].b, e->rec_runs[i].v[k].e);
	}
	st->t_exchange = now() - t0 - st->t_blend;
	return CS_OK;
}

/* The final pieces to rank 0, decoded to float32 as the simulator's gather
 * does (blank pixels stay zero). */
static enum cs_status gather(struct exec *e, float *image, double *t)
{
	const double t0 = now();
	const int tag = cs_schedule_stages(e->s) + 1;
	size_t nf;
	/* rank 0 walks every piece (the whole schedule's); a slice lists its own */
	const struct cs_piece *f = cs_schedule_final(e->gather, &nf);
	MPI_Datatype px;
	MPI_Type_contiguous(16, MPI_BYTE, &px);
	MPI_Type_commit(&px);
	float *piece = NULL;
	size_t cap = 0;
	enum cs_status st = CS_OK;
	size_t nreq = 0;
	if (e->me == 0 && !grow((void **)&e->req, &e->cap_req, nf ? nf : 1, sizeof *e->req))
		st = cs__fail(e->err, CS_ENOMEM, "rank 0: out of memory");
	for (size_t i = 0; i < nf && st == CS_OK; i++) {
		const int64_t b = f[i].begin, len = f[i].end - f[i].begin;
		if (f[i].rank != e->me) {
			if (e->me == 0) {
				int rc = MPI_Irecv(image + 4 * b, (int)len, px, f[i].rank, tag, e->comm,
				                   &e->req[nreq++]);
				if (rc != MPI_SUCCESS)
					st = mpi_fail(e, rc, "MPI_Irecv");
			}
			continue;
		}
		float *dst = image ? image + 4 * b : NULL;
		if (!dst) {
			if (!grow((void **)&piece, &cap, (size_t)len * 4, sizeof *piece)) {
				st = cs__fail(e->err, CS_ENOMEM, "rank %d: out of memory", e->me);
				break;
			}
			memset(piece, 0, (size_t)len * 16);
			dst = piece;
		}
		const uint32_t lb = (uint32_t)b, le = (uint32_t)f[i].end;
		for (size_t k = cs__runs_seek(e->runs.v, e->runs.n, lb); k < e->runs.n && e->runs.v[k].b < le;
		     k++) {
			uint32_t rb = e->runs.v[k].b > lb ? e->runs.v[k].b : lb;
			uint32_t re = e->runs.v[k].e < le ? e->runs.v[k].e : le;
			cs__decode(e->fmt, dst + 4 * (size_t)(rb - lb), e->held + (size_t)rb * e->bpp, re - rb);
		}
		if (!image) {
			int rc = MPI_Send(piece, (int)len, px, 0, tag, e->comm);
			if (rc != MPI_SUCCESS)
				st = mpi_fail(e, rc, "MPI_Send");
		}
	}
	if (st == CS_OK && nreq) {
		int rc = MPI_Waitall((int)nreq, e->req, MPI_STATUSES_IGNORE);
		if (rc != MPI_SUCCESS)
			st = mpi_fail(e, rc, "MPI_Waitall");
	}
	MPI_Type_free(&px);
	free(piece);
	*t = now() - t0;
	return st;
}

static void engine_free(struct exec *e)
{
	free(e->held);
	cs__runs_free(&e->runs);
	cs__blend_scratch_free(&e->scratch);
	free(e->out);
	free(e->in);
	for (size_t i = 0; i < e->cap_sl; i++)
		free(e->sl[i].buf);
	for (size_t i = 0; i < e->cap_rl; i++)
		free(e->rl[i].buf);
	free(e->sl);
	free(e->rl);
	free(e->req);
	free(e->link_of);
	free(e->bl);
	for (size_t i = 0; i < e->cap_rec; i++)
		cs__runs_free(&e->rec_runs[i]);
	free(e->rec_runs);
	free(e->src);
	free(e->done);
}

enum cs_status exec_new(MPI_Comm comm, const cs_schedule *s, const cs_schedule *gather_from,
                        cs_layers *layers, const struct exec_options *o, struct exec **out,
                        struct cs_err *err)
{
	*out = NULL;
	enum cs_status st = exec_check(s, o->format, err);
	if (st != CS_OK)
		return st;
	struct exec *e = calloc(1, sizeof *e);
	if (!e)
		return cs__fail(err, CS_ENOMEM, "out of memory");
	*e = (struct exec){.comm = comm, .s = s, .gather = gather_from ? gather_from : s,
	                   .fmt = o->format, .layers = layers, .opt = *o};
	MPI_Comm_rank(comm, &e->me);
	MPI_Comm_size(comm, &e->n);
	e->bpp = cs_format_bytes(e->fmt);
	e->P = cs_schedule_pixels(s);
	e->opaque = o->opaque_alpha > 0 ? (float)(1.0 - o->opaque_alpha) : 2.0f;
	e->held = malloc((size_t)e->P * e->bpp);
	e->link_of = malloc((size_t)e->n * sizeof *e->link_of);
	if (!e->held || !e->link_of || !cs__blend_scratch_reserve(&e->scratch, (size_t)e->P)) {
		const int me = e->me;
		exec_free(e);
		return cs__fail(err, CS_ENOMEM, "rank %d: out of memory for %lld pixels", me,
		                (long long)cs_schedule_pixels(s));
	}
	/* touched now, so that no run pays the first-touch page faults */
	memset(e->held, 0, (size_t)e->P * e->bpp);
	for (int i = 0; i < e->n; i++)
		e->link_of[i] = -1;
	*out = e;
	return CS_OK;
}

enum cs_status exec_run(struct exec *e, struct exec_result *out, struct cs_err *err)
{
	memset(out, 0, sizeof *out);
	e->err = err;
	const int32_t ns = cs_schedule_stages(e->s);
	out->stages = calloc(ns ? (size_t)ns : 1, sizeof *out->stages);
	if (e->me == 0)
		out->image = calloc((size_t)e->P * 4, sizeof *out->image);
	if (!out->stages || (e->me == 0 && !out->image)) {
		exec_result_free(out);
		return cs__fail(err, CS_ENOMEM, "rank %d: out of memory", e->me);
	}
	enum cs_status st = load(e, e->layers, &e->opt);
	for (int32_t i = 1; i <= ns && st == CS_OK; i++)
		st = run_stage(e, i, &out->stages[i - 1]);
	if (st == CS_OK)
		st = gather(e, out->image, &out->t_gather);
	if (st != CS_OK)
		exec_result_free(out);
	return st;
}

void exec_free(struct exec *e)
{
	if (!e)
		return;
	engine_free(e);
	free(e);
}

void exec_result_free(struct exec_result *r)
{
	if (!r)
		return;
	free(r->image);
	free(r->stages);
	r->image = NULL;
	r->stages = NULL;
}
