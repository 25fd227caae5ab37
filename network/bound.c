/* A lower bound on the makespan the flow engine gives a schedule on a
 * platform, from the schedule's bytes alone: for schedules too large to
 * time one flow at a time (direct send at N = 65536 is 4.3e9 messages),
 * and for -a auto, which need not time a candidate whose bound already
 * exceeds the best time found (network/choose.c).
 *
 * Every term is something the engine cannot beat, whatever the order of
 * events:
 *  - a resource moves at most its capacity: a NIC's bytes over its rate
 *    (with K messages in flight at most, its messages' latencies / K on
 *    top), a node's loopback bytes, a node's blend work over its cores;
 *  - a cut: every byte that leaves a set of nodes crosses one of the links
 *    out of it, whatever the route (a dragonfly group's global links, the
 *    links between the two halves of a torus ring in each dimension, a fat
 *    tree subtree's uplinks);
 *  - with loopback_per_rank, a rank's copies: its bytes sent and received
 *    inside its node at its part of the loopback;
 *  - a rank's stages follow one another, and in each it posts its sends
 *    when it enters (free running: its receives may have landed before),
 *    so a stage lasts at least a latency (three for a rendezvous) and its
 *    bytes through its NIC, or its loopback's, and its blends at one core;
 *    in lockstep every rank enters together, so the receives count too and
 *    the stages' slowest ranks add up.
 * What the bound leaves out is what the engine adds: the sharing of a NIC
 * between a node's ranks stage by stage, links inside a cut, waiting for a
 * partner.  It is tight where one resource binds (a bandwidth-bound
 * all-to-all), loose where the stages' critical paths do.
 *
 * The schedule's records come either from a schedule (messages packed per
 * sender, receiver and stage, as the engine sends them) or streamed from
 * the planner one record at a time (cs__plan_stream), when the schedule
 * would not fit: then a message sent in several records counts as several
 * (its rendezvous only when one record is above the eager limit), and the
 * terms that need exact message counts (latencies per NIC slot, per-message
 * CPU overhead) are left out, so the bound stays a bound. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "net.h"

enum { F_NET_OUT = 1, F_NET_IN = 2, F_LOOP_OUT = 4, F_LOOP_IN = 8, F_RDV_OUT = 16, F_RDV_IN = 32 };

struct acc {
	const cs_platform *p;
	int32_t n, ns;
	int32_t *node, *nic;
	int64_t nnodes, nend;
	double bpp;
	bool exact; /* messages packed as the engine sends them */
	/* by stage and rank */
	double *out, *in, *lout, *lin, *cpu;
	uint8_t *flags;
	int64_t *mout, *min; /* packed messages, exact only */
	/* by stage and endpoint, by stage and node (a stage's loads bound a
	 * lockstep stage; their sums over stages bound the whole run) */
	double *e_out, *e_in;
	int64_t *e_mout, *e_min;
	double *n_loop, *n_cpu;
	int32_t *n_ranks;
	/* by stage and link, when the routes are fixed and the records exact */
	int64_t nlinks;
	double *l_bytes;
	/* by stage and cut: bytes out of and into each set; the sets' capacity */
	int64_t ncut;
	double *cut_out, *cut_in, *cut_cap;
	int64_t messages;
	bool oom;
	/* a direct-send round's scratch (add_round): by node and by cut set,
	 * with the lists of those it touched */
	double *sc_node_px, *sc_set_px;
	int32_t *sc_node_n;
	int64_t *sc_set_n, *sc_nodes, *sc_sets;
	bool node_sets; /* every node's NICs lie in the same cut sets */
};

/* The job's torus, in its own dimensions. */
static void torus_coord(const cs_platform *p, int64_t e, int64_t c[3])
{
	c[0] = e % p->torus[0];
	c[1] = e / p->torus[0] % p->torus[1];
	c[2] = e / p->torus[0] / p->torus[1];
}

static int64_t ipow(int64_t b, int32_t e)
{
	int64_t r = 1;
	while (e-- > 0)
		r *= b;
	return r;
}

/* The cuts of the topology: their count, and each one's capacity each
 * way (cut_cap).  Sets: a dragonfly's groups; a torus's two halves of each
 * dimension (cut 2d: the lower half, 2d + 1: the upper); a fat tree's
 * subtrees of every level below the top. */
