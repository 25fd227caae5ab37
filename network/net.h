/* Internals of the network model shared by its files: the platform record,
 * the topologies' routes and the max-min flow engine.  Not installed. */
#ifndef COMPSCHED_NET_INTERNAL_H
#define COMPSCHED_NET_INTERNAL_H

#include <math.h>
#include <stdbool.h>
#include <stdint.h>

#include <compsched/network.h>
#include <compsched/simulate.h>

#include "core.h"
#include "planner_tier.h"

enum cs_topo { CS_TOPO_CROSSBAR, CS_TOPO_TORUS, CS_TOPO_FAT_TREE, CS_TOPO_DRAGONFLY };
enum cs_mapping { CS_MAP_LINEAR, CS_MAP_ROUND_ROBIN, CS_MAP_RANDOM, CS_MAP_FILE };
/* How a dragonfly routes between groups (topology.c). */
enum cs_routing { CS_ROUTE_MINIMAL, CS_ROUTE_VALIANT, CS_ROUTE_UGAL };

#define CS_NET_MAX_LBR 64

/* A value by a node's rank count: entries at R increasing, linear in R
 * between two, the last beyond the table; none below the first. */
struct cs__by_ranks {
	int32_t ranks[CS_NET_MAX_LBR];
	double value[CS_NET_MAX_LBR];
	int32_t n;
};

struct cs_platform {
	char name[64];
	enum cs_topo topo;
	int32_t torus[3];                 /* X, Y, Z */
	int32_t block[3];                 /* a job's torus is whole blocks of this (0: the machine's) */
	int32_t ft_k, ft_levels;          /* k-ary n-tree */
	double ft_oversubscription;       /* leaf uplinks carry link_bandwidth / this */
	int32_t df_groups, df_routers, df_nodes; /* groups, routers per group, endpoints per router */
	double df_global_bandwidth;       /* one global link */
	int32_t df_global_links;          /* links between two groups, as one of their summed rate */
	enum cs_routing routing;
	int32_t ranks_per_node, cores_per_node;
	/* NICs per node: node n's NICs are the topology's endpoints n K .. n K
	 * + K - 1; a rank uses the NIC its local index binds it to
	 * (round-robin when bind is NULL, else bind[local]) */
	int32_t nics_per_node;
	int32_t *bind;
	int32_t nbind;
	double link_bandwidth, link_latency; /* per direction; seconds per hop */
	double injection_bandwidth, ejection_bandwidth;
	double loopback_bandwidth, loopback_latency; /* messages inside a node */
	/* loopback_by_ranks, loopback_latency_by_ranks: the loopback's rate
	 * and latency when the node holds R ranks (cs__net_loopback,
	 * cs__net_loopback_latency) */
	struct cs__by_ranks lbr, lbl;
	/* loopback_alltoall_by_ranks: the loopback's rate at R ranks when
	 * every rank has messages in flight to all the others (cs__net_loopback_load) */
	struct cs__by_ranks lba;
	/* loopback_per_rank: a rank's messages inside its node (sent and
	 * received) also share its part of the loopback, 2 x the loopback's
	 * rate / the node's ranks (cs__net_rank_copy) */
	bool loopback_per_rank;
	double latency;                   /* per message, NIC and MPI software */
	double send_overhead, recv_overhead; /* CPU seconds per message */
	double eager_limit;               /* bytes; larger messages use rendezvous */
	/* bytes: a message of at most this many (and more than 0) is no flow
	 * (run.c: its route's least equal share, the others' rates untouched;
	 * 0: every message shared) */
	double unshared_bytes;
	int32_t tx_inflight, rx_inflight; /* K per NIC; 0: unlimited */
	enum cs_send_order order;         /* PLAIN or STAGGERED */
	double blend_rate;                /* bytes of input pixels per second per core */
	/* bytes a core copies per second packing a message that is not sent in
	 * place (kernel.h's cs__wire_packed); 0: packing not charged */
	double copy_rate;
	enum cs_mapping mapping;
	uint64_t seed;
	char map_path[256];
	int32_t *map;                     /* CS_MAP_FILE: slot of each rank (node = slot / R) */
	int32_t nmap;
	/* loopback_progress = calls: a rendezvous message inside a node moves
	 * only while its sender is inside MPI (run.c); async (false): also
	 * while it computes.  Last, so that the layout before it is as it was. */
	bool progress_in_calls;
	/* blend_cost = joins: a record of k > 2 sources costs 2 (k - 1) / k
	 * times its input bytes at blend_rate (cs__blend_seconds); input
	 * (false): its input bytes alone. */
	bool blend_joins;
	/* loopback_progress = both: with progress_in_calls, such a message
	 * also moves only while its receiver is inside MPI (the copy out is
	 * the receiver's work in its calls, as the copy in is the sender's) */
	bool progress_receiver;
	/* seconds a blend record costs per run of its sources in its range,
	 * besides its bytes (cs__blend_seconds); 0: nothing */
	double blend_run_cost;
};

