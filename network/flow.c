/* The flow engine: bandwidth shared max-min fairly among the flows that
 * cross each resource, by progressive filling (Bertsekas and Gallager,
 * Data Networks, section 6.5.2; the allocation SimGrid's flow models
 * compute), recomputed when flows start or end.
 *
 * Only what changed is recomputed: the flows connected to the resources
 * whose flows were added or removed, through resources that are saturated
 * (cs__fn_update says why that suffices).  Within that component, the
 * capacity the flows outside leave is shared; resources sit in a heap keyed
 * by their fair share (remaining capacity over unfrozen flows); the
 * smallest share saturates first, its flows freeze at that rate and leave
 * the other resources they cross.  A flow's cap (a CPU job runs at most one
 * core) is a constraint of its own, taken when it is the smallest.
 *
 * Flows keep their remaining amount as of the last rate change (t0), so a
 * recompute touches only the component, and a heap of predicted ends gives
 * the next completion. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "net.h"

struct flow {
	double rem, t0, rate, cap;
	int64_t tag;
	int nres;
};

/* An indexed binary min-heap over ids with keys in key[id]. */
struct heap {
	int64_t *v, n;
	int64_t *pos; /* by id; -1 when absent */
	double *key;  /* by id */
};

static void heap_swap(struct heap *h, int64_t i, int64_t j)
{
	int64_t a = h->v[i], b = h->v[j];
	h->v[i] = b;
	h->v[j] = a;
	h->pos[b] = i;
	h->pos[a] = j;
}

/* Ties go to the lower id, so that equal keys pop in a fixed order. */
static bool heap_less(const struct heap *h, int64_t a, int64_t b)
{
	return h->key[a] < h->key[b] || (h->key[a] == h->key[b] && a < b);
}

static void heap_up(struct heap *h, int64_t i)
{
	while (i > 0) {
		int64_t p = (i - 1) / 2;
		if (!heap_less(h, h->v[i], h->v[p]))
			break;
		heap_swap(h, i, p);
		i = p;
	}
}

static void heap_down(struct heap *h, int64_t i)
{
	for (;;) {
		int64_t l = 2 * i + 1, r = l + 1, m = i;
		if (l < h->n && heap_less(h, h->v[l], h->v[m]))
			m = l;
		if (r < h->n && heap_less(h, h->v[r], h->v[m]))
			m = r;
		if (m == i)
			return;
		heap_swap(h, i, m);
		i = m;
	}
}

static void heap_set(struct heap *h, int64_t id, double k)
{
	h->key[id] = k;
	if (h->pos[id] < 0) {
		h->v[h->n] = id;
		h->pos[id] = h->n++;
		heap_up(h, h->pos[id]);
	} else {
		heap_up(h, h->pos[id]);
		heap_down(h, h->pos[id]);
	}
}

static void heap_remove(struct heap *h, int64_t id)
{
	int64_t i = h->pos[id];
	if (i < 0)
		return;
	h->n--;
	if (i != h->n) {
		heap_swap(h, i, h->n);
		h->pos[id] = -1;
		heap_up(h, i);
		heap_down(h, i);
	}
	h->pos[id] = -1;
}

struct reslist {
	int64_t *f; /* flows on the resource */
	int64_t n, cap;
};

struct cs_flownet {
	int64_t nres;
	double *capacity;
	struct reslist *on;
	/* flows: slots recycled through a free list; each slot holds up to
	 * `stride` resources and its index in each resource's list */
	struct flow *fl;
	int64_t nfl, capfl, stride;
	int64_t *fres, *fidx;
	int64_t *freelist, nfree;
	struct heap ends;   /* flows by predicted end */
	/* the update's scratch, by resource and flow */
	struct heap share;  /* component resources by fair share */
	double *rem, *load, *compsum;
	int64_t *cnt, *cnt0;
	uint32_t *xstamp; /* expanded in this update: all its flows are in it */
	int64_t *expand, nexpand;
	uint32_t *rstamp, *fstamp, stamp;
	int64_t *dirty, ndirty;
	uint32_t *dstamp, dmark;
	int64_t *qres, *qfl; /* the component */
	struct capped *capped;
	int64_t ncapped, capcapped;
	bool *frozen;
	double *ub;   /* by flow: the most it can get in this filling */
	double *ubsum; /* by resource: its component flows' ub summed */
	bool *idle;   /* by resource: cannot saturate in this filling */
	int64_t recomputes;
};