static bool make_cuts(struct acc *A)
{
	const cs_platform *p = A->p;
	switch (p->topo) {
	case CS_TOPO_DRAGONFLY:
		A->ncut = p->df_groups;
		break;
	case CS_TOPO_TORUS:
		A->ncut = 6;
		break;
	case CS_TOPO_FAT_TREE:
		A->ncut = 0;
		for (int32_t l = 1; l < p->ft_levels; l++)
			A->ncut += A->nend / ipow(p->ft_k, l);
		break;
	default:
		A->ncut = 0;
	}
	const size_t k = (size_t)(A->ncut ? A->ncut : 1);
	A->cut_out = calloc(k * (size_t)A->ns, sizeof *A->cut_out);
	A->cut_in = calloc(k * (size_t)A->ns, sizeof *A->cut_in);
	A->cut_cap = calloc(k, sizeof *A->cut_cap);
	if (!A->cut_out || !A->cut_in || !A->cut_cap)
		return false;
	switch (p->topo) {
	case CS_TOPO_DRAGONFLY:
		for (int64_t g = 0; g < A->ncut; g++)
			A->cut_cap[g] = (double)(p->df_groups - 1) * p->df_global_links * p->df_global_bandwidth;
		break;
	case CS_TOPO_TORUS:
		/* between the halves of every ring in dimension d: two links each
		 * way (at the middle and at the wrap), over E / X_d rings */
		for (int d = 0; d < 3; d++) {
			const double cap = p->torus[d] >= 2
			                       ? 2.0 * (double)(A->nend / p->torus[d]) * p->link_bandwidth
			                       : 0;
			A->cut_cap[2 * d] = A->cut_cap[2 * d + 1] = cap;
		}
		break;
	case CS_TOPO_FAT_TREE: {
		int64_t at = 0;
		for (int32_t l = 1; l < p->ft_levels; l++) {
			const int64_t size = ipow(p->ft_k, l), subtrees = A->nend / size;
			/* a level-l subtree has K^l uplinks at its top, its leaf
			 * switches' divided by the oversubscription */
			const double bw = l == 1 ? p->link_bandwidth / p->ft_oversubscription : p->link_bandwidth;
			for (int64_t t = 0; t < subtrees; t++)
				A->cut_cap[at + t] = (double)size * bw;
			at += subtrees;
		}
		break;
	}
	default:
		break;
	}
	return true;
}

/* Bytes from endpoint a to endpoint b of stage st into the cuts they
 * cross. */
static void cross_cuts(struct acc *A, int32_t st, int64_t a, int64_t b, double bytes)
{
	const cs_platform *p = A->p;
	double *cut_out = A->cut_out + (size_t)(st - 1) * (size_t)A->ncut;
	double *cut_in = A->cut_in + (size_t)(st - 1) * (size_t)A->ncut;
	switch (p->topo) {
	case CS_TOPO_DRAGONFLY: {
		const int64_t ga = cs__net_group(p, a), gb = cs__net_group(p, b);
		if (ga != gb) {
			cut_out[ga] += bytes;
			cut_in[gb] += bytes;
		}
		return;
	}
	case CS_TOPO_TORUS: {
		int64_t ca[3], cb[3];
		torus_coord(p, a, ca);
		torus_coord(p, b, cb);
		for (int d = 0; d < 3; d++) {
			const int64_t h = p->torus[d] / 2;
			if (p->torus[d] < 2 || (ca[d] < h) == (cb[d] < h))
				continue;
			/* lower half to upper: out of cut 2d; upper to lower: out of 2d + 1 */
			const int from = ca[d] < h ? 0 : 1;
			cut_out[2 * d + from] += bytes;
			cut_in[2 * d + 1 - from] += bytes;
		}
		return;
	}
	case CS_TOPO_FAT_TREE: {
		int64_t at = 0;
		for (int32_t l = 1; l < p->ft_levels; l++) {
			const int64_t size = ipow(p->ft_k, l);
			if (a / size != b / size) {
				cut_out[at + a / size] += bytes;
				cut_in[at + b / size] += bytes;
			}
			at += A->nend / size;
		}
		return;
	}
	default:
		return;
	}
}

/* One message (or, streamed, one record) of `bytes` bytes. */
static void add_message(struct acc *A, int32_t stage, int32_t src, int32_t dst, double bytes)
{
	const size_t k = (size_t)(stage - 1) * (size_t)A->n;
	const size_t ke = (size_t)(stage - 1) * (size_t)A->nend;
	A->messages++;
	/* an unshared message loads no resource: its latency alone binds (its
	 * protocol is still its size's) */
	const bool rdv = bytes > A->p->eager_limit;
	if (cs__net_unshared(A->p, bytes))
		bytes = 0;
	if (A->node[src] == A->node[dst]) {
		A->lout[k + (size_t)src] += bytes;
		A->lin[k + (size_t)dst] += bytes;
		A->flags[k + (size_t)src] |= F_LOOP_OUT;
		A->flags[k + (size_t)dst] |= F_LOOP_IN;
		A->n_loop[(size_t)(stage - 1) * (size_t)A->nnodes + (size_t)A->node[src]] += bytes;
		return;
	}
	const int64_t a = A->nic[src], b = A->nic[dst];
	A->out[k + (size_t)src] += bytes;
	A->in[k + (size_t)dst] += bytes;
	A->flags[k + (size_t)src] |= F_NET_OUT;
	A->flags[k + (size_t)dst] |= F_NET_IN;
	if (rdv) {
		A->flags[k + (size_t)src] |= F_RDV_OUT;
		A->flags[k + (size_t)dst] |= F_RDV_IN;
	}
	A->e_out[ke + (size_t)a] += bytes;
	A->e_in[ke + (size_t)b] += bytes;
	if (A->exact) {
		A->mout[k + (size_t)src]++;
		A->min[k + (size_t)dst]++;
		A->e_mout[ke + (size_t)a]++;
		A->e_min[ke + (size_t)b]++;
	}
	if (A->l_bytes) {
		int64_t links[CS_NET_MAX_HOPS];
		const int h = cs__net_route(A->p, A->nend, a, b, links);
		double *lb = A->l_bytes + (size_t)(stage - 1) * (size_t)A->nlinks;
		for (int i = 0; i < h; i++)
			lb[links[i]] += bytes;
	}
	cross_cuts(A, stage, a, b, bytes);
}

