/* cs_time_schedule(): every rank's part of a schedule run on a modeled
 * machine, as libcompsched-mpi runs it (mpi/compositor.c):
 *
 *  - a rank enters stage i when it has finished stage i-1 (free running),
 *    or when every rank has (lockstep); it posts its receives, then its
 *    sends, one packed message per partner, in the platform's send order;
 *  - a message of at most eager_limit bytes joins its node's NIC queue at
 *    once and its data may land before the receiver has posted (it then
 *    waits in the unexpected queue, and the copy out of it is not
 *    charged); a larger one sends a request (one latency), which the
 *    receiver answers when it has posted the receive (another latency),
 *    and only then joins the queue (the rendezvous protocol);
 *  - a NIC works its queue in order: the message at the head takes one of
 *    the tx_inflight send slots, then waits for one of the receiving NIC's
 *    rx_inflight slots (first come, first served); holding both, it pays
 *    its latency (latency + hops x link_latency) and then moves its bytes
 *    as a flow through the sender's NIC, the route's links and the
 *    receiver's NIC, at the max-min fair rate (flow.c); messages between
 *    ranks of one node skip the NIC and cross the node's loopback;
 *  - a blend record runs when its last remote source has landed, one at a
 *    time per rank, in the order they became ready (begin order among
 *    records ready together); blending costs len x sources x bytes per
 *    pixel / blend_rate on a core; when a node has more ranks than cores,
 *    its blends share the cores max-min fairly (each at most one core);
 *  - a rank leaves the stage when its sends have completed, its receives
 *    have landed and its blends are done.
 *
 * Sender and receiver CPU costs per message (send_overhead, recv_overhead)
 * are serial work on the rank's core, queued with its blends. */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#ifdef CS_HAVE_SIMGRID
#include <unistd.h>
#endif

#include "net.h"

enum { E_ENTER, E_POSTED, E_RTS, E_CTS, E_LAT, E_CPU };
enum { J_POST, J_RECV, J_BLEND };

struct event {
	double t;
	int64_t seq;
	int kind;
	int64_t a;
};

struct msg {
	int32_t src, dst, stage;
	bool rendezvous, arrived, intra;
	bool adaptive;   /* routing = ugal between groups: its route picked at the NIC */
	int32_t via;     /* the intermediate group it was routed through, -1: the topology's route */
	double bytes, latency; /* latency: of its route (the minimal one for an adaptive message's
	                        * rendezvous requests) */
	int64_t qnext;   /* NIC queue (tx or rx wait) link, -1 */
	int64_t rtsnext; /* receiver's pending requests, -1 */
};

struct job {
	int kind;
	int64_t id;
	int64_t next;
};

struct rankstate {
	int32_t stage;    /* current stage, 1-based; stages+1 when finished */
	bool entered;
	int64_t sends, recvs, blends; /* outstanding in the current stage */
	bool cpu_busy;
	int64_t jhead, jtail; /* CPU job queue */
	int64_t rts;          /* pending rendezvous requests for later stages */
};

struct cs_timing {
	int32_t nranks, nstages;
	double makespan;
	struct cs_stage_time *stages;
	struct cs_rank_time *ranks; /* nstages x nranks */
	int64_t flows, recomputes;
	/* for resource names */
	cs_platform *platform;
	struct cs__net_layout lay;
};

struct sim {
	const cs_schedule *s;
	const cs_platform *p;
	struct cs_time_options o;
	double bpp;
	int32_t n, ns; /* ranks; stages timed (with the gather) */
	int32_t *node; /* by rank: its node */
	int32_t *nic;  /* by rank: its NIC, an endpoint of the topology */
	int64_t nnodes, nendpoints, nres, link0;
	struct cs__net_layout lay;
	bool *shared_cpu; /* by node */
	int32_t *routed;  /* by link: adaptive messages routed over it whose flows have not started */
	cs_flownet *fn;
	struct cs__engine eng; /* what times the flows: fn's, or SimGrid's */
	double *capacity;      /* nres */
	/* messages, by stage then source then send order */
	struct msg *m;
	int64_t nm;
	int64_t *out_off;  /* (ns * n + 1): a rank's sends of a stage, in send order */
	int64_t *out_idx;
	int64_t *in_off;   /* (ns * n + 1): a rank's receives, by source */
	int64_t *in_idx;
	/* blend records: global id = rec_off[stage-1] + k, per rank by begin */
	const struct cs_blend **rec;
	int64_t *rec_rank_off; /* (ns * n + 1) */
	int32_t *missing;
	int64_t *wait_off, *wait_rec; /* records waiting on each message */
	/* NICs */
	int32_t *tx_busy, *rx_busy;
	int64_t *txq_head, *txq_tail, *rxq_head, *rxq_tail;
	/* ranks */
	struct rankstate *rs;
	struct cs__vec jobvec; /* the job pool, struct job, with a free list */
	int64_t jfree;
	int32_t *done_count; /* by stage: ranks that left it */
	/* events */
	struct cs__vec events; /* a binary heap of struct event */
	struct cs__vec ended;  /* struct ended: the flows ending now */
	int64_t seq;
	double now;
	double *res_bytes; /* ns x nres */
	cs_timing *t;
	bool oom;
};

/* ---- events ---------------------------------------------------------- */

static bool ev_less(const struct event *a, const struct event *b)
{
	return a->t < b->t || (a->t == b->t && a->seq < b->seq);
}

static void ev_push(struct sim *S, double t, int kind, int64_t a)
{
	if (!cs__vec_push(&S->events)) {
		S->oom = true;
		return;
	}
	struct event *ev = S->events.data;
	int64_t i = (int64_t)S->events.len - 1;
	ev[i] = (struct event){t, S->seq++, kind, a};
	while (i > 0) {
		int64_t p = (i - 1) / 2;
		if (!ev_less(&ev[i], &ev[p]))
			break;
		struct event x = ev[i];
		ev[i] = ev[p];
		ev[p] = x;
		i = p;
	}
}

static const struct event *ev_top(const struct sim *S)
{
	return S->events.len ? (const struct event *)S->events.data : NULL;
}

static struct event ev_pop(struct sim *S)
{
	struct event *ev = S->events.data;
	const int64_t n = (int64_t)--S->events.len;
	struct event top = ev[0];
	ev[0] = ev[n];
	for (int64_t i = 0;;) {
		int64_t l = 2 * i + 1, r = l + 1, m = i;
		if (l < n && ev_less(&ev[l], &ev[m]))
			m = l;
		if (r < n && ev_less(&ev[r], &ev[m]))
			m = r;
		if (m == i)
			break;
		struct event x = ev[i];
		ev[i] = ev[m];
		ev[m] = x;
		i = m;
	}
	return top;
}

/* ---- per-rank records -------------------------------------------------- */

