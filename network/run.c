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
 *    ranks of one node skip the NIC and cross the node's loopback (with
 *    loopback_per_rank also the sender's and the receiver's copies: the
 *    copies into and out of shared memory are the two ranks' own work,
 *    BENCHMARKS.md, "The here platform on sparse images"; with
 *    loopback_alltoall_by_ranks their capacity follows the messages in
 *    flight on them, net.h's cs__net_loopback_load);
 *  - a blend record runs when its last remote source has landed, one at a
 *    time per rank, in the order they became ready (begin order among
 *    records ready together); blending costs len x sources x bytes per
 *    pixel / blend_rate on a core (with blend_cost = joins, 2 (k - 1) / k
 *    times that for k > 2 sources: net.h's cs__blend_seconds); when a
 *    node has more ranks than cores,
 *    its blends share the cores max-min fairly (each at most one core);
 *  - a rank leaves the stage when its sends have completed, its receives
 *    have landed and its blends are done;
 *  - on a rank's core, its posts (and packs) come first, then its blends:
 *    compsched-mpi blends nothing, not even data that landed before the
 *    stage, until its sends are out.
 *
 * With loopback_progress = calls, a rendezvous message inside a node moves
 * only while its sender is inside MPI: its flow is suspended while the
 * sender's core blends or packs, and resumed when the core is idle (the
 * rank waits in MPI) or posts.  Open MPI's shared-memory transport without
 * a single-copy mechanism pipelines such a message in fragments its sender
 * copies in during its MPI calls: on this machine, 100 us of computing by
 * the sender turns a 60 to 108 us exchange into 161 to 260 us
 * (BENCHMARKS.md, bench-mpi-progress).  With loopback_progress = both the
 * receiver's side too: the copy out of the segment is the receiver's, in
 * its own calls, so the flow also stops while its receiver blends or
 * packs (a rank that blends a record of one message while another is in
 * flight to it); bench-mpi-compute measures the two sides alike, a 1 MiB
 * message of 46 us taking 268 to 269 us when either end computes 200 us.
 *
 * Sender and receiver CPU costs per message (send_overhead, recv_overhead)
 * are serial work on the rank's core, queued with its blends; so is the
 * copy that packs a message compsched-mpi does not send in place (its
 * bytes / copy_rate before it is posted; kernel.h's cs__wire_packed).
 *
 * A message of at most unshared_bytes bytes (a platform's choice, 0 by
 * default) is no flow: after its latency it lands its bytes at the least
 * equal share of its route (each resource's capacity over its flows and
 * it: max-min gives no flow less) and takes nothing from the flows it
 * crosses.  On sparse images most messages are a header alone (8 bytes),
 * and each one's start and end refilled the max-min rates of every flow
 * coupled to it through a shared link: at N = 16384 on frontier (radix-k,
 * the bricks) 152 million flow visits for 0.3 ns flows, 77 s, against 0.5
 * million and 1.4 s with unshared_bytes = 64 (BENCHMARKS.md, "Messages
 * too small to share").  What it leaves out is what those bytes would have
 * taken from the others (at most unshared_bytes over a capacity, per
 * message) and the changes of its own share while it moves. */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "run.h"

/* ---- events ---------------------------------------------------------- */

static bool ev_less(const struct event *a, const struct event *b)
{
	return a->t < b->t || (a->t == b->t && a->seq < b->seq);
}

/* A four-ary heap: half the levels of a binary one and a node's children
 * in two cache lines, where the binary heap's sift-down was a sixth of the
 * engine's time at N = 131072 (radix-k on a 256-group dragonfly).  The
 * pops' order is the same for any arity: (t, seq) is a total order. */
#define EV_ARITY 4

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
		int64_t p = (i - 1) / EV_ARITY;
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
		const int64_t c = EV_ARITY * i + 1, end = c + EV_ARITY < n ? c + EV_ARITY : n;
		int64_t m = i;
		for (int64_t j = c; j < end; j++)
			if (ev_less(&ev[j], &ev[m]))
				m = j;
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
		/* posting, and packing first where it is not sent in place */
		return S->p->send_overhead + (S->m[j->id].pack > 0 ? S->m[j->id].pack / S->p->copy_rate : 0);
	case J_RECV:
		return S->p->recv_overhead;
	default: {
		const struct cs_blend *b = S->rec[j->id];
		const double px = S->rec_px ? (double)S->rec_px[j->id]
		                            : (double)(b->end - b->begin) * (double)b->nsources;
		/* dense, each source is one run; a traffic read from a file
		 * without the count (-1) charges none */
		const int64_t runs = S->rec_runs ? S->rec_runs[j->id] : (int64_t)b->nsources;
		return cs__blend_seconds(S->p, px, b->nsources, S->bpp, runs > 0 ? (double)runs : 0);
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

/* Whether rank r's copies stop a paced message: it is outside MPI, and it
 * is the message's sender or, with loopback_progress = both, its
 * receiver. */
static bool holds(const struct sim *S, int32_t r, bool sender)
{
	return S->rs[r].outside && (sender || S->p->progress_receiver);
}

/* The paced flows a rank sends (sender) or receives in its current stage
 * (k: its slot of the stage) stop (v) or go on, those whose other end lets them. */
static void pace(struct sim *S, size_t k, bool sender, bool v)
{
	const int64_t *off = sender ? S->out_off : S->in_off, *idx = sender ? S->out_idx : S->in_idx;
	for (int64_t i = off[k]; i < off[k + 1]; i++) {
		const struct msg *m = &S->m[idx[i]];
		const int64_t id = S->fid[idx[i]];
		if (id < 0 || holds(S, sender ? m->dst : m->src, !sender))
			continue;
		if (v)
			S->eng.suspend(S->eng.self, S->now, id);
		else if (!S->eng.resume(S->eng.self, S->now, id))
			S->oom = true;
	}
}

/* The rank's core starts (true) or ends work outside MPI: blending, or
 * packing a message before its post; with loopback_progress = calls its
 * paced flows in flight (all of its current stage) stop or go on, and
 * with both also those it receives (a paced message runs while neither
 * end holds it).  Both ends of a running paced flow are in its stage: a
 * rendezvous flow starts once its receive is posted, and neither leaves
 * the stage before it lands. */
static void set_outside(struct sim *S, int32_t r, bool v)
{
	struct rankstate *q = &S->rs[r];
	if (!S->fid || q->outside == v)
		return;
	q->outside = v;
	const size_t k = (size_t)(q->stage - 1) * (size_t)S->n + (size_t)r;
	if (q->npaced > 0)
		pace(S, k, true, v);
	if (q->npaced_in > 0 && S->p->progress_receiver)
		pace(S, k, false, v);
}

static bool outside_mpi(const struct sim *S, const struct job *j)
{
	return j->kind == J_BLEND || (j->kind == J_POST && S->m[j->id].pack > 0);
}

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
		set_outside(S, r, outside_mpi(S, &jb));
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
	if (!q->cpu_busy)
		set_outside(S, r, false); /* waiting in MPI */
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
	if (S->t->msgs)
		S->t->msgs[mi].usable = S->now;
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
	if (S->t->msgs)
		S->t->msgs[mi].posted = S->now;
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

static int message_resources(const struct sim *S, const struct msg *m, int64_t *res);

/* Message mi's bytes have landed: from flow fid, or (fid < 0) unshared. */
static void flow_done(struct sim *S, int64_t mi, int64_t fid)
{
	struct msg *m = &S->m[mi];
	int nr;
	int64_t own[CS_NET_MAX_HOPS + 2];
	const int64_t *res = own;
	if (fid >= 0)
		res = S->eng.resources(S->eng.self, fid, &nr);
	else
		nr = message_resources(S, m, own);
	double *acc = S->res_bytes + (size_t)(m->stage - 1) * (size_t)S->nres;
	for (int i = 0; i < nr; i++)
		acc[res[i]] += m->bytes;
	if (fid >= 0)
		S->eng.release(S->eng.self, fid);
	if (S->t->msgs)
		S->t->msgs[mi].end = S->now;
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
int cs__run_nic_resources(const struct sim *S, int64_t a, int64_t b, int64_t *res)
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
		if (!S->p->loopback_per_rank)
			return 1;
		res[1] = cs__res_rank(&S->lay, m->src);
		res[2] = cs__res_rank(&S->lay, m->dst);
		return 3;
	}
	if (m->via < 0)
		return cs__run_nic_resources(S, S->nic[m->src], S->nic[m->dst], res);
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
	if (cs__net_unshared(S->p, m->bytes)) {
		/* its equal share where that is least: no flow gets less in the
		 * max-min allocation it would have joined */
		double c = INFINITY;
		for (int i = 0; i < nr; i++) {
			const int64_t k = S->eng.flows_on(S->eng.self, res[i]) + 1;
			const double cap = S->ruled && S->ruled[res[i]] ? cs__load_capacity(&S->rule[res[i]], k)
			                                                : S->capacity[res[i]];
			const double x = cap / (double)k;
			c = x < c ? x : c;
		}
		ev_push(S, S->now + m->bytes / c, E_UNSHARED, mi);
		S->t->unshared++;
	} else {
		const int64_t id = S->eng.add(S->eng.self, S->now, res, nr, m->bytes, INFINITY, mi);
		if (id < 0) {
			S->oom = true;
		} else if (m->paced) {
			struct rankstate *q = &S->rs[m->src];
			S->fid[mi] = id;
			q->npaced++;
			S->rs[m->dst].npaced_in++;
			if (holds(S, m->src, true) || holds(S, m->dst, false))
				S->eng.suspend(S->eng.self, S->now, id);
		}
		S->t->flows++;
	}
	if (S->t->msgs)
		S->t->msgs[mi].start = S->now;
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
	/* then the sends, in the send order: once one waits for the core (its
	 * post or its pack), those after it wait their turn behind it, as a
	 * rank posts its sends one after another */
	bool queued = false;
	for (int64_t i = S->out_off[k]; i < S->out_off[k + 1]; i++) {
		queued = queued || S->p->send_overhead > 0 || S->m[S->out_idx[i]].pack > 0;
		if (queued)
			job_push(S, r, J_POST, S->out_idx[i]);
		else
			posted(S, S->out_idx[i]);
	}
	/* and only then the records with no remote source (in begin order) and
	 * those whose data landed early, behind the posts and packs on the
	 * rank's core: compsched-mpi blends nothing before its sends are out
	 * (mpi/compositor.c, run_stage) */
	for (int64_t g = S->rec_rank_off[k]; g < S->rec_rank_off[k + 1]; g++)
		if (S->missing[g] == 0)
			job_push(S, r, J_BLEND, g);
	for (int64_t i = S->in_off[k]; i < S->in_off[k + 1]; i++)
		if (S->m[S->in_idx[i]].arrived)
			landed(S, S->in_idx[i]);
	cpu_next(S, r);
	check_done(S, r);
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
void cs__run_loop(struct sim *S, const struct cs__engine *e)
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
		if (S->o.max_visits > 0 && S->o.engine == CS_ENGINE_FLOW &&
		    cs__fn_visits(S->fn) > S->o.max_visits) {
			S->stopped = true;
			break;
		}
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
			/* ended: no longer one to suspend, whatever runs before its
			 * flow_done below */
			if (tag >= 0 && S->m[tag].paced) {
				S->fid[tag] = -1;
				S->rs[S->m[tag].src].npaced--;
				S->rs[S->m[tag].dst].npaced_in--;
			}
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
			case E_UNSHARED:
				flow_done(S, ev.a, -1);
				break;
			}
		}
	}
}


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
	free(S->loop_latency);
	free(S->routed);
	free(S->capacity);
	free(S->rule);
	free(S->ruled);
	cs__fn_free(S->fn);
	free(S->fid);
	free(S->m);
	free(S->out_off);
	free(S->out_idx);
	free(S->in_off);
	free(S->in_idx);
	free(S->rec);
	free(S->rec_px);
	free(S->rec_runs);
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