/* A blend record of k sources that `pixels` pixels enter (its length
 * times its sources, dense). */
static void add_blend(struct acc *A, int32_t stage, int32_t rank, double pixels, uint32_t k,
                      double runs)
{
	const double work = cs__blend_seconds(A->p, pixels, k, A->bpp, runs);
	A->cpu[(size_t)(stage - 1) * (size_t)A->n + (size_t)rank] += work;
	A->n_cpu[(size_t)(stage - 1) * (size_t)A->nnodes + (size_t)A->node[rank]] += work;
}

/* The cut sets endpoint e is in (dragonfly: its group; torus: a half of
 * each dimension, 2d lower or 2d + 1 upper; fat tree: its subtree of each
 * level), into set[]; their count. */
static int sets_of(const struct acc *A, int64_t e, int64_t *set)
{
	const cs_platform *p = A->p;
	switch (p->topo) {
	case CS_TOPO_DRAGONFLY:
		set[0] = cs__net_group(p, e);
		return 1;
	case CS_TOPO_TORUS: {
		int64_t c[3];
		torus_coord(p, e, c);
		int n = 0;
		for (int d = 0; d < 3; d++)
			if (p->torus[d] >= 2)
				set[n++] = 2 * d + (c[d] >= p->torus[d] / 2);
		return n;
	}
	case CS_TOPO_FAT_TREE: {
		int64_t at = 0;
		int n = 0;
		for (int32_t l = 1; l < p->ft_levels; l++) {
			const int64_t size = ipow(p->ft_k, l);
			set[n++] = at + e / size;
			at += A->nend / size;
		}
		return n;
	}
	default:
		return 0;
	}
}

/* A direct-send round among k ranks (cs__direct_send_round: owner[j]
 * gets part j from each other member and blends all k), taken whole:
 * with T the round's bytes and, for each node and cut set, the bytes of
 * the parts its members own (S) and its member count (c), a member m sends
 * T - S(node m) through its NIC and S(node m) - its own part through its
 * loopback; an owner receives its part from the k - c(its node) members
 * off its node and the c - 1 on it; and c(set) (T - S(set)) bytes leave a
 * set, S(set) (k - c(set)) enter it.  O(k) where the messages are k^2.
 * The sets are taken by each node's first NIC: where a node's NICs could
 * lie in different sets (a torus of several NICs a node), the cut terms of
 * rounds are left out rather than miscounted.  Rendezvous is not looked
 * for (a latency less: still a bound). */