static struct cs_rank_time *rt(struct sim *S, int32_t stage, int32_t r)
{
	return &S->t->ranks[(size_t)(stage - 1) * (size_t)S->n + (size_t)r];
}


/* ---- the CPU ----------------------------------------------------------- */

static double job_work(const struct sim *S, const struct job *j)
{
	switch (j->kind) {
	case J_POST:
		return S->p->send_overhead;
	case J_RECV:
		return S->p->recv_overhead;
	default: {
		const struct cs_blend *b = S->rec[j->id];
		return (double)(b->end - b->begin) * (double)b->nsources * S->bpp / S->p->blend_rate;
	}
	}
}

static struct job *job_at(const struct sim *S, int64_t j)
{
	return (struct job *)S->jobvec.data + j;
}

static void job_push(struct sim *S, int32_t r, int kind, int64_t id)
{
	int64_t j;
	if (S->jfree >= 0) {
		j = S->jfree;
		S->jfree = job_at(S, j)->next;
	} else {
		if (!cs__vec_push(&S->jobvec)) {
			S->oom = true;
			return;
		}
		j = (int64_t)S->jobvec.len - 1;
	}
	*job_at(S, j) = (struct job){kind, id, -1};
	struct rankstate *q = &S->rs[r];
	if (q->jtail >= 0)
		job_at(S, q->jtail)->next = j;
	else
		q->jhead = j;
	q->jtail = j;
}

static void cpu_next(struct sim *S, int32_t r);
static void job_done(struct sim *S, int32_t r, int kind, int64_t id);

/* Start the rank's next job if its core is free. */
static void cpu_next(struct sim *S, int32_t r)
{
	struct rankstate *q = &S->rs[r];
	while (!q->cpu_busy && q->jhead >= 0 && !S->oom) {
		int64_t j = q->jhead;
		const struct job jb = *job_at(S, j);
		double w = job_work(S, &jb);
		if (jb.kind == J_BLEND) {
			struct cs_rank_time *x = rt(S, q->stage, r);
			if (x->blend_busy == 0 && x->blend_start == x->start)
				x->blend_start = S->now;
			x->blend_busy += w;
		}
		if (w <= 0) {
			q->jhead = jb.next;
			if (q->jhead < 0)
				q->jtail = -1;
			job_at(S, j)->next = S->jfree;
			S->jfree = j;
			job_done(S, r, jb.kind, jb.id);
			continue;
		}
		q->cpu_busy = true;
		if (S->shared_cpu[S->node[r]]) {
			int64_t cpu = cs__res_cpu(&S->lay, S->node[r]);
			if (S->eng.add(S->eng.self, S->now, &cpu, 1, w, 1.0, -1 - (int64_t)r) < 0)
				S->oom = true;
			S->t->flows++;
		} else {
			ev_push(S, S->now + w, E_CPU, r);
		}
	}
}

static void cpu_finished(struct sim *S, int32_t r)
{
	struct rankstate *q = &S->rs[r];
	int64_t j = q->jhead;
	const struct job jb = *job_at(S, j);
	q->jhead = jb.next;
	if (q->jhead < 0)
		q->jtail = -1;
	job_at(S, j)->next = S->jfree;
	S->jfree = j;
	q->cpu_busy = false;
	job_done(S, r, jb.kind, jb.id);
	cpu_next(S, r);
}

/* ---- stages ------------------------------------------------------------ */

static void enter(struct sim *S, int32_t r);

static void check_done(struct sim *S, int32_t r)
{
	struct rankstate *q = &S->rs[r];
	if (!q->entered || q->stage > S->ns || q->sends || q->recvs || q->blends || q->cpu_busy ||
	    q->jhead >= 0)
		return;
	struct cs_rank_time *x = rt(S, q->stage, r);
	x->end = S->now;
	if (x->send_end < x->start)
		x->send_end = x->start;
	if (x->recv_end < x->start)
		x->recv_end = x->start;
	if (x->blend_end < x->blend_start)
		x->blend_end = x->blend_start;
	const int32_t st = q->stage;
	q->entered = false;
	q->stage++;
	S->done_count[st - 1]++;
	if (q->stage > S->ns)
		return;
	if (!S->o.lockstep) {
		enter(S, r);
	} else if (S->done_count[st - 1] == S->n) {
		for (int32_t k = 0; k < S->n; k++)
			ev_push(S, S->now, E_ENTER, k);
	}
}

static void usable(struct sim *S, int64_t mi)
{
	const struct msg *m = &S->m[mi];
	struct rankstate *q = &S->rs[m->dst];
	struct cs_rank_time *x = rt(S, m->stage, m->dst);
	if (S->now > x->recv_end)
		x->recv_end = S->now;
	q->recvs--;
	for (int64_t k = S->wait_off[mi]; k < S->wait_off[mi + 1]; k++) {
		int64_t g = S->wait_rec[k];
		if (--S->missing[g] == 0)
			job_push(S, m->dst, J_BLEND, g);
	}
	cpu_next(S, m->dst);
}

static void job_done(struct sim *S, int32_t r, int kind, int64_t id)
{
	switch (kind) {
	case J_POST:
		ev_push(S, S->now, E_POSTED, id);
		break;
	case J_RECV:
		usable(S, id);
		break;
	default: {
		struct cs_rank_time *x = rt(S, S->rs[r].stage, r);
		x->blend_end = S->now;
		S->rs[r].blends--;
		break;
	}
	}
	check_done(S, r);
}

static void landed(struct sim *S, int64_t mi)
{
	if (S->p->recv_overhead > 0) {
		job_push(S, S->m[mi].dst, J_RECV, mi);
		cpu_next(S, S->m[mi].dst);
	} else {
		usable(S, mi);
	}
}

static void tx_pump(struct sim *S, int64_t node);

/* An adaptive message's global links into (+1) or out of (-1) the count
 * of those routed but not started. */
static void routed_count(struct sim *S, const struct msg *m, int32_t d)
{
	int64_t links[CS_NET_MAX_HOPS], glob[CS_NET_MAX_HOPS];
	const int64_t a = S->nic[m->src], b = S->nic[m->dst];
	const int n = m->via < 0 ? cs__net_route(S->p, S->nendpoints, a, b, links)
	                         : cs__net_route_via(S->p, a, b, m->via, links);
	const int ng = cs__net_global_links(S->p, links, n, glob);
	for (int k = 0; k < ng; k++)
		S->routed[glob[k]] += d;
}

/* UGAL (Kim, Dally, Scott, Abts, ISCA 2008, section 4.3) as a fluid model
 * sees it, when a message between two groups gets its NIC slots: the
 * minimal route or one of two Valiant routes through other groups, by the
 * least (flows on the route's busiest global link + 1) / its capacity x
 * the global hops, minimal on a tie.  UGAL-L weighs a port's queue by the
 * hops; here the queue is the flows sharing the link, since max-min gives
 * a newcomer capacity / (flows + 1), and the messages routed over it that
 * are still paying their latency (those decided at one instant would all
 * see the same empty links otherwise).  The two candidate groups are a
 * hash of the pair and the message, as a router draws them at random. */