cs_flownet *cs__fn_new(int64_t nres, const double *capacity)
{
	cs_flownet *f = calloc(1, sizeof *f);
	if (!f)
		return NULL;
	f->nres = nres;
	f->stride = CS_NET_MAX_HOPS + 4;
	f->capacity = malloc((size_t)nres * sizeof *f->capacity);
	f->on = calloc((size_t)nres, sizeof *f->on);
	f->share.pos = malloc((size_t)nres * sizeof *f->share.pos);
	f->share.key = malloc((size_t)nres * sizeof *f->share.key);
	f->share.v = malloc((size_t)nres * sizeof *f->share.v);
	f->rem = malloc((size_t)nres * sizeof *f->rem);
	f->load = calloc((size_t)nres, sizeof *f->load);
	f->compsum = malloc((size_t)nres * sizeof *f->compsum);
	f->xstamp = calloc((size_t)nres, sizeof *f->xstamp);
	f->expand = malloc((size_t)nres * sizeof *f->expand);
	f->cnt = malloc((size_t)nres * sizeof *f->cnt);
	f->cnt0 = malloc((size_t)nres * sizeof *f->cnt0);
	f->rstamp = calloc((size_t)nres, sizeof *f->rstamp);
	f->dstamp = calloc((size_t)nres, sizeof *f->dstamp);
	f->dirty = malloc((size_t)nres * sizeof *f->dirty);
	f->qres = malloc((size_t)nres * sizeof *f->qres);
	f->ubsum = malloc((size_t)nres * sizeof *f->ubsum);
	f->idle = malloc((size_t)nres * sizeof *f->idle);
	if (!f->capacity || !f->on || !f->share.pos || !f->share.key || !f->share.v || !f->rem ||
	    !f->cnt || !f->cnt0 || !f->load || !f->compsum || !f->xstamp || !f->expand || !f->rstamp || !f->dstamp || !f->dirty || !f->qres || !f->ubsum || !f->idle) {
		cs__fn_free(f);
		return NULL;
	}
	memcpy(f->capacity, capacity, (size_t)nres * sizeof *capacity);
	for (int64_t i = 0; i < nres; i++)
		f->share.pos[i] = -1;
	return f;
}

void cs__fn_free(cs_flownet *f)
{
	if (!f)
		return;
	if (f->on)
		for (int64_t i = 0; i < f->nres; i++)
			free(f->on[i].f);
	free(f->on);
	free(f->capacity);
	free(f->fl);
	free(f->fres);
	free(f->fidx);
	free(f->freelist);
	free(f->ends.v);
	free(f->ends.pos);
	free(f->ends.key);
	free(f->share.v);
	free(f->share.pos);
	free(f->share.key);
	free(f->rem);
	free(f->load);
	free(f->compsum);
	free(f->xstamp);
	free(f->expand);
	free(f->cnt);
	free(f->cnt0);
	free(f->rstamp);
	free(f->fstamp);
	free(f->dstamp);
	free(f->dirty);
	free(f->qres);
	free(f->qfl);
	free(f->capped);
	free(f->frozen);
	free(f->ub);
	free(f->ubsum);
	free(f->idle);
	free(f);
}

static bool grow_flows(cs_flownet *f)
{
	int64_t c = f->capfl ? 2 * f->capfl : 1024;
	size_t n = (size_t)c;
#define RE(p, k)                                                 \
	do {                                                         \
		void *q_ = realloc((p), (k) * sizeof *(p));              \
		if (!q_)                                                 \
			return false;                                        \
		(p) = q_;                                                \
	} while (0)
	RE(f->fl, n);
	RE(f->fres, n * (size_t)f->stride);
	RE(f->fidx, n * (size_t)f->stride);
	RE(f->freelist, n);
	RE(f->ends.v, n);
	RE(f->ends.pos, n);
	RE(f->ends.key, n);
	RE(f->fstamp, n);
	RE(f->qfl, n);
	RE(f->frozen, n);
	RE(f->ub, n);
#undef RE
	for (int64_t i = f->capfl; i < c; i++) {
		f->ends.pos[i] = -1;
		f->fstamp[i] = 0;
	}
	f->capfl = c;
	return true;
}

static void mark_dirty(cs_flownet *f, int64_t r)
{
	if (f->dstamp[r] == f->dmark + 1)
		return;
	f->dstamp[r] = f->dmark + 1;
	f->dirty[f->ndirty++] = r;
}