static void add_round(struct acc *A, int32_t stage, uint32_t k, const int32_t *owner,
                      const struct cs_range *parts, const int32_t *layers)
{
	(void)layers; /* the same k ranks as owner, in depth order */
	const size_t ks = (size_t)(stage - 1) * (size_t)A->n;
	const size_t ke = (size_t)(stage - 1) * (size_t)A->nend;
	const size_t km = (size_t)(stage - 1) * (size_t)A->nnodes;
	const size_t kc = (size_t)(stage - 1) * (size_t)A->ncut;
	const int64_t K = A->p->nics_per_node;
	double total = 0;
	int64_t nn = 0, nsets = 0, parts_sent = 0;
	int64_t set[8];
	for (uint32_t j = 0; j < k; j++) {
		const double px = (double)(parts[j].end - parts[j].begin);
		/* the pixels that load the resources (add_message's unshared rule) */
		const double lpx = cs__net_unshared(A->p, px * A->bpp) ? 0 : px;
		const int32_t r = owner[j], x = A->node[r];
		total += lpx;
		parts_sent += px > 0;
		if (A->sc_node_n[x]++ == 0)
			A->sc_nodes[nn++] = x;
		A->sc_node_px[x] += lpx;
		const int ns = A->node_sets ? sets_of(A, (int64_t)x * K, set) : 0;
		for (int i = 0; i < ns; i++) {
			if (A->sc_set_n[set[i]]++ == 0)
				A->sc_sets[nsets++] = set[i];
			A->sc_set_px[set[i]] += lpx;
		}
		if (px > 0)
			add_blend(A, stage, r, (double)(parts[j].end - parts[j].begin) * (double)k, k, k);
	}
	A->messages += parts_sent * (int64_t)(k - 1);
	for (uint32_t j = 0; j < k; j++) {
		const int32_t r = owner[j], x = A->node[r];
		const double pb = (double)(parts[j].end - parts[j].begin) * A->bpp;
		const double own = cs__net_unshared(A->p, pb) ? 0 : pb;
		const double net_out = (total - A->sc_node_px[x]) * A->bpp;
		const double loop_out = A->sc_node_px[x] * A->bpp - own;
		const double net_in = (double)((int64_t)k - A->sc_node_n[x]) * own;
		const double loop_in = (double)(A->sc_node_n[x] - 1) * own;
		const size_t i = ks + (size_t)r;
		A->out[i] += net_out;
		A->lout[i] += loop_out;
		A->in[i] += net_in;
		A->lin[i] += loop_in;
		A->flags[i] |= (net_out > 0 ? F_NET_OUT : 0) | (loop_out > 0 ? F_LOOP_OUT : 0) |
		               (net_in > 0 ? F_NET_IN : 0) | (loop_in > 0 ? F_LOOP_IN : 0);
		A->e_out[ke + (size_t)A->nic[r]] += net_out;
		A->e_in[ke + (size_t)A->nic[r]] += net_in;
		A->n_loop[km + (size_t)x] += loop_out;
	}
	for (int64_t i = 0; i < nsets; i++) {
		const int64_t c = A->sc_sets[i];
		const double n = (double)A->sc_set_n[c], sp = A->sc_set_px[c] * A->bpp;
		A->cut_out[kc + (size_t)c] += n * (total * A->bpp - sp);
		A->cut_in[kc + (size_t)c] += sp * ((double)k - n);
		A->sc_set_n[c] = 0;
		A->sc_set_px[c] = 0;
	}
	for (int64_t i = 0; i < nn; i++) {
		A->sc_node_n[A->sc_nodes[i]] = 0;
		A->sc_node_px[A->sc_nodes[i]] = 0;
	}
}

static void sink_round(void *ctx, int32_t stage, uint32_t k, const int32_t *owner,
                       const struct cs_range *parts, const int32_t *layers)
{
	add_round(ctx, stage, k, owner, parts, layers);
}

/* ---- streamed records ---------------------------------------------------- */

static void sink_message(void *ctx, int32_t stage, int32_t src, int32_t dst, int64_t begin,
                         int64_t end)
{
	add_message(ctx, stage, src, dst, (double)(end - begin) * ((struct acc *)ctx)->bpp);
}

static void sink_blend(void *ctx, int32_t stage, int32_t rank, int64_t begin, int64_t end,
                       uint32_t nsources)
{
	add_blend(ctx, stage, rank, (double)(end - begin) * (double)nsources, nsources, nsources);
}

/* ---- setup and the bound ------------------------------------------------ */

static void acc_free(struct acc *A)
{
	free(A->node);
	free(A->nic);
	free(A->out);
	free(A->in);
	free(A->lout);
	free(A->lin);
	free(A->cpu);
	free(A->flags);
	free(A->mout);
	free(A->min);
	free(A->e_out);
	free(A->e_in);
	free(A->e_mout);
	free(A->e_min);
	free(A->n_loop);
	free(A->n_cpu);
	free(A->n_ranks);
	free(A->l_bytes);
	free(A->cut_out);
	free(A->cut_in);
	free(A->cut_cap);
	free(A->sc_node_px);
	free(A->sc_set_px);
	free(A->sc_node_n);
	free(A->sc_set_n);
	free(A->sc_nodes);
	free(A->sc_sets);
}