static void route_adaptive(struct sim *S, int64_t mi)
{
	struct msg *m = &S->m[mi];
	const int64_t a = S->nic[m->src], b = S->nic[m->dst], G = S->p->df_groups;
	const int64_t ga = cs__net_group(S->p, a), gb = cs__net_group(S->p, b);
	int64_t links[CS_NET_MAX_HOPS], glob[CS_NET_MAX_HOPS];
	double best = INFINITY;
	int best_hops = 0;
	for (int c = 0; c < 3; c++) {
		int64_t via = -1;
		if (c > 0) {
			/* the c-th candidate: a group other than ga and gb */
			uint64_t h = ((uint64_t)mi * 2 + (uint64_t)c) * 0x9e3779b97f4a7c15ULL;
			h ^= h >> 29;
			h *= 0xbf58476d1ce4e5b9ULL;
			h ^= h >> 32;
			via = (int64_t)(h % (uint64_t)(G - 2));
			const int64_t lo = ga < gb ? ga : gb, hi = ga < gb ? gb : ga;
			via += via >= lo;
			via += via >= hi;
		}
		const int n = via < 0 ? cs__net_route(S->p, S->nendpoints, a, b, links)
		                      : cs__net_route_via(S->p, a, b, via, links);
		const int ng = cs__net_global_links(S->p, links, n, glob);
		double q = 0;
		for (int k = 0; k < ng; k++) {
			const double x = (double)(S->eng.flows_on(S->eng.self, S->link0 + glob[k]) +
			                          S->routed[glob[k]] + 1) /
			                 cs__net_link_capacity(S->p, S->nendpoints, glob[k]);
			q = x > q ? x : q;
		}
		if (q * ng < best) {
			best = q * ng;
			m->via = (int32_t)via;
			best_hops = n;
		}
	}
	m->latency = S->p->latency + best_hops * S->p->link_latency;
	routed_count(S, m, 1);
}

static void start_latency(struct sim *S, int64_t mi)
{
	if (S->m[mi].adaptive)
		route_adaptive(S, mi);
	ev_push(S, S->now + S->m[mi].latency, E_LAT, mi);
}

/* The head of the node's queue takes send slots while there are any. */
static void tx_pump(struct sim *S, int64_t node)
{
	const int32_t K = S->p->tx_inflight, KR = S->p->rx_inflight;
	while (S->txq_head[node] >= 0 && (K == 0 || S->tx_busy[node] < K)) {
		int64_t mi = S->txq_head[node];
		struct msg *m = &S->m[mi];
		S->txq_head[node] = m->qnext;
		if (S->txq_head[node] < 0)
			S->txq_tail[node] = -1;
		m->qnext = -1;
		S->tx_busy[node]++;
		int64_t d = S->nic[m->dst];
		if (KR == 0 || S->rx_busy[d] < KR) {
			S->rx_busy[d]++;
			start_latency(S, mi);
		} else if (S->rxq_tail[d] >= 0) {
			S->m[S->rxq_tail[d]].qnext = mi;
			S->rxq_tail[d] = mi;
		} else {
			S->rxq_head[d] = S->rxq_tail[d] = mi;
		}
	}
}

static void to_nic(struct sim *S, int64_t mi)
{
	struct msg *m = &S->m[mi];
	if (m->intra) {
		start_latency(S, mi);
		return;
	}
	int64_t node = S->nic[m->src];
	m->qnext = -1;
	if (S->txq_tail[node] >= 0)
		S->m[S->txq_tail[node]].qnext = mi;
	else
		S->txq_head[node] = mi;
	S->txq_tail[node] = mi;
	tx_pump(S, node);
}

static void posted(struct sim *S, int64_t mi)
{
	struct msg *m = &S->m[mi];
	if (m->rendezvous)
		ev_push(S, S->now + m->latency, E_RTS, mi);
	else
		to_nic(S, mi);
}

static void rts_arrived(struct sim *S, int64_t mi)
{
	struct msg *m = &S->m[mi];
	struct rankstate *q = &S->rs[m->dst];
	if (q->stage > m->stage || (q->stage == m->stage && q->entered)) {
		ev_push(S, S->now + m->latency, E_CTS, mi);
		return;
	}
	m->rtsnext = q->rts;
	q->rts = mi;
}

static void flow_done(struct sim *S, int64_t mi, int64_t fid)
{
	struct msg *m = &S->m[mi];
	int nr;
	const int64_t *res = S->eng.resources(S->eng.self, fid, &nr);
	double *acc = S->res_bytes + (size_t)(m->stage - 1) * (size_t)S->nres;
	for (int i = 0; i < nr; i++)
		acc[res[i]] += m->bytes;
	S->eng.release(S->eng.self, fid);
	if (!m->intra) {
		int64_t a = S->nic[m->src], d = S->nic[m->dst];
		S->tx_busy[a]--;
		S->rx_busy[d]--;
		if (S->rxq_head[d] >= 0) {
			int64_t w = S->rxq_head[d];
			S->rxq_head[d] = S->m[w].qnext;
			if (S->rxq_head[d] < 0)
				S->rxq_tail[d] = -1;
			S->m[w].qnext = -1;
			S->rx_busy[d]++;
			start_latency(S, w);
		}
		tx_pump(S, a);
	}
	struct cs_rank_time *xs = rt(S, m->stage, m->src);
	if (S->now > xs->send_end)
		xs->send_end = S->now;
	S->rs[m->src].sends--;
	check_done(S, m->src);
	struct rankstate *q = &S->rs[m->dst];
	if (q->stage == m->stage && q->entered)
		landed(S, mi);
	else
		m->arrived = true;
	check_done(S, m->dst);
}

/* The resources of a message from NIC a to NIC b of two nodes: nic-out,
 * the topology's route, nic-in.  The SimGrid platform's routes are these
 * lists too. */
static int nic_resources(const struct sim *S, int64_t a, int64_t b, int64_t *res)
{
	int nr = 0;
	res[nr++] = cs__res_nic_out(&S->lay, a);
	int64_t links[CS_NET_MAX_HOPS];
	int h = cs__net_route(S->p, S->nendpoints, a, b, links);
	for (int i = 0; i < h; i++)
		res[nr++] = S->link0 + links[i];
	res[nr++] = cs__res_nic_in(&S->lay, b);
	return nr;
}

/* A message's resources: the loopback of its node, or its NICs' route
 * (the one it was given, for an adaptive message). */