int64_t cs__fn_add(cs_flownet *f, double now, const int64_t *res, int nres, double amount,
                   double cap, int64_t tag)
{
	if (nres > f->stride || (nres == 0 && !isfinite(cap)))
		return -1;
	int64_t id;
	if (f->nfree)
		id = f->freelist[--f->nfree];
	else {
		if (f->nfl == f->capfl && !grow_flows(f))
			return -1;
		id = f->nfl++;
	}
	struct flow *w = &f->fl[id];
	*w = (struct flow){.rem = amount, .t0 = now, .rate = 0, .cap = cap, .tag = tag, .nres = nres};
	int64_t *fr = f->fres + id * f->stride, *fi = f->fidx + id * f->stride;
	for (int i = 0; i < nres; i++) {
		struct reslist *l = &f->on[res[i]];
		if (l->n == l->cap) {
			int64_t c = l->cap ? 2 * l->cap : 4;
			int64_t *q = realloc(l->f, (size_t)c * sizeof *q);
			if (!q)
				return -1;
			l->f = q;
			l->cap = c;
		}
		fr[i] = res[i];
		fi[i] = l->n;
		l->f[l->n++] = id;
		mark_dirty(f, res[i]);
	}
	if (nres == 0) {
		/* no shared resource: the cap alone sets the rate */
		w->rate = cap;
		heap_set(&f->ends, id, now + amount / cap);
	}
	return id;
}

static void detach(cs_flownet *f, int64_t id)
{
	struct flow *w = &f->fl[id];
	int64_t *fr = f->fres + id * f->stride, *fi = f->fidx + id * f->stride;
	for (int i = 0; i < w->nres; i++) {
		struct reslist *l = &f->on[fr[i]];
		f->load[fr[i]] -= w->rate;
		if (l->n == 1 || f->load[fr[i]] < 0)
			f->load[fr[i]] = 0; /* the last flow leaves no rounding behind */
		int64_t at = fi[i], last = l->f[--l->n];
		if (last != id) {
			/* move the list's last flow into the hole and fix its index */
			l->f[at] = last;
			int64_t *lr = f->fres + last * f->stride, *li = f->fidx + last * f->stride;
			for (int j = 0; j < f->fl[last].nres; j++)
				if (lr[j] == fr[i] && li[j] == l->n) {
					li[j] = at;
					break;
				}
		}
		mark_dirty(f, fr[i]);
	}
	heap_remove(&f->ends, id);
}

bool cs__fn_pop(cs_flownet *f, double t, int64_t *tag, int64_t *id)
{
	if (f->ends.n == 0)
		return false;
	int64_t top = f->ends.v[0];
	if (f->ends.key[top] > t)
		return false;
	detach(f, top);
	*tag = f->fl[top].tag;
	*id = top;
	return true;
}

const int64_t *cs__fn_resources(const cs_flownet *f, int64_t id, int *n)
{
	*n = f->fl[id].nres;
	return f->fres + id * f->stride;
}

void cs__fn_release(cs_flownet *f, int64_t id)
{
	f->freelist[f->nfree++] = id;
}

double cs__fn_next(const cs_flownet *f)
{
	return f->ends.n ? f->ends.key[f->ends.v[0]] : INFINITY;
}

int64_t cs__fn_recomputes(const cs_flownet *f) { return f->recomputes; }

struct capped {
	double cap;
	int64_t id;
};

static int cmp_cap(const void *a, const void *b)
{
	const struct capped *x = a, *y = b;
	if (x->cap != y->cap)
		return x->cap < y->cap ? -1 : 1;
	return (x->id > y->id) - (x->id < y->id);
}

/* Freeze a flow at `rate` and take it out of its resources' shares; the
 * resource being saturated (`sat`, or -1) has left the heap already. */