static enum cs_status acc_init(struct acc *A, const cs_platform *p, int32_t n, int32_t ns,
                               const struct cs_time_options *o, bool exact, struct cs_err *err)
{
	A->p = p;
	A->n = n;
	A->ns = ns;
	A->exact = exact;
	enum cs_status bst = cs__net_bpp(o, &A->bpp, err);
	if (bst != CS_OK)
		return bst;
	A->node = malloc((size_t)n * sizeof *A->node);
	A->nic = malloc((size_t)n * sizeof *A->nic);
	if (!A->node || !A->nic)
		return cs__fail(err, CS_ENOMEM, "out of memory bounding %d ranks", (int)n);
	enum cs_status st = cs__net_map(p, n, A->node, A->nic, &A->nnodes, &A->nend, err);
	if (st != CS_OK)
		return st;
	const size_t k = (size_t)(ns ? ns : 1) * (size_t)n;
	A->out = calloc(k, sizeof *A->out);
	A->in = calloc(k, sizeof *A->in);
	A->lout = calloc(k, sizeof *A->lout);
	A->lin = calloc(k, sizeof *A->lin);
	A->cpu = calloc(k, sizeof *A->cpu);
	A->flags = calloc(k, sizeof *A->flags);
	A->mout = calloc(exact ? k : 1, sizeof *A->mout);
	A->min = calloc(exact ? k : 1, sizeof *A->min);
	const size_t se = (size_t)(ns ? ns : 1) * (size_t)A->nend;
	const size_t sm = (size_t)(ns ? ns : 1) * (size_t)A->nnodes;
	A->e_out = calloc(se, sizeof *A->e_out);
	A->e_in = calloc(se, sizeof *A->e_in);
	A->e_mout = calloc(se, sizeof *A->e_mout);
	A->e_min = calloc(se, sizeof *A->e_min);
	A->n_loop = calloc(sm, sizeof *A->n_loop);
	A->n_cpu = calloc(sm, sizeof *A->n_cpu);
	A->n_ranks = calloc((size_t)A->nnodes, sizeof *A->n_ranks);
	/* the busiest link, by the fixed routes (UGAL's depend on the load,
	 * and a streamed direct send's N^2 routes would take longer than the
	 * engine: the cuts stand in) */
	A->nlinks = cs__net_links(p, A->nend);
	if (exact && p->routing != CS_ROUTE_UGAL && A->nlinks > 0)
		A->l_bytes = calloc((size_t)(ns ? ns : 1) * (size_t)A->nlinks, sizeof *A->l_bytes);
	if (!A->out || !A->in || !A->lout || !A->lin || !A->cpu || !A->flags || !A->mout ||
	    !A->min || !A->e_out || !A->e_in || !A->e_mout || !A->e_min || !A->n_loop ||
	    !A->n_cpu || !A->n_ranks || (exact && p->routing != CS_ROUTE_UGAL && A->nlinks > 0 &&
	                                 !A->l_bytes) || !make_cuts(A))
		return cs__fail(err, CS_ENOMEM, "out of memory bounding %d ranks", (int)n);
	for (int32_t r = 0; r < n; r++)
		A->n_ranks[A->node[r]]++;
	if (!exact) {
		const size_t nc = (size_t)(A->ncut ? A->ncut : 1);
		A->sc_node_px = calloc((size_t)A->nnodes, sizeof *A->sc_node_px);
		A->sc_node_n = calloc((size_t)A->nnodes, sizeof *A->sc_node_n);
		A->sc_nodes = malloc((size_t)A->nnodes * sizeof *A->sc_nodes);
		A->sc_set_px = calloc(nc, sizeof *A->sc_set_px);
		A->sc_set_n = calloc(nc, sizeof *A->sc_set_n);
		A->sc_sets = malloc(nc * sizeof *A->sc_sets);
		if (!A->sc_node_px || !A->sc_node_n || !A->sc_nodes || !A->sc_set_px || !A->sc_set_n ||
		    !A->sc_sets)
			return cs__fail(err, CS_ENOMEM, "out of memory bounding %d ranks", (int)n);
		/* a node's NICs in one set of every cut (sets_of by its first) */
		const int64_t K = p->nics_per_node;
		A->node_sets = K == 1 || (p->topo == CS_TOPO_DRAGONFLY && p->df_nodes % K == 0) ||
		               (p->topo == CS_TOPO_FAT_TREE && p->ft_k % K == 0) ||
		               p->topo == CS_TOPO_CROSSBAR;
	}
	return CS_OK;
}

/* Entry i of stages [s0, s1) of a by-stage array of `stride` entries a
 * stage, summed. */
static double sum_d(const double *v, int64_t stride, int64_t i, int32_t s0, int32_t s1)
{
	double x = 0;
	for (int32_t st = s0; st < s1; st++)
		x += v[(size_t)st * (size_t)stride + (size_t)i];
	return x;
}

static double sum_i(const int64_t *v, int64_t stride, int64_t i, int32_t s0, int32_t s1)
{
	int64_t x = 0;
	for (int32_t st = s0; st < s1; st++)
		x += v[(size_t)st * (size_t)stride + (size_t)i];
	return (double)x;
}

/* The resource terms of stages [s0, s1): each resource's bytes summed
 * over them at its capacity (over one stage, a lockstep stage's bound;
 * over all, the run's).  The largest, with what it is into `what` (when
 * not NULL). */