static int message_resources(const struct sim *S, const struct msg *m, int64_t *res)
{
	if (m->intra) {
		res[0] = cs__res_loop(&S->lay, S->node[m->src]);
		return 1;
	}
	if (m->via < 0)
		return nic_resources(S, S->nic[m->src], S->nic[m->dst], res);
	int nr = 0;
	res[nr++] = cs__res_nic_out(&S->lay, S->nic[m->src]);
	int64_t links[CS_NET_MAX_HOPS];
	const int h = cs__net_route_via(S->p, S->nic[m->src], S->nic[m->dst], m->via, links);
	for (int i = 0; i < h; i++)
		res[nr++] = S->link0 + links[i];
	res[nr++] = cs__res_nic_in(&S->lay, S->nic[m->dst]);
	return nr;
}

static void start_flow(struct sim *S, int64_t mi)
{
	const struct msg *m = &S->m[mi];
	if (m->adaptive)
		routed_count(S, m, -1);
	int64_t res[CS_NET_MAX_HOPS + 2];
	const int nr = message_resources(S, m, res);
	if (S->eng.add(S->eng.self, S->now, res, nr, m->bytes, INFINITY, mi) < 0)
		S->oom = true;
	S->t->flows++;
}

static void enter(struct sim *S, int32_t r)
{
	struct rankstate *q = &S->rs[r];
	const int32_t st = q->stage;
	q->entered = true;
	struct cs_rank_time *x = rt(S, st, r);
	*x = (struct cs_rank_time){S->now, S->now, S->now, S->now, S->now, 0, S->now};
	const size_t k = (size_t)(st - 1) * (size_t)S->n + (size_t)r;
	q->sends = S->out_off[k + 1] - S->out_off[k];
	q->recvs = S->in_off[k + 1] - S->in_off[k];
	q->blends = S->rec_rank_off[k + 1] - S->rec_rank_off[k];
	/* receives first: answer the requests that came early, take the data
	 * that landed early */
	for (int64_t *pp = &q->rts; *pp >= 0;) {
		int64_t mi = *pp;
		if (S->m[mi].stage == st) {
			*pp = S->m[mi].rtsnext;
			ev_push(S, S->now + S->m[mi].latency, E_CTS, mi);
		} else {
			pp = &S->m[mi].rtsnext;
		}
	}
	/* records with no remote source are ready now (in begin order) */
	for (int64_t g = S->rec_rank_off[k]; g < S->rec_rank_off[k + 1]; g++)
		if (S->missing[g] == 0)
			job_push(S, r, J_BLEND, g);
	for (int64_t i = S->in_off[k]; i < S->in_off[k + 1]; i++)
		if (S->m[S->in_idx[i]].arrived)
			landed(S, S->in_idx[i]);
	/* then the sends, in the send order */
	for (int64_t i = S->out_off[k]; i < S->out_off[k + 1]; i++) {
		if (S->p->send_overhead > 0)
			job_push(S, r, J_POST, S->out_idx[i]);
		else
			posted(S, S->out_idx[i]);
	}
	cpu_next(S, r);
	check_done(S, r);
}

/* ---- building the rank programs ---------------------------------------- */

struct pair {
	int32_t src, dst;
	int64_t pixels;
};