static void freeze(cs_flownet *f, int64_t id, double rate, double now, int64_t sat)
{
	struct flow *w = &f->fl[id];
	f->frozen[id] = true;
	const double was = w->rate;
	if (rate != w->rate) {
		w->rem -= w->rate * (now - w->t0);
		if (w->rem < 0)
			w->rem = 0;
		w->t0 = now;
		w->rate = rate;
		heap_set(&f->ends, id, now + w->rem / rate);
	} else if (f->ends.pos[id] < 0) {
		heap_set(&f->ends, id, w->t0 + w->rem / rate);
	}
	const int64_t *fr = f->fres + id * f->stride;
	for (int i = 0; i < w->nres; i++) {
		int64_t r = fr[i];
		f->load[r] += rate - was;
		f->rem[r] -= rate;
		f->cnt[r]--;
		if (r == sat || f->idle[r])
			continue;
		if (f->cnt[r] == 0)
			heap_remove(&f->share, r);
		else
			heap_set(&f->share, r, (f->rem[r] > 0 ? f->rem[r] : 0) / (double)f->cnt[r]);
	}
}

/* Add a resource to the update's component; `expand` resources bring in
 * all their flows. */
static void take_res(cs_flownet *f, int64_t r, bool expand, int64_t *nr)
{
	const uint32_t st = f->stamp;
	if (f->rstamp[r] != st) {
		f->rstamp[r] = st;
		f->qres[(*nr)++] = r;
	}
	if (expand && f->xstamp[r] != st) {
		f->xstamp[r] = st;
		f->expand[f->nexpand++] = r;
	}
}

static bool saturated(const cs_flownet *f, int64_t r)
{
	return f->load[r] >= f->capacity[r] * (1 - 1e-9);
}

/* Bring in the flows of the resources waiting to expand, and their
 * resources: the saturated ones expand in turn (they bind their flows
 * together); the others stay at the edge, where flows outside the update
 * keep their rates. */
static void grow_component(cs_flownet *f, int64_t *nr, int64_t *nf)
{
	const uint32_t st = f->stamp;
	while (f->nexpand) {
		const struct reslist *l = &f->on[f->expand[--f->nexpand]];
		for (int64_t j = 0; j < l->n; j++) {
			int64_t id = l->f[j];
			if (f->fstamp[id] == st)
				continue;
			f->fstamp[id] = st;
			f->qfl[(*nf)++] = id;
			const int64_t *fr = f->fres + id * f->stride;
			for (int k = 0; k < f->fl[id].nres; k++)
				take_res(f, fr[k], saturated(f, fr[k]), nr);
		}
	}
}