static double resources(const struct acc *A, int32_t s0, int32_t s1, char *what, size_t cap)
{
	const cs_platform *p = A->p;
	const double lat = p->latency;
	double best = 0;
#define SUM(arr, stride, i) sum_d((arr), (stride), (i), s0, s1)
#define TAKE(x, ...)                                                            \
	do {                                                                        \
		const double x_ = (x);                                                  \
		if (x_ > best) {                                                        \
			best = x_;                                                          \
			if (what)                                                           \
				snprintf(what, cap, __VA_ARGS__);                               \
		}                                                                       \
	} while (0)
	for (int64_t e = 0; e < A->nend; e++) {
		const double out = SUM(A->e_out, A->nend, e), in = SUM(A->e_in, A->nend, e);
		TAKE(out / p->injection_bandwidth, "nic-out %lld: %.4g B at %.4g B/s", (long long)e, out,
		     p->injection_bandwidth);
		TAKE(in / p->ejection_bandwidth, "nic-in %lld: %.4g B at %.4g B/s", (long long)e, in,
		     p->ejection_bandwidth);
		if (A->exact && p->tx_inflight > 0) {
			const double m = sum_i(A->e_mout, A->nend, e, s0, s1);
			TAKE((m * lat + out / p->injection_bandwidth) / p->tx_inflight,
			     "nic-out %lld: %.0f messages of %.3g s latency and %.4g B, %d at a time",
			     (long long)e, m, lat, out, (int)p->tx_inflight);
		}
		if (A->exact && p->rx_inflight > 0) {
			const double m = sum_i(A->e_min, A->nend, e, s0, s1);
			TAKE((m * lat + in / p->ejection_bandwidth) / p->rx_inflight,
			     "nic-in %lld: %.0f messages of %.3g s latency and %.4g B, %d at a time",
			     (long long)e, m, lat, in, (int)p->rx_inflight);
		}
	}
	for (int64_t m = 0; m < A->nnodes; m++) {
		if (A->n_ranks[m] == 0)
			continue;
		const double loop = cs__net_loopback_peak(p, A->n_ranks[m], false);
		const double lb = SUM(A->n_loop, A->nnodes, m), cpu = SUM(A->n_cpu, A->nnodes, m);
		TAKE(lb / loop, "loopback %lld: %.4g B at %.4g B/s", (long long)m, lb, loop);
		const int32_t c = A->n_ranks[m] < p->cores_per_node ? A->n_ranks[m] : p->cores_per_node;
		TAKE(cpu / c, "cpu %lld: %.4g core-seconds of blends on %d cores", (long long)m, cpu, (int)c);
	}
	/* loopback_per_rank: a rank's copies in and out of shared memory */
	for (int32_t r = 0; p->loopback_per_rank && r < A->n; r++) {
		const double rc = cs__net_loopback_peak(p, A->n_ranks[A->node[r]], true);
		const double lb = SUM(A->lout, A->n, r) + SUM(A->lin, A->n, r);
		TAKE(lb / rc, "rank %d's copies: %.4g B at %.4g B/s", (int)r, lb, rc);
	}
	for (int64_t l = 0; A->l_bytes && l < A->nlinks; l++) {
		const double lb = SUM(A->l_bytes, A->nlinks, l);
		if (lb > 0) {
			char name[96];
			cs__net_link_name(p, A->nend, l, name, sizeof name);
			const double c = cs__net_link_capacity(p, A->nend, l);
			TAKE(lb / c, "%s: %.4g B at %.4g B/s", name, lb, c);
		}
	}
	const char *set = p->topo == CS_TOPO_DRAGONFLY ? "group" : p->topo == CS_TOPO_TORUS ? "half" : "subtree";
	for (int64_t c = 0; c < A->ncut; c++) {
		if (!(A->cut_cap[c] > 0))
			continue;
		const double out = SUM(A->cut_out, A->ncut, c), in = SUM(A->cut_in, A->ncut, c);
		TAKE(out / A->cut_cap[c], "out of %s %lld: %.4g B at %.4g B/s", set, (long long)c, out,
		     A->cut_cap[c]);
		TAKE(in / A->cut_cap[c], "into %s %lld: %.4g B at %.4g B/s", set, (long long)c, in,
		     A->cut_cap[c]);
	}
#undef SUM
#undef TAKE
	return best;
}

/* A rank's stage st at the least: its blends and per-message CPU time, and
 * its sends after a latency (three for a rendezvous) through its NIC or
 * its loopback; in lockstep its receives the same way. */