static enum cs_status build(struct sim *S, struct cs_err *err)
{
	const int32_t n = S->n, ns = S->ns, stages = cs_schedule_stages(S->s);
	const size_t slots = (size_t)ns * (size_t)n + 1;
	/* packed messages of every stage */
	struct pair *pr = NULL;
	size_t cap = 0;
	int64_t total = 0;
	for (int32_t st = 1; st <= stages; st++) {
		size_t nm;
		cs_schedule_messages(S->s, st, &nm);
		total += (int64_t)nm;
	}
	size_t nf;
	const struct cs_piece *fin = cs_schedule_final(S->s, &nf);
	if (S->o.gather)
		total += (int64_t)nf;
	S->m = malloc((size_t)(total ? total : 1) * sizeof *S->m);
	S->out_off = calloc(slots, sizeof *S->out_off);
	S->in_off = calloc(slots, sizeof *S->in_off);
	S->rec_rank_off = calloc(slots, sizeof *S->rec_rank_off);
	if (!S->m || !S->out_off || !S->in_off || !S->rec_rank_off)
		return cs__fail(err, CS_ENOMEM, "out of memory timing %lld messages", (long long)total);
	S->nm = 0;
	for (int32_t st = 1; st <= ns; st++) {
		/* the stage's ranges by (src, dst): the senders' programs in rank
		 * order; the gather (the stage after the last) sends each final
		 * piece to rank 0, bucketed by rank the same way */
		size_t nm = nf;
		const struct cs_message *mm = NULL;
		if (st <= stages)
			mm = cs_schedule_messages(S->s, st, &nm);
		if (nm > cap) {
			struct pair *q = realloc(pr, nm * sizeof *q);
			if (!q) {
				free(pr);
				return cs__fail(err, CS_ENOMEM, "out of memory timing stage %d", (int)st);
			}
			pr = q;
			cap = nm;
		}
		size_t np = 0;
		if (st <= stages) {
			const struct cs_rank_stage r0 = cs_schedule_rank(S->s, st, 0);
			for (size_t i = 0; i < nm; i++) {
				const struct cs_message *x = &mm[r0.sends[i]];
				pr[np++] = (struct pair){x->src, x->dst, x->end - x->begin};
			}
		} else {
			/* the schedule's final pieces by rank; rank 0 keeps its own */
			for (int32_t r = 1; r < n; r++) {
				size_t nr;
				const size_t *at = cs__schedule_final_of(S->s, r, &nr);
				for (size_t i = 0; i < nr; i++)
					pr[np++] = (struct pair){r, 0, fin[at[i]].end - fin[at[i]].begin};
			}
		}
		for (size_t i = 0; i < np;) {
			size_t j = i;
			int64_t px = 0;
			for (; j < np && pr[j].src == pr[i].src && pr[j].dst == pr[i].dst; j++)
				px += pr[j].pixels;
			struct msg *m = &S->m[S->nm++];
			const bool intra = S->node[pr[i].src] == S->node[pr[i].dst];
			*m = (struct msg){.src = pr[i].src, .dst = pr[i].dst, .stage = st, .intra = intra,
			                  .via = -1, .bytes = (double)px * S->bpp, .qnext = -1,
			                  .rtsnext = -1};
			m->rendezvous = m->bytes > S->p->eager_limit;
			if (intra) {
				m->latency = S->p->loopback_latency;
			} else {
				int64_t links[CS_NET_MAX_HOPS];
				int h = cs__net_route(S->p, S->nendpoints, S->nic[m->src], S->nic[m->dst], links);
				m->latency = S->p->latency + h * S->p->link_latency;
				m->adaptive = S->p->routing == CS_ROUTE_UGAL && S->p->df_groups > 2 &&
				              cs__net_group(S->p, S->nic[m->src]) !=
				                  cs__net_group(S->p, S->nic[m->dst]);
			}
			S->out_off[(size_t)(st - 1) * (size_t)n + (size_t)m->src + 1]++;
			S->in_off[(size_t)(st - 1) * (size_t)n + (size_t)m->dst + 1]++;
			i = j;
		}
	}
	free(pr);
	for (size_t k = 1; k < slots; k++) {
		S->out_off[k] += S->out_off[k - 1];
		S->in_off[k] += S->in_off[k - 1];
	}
	S->out_idx = malloc((size_t)(S->nm ? S->nm : 1) * sizeof *S->out_idx);
	S->in_idx = malloc((size_t)(S->nm ? S->nm : 1) * sizeof *S->in_idx);
	int64_t *fill = malloc(slots * sizeof *fill);
	if (!S->out_idx || !S->in_idx || !fill) {
		free(fill);
		return cs__fail(err, CS_ENOMEM, "out of memory timing");
	}
	/* messages are by (stage, src, dst): sends fall into place, receives
	 * by source too */
	memcpy(fill, S->out_off, slots * sizeof *fill);
	for (int64_t i = 0; i < S->nm; i++)
		S->out_idx[fill[(size_t)(S->m[i].stage - 1) * (size_t)n + (size_t)S->m[i].src]++] = i;
	memcpy(fill, S->in_off, slots * sizeof *fill);
	for (int64_t i = 0; i < S->nm; i++)
		S->in_idx[fill[(size_t)(S->m[i].stage - 1) * (size_t)n + (size_t)S->m[i].dst]++] = i;
	free(fill);
	/* the staggered order: destinations rank+1, rank+2, ... mod N, i.e.
	 * the plain list rotated to start after the rank */
	enum cs_send_order order = S->o.order != CS_ORDER_PLATFORM ? S->o.order : S->p->order;
	if (order == CS_ORDER_STAGGERED) {
		int64_t *tmp = NULL;
		size_t tcap = 0;
		for (size_t k = 0; k + 1 < slots; k++) {
			int64_t a = S->out_off[k], b = S->out_off[k + 1];
			if (b - a < 2)
				continue;
			int32_t r = (int32_t)(k % (size_t)n);
			int64_t split = a;
			while (split < b && S->m[S->out_idx[split]].dst < r)
				split++;
			if ((size_t)(b - a) > tcap) {
				int64_t *q = realloc(tmp, (size_t)(b - a) * sizeof *q);
				if (!q) {
					free(tmp);
					return cs__fail(err, CS_ENOMEM, "out of memory timing");
				}
				tmp = q;
				tcap = (size_t)(b - a);
			}
			size_t w = 0;
			for (int64_t i = split; i < b; i++)
				tmp[w++] = S->out_idx[i];
			for (int64_t i = a; i < split; i++)
				tmp[w++] = S->out_idx[i];
			memcpy(S->out_idx + a, tmp, w * sizeof *tmp);
		}
		free(tmp);
	}
	/* blend records by rank and begin */
	int64_t nrec = 0;
	for (int32_t st = 1; st <= stages; st++) {
		size_t nb;
		cs_schedule_blends(S->s, st, &nb);
		nrec += (int64_t)nb;
	}
	S->rec = malloc((size_t)(nrec ? nrec : 1) * sizeof *S->rec);
	S->missing = calloc((size_t)(nrec ? nrec : 1), sizeof *S->missing);
	S->wait_off = calloc((size_t)S->nm + 1, sizeof *S->wait_off);
	if (!S->rec || !S->missing || !S->wait_off)
		return cs__fail(err, CS_ENOMEM, "out of memory timing");
	int64_t g = 0;
	for (int32_t st = 1; st <= stages; st++) {
		/* by rank and begin: the blend programs */
		size_t nb;
		const struct cs_blend *b = cs_schedule_blends(S->s, st, &nb);
		const struct cs_rank_stage r0 = cs_schedule_rank(S->s, st, 0);
		for (size_t i = 0; i < nb; i++) {
			S->rec[g + (int64_t)i] = &b[r0.blends[i]];
			S->rec_rank_off[(size_t)(st - 1) * (size_t)n + (size_t)b[r0.blends[i]].rank + 1]++;
		}
		g += (int64_t)nb;
	}
	for (size_t k = 1; k < slots; k++)
		S->rec_rank_off[k] += S->rec_rank_off[k - 1];
	/* each record waits for the messages of its remote sources: two passes,
	 * count then fill */
	for (int pass = 0; pass < 2; pass++) {
		int64_t *pos = NULL;
		if (pass == 1) {
			for (int64_t i = 0; i < S->nm; i++)
				S->wait_off[i + 1] += S->wait_off[i];
			S->wait_rec = malloc((size_t)(S->wait_off[S->nm] ? S->wait_off[S->nm] : 1) *
			                     sizeof *S->wait_rec);
			pos = malloc((size_t)(S->nm ? S->nm : 1) * sizeof *pos);
			if (!S->wait_rec || !pos) {
				free(pos);
				return cs__fail(err, CS_ENOMEM, "out of memory timing");
			}
			memcpy(pos, S->wait_off, (size_t)S->nm * sizeof *pos);
		}
		for (int32_t st = 1; st <= stages; st++)
			for (int32_t r = 0; r < n; r++) {
				const size_t k = (size_t)(st - 1) * (size_t)n + (size_t)r;
				for (int64_t gi = S->rec_rank_off[k]; gi < S->rec_rank_off[k + 1]; gi++) {
					const struct cs_blend *b = S->rec[gi];
					for (uint32_t j = 0; j < b->nsources; j++) {
						int32_t q = b->sources[j];
						if (q == r)
							continue;
						/* the receive from q: receives are by source */
						int64_t lo = S->in_off[k], hi = S->in_off[k + 1];
						while (lo < hi) {
							int64_t mid = lo + (hi - lo) / 2;
							if (S->m[S->in_idx[mid]].src < q)
								lo = mid + 1;
							else
								hi = mid;
						}
						if (lo == S->in_off[k + 1] || S->m[S->in_idx[lo]].src != q)
							continue; /* held, not received: nothing to wait for */
						int64_t mi = S->in_idx[lo];
						if (pass == 0) {
							S->wait_off[mi + 1]++;
							S->missing[gi]++;
						} else {
							S->wait_rec[pos[mi]++] = gi;
						}
					}
				}
			}
		free(pos);
	}
	return CS_OK;
}

/* ---- the run ----------------------------------------------------------- */

struct ended {
	int64_t tag, fid;
};

static int by_tag(const void *a, const void *b)
{
	const struct ended *x = a, *y = b;
	/* messages (tag >= 0) first, then blends (tag -1 - rank) by rank */
	const int64_t kx = x->tag >= 0 ? x->tag : INT64_MAX + x->tag + 1;
	const int64_t ky = y->tag >= 0 ? y->tag : INT64_MAX + y->tag + 1;
	return (kx > ky) - (kx < ky);
}

/* Every event at one instant is handled before the engine moves on: with
 * the flow engine, one max-min update per distinct time. */