/* Core seconds a blend record takes that `pixels` pixels of its k sources
 * enter, bpp bytes each.  blend_rate is measured on records of two dense
 * sources (compsched-mpi calibrate's B_blend), which cost what their input
 * bytes do.  The kernel folds k sources as a tree of k - 1 two-source
 * joins (kernel.h, cs__blend), each costing about what a two-source record
 * costs per output pixel: a record of k dense sources took 1.49, 1.58 and
 * 1.77 times its input bytes' blend_rate time at k = 3, 4 and 8 on the
 * machine here, against 2 (k - 1) / k = 1.33, 1.5 and 1.75, and in runs the
 * same ratios (BENCHMARKS.md, "what a blend record costs"); on the bricks
 * the compositor's four-source records cost the same per input byte
 * whatever their overlap ("What a record costs on the bricks"), so the
 * factor goes by the sources, not by the overs.  `runs`: the runs of its
 * sources in its range (a traffic's, or k for dense sources), each
 * charged blend_run_cost: the kernel writes its output where the record's
 * pixels are, lines no prefetcher has fetched at each run's start (the
 * output is the rank's held image, cold), which blend_rate, measured
 * streaming dense sources, does not see (BENCHMARKS.md, "A record's runs"). */
static inline double cs__blend_seconds(const struct cs_platform *p, double pixels, uint32_t k,
                                       double bpp, double runs)
{
	const double w = pixels * bpp / p->blend_rate;
	return (p->blend_joins && k > 2 ? w * 2.0 * (double)(k - 1) / (double)k : w) +
	       runs * p->blend_run_cost;
}

/* Node and NIC (a topology endpoint) of every rank under the platform's
 * mapping and NIC binding, into node[N] and nic[N], with the machine's
 * node and endpoint counts; fails when the topology has too few nodes or
 * the mapping file is of another length. */
enum cs_status cs__net_map(const cs_platform *p, int32_t nranks, int32_t *node, int32_t *nic,
                           int64_t *nnodes, int64_t *nendpoints, struct cs_err *err);
/* Endpoints (NIC attachments) the topology has; cs_platform_nodes() is
 * this over nics_per_node. */
int64_t cs__net_endpoints(const cs_platform *p, int32_t nranks);

/* The machine a job of nranks ranks runs on: p itself, or for a torus of
 * blocks (torus_block), a copy whose torus is the job's block (the
 * pointers shared with p: never freed through it). */
cs_platform cs__net_job_platform(const cs_platform *p, int32_t nranks);

/* A message the model does not share (unshared_bytes): no flow, its bytes
 * at its route's least equal share, the flows around it keeping theirs;
 * the lower bound leaves its bytes out of the resources' totals. */
static inline bool cs__net_unshared(const cs_platform *p, double bytes)
{
	return p->unshared_bytes > 0 && bytes > 0 && bytes <= p->unshared_bytes;
}

/* The loopback bandwidth of a node that holds `ranks` ranks: a
 * loopback_by_ranks entry, linear in R between two, the last one beyond
 * the table, loopback_bandwidth below its first entry or without one. */
double cs__net_loopback(const cs_platform *p, int64_t ranks);
/* A message's latency inside a node of `ranks` ranks: loopback_latency_by_ranks'
 * entry, else loopback_latency. */