static double rank_stage(const struct acc *A, int32_t st, int32_t r, bool lock)
{
	const cs_platform *p = A->p;
	const size_t k = (size_t)st * (size_t)A->n + (size_t)r;
	const uint8_t fl = A->flags[k];
	const int32_t on_node = A->n_ranks[A->node[r]];
	const double lat = p->latency, llat = cs__net_loopback_latency(p, on_node);
	const double loop = cs__net_loopback_peak(p, on_node, false);
	const double rc = cs__net_loopback_peak(p, on_node, true);
	double t = A->cpu[k];
	if (A->exact)
		t += (double)A->mout[k] * p->send_overhead + (double)A->min[k] * p->recv_overhead;
	if (fl & F_NET_OUT)
		t = fmax(t, lat * (fl & F_RDV_OUT ? 3 : 1) + A->out[k] / p->injection_bandwidth);
	if (fl & F_LOOP_OUT)
		t = fmax(t, llat + A->lout[k] / loop);
	if (lock && (fl & F_NET_IN))
		t = fmax(t, lat * (fl & F_RDV_IN ? 3 : 1) + A->in[k] / p->ejection_bandwidth);
	if (lock && (fl & F_LOOP_IN))
		t = fmax(t, llat + A->lin[k] / loop);
	/* its own copies: of its sends, and in lockstep of its receives too
	 * (free running they may have landed in an earlier stage) */
	if (p->loopback_per_rank && (fl & F_LOOP_OUT))
		t = fmax(t, llat + A->lout[k] / rc);
	if (p->loopback_per_rank && lock && (fl & (F_LOOP_OUT | F_LOOP_IN)))
		t = fmax(t, llat + (A->lout[k] + A->lin[k]) / rc);
	return t;
}

static void finish(const struct acc *A, const struct cs_time_options *o, struct cs_time_bound *b)
{
	const bool lock = o && o->lockstep;
	/* nothing sent and nothing blended (one rank) binds nothing */
	char what[sizeof b->binding] = "nothing: no bytes and no blends";
	b->resource = resources(A, 0, A->ns, what, sizeof what);
	snprintf(b->binding, sizeof b->binding, "%s", what);
	double ranks = 0;
	if (lock) {
		/* every stage at least its slowest rank and its busiest resource */
		for (int32_t st = 0; st < A->ns; st++) {
			double x = resources(A, st, st + 1, NULL, 0);
			for (int32_t r = 0; r < A->n; r++)
				x = fmax(x, rank_stage(A, st, r, true));
			ranks += x;
		}
		if (ranks > b->resource && A->ns == 1)
			snprintf(b->binding, sizeof b->binding,
			         "the one stage, its slowest rank or busiest resource");
		else if (ranks > b->resource)
			snprintf(b->binding, sizeof b->binding,
			         "the %d stages in lockstep, each its slowest rank or busiest resource",
			         (int)A->ns);
	} else {
		int32_t who = 0;
		for (int32_t r = 0; r < A->n; r++) {
			double chain = 0;
			for (int32_t st = 0; st < A->ns; st++)
				chain += rank_stage(A, st, r, false);
			if (chain > ranks) {
				ranks = chain;
				who = r;
			}
		}
		if (ranks > b->resource)
			snprintf(b->binding, sizeof b->binding, "rank %d's stages one after another", (int)who);
	}
	b->ranks = ranks;
	b->makespan = fmax(ranks, b->resource);
	b->messages = A->messages;
	b->streamed = !A->exact;
}

static enum cs_status time_bound(const cs_schedule *s, const cs_platform *platform,
                                 const struct cs_time_options *o, struct cs_time_bound *b,
                                 struct cs_err *err);

enum cs_status cs_time_bound(const cs_schedule *s, const cs_platform *platform,
                             const struct cs_time_options *o, struct cs_time_bound *b,
                             struct cs_err *err)
{
	*b = (struct cs_time_bound){0};
	struct cs_time_options with;
	const struct cs_time_options *use;
	cs_traffic *own;
	enum cs_status st = cs__net_traffic(s, o, &with, &own, &use, err);
	if (st == CS_OK)
		st = time_bound(s, platform, use, b, err);
	cs_traffic_free(own);
	return st;
}