static void run_loop(struct sim *S, const struct cs__engine *e)
{
	S->eng = *e;
	while (!S->oom) {
		const double te = ev_top(S) ? ev_top(S)->t : INFINITY;
		double tn;
		if (!S->eng.advance(S->eng.self, S->now, te, &tn)) {
			S->oom = true;
			break;
		}
		if (!isfinite(tn))
			break;
		S->now = tn > S->now ? tn : S->now;
		/* a flow due within rounding of now ends now */
		const double due = S->now + S->now * 1e-12;
		/* flows that end together are handled in one order (by tag:
		 * messages by stage, source, destination, then blends by rank),
		 * whichever order the engine reports them in: the NIC queues and
		 * the cores take them in that order */
		S->ended.len = 0;
		int64_t tag, fid;
		while (S->eng.pop(S->eng.self, due, &tag, &fid)) {
			struct ended *x = cs__vec_push(&S->ended);
			if (!x) {
				S->oom = true;
				return;
			}
			*x = (struct ended){tag, fid};
		}
		struct ended *xs = S->ended.data;
		if (S->ended.len > 1)
			qsort(xs, S->ended.len, sizeof *xs, by_tag);
		for (size_t i = 0; i < S->ended.len; i++) {
			if (xs[i].tag >= 0) {
				flow_done(S, xs[i].tag, xs[i].fid);
			} else {
				S->eng.release(S->eng.self, xs[i].fid);
				cpu_finished(S, (int32_t)(-1 - xs[i].tag));
			}
		}
		while (ev_top(S) && ev_top(S)->t <= S->now && !S->oom) {
			struct event ev = ev_pop(S);
			switch (ev.kind) {
			case E_ENTER:
				enter(S, (int32_t)ev.a);
				break;
			case E_POSTED:
				posted(S, ev.a);
				break;
			case E_RTS:
				rts_arrived(S, ev.a);
				break;
			case E_CTS:
				to_nic(S, ev.a);
				break;
			case E_LAT:
				start_flow(S, ev.a);
				break;
			case E_CPU:
				cpu_finished(S, (int32_t)ev.a);
				break;
			}
		}
	}
}

#ifdef CS_HAVE_SIMGRID
static int sg_route(void *ctx, int64_t a, int64_t b, int64_t *res)
{
	const struct sim *S = ctx;
	if (a >= S->nendpoints) {
		res[0] = cs__res_loop(&S->lay, a - S->nendpoints);
		return 1;
	}
	return nic_resources(S, a, b, res);
}

static void sg_body(void *ctx, const struct cs__engine *e) { run_loop(ctx, e); }

static int by_node_pair(const void *x, const void *y)
{
	const int64_t *a = x, *b = y;
	if (a[0] != b[0])
		return a[0] < b[0] ? -1 : 1;
	return (a[1] > b[1]) - (a[1] < b[1]);
}

/* What the child sends back after the run. */
struct sg_result {
	enum cs_status status;
	char msg[CS_ERR_MSG_SIZE];
	int64_t flows;
	bool oom;
};

/* The result through the pipe: written by the child (out), read by the
 * parent, in one order. */
static bool sg_result_io(struct sim *S, struct sg_result *r, int fd, bool out)
{
	const size_t nrt = (size_t)S->ns * (size_t)S->n, nrb = (size_t)S->ns * (size_t)S->nres;
	return cs__pipe_all(fd, r, sizeof *r, out) &&
	       cs__pipe_all(fd, S->t->ranks, nrt * sizeof *S->t->ranks, out) &&
	       cs__pipe_all(fd, S->res_bytes, nrb * sizeof *S->res_bytes, out) &&
	       cs__pipe_all(fd, S->rs, (size_t)S->n * sizeof *S->rs, out);
}

static enum cs_status sg_child(struct sim *S, const struct cs__sg_machine *mc, int fd)
{
	struct sg_result r = {0};
	struct cs_err e = {0};
	cs__sg_run_fn run = NULL;
	*(void **)&run = cs__sg_symbol("cs_simgrid_run", &e);
	r.status = run ? run(mc, sg_body, S, &e) : e.status;
	memcpy(r.msg, e.msg, sizeof r.msg);
	r.flows = S->t->flows;
	r.oom = S->oom;
	return sg_result_io(S, &r, fd, true) ? CS_OK : CS_EIO;
}

/* SimGrid runs once per process (its engine cannot be initialised twice),
 * so each timing runs in a child process, which sends back its status, the
 * per-rank records, the resource loads and where each rank stopped. */
static enum cs_status run_simgrid(struct sim *S, struct cs_err *err)
{
	const int64_t H = S->nendpoints + S->nnodes; /* the hosts, as cs__sg_machine has them */
	int64_t *pr = malloc((size_t)(S->nm ? S->nm : 1) * 2 * sizeof *pr);
	int64_t *off = calloc((size_t)H + 1, sizeof *off);
	if (!pr || !off) {
		free(pr);
		free(off);
		return cs__fail(err, CS_ENOMEM, "out of memory writing the SimGrid platform");
	}
	/* the host pairs that exchange messages, each once, by source: NIC to
	 * NIC between nodes, a node to itself inside one */
	for (int64_t i = 0; i < S->nm; i++) {
		const struct msg *m = &S->m[i];
		pr[2 * i] = m->intra ? S->nendpoints + S->node[m->src] : S->nic[m->src];
		pr[2 * i + 1] = m->intra ? S->nendpoints + S->node[m->dst] : S->nic[m->dst];
	}
	if (S->nm > 1)
		qsort(pr, (size_t)S->nm, 2 * sizeof *pr, by_node_pair);
	int64_t np = 0;
	for (int64_t i = 0; i < S->nm; i++)
		if (np == 0 || pr[2 * i] != pr[2 * (np - 1)] || pr[2 * i + 1] != pr[2 * (np - 1) + 1]) {
			pr[2 * np] = pr[2 * i];
			pr[2 * np + 1] = pr[2 * i + 1];
			np++;
		}
	for (int64_t i = 0; i < np; i++) {
		off[pr[2 * i] + 1]++;
		pr[i] = pr[2 * i + 1]; /* in place: i <= 2i + 1 */
	}
	for (int64_t a = 0; a < H; a++)
		off[a + 1] += off[a];
	struct cs__sg_machine mc = {
		.endpoints = S->nendpoints, .nodes = S->nnodes, .nres = S->nres, .capacity = S->capacity,
		.cores_per_node = S->p->cores_per_node, .pair_off = off, .pair_dst = pr,
		.route = sg_route, .ctx = S,
	};
	int fd;
	const int pid = cs__sg_spawn(&fd, err);
	if (pid == 0) {
		enum cs_status st = sg_child(S, &mc, fd);
		close(fd);
		_exit(st == CS_OK ? 0 : 1);
	}
	free(pr);
	free(off);
	if (pid < 0)
		return err->status;
	struct sg_result r;
	const bool ok = sg_result_io(S, &r, fd, false);
	close(fd);
	enum cs_status st = cs__sg_reap(pid, ok, err);
	if (st != CS_OK)
		return st;
	if (r.status != CS_OK) {
		r.msg[sizeof r.msg - 1] = 0;
		return cs__fail(err, r.status, "%s", r.msg);
	}
	S->t->flows = r.flows;
	S->oom = r.oom;
	return CS_OK;
}
#endif