bool cs__fn_update(cs_flownet *f, double now)
{
	if (f->ndirty == 0)
		return true;
	f->recomputes++;
	/* The component: the flows whose rates the change can move.  Max-min
	 * rates couple only through saturated resources: a flow outside keeps
	 * its bottleneck, and so its rate, unless the update saturates a
	 * resource it crosses, in which case that resource expands and the
	 * filling starts again. */
	if (++f->stamp == 0) {
		memset(f->rstamp, 0, (size_t)f->nres * sizeof *f->rstamp);
		memset(f->xstamp, 0, (size_t)f->nres * sizeof *f->xstamp);
		memset(f->fstamp, 0, (size_t)f->capfl * sizeof *f->fstamp);
		f->stamp = 1;
	}
	int64_t nr = 0, nf = 0;
	f->nexpand = 0;
	for (int64_t i = 0; i < f->ndirty; i++)
		take_res(f, f->dirty[i], true, &nr);
	f->ndirty = 0;
	f->dmark++;
	grow_component(f, &nr, &nf);
	struct heap *h = &f->share;
restart:
	/* capacity left to the component's flows on each of its resources */
	for (int64_t i = 0; i < nr; i++) {
		f->cnt[f->qres[i]] = 0;
		f->compsum[f->qres[i]] = 0;
	}
	f->ncapped = 0;
	for (int64_t i = 0; i < nf; i++) {
		int64_t id = f->qfl[i];
		f->frozen[id] = false;
		const int64_t *fr = f->fres + id * f->stride;
		for (int k = 0; k < f->fl[id].nres; k++) {
			f->cnt[fr[k]]++;
			f->compsum[fr[k]] += f->fl[id].rate;
		}
		if (isfinite(f->fl[id].cap)) {
			if (f->ncapped == f->capcapped) {
				int64_t c = f->capcapped ? 2 * f->capcapped : 64;
				struct capped *q = realloc(f->capped, (size_t)c * sizeof *q);
				if (!q)
					return false;
				f->capped = q;
				f->capcapped = c;
			}
			f->capped[f->ncapped++] = (struct capped){f->fl[id].cap, id};
		}
	}
	if (f->ncapped > 1)
		qsort(f->capped, (size_t)f->ncapped, sizeof *f->capped, cmp_cap);
	h->n = 0;
	for (int64_t i = 0; i < nr; i++) {
		int64_t r = f->qres[i];
		f->cnt0[r] = f->cnt[r];
		if (f->cnt[r] == f->on[r].n) {
			f->rem[r] = f->capacity[r];
		} else {
			double outside = f->load[r] - f->compsum[r];
			f->rem[r] = f->capacity[r] - (outside > 0 ? outside : 0);
		}
		f->ubsum[r] = 0;
	}
	/* A resource whose flows cannot fill it even at the most each can get
	 * anywhere (its cap, the capacity left on each resource it crosses)
	 * never saturates: were it to, its flows' rates would sum to its
	 * capacity left, above their bounds' sum.  So it never binds, and it
	 * stays out of the heap: most torus links under NIC-bound flows.  The
	 * test is strict, so that no tie between resources changes and the
	 * rates stay the same to the bit. */
	for (int64_t i = 0; i < nf; i++) {
		int64_t id = f->qfl[i];
		const int64_t *fr = f->fres + id * f->stride;
		double u = f->fl[id].cap;
		for (int k = 0; k < f->fl[id].nres; k++)
			u = f->rem[fr[k]] < u ? f->rem[fr[k]] : u;
		f->ub[id] = u > 0 ? u : 0;
		for (int k = 0; k < f->fl[id].nres; k++)
			f->ubsum[fr[k]] += f->ub[id];
	}
	for (int64_t i = 0; i < nr; i++) {
		int64_t r = f->qres[i];
		f->idle[r] = f->cnt[r] > 0 && f->ubsum[r] < f->rem[r] * (1 - 1e-9);
		if (f->cnt[r] > 0 && !f->idle[r]) {
			h->key[r] = (f->rem[r] > 0 ? f->rem[r] : 0) / (double)f->cnt[r];
			h->v[h->n] = r;
			h->pos[r] = h->n++;
		}
	}
	for (int64_t i = h->n / 2; i-- > 0;)
		heap_down(h, i);
	int64_t ci = 0;
	for (;;) {
		while (ci < f->ncapped && f->frozen[f->capped[ci].id])
			ci++;
		double s = h->n ? h->key[h->v[0]] : INFINITY;
		if (ci < f->ncapped && f->capped[ci].cap <= s) {
			freeze(f, f->capped[ci].id, f->capped[ci].cap, now, -1);
			continue;
		}
		if (h->n == 0)
			break;
		int64_t r = h->v[0];
		if (f->cnt0[r] < f->on[r].n) {
			/* an edge resource saturates: the flows outside that cross it
			 * may have to slow down; take them in and fill again */
			for (int64_t i = 0; i < h->n; i++)
				h->pos[h->v[i]] = -1;
			h->n = 0;
			f->xstamp[r] = f->stamp;
			f->expand[f->nexpand++] = r;
			grow_component(f, &nr, &nf);
			goto restart;
		}
		/* a share rounded to nothing would stall its flows for ever */
		double rate = s > 0 ? s : f->capacity[r] * 1e-15;
		heap_remove(h, r);
		const struct reslist *l = &f->on[r];
		for (int64_t j = 0; j < l->n; j++)
			if (f->fstamp[l->f[j]] == f->stamp && !f->frozen[l->f[j]])
				freeze(f, l->f[j], rate, now, r);
	}
	return true;
}

/* ---- as the rank programs' engine -------------------------------------- */

static int64_t eng_add(void *self, double now, const int64_t *res, int nres, double amount,
                       double cap, int64_t tag)
{
	return cs__fn_add(self, now, res, nres, amount, cap, tag);
}

static bool eng_advance(void *self, double now, double until, double *t)
{
	if (!cs__fn_update(self, now))
		return false;
	const double tf = cs__fn_next(self);
	*t = tf < until ? tf : until;
	return true;
}

static bool eng_pop(void *self, double t, int64_t *tag, int64_t *id)
{
	return cs__fn_pop(self, t, tag, id);
}

static const int64_t *eng_resources(void *self, int64_t id, int *n)
{
	return cs__fn_resources(self, id, n);
}

static void eng_release(void *self, int64_t id) { cs__fn_release(self, id); }

struct cs__engine cs__fn_engine(cs_flownet *f)
{
	return (struct cs__engine){f, eng_add, eng_advance, eng_pop, eng_resources, eng_release};
}