double cs__net_loopback_latency(const cs_platform *p, int64_t ranks);
/* With loopback_per_rank, the rate a rank's sends and receives inside a
 * node of `ranks` ranks share: each byte through shared memory is copied
 * twice (into the segment by its sender, out by its receiver), so the
 * node's `ranks` ranks together copy 2 x cs__net_loopback(); each its
 * equal part of that.  INFINITY without loopback_per_rank. */
double cs__net_rank_copy(const cs_platform *p, int64_t ranks);

/* A resource whose capacity depends on how many flows cross it: c_lo at
 * n_lo flows or fewer, c_hi at n_hi or more, linear in between. */
struct cs__load_rule {
	double n_lo, n_hi, c_lo, c_hi;
};
/* (inline: simgrid/engine.c links nothing of the library) */
static inline double cs__load_capacity(const struct cs__load_rule *r, int64_t n)
{
	const double x = (double)n;
	if (x <= r->n_lo)
		return r->c_lo;
	if (x >= r->n_hi)
		return r->c_hi;
	return r->c_lo + (x - r->n_lo) / (r->n_hi - r->n_lo) * (r->c_hi - r->c_lo);
}
/* With loopback_alltoall_by_ranks, the load rule of a node's loopback of
 * `ranks` ranks (rank_part false) or of one of its ranks' copies (true,
 * with loopback_per_rank): loopback_by_ranks' rate when the node's ranks
 * exchange in pairs (R flows on the loopback, 2 on a rank's copies),
 * loopback_alltoall_by_ranks' when each sends to all the others at once
 * (R (R - 1) and 2 (R - 1)), as calibrate measures the two (B_exchange,
 * B_alltoall).  False where the capacity is fixed: no table, fewer than
 * 3 ranks (one partner is all there is) or below the table's first entry. */
bool cs__net_loopback_load(const cs_platform *p, int64_t ranks, bool rank_part,
                           struct cs__load_rule *rule);
/* The most the loopback (rank_part false) or a rank's copies (true) can
 * move at any load: the rate a lower bound takes. */
double cs__net_loopback_peak(const cs_platform *p, int64_t ranks, bool rank_part);

/* Resources, for E endpoints and M nodes: nic-out of each endpoint [0, E),
 * nic-in [E, 2E), the loopback of each node [2E, 2E + M), its cores
 * [2E + M, 2E + 2M), with loopback_per_rank each rank's copies [2E + 2M,
 * 2E + 2M + N) (else none), then the topology's links.  With one NIC a
 * node, E = M and the four kinds are node-indexed blocks of M. */
struct cs__net_layout {
	int64_t endpoints, nodes, link0;
};
static inline int64_t cs__res_nic_out(const struct cs__net_layout *l, int64_t e)
{
	(void)l;
	return e;
}
static inline int64_t cs__res_nic_in(const struct cs__net_layout *l, int64_t e) { return l->endpoints + e; }
static inline int64_t cs__res_loop(const struct cs__net_layout *l, int64_t n) { return 2 * l->endpoints + n; }
static inline int64_t cs__res_cpu(const struct cs__net_layout *l, int64_t n) { return 2 * l->endpoints + l->nodes + n; }
static inline int64_t cs__res_rank(const struct cs__net_layout *l, int64_t r) { return 2 * l->endpoints + 2 * l->nodes + r; }
/* Links of the topology over its endpoints, their capacities and names. */
int64_t cs__net_links(const cs_platform *p, int64_t nendpoints);
double cs__net_link_capacity(const cs_platform *p, int64_t nendpoints, int64_t link);
void cs__net_link_name(const cs_platform *p, int64_t nendpoints, int64_t link, char *buf, size_t cap);
/* The links from endpoint a to endpoint b (a != b), at most CS_NET_MAX_HOPS,
 * on the topology's minimal route. */
#define CS_NET_MAX_HOPS 256
int cs__net_route(const cs_platform *p, int64_t nendpoints, int64_t a, int64_t b, int64_t *links);
/* A dragonfly's group of a endpoint, and the route from a to b through
 * group `via` (Valiant's: to via's router holding the link from a's group,
 * across via, on to b's group; via is neither a's group nor b's). */