static void summarise(struct sim *S)
{
	cs_timing *t = S->t;
	const int64_t E = S->nendpoints;
	for (int32_t st = 1; st <= S->ns; st++) {
		struct cs_stage_time *x = &t->stages[st - 1];
		x->stage = st;
		x->start = INFINITY;
		x->end = 0;
		for (int32_t r = 0; r < S->n; r++) {
			const struct cs_rank_time *y = rt(S, st, r);
			double xe = (y->send_end > y->recv_end ? y->send_end : y->recv_end) - y->start;
			x->start = y->start < x->start ? y->start : x->start;
			x->end = y->end > x->end ? y->end : x->end;
			x->exchange = xe > x->exchange ? xe : x->exchange;
			x->blend = y->blend_busy > x->blend ? y->blend_busy : x->blend;
			x->slowest = y->end - y->start > x->slowest ? y->end - y->start : x->slowest;
		}
		if (S->n == 0)
			x->start = 0;
		const double *acc = S->res_bytes + (size_t)(st - 1) * (size_t)S->nres;
		const double span = x->end - x->start;
		x->link = x->nic = (struct cs_resource_load){-1, 0, 0};
		for (int64_t r = 0; r < 2 * E; r++)
			if (acc[r] > x->nic.bytes)
				x->nic = (struct cs_resource_load){r, acc[r], 0};
		for (int64_t r = S->link0; r < S->nres; r++)
			if (acc[r] > x->link.bytes)
				x->link = (struct cs_resource_load){r, acc[r], 0};
		const double cap_nic = x->nic.id >= 0 ? (x->nic.id < E ? S->p->injection_bandwidth
		                                                       : S->p->ejection_bandwidth)
		                                      : 0;
		if (x->nic.id >= 0 && span > 0)
			x->nic.utilisation = x->nic.bytes / (cap_nic * span);
		if (x->link.id >= 0 && span > 0)
			x->link.utilisation =
				x->link.bytes /
				(cs__net_link_capacity(S->p, E, x->link.id - S->link0) * span);
		if (x->end > t->makespan)
			t->makespan = x->end;
	}
}

static void sim_free(struct sim *S)
{
	free(S->node);
	free(S->nic);
	free(S->shared_cpu);
	free(S->routed);
	free(S->capacity);
	cs__fn_free(S->fn);
	free(S->m);
	free(S->out_off);
	free(S->out_idx);
	free(S->in_off);
	free(S->in_idx);
	free(S->rec);
	free(S->rec_rank_off);
	free(S->missing);
	free(S->wait_off);
	free(S->wait_rec);
	free(S->tx_busy);
	free(S->rx_busy);
	free(S->txq_head);
	free(S->txq_tail);
	free(S->rxq_head);
	free(S->rxq_tail);
	free(S->rs);
	cs__vec_free(&S->jobvec);
	free(S->done_count);
	cs__vec_free(&S->events);
	cs__vec_free(&S->ended);
	free(S->res_bytes);
}

static cs_platform *platform_copy(const cs_platform *p)
{
	cs_platform *q = malloc(sizeof *q);
	if (!q)
		return NULL;
	*q = *p;
	q->map = NULL; /* names need only the topology */
	q->bind = NULL;
	return q;
}

bool cs_engine_available(enum cs_engine e)
{
#ifdef CS_HAVE_SIMGRID
	return e == CS_ENGINE_FLOW || e == CS_ENGINE_SIMGRID;
#else
	return e == CS_ENGINE_FLOW;
#endif
}