static enum cs_status time_bound(const cs_schedule *s, const cs_platform *platform,
                                 const struct cs_time_options *o, struct cs_time_bound *b,
                                 struct cs_err *err)
{
	*b = (struct cs_time_bound){0};
	if (cs_schedule_slice_rank(s) >= 0)
		return cs__fail(err, CS_EINVAL,
		                "the schedule is rank %d's slice; the bound needs the whole schedule",
		                (int)cs_schedule_slice_rank(s));
	const int32_t n = cs_schedule_ranks(s), stages = cs_schedule_stages(s);
	const bool gather = o && o->gather;
	const cs_platform job = cs__net_job_platform(platform, n);
	struct acc A = {0};
	enum cs_status st = acc_init(&A, &job, n, stages + gather, o, true, err);
	/* a traffic's links are the packed messages below, in their order, and
	 * its records the stages' arrays (the engine checks them: programs.c) */
	size_t ntl = 0, ntb = 0, tl = 0, tb0 = 0;
	const struct cs_link_traffic *links = o && o->traffic ? cs_traffic_links(o->traffic, &ntl) : NULL;
	const struct cs_blend_traffic *recs = o && o->traffic ? cs_traffic_blends(o->traffic, &ntb) : NULL;
	const int64_t *rruns = recs ? cs_traffic_blend_runs(o->traffic, &ntb) : NULL;
	for (int32_t sg = 1; st == CS_OK && sg <= stages; sg++) {
		size_t nm, nb;
		const struct cs_message *m = cs_schedule_messages(s, sg, &nm);
		const struct cs_blend *bl = cs_schedule_blends(s, sg, &nb);
		/* packed per sender and receiver as the engine sends them: a rank's
		 * sends come by receiver (the rank programs' order) */
		const struct cs_rank_stage r0 = cs_schedule_rank(s, sg, 0);
		for (size_t i = 0; i < nm;) {
			const struct cs_message *x = &m[r0.sends[i]];
			int64_t px = 0;
			size_t j = i;
			for (; j < nm && m[r0.sends[j]].src == x->src && m[r0.sends[j]].dst == x->dst; j++)
				px += m[r0.sends[j]].end - m[r0.sends[j]].begin;
			if (links && (tl >= ntl || links[tl].stage != sg || links[tl].src != x->src ||
			              links[tl].dst != x->dst)) {
				st = cs__fail(err, CS_EINVAL, "the traffic is not this schedule's: its link %zu "
				              "is not stage %d's message from %d to %d", tl + 1, (int)sg,
				              (int)x->src, (int)x->dst);
				break;
			}
			add_message(&A, sg, x->src, x->dst, links ? (double)links[tl++].bytes : (double)px * A.bpp);
			i = j;
		}
		if (recs && st == CS_OK && tb0 + nb > ntb)
			st = cs__fail(err, CS_EINVAL, "the traffic is not this schedule's: %zu blend records",
			              ntb);
		for (size_t i = 0; st == CS_OK && i < nb; i++)
			add_blend(&A, sg, bl[i].rank,
			          recs ? (double)recs[tb0 + i].pixels
			               : (double)(bl[i].end - bl[i].begin) * (double)bl[i].nsources,
			          bl[i].nsources,
			          !recs ? bl[i].nsources : rruns[tb0 + i] > 0 ? (double)rruns[tb0 + i] : 0);
		tb0 += nb;
	}
	if (st == CS_OK && gather) {
		size_t nf;
		const struct cs_piece *f = cs_schedule_final(s, &nf);
		/* a rank's pieces go to rank 0 as one message */
		int64_t *px = calloc((size_t)n, sizeof *px);
		if (!px)
			st = cs__fail(err, CS_ENOMEM, "out of memory bounding the gather");
		for (size_t i = 0; px && i < nf; i++)
			px[f[i].rank] += f[i].end - f[i].begin;
		for (int32_t r = 1; px && r < n; r++)
			if (px[r])
				add_message(&A, stages + 1, r, 0, (double)px[r] * A.bpp);
		free(px);
	}
	if (st == CS_OK)
		finish(&A, o, b);
	acc_free(&A);
	return st;
}

enum cs_status cs_time_bound_plan(const struct cs_plan_params *pp, const cs_platform *platform,
                                  const struct cs_time_options *o, struct cs_time_bound *b,
                                  struct cs_err *err)
{
	*b = (struct cs_time_bound){0};
	if (o && (o->traffic || o->layers))
		return cs__fail(err, CS_EINVAL, "a traffic belongs to a schedule: bound the schedule "
		                "(cs_time_bound), not a streamed plan");
	/* the stage count first: a streamed plan without a sink stores the
	 * header only, so plan it once to count (cheap: no records kept) */
	struct acc A = {0};
	enum cs_status st = cs_algorithm_supports(pp->algorithm, pp->ranks, err);
	if (st != CS_OK)
		return st;
	const cs_platform job = cs__net_job_platform(platform, pp->ranks);
	/* stages: at most ceil(log2 N) + 2 for every algorithm (the planner's
	 * own size bound); the bound sums only the stages that hold records */
	const int32_t most = cs__log2_floor(pp->ranks) + 3;
	const bool gather = o && o->gather;
	st = acc_init(&A, &job, pp->ranks, most + gather, o, false, err);
	cs_schedule *s = NULL;
	if (st == CS_OK) {
		const struct cs__plan_sink sink = {&A, sink_message, sink_blend, sink_round};
		st = cs__plan_stream(pp, &sink, &s, err);
	}
	if (st == CS_OK && gather) {
		size_t nf;
		const struct cs_piece *f = cs_schedule_final(s, &nf);
		const int32_t at = cs_schedule_stages(s) + 1;
		for (size_t i = 0; i < nf; i++)
			if (f[i].rank != 0)
				add_message(&A, at, f[i].rank, 0, (double)(f[i].end - f[i].begin) * A.bpp);
	}
	/* the stages the schedule has, not the ones reserved: the lockstep
	 * bound's sentence counts them (the empty ones added nothing) */
	if (st == CS_OK && cs_schedule_stages(s) + (gather ? 1 : 0) <= A.ns)
		A.ns = cs_schedule_stages(s) + (gather ? 1 : 0);
	if (st == CS_OK)
		finish(&A, o, b);
	cs_schedule_free(s);
	acc_free(&A);
	return st;
}