int64_t cs__net_group(const cs_platform *p, int64_t endpoint);
int cs__net_route_via(const cs_platform *p, int64_t a, int64_t b, int64_t via, int64_t *links);
/* The intermediate group routing = valiant takes from a to b in other
 * groups: a hash of the pair, so that a pair's messages keep one route
 * (SimGrid's routes are per pair) and pairs spread over every group. */
int64_t cs__net_valiant_group(const cs_platform *p, int64_t a, int64_t b);
/* Global links of a dragonfly route (the links UGAL weighs), into out;
 * their count. */
int cs__net_global_links(const cs_platform *p, const int64_t *links, int n, int64_t *out);

/* The longest list of resources a message of this platform crosses: the
 * longest route of the topology plus the two NICs. */
int cs__net_max_path(const cs_platform *p);

/* The max-min fair flow engine (flow.c).  maxpath: the most resources a
 * flow will cross; NULL when out of memory or beyond 2^31 - 1 resources
 * (a flow's are held in 32 bits). */
typedef struct cs_flownet cs_flownet;
cs_flownet *cs__fn_new(int64_t nres, const double *capacity, int maxpath);
void cs__fn_free(cs_flownet *f);
/* A flow of `amount` units over the listed resources, at most `cap` units
 * per second (INFINITY for none), started now; returns its id or -1 when
 * out of memory.  `tag` comes back when it ends. */
int64_t cs__fn_add(cs_flownet *f, double now, const int64_t *res, int nres, double amount,
                   double cap, int64_t tag);
/* Recompute the rates the last additions and removals changed. */
bool cs__fn_update(cs_flownet *f, double now);
/* The earliest end of a running flow (INFINITY when none). */
double cs__fn_next(const cs_flownet *f);
/* Detach one flow ending at or before t; false when none.  Its tag and id
 * come back; its resources stay readable until cs__fn_release(id). */
bool cs__fn_pop(cs_flownet *f, double t, int64_t *tag, int64_t *id);
int64_t cs__fn_recomputes(const cs_flownet *f);
/* Flows refilled so far, summed over every filling of every update. */
int64_t cs__fn_visits(const cs_flownet *f);
/* A running flow's current rate (for the tests' check against a filling
 * from scratch). */
double cs__fn_rate(const cs_flownet *f, int64_t id);
/* A recomputation holding more than `fraction` of the flows in flight takes
 * in their whole connected component (0.5 unless set; above 1, never): the
 * tests check both ways against a filling from scratch.  The counts are of
 * the recomputations that did so and of all fillings (a recomputation
 * whose component grows fills more than once). */
void cs__fn_set_whole(cs_flownet *f, double fraction);
void cs__fn_counts(const cs_flownet *f, int64_t *wholes, int64_t *refills);
int64_t cs__fn_flows_on(const cs_flownet *f, int64_t res);
/* From now on resource `res`'s capacity follows `rule` by the flows on it
 * (copied); false when out of memory. */
bool cs__fn_set_rule(cs_flownet *f, int64_t res, const struct cs__load_rule *rule);
/* A flow's resources, in the flownet's buffer: valid until the next call. */
const int64_t *cs__fn_resources(const cs_flownet *f, int64_t id, int *n);
void cs__fn_release(cs_flownet *f, int64_t id);
/* A running flow off its resources from now, what it has left kept (its
 * share goes to the others at the next update), and back on them: resume
 * is false when out of memory, the flow still suspended.  Either is a no-op
 * when the flow already is so. */
void cs__fn_suspend(cs_flownet *f, double now, int64_t id);
bool cs__fn_resume(cs_flownet *f, double now, int64_t id);

/* What the rank programs (run.c) need of whatever times their flows: the
 * built-in max-min engine above, or SimGrid (simgrid/engine.c).  A flow is
 * a message over [nic-out, links..., nic-in] or [loopback] of one node, or
 * a blend on a node's shared cores [cpu] with cap 1 (one core). */
