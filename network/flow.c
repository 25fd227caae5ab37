/* The flow engine: bandwidth shared max-min fairly among the flows that
 * cross each resource, by progressive filling (Bertsekas and Gallager,
 * Data Networks, section 6.5.2; the allocation SimGrid's flow models
 * compute), recomputed when flows start or end.
 *
 * Only what changed is recomputed, and only as far as the change reaches
 * (local repair).  The max-min allocation is the one in which every flow
 * has a bottleneck: a saturated resource on its path where no flow has a
 * higher rate (or its cap).  An update starts from the flows of the
 * resources whose flows were added or removed, fills them with the
 * capacity the flows outside leave, and then checks the outside flows the
 * new rates could have wronged: those on a resource that saturates at a
 * share below theirs (they must slow down), and those whose bottleneck is
 * a resource of the update that no longer binds them (they may speed up).
 * Each such resource brings its flows in and the filling starts again;
 * when none is left, every flow has its bottleneck, so the rates are the
 * unique max-min ones.  A flow records its bottleneck and a resource the
 * rate of the flows bottlenecked at it (which max-min makes one rate), so
 * the checks cost a resource, not its flows.  (The engine before this one
 * took in every flow connected through saturated resources: on a machine
 * of NICs shared by a few flows each, that was most of the flows of a
 * stage at every event.)
 *
 * Within an update, resources sit in a heap keyed by their fair share
 * (remaining capacity over unfrozen flows); the smallest share saturates
 * first, its flows freeze at that rate and leave the other resources they
 * cross.  A flow's cap (a CPU job runs at most one core) is a constraint of
 * its own, taken when it is the smallest.
 *
 * Flows keep their remaining amount as of the last rate change (t0), so a
 * recompute touches only the flows it takes in, and a heap of predicted
 * ends gives the next completion.  Neither heap's order depends on when a
 * key was set (ties go to the lower id), which is what lets the share heap
 * keep stale keys below the true ones and the ends be set once at the end
 * of an update, with the rates and the event order unchanged to the bit.
 *
 * A resource with a load rule (cs__fn_set_rule: a loopback whose rate
 * grows with the messages in flight) changes its capacity whenever a flow
 * joins or leaves it; the update then takes in all its flows, as for a
 * flow that left, whether or not any was bottlenecked there, since a
 * capacity that fell can wrong flows bottlenecked elsewhere. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "net.h"

struct flow {
	double rem, t0, rate, cap;
	int64_t tag;
	int64_t bott; /* the resource it is frozen at, FN_CAPPED, or FN_NONE before its first update */
	int nres;
	bool paused; /* off its resources, its remaining amount kept (cs__fn_suspend) */
};

enum { FN_NONE = -1, FN_CAPPED = -2 };

/* An indexed min-heap over ids, each entry its key beside its id, so that
 * a sift compares entries side by side rather than keys scattered by id
 * (the sifts were a fifth of the engine's time at N = 131072, most of it
 * waiting on those loads). */
struct hent {
	double key;
	int64_t id;
};
struct heap {
	struct hent *v;
	int64_t n;
	int64_t *pos; /* by id; -1 when absent */
};

static void heap_swap(struct heap *h, int64_t i, int64_t j)
{
	const struct hent a = h->v[i], b = h->v[j];
	h->v[i] = b;
	h->v[j] = a;
	h->pos[b.id] = i;
	h->pos[a.id] = j;
}

/* Ties go to the lower id, so that equal keys pop in a fixed order. */
static bool heap_less(struct hent a, struct hent b)
{
	return a.key < b.key || (a.key == b.key && a.id < b.id);
}

/* The key of an id in the heap. */
static inline double heap_key(const struct heap *h, int64_t id) { return h->v[h->pos[id]].key; }

/* Four children a node: half the levels of a binary heap, and a node's
 * children side by side in v (the share heap's sift-downs were a fifth of
 * the engine's time at N = 131072).  The order of pops does not depend on
 * the arity: (key, id) is a total order. */
#define HEAP_ARITY 4

static void heap_up(struct heap *h, int64_t i)
{
	while (i > 0) {
		int64_t p = (i - 1) / HEAP_ARITY;
		if (!heap_less(h->v[i], h->v[p]))
			break;
		heap_swap(h, i, p);
		i = p;
	}
}

static void heap_down(struct heap *h, int64_t i)
{
	for (;;) {
		const int64_t c = HEAP_ARITY * i + 1;
		int64_t m = i;
		const int64_t end = c + HEAP_ARITY < h->n ? c + HEAP_ARITY : h->n;
		for (int64_t j = c; j < end; j++)
			if (heap_less(h->v[j], h->v[m]))
				m = j;
		if (m == i)
			return;
		heap_swap(h, i, m);
		i = m;
	}
}