static enum cs_status time_schedule(const cs_schedule *s, const cs_platform *p,
                                    const struct cs_time_options *o, cs_timing **out,
                                    struct cs_err *err);

enum cs_status cs_time_schedule(const cs_schedule *s, const cs_platform *p,
                                const struct cs_time_options *o, cs_timing **out,
                                struct cs_err *err)
{
	*out = NULL;
	struct cs_time_options with;
	const struct cs_time_options *use;
	cs_traffic *own;
	enum cs_status st = cs__net_traffic(s, o, &with, &own, &use, err);
	if (st == CS_OK)
		st = time_schedule(s, p, use, out, err);
	cs_traffic_free(own);
	return st;
}

static enum cs_status time_schedule(const cs_schedule *s, const cs_platform *p,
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
	enum cs_status bst = cs__net_bpp(&S.o, &S.bpp, err);
	if (bst != CS_OK)
		return bst;
	if (S.o.engine != CS_ENGINE_FLOW && S.o.engine != CS_ENGINE_SIMGRID)
		return cs__fail(err, CS_EINVAL, "engine %d: expected flow or simgrid", (int)S.o.engine);
	if (S.o.engine == CS_ENGINE_SIMGRID && p->routing == CS_ROUTE_UGAL)
		return cs__fail(err, CS_EINVAL,
		                "--engine simgrid: routing = ugal picks each message's route by the load "
		                "when it starts, and SimGrid's routes are fixed per pair of hosts (time "
		                "with routing = minimal or valiant, or with the flow engine)");
	if (S.o.engine == CS_ENGINE_SIMGRID && p->unshared_bytes > 0)
		return cs__fail(err, CS_EINVAL,
		                "--engine simgrid: unshared_bytes is the flow engine's approximation "
		                "(SimGrid shares every message; time with unshared_bytes = 0, or with "
		                "the flow engine)");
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
	S.link0 = 2 * S.nendpoints + 2 * S.nnodes + (p->loopback_per_rank ? S.n : 0);
	S.lay = (struct cs__net_layout){S.nendpoints, S.nnodes, S.link0};
	S.nres = S.link0 + cs__net_links(p, S.nendpoints);
	double *capacity = S.capacity = malloc((size_t)S.nres * sizeof *capacity);
	int64_t *per_node = calloc((size_t)S.nnodes, sizeof *per_node);
	S.shared_cpu = calloc((size_t)S.nnodes, sizeof *S.shared_cpu);
	S.loop_latency = calloc((size_t)S.nnodes, sizeof *S.loop_latency);
	S.routed = calloc((size_t)(S.nres - S.link0 + 1), sizeof *S.routed);
	cs_timing *t = calloc(1, sizeof *t);
	S.t = t;
	if (!capacity || !per_node || !S.shared_cpu || !S.loop_latency || !S.routed || !t) {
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
		S.loop_latency[i] = cs__net_loopback_latency(p, per_node[i]);
		capacity[cs__res_loop(&S.lay, i)] = cs__net_loopback(p, per_node[i]);
	}
	if (p->loopback_per_rank)
		for (int32_t r = 0; r < S.n; r++)
			capacity[cs__res_rank(&S.lay, r)] = cs__net_rank_copy(p, per_node[S.node[r]]);
	/* a message inside a node crosses its loopback and, with
	 * loopback_per_rank, its two ranks' copies */
	const int maxpath = cs__net_max_path(p);
	S.fn = cs__fn_new(S.nres, capacity, maxpath < 3 && p->loopback_per_rank ? 3 : maxpath);
	/* loopback_alltoall_by_ranks: loopbacks and copies whose rate follows
	 * the messages in flight (both engines take the rules) */
	bool ok = S.fn != NULL;
	if (ok && p->lba.n > 0) {
		S.rule = malloc((size_t)S.nres * sizeof *S.rule);
		S.ruled = calloc((size_t)S.nres, sizeof *S.ruled);
		ok = S.rule && S.ruled;
		for (int64_t i = 0; ok && i < S.nnodes; i++) {
			const int64_t r = cs__res_loop(&S.lay, i);
			if ((S.ruled[r] = cs__net_loopback_load(p, per_node[i], false, &S.rule[r])))
				ok = cs__fn_set_rule(S.fn, r, &S.rule[r]);
		}
		for (int32_t k = 0; ok && p->loopback_per_rank && k < S.n; k++) {
			const int64_t r = cs__res_rank(&S.lay, k);
			if ((S.ruled[r] = cs__net_loopback_load(p, per_node[S.node[k]], true, &S.rule[r])))
				ok = cs__fn_set_rule(S.fn, r, &S.rule[r]);
		}
	}
	free(per_node);
	t->nranks = S.n;
	t->nstages = S.ns;
	t->gather = S.o.gather;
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
	if (!ok || !t->stages || !t->ranks || !t->platform || !S.res_bytes || !S.tx_busy ||
	    !S.rx_busy || !S.txq_head || !S.txq_tail || !S.rxq_head || !S.rxq_tail || !S.rs ||
	    !S.done_count) {
		sim_free(&S);
		cs_timing_free(t);
		return cs__fail(err, CS_ENOMEM, "out of memory timing %d ranks", (int)S.n);
	}
	t->lay = S.lay;
	for (int64_t i = 0; i < S.nendpoints; i++)
		S.txq_head[i] = S.txq_tail[i] = S.rxq_head[i] = S.rxq_tail[i] = -1;
	st = cs__run_build(&S, err);
	if (st == CS_OK && p->progress_in_calls) {
		S.fid = malloc((size_t)(S.nm ? S.nm : 1) * sizeof *S.fid);
		if (!S.fid)
			st = cs__fail(err, CS_ENOMEM, "out of memory timing the schedule");
		for (int64_t i = 0; S.fid && i < S.nm; i++)
			S.fid[i] = -1;
	}
	if (st == CS_OK && S.o.messages) {
		t->msgs = malloc((size_t)(S.nm ? S.nm : 1) * sizeof *t->msgs);
		if (!t->msgs)
			st = cs__fail(err, CS_ENOMEM, "out of memory keeping %lld messages' times",
			              (long long)S.nm);
		t->nmsgs = t->msgs ? S.nm : 0;
		for (int64_t i = 0; i < t->nmsgs; i++)
			t->msgs[i] = (struct cs_message_time){.stage = S.m[i].stage, .src = S.m[i].src,
			                                      .dst = S.m[i].dst, .bytes = S.m[i].bytes};
	}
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
		st = cs__run_simgrid(&S, err);
	else
#endif
		cs__run_loop(&S, &S.eng);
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
	if (S.stopped) {
		const double at = S.now;
		const int64_t v = cs__fn_visits(S.fn);
		sim_free(&S);
		cs_timing_free(t);
		return cs__fail(err, CS_ESTOPPED,
		                "the flow engine stopped at its budget, %lld flow visits, %.6g s into the "
		                "schedule (max_visits %lld)",
		                (long long)v, at, (long long)S.o.max_visits);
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
	t->visits = S.o.engine == CS_ENGINE_SIMGRID ? 0 : cs__fn_visits(S.fn);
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
	free(t->msgs);
	free(t->platform);
	free(t);
}

double cs_timing_makespan(const cs_timing *t) { return t->makespan; }
int32_t cs_timing_stages(const cs_timing *t) { return t->nstages; }
int64_t cs_timing_flows(const cs_timing *t) { return t->flows; }
int64_t cs_timing_recomputes(const cs_timing *t) { return t->recomputes; }
int64_t cs_timing_visits(const cs_timing *t) { return t->visits; }
int64_t cs_timing_unshared(const cs_timing *t) { return t->unshared; }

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

const struct cs_message_time *cs_timing_messages(const cs_timing *t, int64_t *count)
{
	*count = t->nmsgs;
	return t->msgs;
}

void cs_timing_resource_name(const cs_timing *t, int64_t id, char *buf, size_t cap)
{
	const int64_t E = t->lay.endpoints, M = t->lay.nodes;
	if (id < 0)
		snprintf(buf, cap, "-");
	else if (id < 2 * E)
		snprintf(buf, cap, "%s %lld", id < E ? "nic-out" : "nic-in", (long long)(id % E));
	else if (id < 2 * E + 2 * M)
		snprintf(buf, cap, "%s %lld", id - 2 * E < M ? "loopback" : "cpu",
		         (long long)((id - 2 * E) % M));
	else if (id < t->lay.link0)
		snprintf(buf, cap, "rank %lld's copies", (long long)(id - 2 * E - 2 * M));
	else
		cs__net_link_name(t->platform, E, id - t->lay.link0, buf, cap);
}