struct cs__engine {
	void *self;
	int64_t (*add)(void *self, double now, const int64_t *res, int nres, double amount,
	               double cap, int64_t tag);
	/* Move time on from `now` to the earliest flow end, or to `until`
	 * (INFINITY: until a flow ends) when none ends before; *t is the time
	 * reached, INFINITY when nothing runs and `until` is INFINITY.  False
	 * when out of memory. */
	bool (*advance)(void *self, double now, double until, double *t);
	/* Detach one flow that ended by t (see cs__fn_pop). */
	bool (*pop)(void *self, double t, int64_t *tag, int64_t *id);
	const int64_t *(*resources)(void *self, int64_t id, int *n);
	void (*release)(void *self, int64_t id);
	/* Flows running on a resource now (routing = ugal's load; NULL in an
	 * engine that cannot tell). */
	int64_t (*flows_on)(void *self, int64_t res);
	/* A running flow paused from now and resumed (loopback_progress =
	 * calls: a message whose sender computes); resume is false when out of
	 * memory. */
	void (*suspend)(void *self, double now, int64_t id);
	bool (*resume)(void *self, double now, int64_t id);
};
struct cs__engine cs__fn_engine(cs_flownet *f);

/* The SimGrid engine (simgrid/engine.c, built with -Dsimgrid as the module
 * compsched-simgrid.so, which sg_run.c loads by name: cs_simgrid_run): the machine
 * as SimGrid's XML (one host per node with its cores and one per NIC, one
 * link per NIC direction, loopback and topology link, each of zero
 * latency, and an explicit route for every pair of hosts that exchanges
 * messages), then
 * body() run inside one SimGrid actor with an engine whose flows are
 * SimGrid communications and executions.  SimGrid can be initialised once
 * per process: the caller forks first. */
struct cs__sg_machine {
	/* hosts: h < endpoints is NIC endpoint h (messages between nodes
	 * leave and arrive there); endpoints + n is node n (its cores, and
	 * its loopback's messages); with loopback_per_rank (ranks > 0)
	 * endpoints + nodes + r is rank r, where its messages inside its node
	 * leave and arrive (through its copies, the loopback, its peer's) */
	int64_t endpoints, nodes, ranks, nres;
	const double *capacity;     /* nres, as for cs__fn_new, laid out as cs__net_layout */
	/* nres or NULL: where ruled[r], r's capacity follows rule[r] by the
	 * flows on it (cs__fn_set_rule); capacity[r] is its capacity with none */
	const struct cs__load_rule *rule;
	const bool *ruled;
	int32_t cores_per_node;
	const int64_t *pair_off;    /* hosts + 1: host a's destinations */
	const int64_t *pair_dst;
	/* hosts: whether host h sends, receives or blends; only those are
	 * written (a Full zone's table is hosts^2: fat-tree 16 3's 8,192
	 * hosts made SimGrid clear 512 MiB, 4 s, for a run on 2 ranks) */
	const bool *used;
	int64_t driver; /* a used host, where the rank programs' actor runs */
	/* The resources of a message from host a to host b (a node's
	 * loopback when a == b is a node; when both are ranks, their copies
	 * and their node's loopback) into res; returns their count. */
	int (*route)(void *ctx, int64_t a, int64_t b, int64_t *res);
	void *ctx;
};
typedef enum cs_status (*cs__sg_run_fn)(const struct cs__sg_machine *m,
                                       void (*body)(void *ctx, const struct cs__engine *e),
                                       void *ctx, struct cs_err *err);
/* The module's check of the routes (cs_simgrid_cluster_routes): SimGrid's
 * own cluster of that topology ("TORUS" or "FAT_TREE", with SimGrid's
 * topo_parameters) over nnodes hosts; for every ordered pair (a, b), a !=
 * b, at [a * nnodes + b] the number of links of its route, and for the
 * torus the nodes it steps through (path[(a * nnodes + b) * maxhops + i]). */
typedef enum cs_status (*cs__sg_routes_fn)(const char *topology, const char *params,
                                          int64_t nnodes, int maxhops, int32_t *hops,
                                          int64_t *path, struct cs_err *err);