enum cs_status cs_time_schedule(const cs_schedule *s, const cs_platform *p,
                                const struct cs_time_options *o, cs_timing **out,
                                struct cs_err *err)
{
	*out = NULL;
	/* a torus of blocks: the job's own block of it */
	const cs_platform job = cs__net_job_platform(p, cs_schedule_ranks(s));
	p = &job;
	struct sim S = {.s = s, .p = p, .jfree = -1};
	if (cs_schedule_slice_rank(s) >= 0)
		return cs__fail(err, CS_EINVAL,
		                "the schedule is rank %d's slice; timing needs the whole schedule",
		                (int)cs_schedule_slice_rank(s));
	cs__vec_init(&S.events, sizeof(struct event));
	cs__vec_init(&S.jobvec, sizeof(struct job));
	cs__vec_init(&S.ended, sizeof(struct ended));
	S.o = o ? *o : (struct cs_time_options){0};
	S.bpp = S.o.bytes_per_pixel > 0 ? S.o.bytes_per_pixel : 16.0;
	if (!isfinite(S.bpp))
		return cs__fail(err, CS_EINVAL, "bytes per pixel: %g is not a size", S.bpp);
	if (S.o.engine != CS_ENGINE_FLOW && S.o.engine != CS_ENGINE_SIMGRID)
		return cs__fail(err, CS_EINVAL, "engine %d: expected flow or simgrid", (int)S.o.engine);
	if (S.o.engine == CS_ENGINE_SIMGRID && p->routing == CS_ROUTE_UGAL)
		return cs__fail(err, CS_EINVAL,
		                "--engine simgrid: routing = ugal picks each message's route by the load "
		                "when it starts, and SimGrid's routes are fixed per pair of hosts (time "
		                "with routing = minimal or valiant, or with the flow engine)");
	if (!cs_engine_available(S.o.engine))
		return cs__fail(err, CS_EDEPENDENCY,
		                "--engine simgrid: this build has no SimGrid (configure with "
		                "-Dsimgrid=enabled and libsimgrid-dev installed)");
	S.n = cs_schedule_ranks(s);
	S.ns = cs_schedule_stages(s) + (S.o.gather ? 1 : 0);
	S.node = malloc((size_t)S.n * sizeof *S.node);
	S.nic = malloc((size_t)S.n * sizeof *S.nic);
	if (!S.node || !S.nic) {
		sim_free(&S);
		return cs__fail(err, CS_ENOMEM, "out of memory");
	}
	enum cs_status st = cs__net_map(p, S.n, S.node, S.nic, &S.nnodes, &S.nendpoints, err);
	if (st != CS_OK) {
		sim_free(&S);
		return st;
	}
	S.link0 = 2 * S.nendpoints + 2 * S.nnodes;
	S.lay = (struct cs__net_layout){S.nendpoints, S.nnodes, S.link0};
	S.nres = S.link0 + cs__net_links(p, S.nendpoints);
	double *capacity = S.capacity = malloc((size_t)S.nres * sizeof *capacity);
	int64_t *per_node = calloc((size_t)S.nnodes, sizeof *per_node);
	S.shared_cpu = calloc((size_t)S.nnodes, sizeof *S.shared_cpu);
	S.routed = calloc((size_t)(S.nres - S.link0 + 1), sizeof *S.routed);
	cs_timing *t = calloc(1, sizeof *t);
	S.t = t;
	if (!capacity || !per_node || !S.shared_cpu || !S.routed || !t) {
		free(per_node);
		free(t);
		sim_free(&S);
		return cs__fail(err, CS_ENOMEM, "out of memory");
	}
	for (int64_t e = 0; e < S.nendpoints; e++) {
		capacity[cs__res_nic_out(&S.lay, e)] = p->injection_bandwidth;
		capacity[cs__res_nic_in(&S.lay, e)] = p->ejection_bandwidth;
	}
	for (int64_t i = 0; i < S.nnodes; i++)
		capacity[cs__res_cpu(&S.lay, i)] = p->cores_per_node;
	for (int64_t l = 0; l < S.nres - S.link0; l++)
		capacity[S.link0 + l] = cs__net_link_capacity(p, S.nendpoints, l);
	for (int32_t r = 0; r < S.n; r++)
		per_node[S.node[r]]++;
	for (int64_t i = 0; i < S.nnodes; i++) {
		S.shared_cpu[i] = per_node[i] > p->cores_per_node;
		capacity[cs__res_loop(&S.lay, i)] = cs__net_loopback(p, per_node[i]);
	}
	free(per_node);
	S.fn = cs__fn_new(S.nres, capacity, cs__net_max_path(p));
	t->nranks = S.n;
	t->nstages = S.ns;
	t->stages = calloc((size_t)(S.ns ? S.ns : 1), sizeof *t->stages);
	t->ranks = calloc((size_t)(S.ns ? S.ns : 1) * (size_t)S.n, sizeof *t->ranks);
	t->platform = platform_copy(p);
	S.res_bytes = calloc((size_t)(S.ns ? S.ns : 1) * (size_t)S.nres, sizeof *S.res_bytes);
	S.tx_busy = calloc((size_t)S.nendpoints, sizeof *S.tx_busy);
	S.rx_busy = calloc((size_t)S.nendpoints, sizeof *S.rx_busy);
	S.txq_head = malloc((size_t)S.nendpoints * sizeof *S.txq_head);
	S.txq_tail = malloc((size_t)S.nendpoints * sizeof *S.txq_tail);
	S.rxq_head = malloc((size_t)S.nendpoints * sizeof *S.rxq_head);
	S.rxq_tail = malloc((size_t)S.nendpoints * sizeof *S.rxq_tail);
	S.rs = calloc((size_t)S.n, sizeof *S.rs);
	S.done_count = calloc((size_t)(S.ns ? S.ns : 1), sizeof *S.done_count);
	if (!S.fn || !t->stages || !t->ranks || !t->platform || !S.res_bytes || !S.tx_busy ||
	    !S.rx_busy || !S.txq_head || !S.txq_tail || !S.rxq_head || !S.rxq_tail || !S.rs ||
	    !S.done_count) {
		sim_free(&S);
		cs_timing_free(t);
		return cs__fail(err, CS_ENOMEM, "out of memory timing %d ranks", (int)S.n);
	}
	t->lay = S.lay;
	for (int64_t i = 0; i < S.nendpoints; i++)
		S.txq_head[i] = S.txq_tail[i] = S.rxq_head[i] = S.rxq_tail[i] = -1;
	st = build(&S, err);
	if (st != CS_OK) {
		sim_free(&S);
		cs_timing_free(t);
		return st;
	}
	for (int32_t r = 0; r < S.n; r++)
		S.rs[r] = (struct rankstate){.stage = 1, .jhead = -1, .jtail = -1, .rts = -1};
	if (S.ns > 0)
		for (int32_t r = 0; r < S.n; r++)
			ev_push(&S, 0, E_ENTER, r);
	S.eng = cs__fn_engine(S.fn);
#ifdef CS_HAVE_SIMGRID
	if (S.o.engine == CS_ENGINE_SIMGRID)
		st = run_simgrid(&S, err);
	else
#endif
		run_loop(&S, &S.eng);
	if (st != CS_OK) {
		sim_free(&S);
		cs_timing_free(t);
		return st;
	}
	if (S.oom) {
		sim_free(&S);
		cs_timing_free(t);
		return cs__fail(err, CS_ENOMEM, "out of memory timing the schedule");
	}
	for (int32_t r = 0; r < S.n; r++)
		if (S.rs[r].stage <= S.ns) {
			int32_t stuck = S.rs[r].stage;
			sim_free(&S);
			cs_timing_free(t);
			return cs__fail(err, CS_EINVALID,
			                "rank %d never finished stage %d: the schedule's blends wait for data "
			                "that is not sent (validate it first)", (int)r, (int)stuck);
		}
	t->recomputes = S.o.engine == CS_ENGINE_SIMGRID ? 0 : cs__fn_recomputes(S.fn);
	summarise(&S);
	sim_free(&S);
	*out = t;
	return CS_OK;
}

void cs_timing_free(cs_timing *t)
{
	if (!t)
		return;
	free(t->stages);
	free(t->ranks);
	free(t->platform);
	free(t);
}

double cs_timing_makespan(const cs_timing *t) { return t->makespan; }
int32_t cs_timing_stages(const cs_timing *t) { return t->nstages; }
int64_t cs_timing_flows(const cs_timing *t) { return t->flows; }
int64_t cs_timing_recomputes(const cs_timing *t) { return t->recomputes; }

const struct cs_stage_time *cs_timing_stage(const cs_timing *t, int32_t stage)
{
	return stage >= 1 && stage <= t->nstages ? &t->stages[stage - 1] : NULL;
}

const struct cs_rank_time *cs_timing_ranks(const cs_timing *t, int32_t stage)
{
	return stage >= 1 && stage <= t->nstages
	           ? t->ranks + (size_t)(stage - 1) * (size_t)t->nranks
	           : NULL;
}

void cs_timing_resource_name(const cs_timing *t, int64_t id, char *buf, size_t cap)
{
	const int64_t E = t->lay.endpoints, M = t->lay.nodes;
	if (id < 0)
		snprintf(buf, cap, "-");
	else if (id < 2 * E)
		snprintf(buf, cap, "%s %lld", id < E ? "nic-out" : "nic-in", (long long)(id % E));
	else if (id < t->lay.link0)
		snprintf(buf, cap, "%s %lld", id - 2 * E < M ? "loopback" : "cpu",
		         (long long)((id - 2 * E) % M));
	else
		cs__net_link_name(t->platform, E, id - t->lay.link0, buf, cap);
}