static void heap_set(struct heap *h, int64_t id, double k)
{
	if (h->pos[id] < 0) {
		h->v[h->n] = (struct hent){k, id};
		h->pos[id] = h->n++;
		heap_up(h, h->pos[id]);
	} else {
		h->v[h->pos[id]].key = k;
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
	int32_t *fres, *fidx; /* 32 bits: half the bytes the fillings' passes read */
	int64_t *resbuf;      /* cs__fn_resources' answer */
	int64_t *freelist, nfree;
	int64_t nlive; /* flows on resources */
	struct heap ends;   /* flows by predicted end */
	/* the update's scratch, by resource and flow */
	struct heap share;  /* component resources by fair share */
	double *rem, *load, *compsum;
	int64_t *cnt, *cnt0;
	uint32_t *xstamp; /* expanded in this update: all its flows are in it */
	int64_t *expand, nexpand;
	uint32_t *rstamp, *fstamp, stamp;
	uint32_t *endstamp; /* by flow: its predicted end to set at the update's end */
	int64_t *dirty, ndirty; /* resources a flow left since the last update */
	int64_t *fresh, nfresh; /* flows added since the last update */
	uint32_t *dstamp, dmark;
	int64_t *qres, *qfl; /* the component */
	struct capped *capped;
	int64_t ncapped, capcapped;
	bool *frozen;
	double *ub;   /* by flow: the most it can get in this filling */
	double *ubsum; /* by resource: its component flows' ub summed */
	bool *idle;   /* by resource: cannot saturate in this filling */
	bool idle_any; /* some resource of this filling is idle */
	/* by resource: flows outside the update bottlenecked at it (all of them,
	 * between updates), and the rate they share */
	int64_t *nbott;
	double *bshare;
	double *maxin; /* by resource: the highest rate of the update's flows on it */
	int64_t recomputes, visits;
	double whole;              /* see cs__fn_set_whole */
	struct cs__load_rule *rule; /* by resource, NULL until one is set */
	bool *ruled;
	int64_t wholes, refills;
};

cs_flownet *cs__fn_new(int64_t nres, const double *capacity, int maxpath)
{
	if (nres > INT32_MAX)
		return NULL;
	cs_flownet *f = calloc(1, sizeof *f);
	if (!f)
		return NULL;
	f->nres = nres;
	/* a flow's slot holds its longest path: a fixed CS_NET_MAX_HOPS would
	 * take 4 KiB a flow, 4 GiB for direct send at N = 1024 */
	f->stride = maxpath > 0 ? maxpath : 1;
	f->resbuf = malloc((size_t)f->stride * sizeof *f->resbuf);
	f->capacity = malloc((size_t)nres * sizeof *f->capacity);
	f->on = calloc((size_t)nres, sizeof *f->on);
	f->share.pos = malloc((size_t)nres * sizeof *f->share.pos);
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
	f->nbott = calloc((size_t)nres, sizeof *f->nbott);
	f->bshare = calloc((size_t)nres, sizeof *f->bshare);
	f->maxin = calloc((size_t)nres, sizeof *f->maxin);
	if (!f->nbott || !f->resbuf || !f->bshare || !f->maxin || !f->capacity || !f->on || !f->share.pos || !f->share.v || !f->rem ||
	    !f->cnt || !f->cnt0 || !f->load || !f->compsum || !f->xstamp || !f->expand || !f->rstamp || !f->dstamp || !f->dirty || !f->qres || !f->ubsum || !f->idle) {
		cs__fn_free(f);
		return NULL;
	}
	f->whole = 0.5;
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
	free(f->resbuf);
	free(f->freelist);
	free(f->ends.v);
	free(f->ends.pos);
	free(f->share.v);
	free(f->share.pos);
	free(f->rem);
	free(f->load);
	free(f->compsum);
	free(f->xstamp);
	free(f->expand);
	free(f->cnt);
	free(f->cnt0);
	free(f->rstamp);
	free(f->fstamp);
	free(f->endstamp);
	free(f->dstamp);
	free(f->dirty);
	free(f->qres);
	free(f->qfl);
	free(f->capped);
	free(f->frozen);
	free(f->ub);
	free(f->fresh);
	free(f->ubsum);
	free(f->idle);
	free(f->nbott);
	free(f->bshare);
	free(f->maxin);
	free(f->rule);
	free(f->ruled);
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
	RE(f->fstamp, n);
	RE(f->endstamp, n);
	RE(f->qfl, n);
	RE(f->frozen, n);
	RE(f->ub, n);
	RE(f->fresh, n);
#undef RE
	for (int64_t i = f->capfl; i < c; i++) {
		f->ends.pos[i] = -1;
		f->fstamp[i] = 0;
		f->endstamp[i] = 0;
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

bool cs__fn_set_rule(cs_flownet *f, int64_t res, const struct cs__load_rule *rule)
{
	if (!f->rule)
		f->rule = malloc((size_t)f->nres * sizeof *f->rule);
	if (!f->ruled)
		f->ruled = calloc((size_t)f->nres, sizeof *f->ruled);
	if (!f->rule || !f->ruled)
		return false;
	f->rule[res] = *rule;
	f->ruled[res] = true;
	f->capacity[res] = cs__load_capacity(rule, f->on[res].n);
	return true;
}

/* A flow joined or left resource r: its capacity by its rule. */
static inline void reload(cs_flownet *f, int64_t r)
{
	if (f->ruled && f->ruled[r]) {
		f->capacity[r] = cs__load_capacity(&f->rule[r], f->on[r].n);
		mark_dirty(f, r);
	}
}

/* Room in every list of res for one more flow, so that a failure (out of
 * memory, a list past 32 bits) leaves the network as it was, not a flow
 * entered on some of its resources. */
static bool make_room(cs_flownet *f, const int64_t *res, int nres)
{
	for (int i = 0; i < nres; i++) {
		struct reslist *l = &f->on[res[i]];
		int64_t need = l->n + 1; /* a route that crosses a resource twice joins it twice */
		for (int j = 0; j < i; j++)
			need += res[j] == res[i];
		if (need > INT32_MAX)
			return false;
		if (need > l->cap) {
			int64_t c = l->cap ? 2 * l->cap : 4;
			while (c < need)
				c *= 2;
			int64_t *q = realloc(l->f, (size_t)c * sizeof *q);
			if (!q)
				return false;
			l->f = q;
			l->cap = c;
		}
	}
	return true;
}

/* Flow id onto the lists of its resources (fres), for the next update. */
static void attach(cs_flownet *f, int64_t id)
{
	const int32_t *fr = f->fres + id * f->stride;
	int32_t *fi = f->fidx + id * f->stride;
	for (int i = 0; i < f->fl[id].nres; i++) {
		struct reslist *l = &f->on[fr[i]];
		fi[i] = (int32_t)l->n;
		l->f[l->n++] = id;
		reload(f, fr[i]);
	}
	f->fresh[f->nfresh++] = id;
	f->nlive++;
}

int64_t cs__fn_add(cs_flownet *f, double now, const int64_t *res, int nres, double amount,
                   double cap, int64_t tag)
{
	if (nres > f->stride || (nres == 0 && !isfinite(cap)))
		return -1;
	if (!make_room(f, res, nres))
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
	*w = (struct flow){.rem = amount, .t0 = now, .rate = 0, .cap = cap, .tag = tag,
	                   .bott = FN_NONE, .nres = nres};
	int32_t *fr = f->fres + id * f->stride;
	for (int i = 0; i < nres; i++)
		fr[i] = (int32_t)res[i];
	if (nres > 0) {
		attach(f, id);
	} else {
		/* no shared resource: the cap alone sets the rate */
		w->rate = cap;
		w->bott = FN_CAPPED;
		heap_set(&f->ends, id, now + amount / cap);
	}
	return id;
}

static void detach(cs_flownet *f, int64_t id)
{
	struct flow *w = &f->fl[id];
	if (w->bott >= 0)
		f->nbott[w->bott]--;
	if (w->nres > 0)
		f->nlive--;
	int32_t *fr = f->fres + id * f->stride, *fi = f->fidx + id * f->stride;
	for (int i = 0; i < w->nres; i++) {
		struct reslist *l = &f->on[fr[i]];
		f->load[fr[i]] -= w->rate;
		if (l->n == 1 || f->load[fr[i]] < 0)
			f->load[fr[i]] = 0; /* the last flow leaves no rounding behind */
		int64_t at = fi[i], last = l->f[--l->n];
		if (last != id) {
			/* move the list's last flow into the hole and fix its index */
			l->f[at] = last;
			int32_t *lr = f->fres + last * f->stride, *li = f->fidx + last * f->stride;
			for (int j = 0; j < f->fl[last].nres; j++)
				if (lr[j] == fr[i] && li[j] == l->n) {
					li[j] = (int32_t)at;
					break;
				}
		}
		mark_dirty(f, fr[i]);
		reload(f, fr[i]);
	}
	heap_remove(&f->ends, id);
}

/* The flow leaves its resources with what it has moved counted, as if
 * ended, and keeps its slot, its route and what is left. */
void cs__fn_suspend(cs_flownet *f, double now, int64_t id)
{
	struct flow *w = &f->fl[id];
	if (w->paused || w->nres == 0)
		return;
	w->rem -= w->rate * (now - w->t0);
	if (w->rem < 0)
		w->rem = 0;
	w->t0 = now;
	detach(f, id);
	w->rate = 0;
	w->bott = FN_NONE;
	w->paused = true;
}

bool cs__fn_resume(cs_flownet *f, double now, int64_t id)
{
	struct flow *w = &f->fl[id];
	if (!w->paused)
		return true;
	const int32_t *fr = f->fres + id * f->stride;
	for (int i = 0; i < w->nres; i++)
		f->resbuf[i] = fr[i];
	if (!make_room(f, f->resbuf, w->nres))
		return false;
	w->paused = false;
	w->t0 = now;
	attach(f, id);
	return true;
}

bool cs__fn_pop(cs_flownet *f, double t, int64_t *tag, int64_t *id)
{
	if (f->ends.n == 0)
		return false;
	const int64_t top = f->ends.v[0].id;
	if (f->ends.v[0].key > t)
		return false;
	detach(f, top);
	*tag = f->fl[top].tag;
	*id = top;
	return true;
}

const int64_t *cs__fn_resources(const cs_flownet *f, int64_t id, int *n)
{
	*n = f->fl[id].nres;
	const int32_t *fr = f->fres + id * f->stride;
	for (int i = 0; i < *n; i++)
		f->resbuf[i] = fr[i];
	return f->resbuf;
}

void cs__fn_release(cs_flownet *f, int64_t id)
{
	f->freelist[f->nfree++] = id;
}

double cs__fn_next(const cs_flownet *f)
{
	return f->ends.n ? f->ends.v[0].key : INFINITY;
}

int64_t cs__fn_recomputes(const cs_flownet *f) { return f->recomputes; }

int64_t cs__fn_visits(const cs_flownet *f) { return f->visits; }

double cs__fn_rate(const cs_flownet *f, int64_t id) { return f->fl[id].rate; }

void cs__fn_set_whole(cs_flownet *f, double fraction) { f->whole = fraction; }

void cs__fn_counts(const cs_flownet *f, int64_t *wholes, int64_t *refills)
{
	*wholes = f->wholes;
	*refills = f->refills;
}

int64_t cs__fn_flows_on(const cs_flownet *f, int64_t res) { return f->on[res].n; }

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

/* A resource's fair share in a filling: the capacity left to its unfrozen
 * flows (none below zero) over their count.  The heap's keys are always
 * this expression, so that a share recomputed anywhere equals its key to
 * the bit. */
static inline double fair_share(const cs_flownet *f, int64_t r)
{
	return (f->rem[r] > 0 ? f->rem[r] : 0) / (double)f->cnt[r];
}

/* Freeze a flow at `rate` and take it out of its resources' shares; the
 * resource being saturated (`sat`, or -1) has left the heap already. */
static void freeze(cs_flownet *f, int64_t id, double rate, double now, int64_t sat)
{
	struct flow *w = &f->fl[id];
	f->frozen[id] = true;
	w->bott = sat >= 0 ? sat : FN_CAPPED;
	const double was = w->rate;
	if (rate != w->rate) {
		w->rem -= w->rate * (now - w->t0);
		if (w->rem < 0)
			w->rem = 0;
		w->t0 = now;
		w->rate = rate;
		f->endstamp[id] = f->stamp;
	} else if (f->ends.pos[id] < 0) {
		f->endstamp[id] = f->stamp;
	}
	const int32_t *fr = f->fres + id * f->stride;
	for (int i = 0; i < w->nres; i++) {
		int64_t r = fr[i];
		f->load[r] += rate - was;
		f->rem[r] -= rate;
		f->cnt[r]--;
		if (rate > f->maxin[r])
			f->maxin[r] = rate;
		if (r == sat || f->idle[r])
			continue;
		if (f->cnt[r] == 0) {
			heap_remove(&f->share, r);
		} else {
			/* a flow freezes at the smallest share, so the shares of
			 * the others it crosses can only rise: the heap keeps the
			 * old key, a bound below, and the top is refreshed when it
			 * comes up (fill_top); rounding may lower one, which goes
			 * in at once */
			const double k = fair_share(f, r);
			if (f->share.pos[r] < 0 || k < heap_key(&f->share, r))
				heap_set(&f->share, r, k);
		}
	}
}

/* The resource of the least share (and, of equal ones, the lowest id),
 * its stale key raised first: every key in the heap is at most its
 * resource's share, so once the top's key is its share, no resource has
 * a smaller one, and the order is the one an exact heap gives. */
static int64_t fill_top(cs_flownet *f)
{
	struct heap *h = &f->share;
	while (h->n) {
		const int64_t r = h->v[0].id;
		const double k = fair_share(f, r);
		if (!(k > h->v[0].key))
			return r;
		h->v[0].key = k;
		heap_down(h, 0);
	}
	return -1;
}

/* Add a resource to the update; `expand` resources bring in all their
 * flows. */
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

/* Rates recomputed over different sets of flows agree to rounding: two
 * shares within this are one share. */
static bool same_share(double a, double b)
{
	return fabs(a - b) <= 1e-9 * fmax(a, b);
}

/* Bring in the flows of the resources waiting to expand, and the resources
 * those flows cross, which do not expand: their other flows stay outside
 * at their rates until a check below finds one wronged. */
static void grow_component(cs_flownet *f, int64_t *nr, int64_t *nf)
{
	const uint32_t st = f->stamp;
	while (f->nexpand) {
		const int64_t x = f->expand[--f->nexpand];
		const struct reslist *l = &f->on[x];
		for (int64_t j = 0; j < l->n; j++) {
			int64_t id = l->f[j];
			if (f->fstamp[id] == st)
				continue;
			f->fstamp[id] = st;
			f->qfl[(*nf)++] = id;
			/* inside the update, a flow counts for no bottleneck */
			if (f->fl[id].bott >= 0)
				f->nbott[f->fl[id].bott]--;
			const int32_t *fr = f->fres + id * f->stride;
			for (int k = 0; k < f->fl[id].nres; k++)
				take_res(f, fr[k], false, nr);
		}
	}
}

/* Grow the update; once it holds most of the flows, take in the whole of
 * their connected component.  A filling with no flow outside has nothing
 * to check, so it ends in one pass; a component that keeps failing its
 * checks restarts its filling each time it grows (radix-k at N = 262144
 * on a 256-group dragonfly under Valiant's routes: 9 to 30 fillings of a
 * million flows for one event, 20 s and more each). */
static void grow(cs_flownet *f, int64_t *nr, int64_t *nf)
{
	grow_component(f, nr, nf);
	if ((double)*nf <= f->whole * (double)f->nlive)
		return;
	f->wholes++;
	const uint32_t st = f->stamp;
	for (int64_t done = 0; done < *nr;) {
		const int64_t end = *nr;
		for (int64_t i = done; i < end; i++)
			if (f->xstamp[f->qres[i]] != st) {
				f->xstamp[f->qres[i]] = st;
				f->expand[f->nexpand++] = f->qres[i];
			}
		done = end;
		grow_component(f, nr, nf);
	}
}

/* Resource r saturates at share s with flows outside the update on it: is
 * s a bottleneck share for the update's flows as it stands?  It is when no
 * outside flow on r runs faster than s (else that flow must slow down) and
 * the outside flows bottlenecked at r run at s (else they should have what
 * the update's flows get). */
static bool edge_holds(const cs_flownet *f, int64_t r, double s)
{
	if (f->nbott[r] > 0) {
		/* r bound them, so no flow on it ran faster than their share;
		 * the outside flows have kept their rates since */
		return same_share(f->bshare[r], s);
	}
	const struct reslist *l = &f->on[r];
	for (int64_t j = 0; j < l->n; j++) {
		const int64_t id = l->f[j];
		if (f->fstamp[id] != f->stamp && f->fl[id].rate > s && !same_share(f->fl[id].rate, s))
			return false;
	}
	return true;
}

/* Resource r saturates at share s, below the rate of outside flows on it
 * (edge_holds failed): take those flows in where the filling stands.  In a
 * filling from scratch with them they would rise with the unfrozen flows
 * and not freeze below s: every resource they cross outside the update has
 * room for their rate today, and no resource of the update that saturated
 * below s carries them (its check would have failed).  So they join the
 * unfrozen flows at level s, their resources join the update, and r's
 * share rises above s.  False, taking nothing in, when r's failure is an
 * outside flow bottlenecked at r below s, which must rise (the filling
 * then starts again with r's flows). */
static bool absorb(cs_flownet *f, int64_t r, double s, int64_t *nr, int64_t *nf)
{
	const uint32_t st = f->stamp;
	const struct reslist *l = &f->on[r];
	bool any = false;
	for (int64_t j = 0; j < l->n; j++) {
		const struct flow *g = &f->fl[l->f[j]];
		if (f->fstamp[l->f[j]] == st)
			continue;
		if (same_share(g->rate, s))
			continue;
		if (g->rate < s ? g->bott == r : isfinite(g->cap))
			return false; /* it must rise; or it is capped, out of the heap */
		any = any || g->rate > s;
	}
	if (!any)
		return false;
	/* The bounds that kept idle resources out of the heap assumed these
	 * flows' capacity taken: with it given back, any may saturate. */
	for (int64_t i = 0; f->idle_any && i < *nr; i++) {
		const int64_t q = f->qres[i];
		if (f->idle[q] && f->cnt[q] > 0)
			heap_set(&f->share, q, fair_share(f, q));
		f->idle[q] = false;
	}
	f->idle_any = false;
	for (int64_t j = 0; j < l->n; j++) {
		const int64_t id = l->f[j];
		struct flow *g = &f->fl[id];
		if (f->fstamp[id] == st || !(g->rate > s && !same_share(g->rate, s)))
			continue;
		f->fstamp[id] = st;
		f->qfl[(*nf)++] = id;
		f->frozen[id] = false;
		if (g->bott >= 0)
			f->nbott[g->bott]--;
		const int32_t *fr = f->fres + id * f->stride;
		for (int k = 0; k < g->nres; k++) {
			const int64_t q = fr[k];
			if (f->rstamp[q] != st) {
				f->rstamp[q] = st;
				f->qres[(*nr)++] = q;
				f->cnt[q] = f->cnt0[q] = 0;
				f->maxin[q] = 0;
				const double outside = f->load[q] - g->rate;
				f->rem[q] = f->capacity[q] - (outside > 0 ? outside : 0);
			} else {
				f->rem[q] += g->rate;
			}
			f->cnt[q]++;
			f->cnt0[q]++;
			f->idle[q] = false;
			heap_set(&f->share, q, fair_share(f, q));
		}
	}
	return true;
}

/* Resource r saturates at share s below the share `share` of outside
 * flows bottlenecked at it (they must rise), with nothing above s outside
 * on it: take them in where the filling stands, if that is consistent.
 * In a filling from scratch with them, r's share is s' = (capacity left
 * + their rates) / (unfrozen flows + them), between their rate and s: r
 * saturates there instead, and that is the same filling if their rate is
 * not below the level already reached (`level`; then r's share, an
 * average of its share without them and their rate, never fell below the
 * level on the way: it did not saturate earlier) and their other
 * resources, all outside the update, have room for them at s'.  Then they
 * join at s' and r pops next.  False, taking
 * nothing in, when that does not hold (the filling starts again). */
static bool absorb_up(cs_flownet *f, int64_t r, double s, double level, int64_t *nr, int64_t *nf)
{
	const uint32_t st = f->stamp;
	const struct reslist *l = &f->on[r];
	double sum = 0;
	int64_t m = 0;
	for (int64_t j = 0; j < l->n; j++) {
		const int64_t id = l->f[j];
		if (f->fstamp[id] == st)
			continue;
		if (f->fl[id].rate > s && !same_share(f->fl[id].rate, s))
			return false; /* one must come down first: absorb()'s case */
		if (f->fl[id].bott != r)
			continue;
		if (isfinite(f->fl[id].cap) || f->fl[id].rate < level)
			return false; /* a capped flow is in the sorted cap list or nowhere */
		sum += f->fl[id].rate;
		m++;
	}
	if (m == 0)
		return false;
	const double sp = ((f->rem[r] > 0 ? f->rem[r] : 0) + sum) / (double)(f->cnt[r] + m);
	/* their other resources: outside the update, with room for all of them
	 * at s' (compsum, unused while filling, sums what each would take) */
	for (int64_t j = 0; j < l->n; j++) {
		const int64_t id = l->f[j];
		if (f->fstamp[id] == st || f->fl[id].bott != r)
			continue;
		const int32_t *fr = f->fres + id * f->stride;
		for (int k = 0; k < f->fl[id].nres; k++)
			if (fr[k] != r) {
				if (f->rstamp[fr[k]] == st)
					return false;
				f->compsum[fr[k]] = 0;
			}
	}
	bool room = true;
	for (int64_t j = 0; j < l->n && room; j++) {
		const int64_t id = l->f[j];
		if (f->fstamp[id] == st || f->fl[id].bott != r)
			continue;
		const int32_t *fr = f->fres + id * f->stride;
		for (int k = 0; k < f->fl[id].nres && room; k++) {
			const int64_t q = fr[k];
			if (q == r)
				continue;
			f->compsum[q] += sp - f->fl[id].rate;
			room = f->compsum[q] <= (f->capacity[q] - f->load[q]) * (1 - 1e-9);
		}
	}
	if (!room)
		return false;
	for (int64_t j = 0; j < l->n; j++) {
		const int64_t id = l->f[j];
		struct flow *g = &f->fl[id];
		if (f->fstamp[id] == st || g->bott != r)
			continue;
		f->fstamp[id] = st;
		f->qfl[(*nf)++] = id;
		f->frozen[id] = false;
		f->nbott[r]--;
		const int32_t *fr = f->fres + id * f->stride;
		for (int k = 0; k < g->nres; k++) {
			const int64_t q = fr[k];
			if (q != r && f->rstamp[q] != st) {
				f->rstamp[q] = st;
				f->qres[(*nr)++] = q;
				f->cnt[q] = f->cnt0[q] = 0;
				f->maxin[q] = 0;
				f->rem[q] = f->capacity[q] - f->load[q];
				f->idle[q] = false;
			}
			f->rem[q] += g->rate;
			f->cnt[q]++;
			f->cnt0[q]++;
			if (q != r)
				heap_set(&f->share, q, fair_share(f, q));
		}
	}
	heap_set(&f->share, r, fair_share(f, r));
	return true;
}

bool cs__fn_update(cs_flownet *f, double now)
{
	if (f->ndirty == 0 && f->nfresh == 0)
		return true;
	f->recomputes++;
	if (++f->stamp == 0) {
		memset(f->rstamp, 0, (size_t)f->nres * sizeof *f->rstamp);
		memset(f->xstamp, 0, (size_t)f->nres * sizeof *f->xstamp);
		memset(f->fstamp, 0, (size_t)f->capfl * sizeof *f->fstamp);
		memset(f->endstamp, 0, (size_t)f->capfl * sizeof *f->endstamp);
		f->stamp = 1;
	}
	int64_t nr = 0, nf = 0;
	f->nexpand = 0;
	/* A flow that left gives its resources' capacity back: the flows
	 * bottlenecked at them may speed up, and no other (a flow bottlenecked
	 * elsewhere keeps its bottleneck).  A new flow comes in alone; where it
	 * takes a share from others, the edge check below brings them in. */
	for (int64_t i = 0; i < f->ndirty; i++)
		if (f->nbott[f->dirty[i]] > 0 || (f->ruled && f->ruled[f->dirty[i]]))
			take_res(f, f->dirty[i], true, &nr);
	f->ndirty = 0;
	f->dmark++;
	for (int64_t i = 0; i < f->nfresh; i++) {
		const int64_t id = f->fresh[i];
		/* a flow added and suspended before this update is on no resource */
		if (f->fstamp[id] == f->stamp || f->fl[id].paused)
			continue;
		f->fstamp[id] = f->stamp;
		f->qfl[nf++] = id;
		const int32_t *fr = f->fres + id * f->stride;
		for (int k = 0; k < f->fl[id].nres; k++)
			take_res(f, fr[k], false, &nr);
	}
	f->nfresh = 0;
	grow(f, &nr, &nf);
	struct heap *h = &f->share;
	/* Each time a check fails, the wronged resources expand (their flows
	 * come in), not the saturated resources around them: where every
	 * global link of a dragonfly is saturated (Valiant's or UGAL's routes),
	 * taking those in as well, to a depth that doubled at each failure,
	 * brought in most of the machine's flows for changes that moved a few
	 * (radix-k at N = 32768 on frontier with UGAL: 106 s with it, 47 s
	 * without). */
restart:
	f->refills++;
	f->visits += nf;
	/* capacity left to the update's flows on each of its resources */
	for (int64_t i = 0; i < nr; i++) {
		f->cnt[f->qres[i]] = 0;
		f->compsum[f->qres[i]] = 0;
		f->maxin[f->qres[i]] = 0;
	}
	f->ncapped = 0;
	for (int64_t i = 0; i < nf; i++) {
		int64_t id = f->qfl[i];
		f->frozen[id] = false;
		const int32_t *fr = f->fres + id * f->stride;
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
		const int32_t *fr = f->fres + id * f->stride;
		double u = f->fl[id].cap;
		for (int k = 0; k < f->fl[id].nres; k++)
			u = f->rem[fr[k]] < u ? f->rem[fr[k]] : u;
		f->ub[id] = u > 0 ? u : 0;
		for (int k = 0; k < f->fl[id].nres; k++)
			f->ubsum[fr[k]] += f->ub[id];
	}
	f->idle_any = false;
	for (int64_t i = 0; i < nr; i++) {
		int64_t r = f->qres[i];
		f->idle[r] = f->cnt[r] > 0 && f->ubsum[r] < f->rem[r] * (1 - 1e-9);
		f->idle_any = f->idle_any || f->idle[r];
		if (f->cnt[r] > 0 && !f->idle[r]) {
			h->v[h->n] = (struct hent){fair_share(f, r), r};
			h->pos[r] = h->n++;
		}
	}
	for (int64_t i = (h->n + HEAP_ARITY - 2) / HEAP_ARITY; i-- > 0;)
		heap_down(h, i);
	int64_t ci = 0;
	double level = 0; /* the share the last flows froze at */
	for (;;) {
		while (ci < f->ncapped && f->frozen[f->capped[ci].id])
			ci++;
		const int64_t top = fill_top(f);
		double s = top >= 0 ? h->v[0].key : INFINITY;
		if (ci < f->ncapped && f->capped[ci].cap <= s) {
			level = f->capped[ci].cap;
			freeze(f, f->capped[ci].id, f->capped[ci].cap, now, -1);
			continue;
		}
		if (h->n == 0)
			break;
		int64_t r = h->v[0].id;
		/* a share rounded to nothing would stall its flows for ever */
		double rate = s > 0 ? s : f->capacity[r] * 1e-15;
		if (f->cnt0[r] < f->on[r].n && !edge_holds(f, r, rate)) {
			if (absorb(f, r, rate, &nr, &nf) || absorb_up(f, r, rate, level, &nr, &nf))
				continue;
			/* an outside flow on it should rise: take its flows in and
			 * fill again, and with them those of every other resource of
			 * the update that binds outside flows below the level reached,
			 * which would fail the same way (one filling for them all,
			 * not one each) */
			for (int64_t i = 0; i < h->n; i++)
				h->pos[h->v[i].id] = -1;
			h->n = 0;
			for (int64_t i = 0; i < nr; i++) {
				const int64_t q = f->qres[i];
				if (q != r && f->xstamp[q] != f->stamp && f->nbott[q] > 0 && f->bshare[q] < level) {
					f->xstamp[q] = f->stamp;
					f->expand[f->nexpand++] = q;
				}
			}
			f->xstamp[r] = f->stamp;
			f->expand[f->nexpand++] = r;
			grow(f, &nr, &nf);
			goto restart;
		}
		heap_remove(h, r);
		level = rate;
		const struct reslist *l = &f->on[r];
		for (int64_t j = 0; j < l->n; j++)
			if (f->fstamp[l->f[j]] == f->stamp && !f->frozen[l->f[j]])
				freeze(f, l->f[j], rate, now, r);
	}
	/* The outside flows bottlenecked at a resource of the update: that
	 * resource must still be saturated and give them the most of any flow
	 * on it, or they should run faster.  Every wronged resource expands;
	 * then one more filling. */
	bool again = false;
	for (int64_t i = 0; i < nr; i++) {
		int64_t r = f->qres[i];
		if (f->nbott[r] == 0 || f->xstamp[r] == f->stamp)
			continue;
		if (!saturated(f, r) ||
		    (f->maxin[r] > f->bshare[r] && !same_share(f->maxin[r], f->bshare[r]))) {
			f->xstamp[r] = f->stamp;
			f->expand[f->nexpand++] = r;
			again = true;
		}
	}
	if (again) {
		for (int64_t i = 0; i < h->n; i++)
			h->pos[h->v[i].id] = -1;
		h->n = 0;
		grow(f, &nr, &nf);
		goto restart;
	}
	/* the predicted ends, once per flow whose rate changed (not at each
	 * filling: the heap's order by end and id does not depend on when) */
	for (int64_t i = 0; i < nf; i++) {
		const int64_t id = f->qfl[i];
		const struct flow *w = &f->fl[id];
		if (f->endstamp[id] == f->stamp)
			heap_set(&f->ends, id, w->t0 + w->rem / w->rate);
		if (w->bott >= 0) {
			f->nbott[w->bott]++;
			f->bshare[w->bott] = w->rate;
		}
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

static int64_t eng_flows_on(void *self, int64_t res) { return cs__fn_flows_on(self, res); }

static void eng_suspend(void *self, double now, int64_t id) { cs__fn_suspend(self, now, id); }

static bool eng_resume(void *self, double now, int64_t id) { return cs__fn_resume(self, now, id); }

struct cs__engine cs__fn_engine(cs_flownet *f)
{
	return (struct cs__engine){f,           eng_add,      eng_advance, eng_pop,   eng_resources,
	                           eng_release, eng_flows_on, eng_suspend, eng_resume};
}