/* The interface a module was built with (its cs_simgrid_interface()): the
 * structs' sizes and a revision raised whenever the calls or the structs
 * change otherwise.  A library loads only a module of its own interface: a
 * build tree's library otherwise took the module an older `meson install`
 * had left, whose cs__sg_machine lacked a field, and crashed in it. */
#define CS__SG_REVISION 1
#define CS__SG_INTERFACE                                                      \
	((uint64_t)sizeof(struct cs__sg_machine) << 40 | (uint64_t)sizeof(struct cs__engine) << 24 | \
	 (uint64_t)CS__SG_REVISION)
typedef uint64_t (*cs__sg_interface_fn)(void);

/* The plumbing (network/sg.c, with -Dsimgrid): a symbol of the module
 * (NULL, err set, when it cannot be loaded); a child process with a pipe
 * (0 in the child, *fd its write end; the pid in the parent, *fd the read
 * end; -1 and err); the child's end, with ok false when its result did not
 * arrive; a whole buffer through the pipe, written (out) or read. */
void *cs__sg_symbol(const char *name, struct cs_err *err);
int cs__sg_spawn(int *fd, struct cs_err *err);
enum cs_status cs__sg_reap(int pid, bool ok, struct cs_err *err);
bool cs__pipe_all(int fd, void *buf, size_t len, bool out);
/* SimGrid's routes on the platform's torus or fat tree, as above, run in a
 * child process (for tests/test_network.c). */
enum cs_status cs__sg_cluster_routes(const cs_platform *p, int64_t nnodes, int maxhops,
                                     int32_t *hops, int64_t *path, struct cs_err *err);

/* cs_plan_auto_on() with its bounds (prune: pruning, untimed candidates,
 * duplicates) or without them, every candidate timed: the tests compare
 * the two choices. */
enum cs_status cs__plan_auto_on(const struct cs_plan_params *params, const struct cs_net *net,
                                const cs_platform *platform, const struct cs_time_options *o,
                                bool prune, struct cs_choice *why, cs_schedule **out,
                                struct cs_err *err);

/* Bytes a pixel takes on the wire under o: its bytes_per_pixel, else
 * those of the storage format compsched-mpi sends by default (rgba32f, as
 * the kernel defines it: kernel/formats.c). */
static inline double cs__net_pixel_bytes(const struct cs_time_options *o)
{
	return o && o->bytes_per_pixel > 0 ? o->bytes_per_pixel : (double)cs_format_bytes(CS_RGBA32F);
}

/* o's own traffic, or with layers and no traffic one counted for s into
 * *own (the caller frees it) and a copy of o that carries it in *with; o
 * itself otherwise (*own NULL). */
static inline enum cs_status cs__net_traffic(const cs_schedule *s, const struct cs_time_options *o,
                                             struct cs_time_options *with, cs_traffic **own,
                                             const struct cs_time_options **use, struct cs_err *err)
{
	*own = NULL;
	*use = o;
	if (!o || o->traffic || !o->layers)
		return CS_OK;
	enum cs_status st = cs_traffic_compute(s, o->layers, o->sim, own, err);
	if (st != CS_OK)
		return st;
	*with = *o;
	with->traffic = *own;
	*use = with;
	return CS_OK;
}

/* The same for a timing or bound, checked: with a traffic, its format's
 * bytes (a different bytes_per_pixel is refused). */
static inline enum cs_status cs__net_bpp(const struct cs_time_options *o, double *bpp,
                                         struct cs_err *err)
{
	*bpp = cs__net_pixel_bytes(o);
	if (!isfinite(*bpp))
		return cs__fail(err, CS_EINVAL, "bytes per pixel: %g is not a size", *bpp);
	if (o && o->traffic) {
		const double tb = (double)cs_traffic_bytes_per_pixel(o->traffic);
		if (o->bytes_per_pixel > 0 && o->bytes_per_pixel != tb)
			return cs__fail(err, CS_EINVAL,
			                "the traffic counts %g bytes a pixel, the timing was asked %g", tb,
			                o->bytes_per_pixel);
		*bpp = tb;
	}
	return CS_OK;
}

#endif
