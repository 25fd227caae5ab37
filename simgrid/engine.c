/* SimGrid (3.32, its C API) as the engine that times the rank programs of
 * network/run.c: the independent reference for the built-in max-min flow
 * engine.  The only file that includes SimGrid's headers.
 *
 * The machine is written as SimGrid's XML: one host per node (its cores,
 * 1e9 flop/s each, so a blend of w core-seconds is 1e9 w flops) and one per
 * NIC (where a message between nodes leaves and arrives), one link per
 * resource of network/net.h (nic-out and nic-in per NIC, the loopback per
 * node, then the topology's links) at that resource's capacity, and in a
 * Full zone an explicit route for each pair of hosts that exchanges
 * messages: nic-out, the topology's deterministic route, nic-in (a node to
 * itself: its loopback; with loopback_per_rank one host a rank too, and a
 * rank to a rank of its node: the sender's copies, the loopback, the
 * receiver's copies).  Choices, each measured here:
 *  - every link has zero latency: SimGrid's CM02/LV08 weight a flow's
 *    share by its route latency (a 1-hop and a 3-hop flow on one link split
 *    3:1), which max-min fairness of messages does not; the rank programs
 *    pay each message's latency before its flow starts, as with the flow
 *    engine;
 *  - the explicit routes and not SimGrid's TORUS/FAT_TREE clusters: those
 *    put a node's limiter link on every hop through it (a torus node is a
 *    router, so forwarded traffic would count against its NIC) and make the
 *    limiter one link for both directions, where a SeaStar or an HCA has
 *    separate injection and ejection paths;
 *  - network/model CM02 with no cross traffic (SimGrid adds 5% of a flow on
 *    its reverse route by default) and no TCP window: bandwidth-factor and
 *    latency-factor are 1, so a lone flow takes bytes / bandwidth.
 * A link with a load rule (loopback_alltoall_by_ranks) is given its new
 * bandwidth (sg_link_set_bandwidth) each time a flow joins or leaves it,
 * at that simulated instant, as the flow engine changes its capacity.
 * A flow is an actor running sg_host_sendto() (messages) or
 * sg_actor_execute() (blends on shared cores); the rank programs run in
 * one driver actor, which sleeps on a semaphore until the next event of
 * its own or the next flow end.
 *
 * Built as a module that libcompsched loads (dlopen) in the child process
 * that runs one timing, never linked into the library: libsimgrid carries
 * SMPI's MPI_* symbols, which would take the place of Open MPI's in every
 * MPI program that links libcompsched.  So this file uses nothing of the
 * library but the types and constants of net.h and the callbacks it is
 * given.
 *
 * Its second entry, cs_simgrid_cluster_routes(), loads SimGrid's own TORUS
 * or FAT_TREE cluster and reports its routes, which tests/test_network.c
 * compares with network/topology.c's (docs/network.md says where and why
 * they differ). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <simgrid/actor.h>
#include <simgrid/engine.h>
#include <simgrid/host.h>
#include <simgrid/link.h>
#include <simgrid/semaphore.h>

#include <xbt/dynar.h>

#include "sg_comm.h"
#include "net.h"

#define STRIDE (CS_NET_MAX_HOPS + 2)
#define FLOPS_PER_CORE 1e9

struct sg_flow {
	int64_t tag;
	int nres;
	bool paused;
	double amount;
	cs__sg_comm *comm; /* a message's, once its actor has started it */
	int64_t res[STRIDE];
};

/* A growable array of elements of one size. */
struct arr {
	void *data;
	size_t len, cap, elem;
};

static void *arr_push(struct arr *a)
{
	if (a->len == a->cap) {
		size_t cap = a->cap ? 2 * a->cap : 64;
		void *p = realloc(a->data, cap * a->elem);
		if (!p)
			return NULL;
		a->data = p;
		a->cap = cap;
	}
	return (char *)a->data + a->len++ * a->elem;
}

/* SimGrid is once per process, so is this. */
static struct {
	int64_t endpoints, nodes; /* the hosts: endpoints, nodes, ranks (cs__sg_machine) */
	struct arr flows; /* struct sg_flow */
	struct arr freel; /* int64_t: free flow ids */
	struct arr done;  /* int64_t: ended, not yet popped (FIFO from head) */
	size_t done_head;
	int64_t running;
	sg_sem_t wake;
	sg_host_t *host;
	/* load rules (cs__sg_machine): by resource, its flows and its link */
	const struct cs__load_rule *rule;
	const bool *ruled;
	int64_t *nflows;
	sg_link_t *link;
	bool oom;
	void (*body)(void *ctx, const struct cs__engine *e);
	void *ctx;
} G;

/* A flow joins (+1) or leaves (-1) its resources: the bandwidth of those
 * with a load rule. */
static void reload(const struct sg_flow *f, int d)
{
	for (int i = 0; G.ruled && i < f->nres; i++) {
		const int64_t r = f->res[i];
		if (!G.ruled[r])
			continue;
		G.nflows[r] += d;
		if (!G.link[r]) {
			char name[32];
			snprintf(name, sizeof name, "r%lld", (long long)r);
			G.link[r] = sg_link_by_name(name);
		}
		sg_link_set_bandwidth(G.link[r], cs__load_capacity(&G.rule[r], G.nflows[r]));
	}
}

static void flow_ended(int64_t id)
{
	G.running--;
	int64_t *p = arr_push(&G.done);
	if (!p)
		G.oom = true;
	else
		*p = id;
	sg_sem_release(G.wake);
}

/* The host of the rank whose copies are resource `res` (loopback_per_rank:
 * hosts E + M + r, resources 2E + 2M + r, cs__net_layout). */
static int64_t rank_host(int64_t res)
{
	return G.endpoints + G.nodes + res - (2 * G.endpoints + 2 * G.nodes);
}

/* A message's transfer, paused at once if it was paused before its actor
 * ran (eng_suspend), and waited on. */
static void transfer(int64_t id, sg_host_t from, sg_host_t to, double amount)
{
	cs__sg_comm *c = cs__sg_comm_start(from, to, amount);
	/* the array may have moved since this actor started */
	struct sg_flow *f = (struct sg_flow *)G.flows.data + id;
	f->comm = c;
	if (f->paused)
		cs__sg_comm_suspend(c);
	cs__sg_comm_wait(c);
	f = (struct sg_flow *)G.flows.data + id;
	f->comm = NULL;
	cs__sg_comm_free(c);
}

static void flow_actor(int argc, char **argv)
{
	(void)argc;
	(void)argv;
	const int64_t id = (int64_t)(intptr_t)sg_actor_self_get_data();
	/* copied out: the array may move while this actor waits */
	const struct sg_flow f = ((const struct sg_flow *)G.flows.data)[id];
	const int64_t E = G.endpoints, M = G.nodes, r0 = f.res[0];
	if (r0 >= 2 * E + M) {
		sg_actor_execute(f.amount * FLOPS_PER_CORE); /* a blend, on its node's host */
	} else if (r0 >= 2 * E && f.nres == 3) {
		/* loopback_per_rank: rank to rank, through their copies */
		transfer(id, G.host[rank_host(f.res[1])], G.host[rank_host(f.res[2])], f.amount);
	} else if (r0 >= 2 * E) {
		transfer(id, G.host[E + r0 - 2 * E], G.host[E + r0 - 2 * E], f.amount);
	} else {
		/* nic-out of r0 to nic-in (E + b) of b */
		transfer(id, G.host[r0], G.host[f.res[f.nres - 1] - E], f.amount);
	}
	reload(&f, -1);
	flow_ended(id);
}

static int64_t eng_add(void *self, double now, const int64_t *res, int nres, double amount,
                       double cap, int64_t tag)
{
	(void)self;
	(void)now;
	(void)cap; /* the only capped flows are blends: one core, as SimGrid's hosts do */
	int64_t id;
	if (G.freel.len) {
		id = ((int64_t *)G.freel.data)[--G.freel.len];
	} else {
		if (!arr_push(&G.flows))
			return -1;
		id = (int64_t)G.flows.len - 1;
	}
	struct sg_flow *f = (struct sg_flow *)G.flows.data + id;
	*f = (struct sg_flow){.tag = tag, .nres = nres, .amount = amount};
	memcpy(f->res, res, (size_t)nres * sizeof *res);
	G.running++;
	if (!(amount > 0)) {
		flow_ended(id);
		return id;
	}
	reload(f, +1);
	/* the actor runs where the flow starts: its NIC's host, or its node's */
	const int64_t E = G.endpoints, M = G.nodes, r0 = res[0];
	int64_t a = r0 < E ? r0 : r0 < 2 * E + M ? E + r0 - 2 * E : E + r0 - 2 * E - M;
	if (r0 >= 2 * E && r0 < 2 * E + M && nres == 3)
		a = rank_host(res[1]); /* its sender's */
	sg_actor_t act = sg_actor_init("flow", G.host[a]);
	sg_actor_set_data(act, (void *)(intptr_t)id);
	sg_actor_start_(act, flow_actor, 0, NULL);
	return id;
}

static bool eng_advance(void *self, double now, double until, double *t)
{
	(void)self;
	(void)now;
	if (G.oom)
		return false;
	if (G.done.len > G.done_head) {
		*t = simgrid_get_clock();
		return true;
	}
	if (!isfinite(until)) {
		if (G.running == 0) {
			*t = INFINITY;
			return true;
		}
		sg_sem_acquire(G.wake);
		sg_actor_yield(); /* let the other flows ending now report */
		*t = simgrid_get_clock();
		return !G.oom;
	}
	const double delta = until - simgrid_get_clock();
	/* sg_sem_acquire_timeout(s, 0) waits for a release: never ask it */
	if (delta <= 0 || sg_sem_acquire_timeout(G.wake, delta) != 0)
		*t = until; /* the event's own time, not the clock's rounding of it */
	else {
		sg_actor_yield();
		*t = simgrid_get_clock();
	}
	return !G.oom;
}

static bool eng_pop(void *self, double t, int64_t *tag, int64_t *id)
{
	(void)self;
	(void)t; /* what ended, ended by now */
	if (G.done.len == G.done_head) {
		G.done.len = G.done_head = 0;
		return false;
	}
	*id = ((const int64_t *)G.done.data)[G.done_head++];
	*tag = ((const struct sg_flow *)G.flows.data)[*id].tag;
	return true;
}

static const int64_t *eng_resources(void *self, int64_t id, int *n)
{
	(void)self;
	const struct sg_flow *f = (const struct sg_flow *)G.flows.data + id;
	*n = f->nres;
	return f->res;
}

static void eng_release(void *self, int64_t id)
{
	(void)self;
	int64_t *p = arr_push(&G.freel);
	if (!p)
		G.oom = true;
	else
		*p = id;
}

/* A message whose sender computes (loopback_progress = calls): its
 * transfer suspended, or (its actor not yet run) started suspended. */
static void eng_suspend(void *self, double now, int64_t id)
{
	(void)self;
	(void)now;
	struct sg_flow *f = (struct sg_flow *)G.flows.data + id;
	if (f->paused)
		return;
	f->paused = true;
	reload(f, -1);
	if (f->comm)
		cs__sg_comm_suspend(f->comm);
}

static bool eng_resume(void *self, double now, int64_t id)
{
	(void)self;
	(void)now;
	struct sg_flow *f = (struct sg_flow *)G.flows.data + id;
	if (!f->paused)
		return true;
	f->paused = false;
	reload(f, +1);
	if (f->comm)
		cs__sg_comm_resume(f->comm);
	return true;
}

static void driver(int argc, char **argv)
{
	(void)argc;
	(void)argv;
	G.wake = sg_sem_init(0);
	const struct cs__engine e = {NULL,        eng_add, eng_advance, eng_pop,   eng_resources,
	                             eng_release, NULL,    eng_suspend, eng_resume};
	G.body(G.ctx, &e);
}

/* The machine, into an open file. */
static bool write_machine(FILE *f, const void *ctx)
{
	const struct cs__sg_machine *m = ctx;
	fprintf(f, "<?xml version='1.0'?>\n"
	           "<!DOCTYPE platform SYSTEM \"https://simgrid.org/simgrid.dtd\">\n"
	           "<platform version=\"4.1\">\n<zone id=\"machine\" routing=\"Full\">\n");
	const int64_t E = m->endpoints, M = m->nodes;
	for (int64_t h = 0; h < E + M + m->ranks; h++)
		if (m->used[h])
			fprintf(f, "<host id=\"h%lld\" speed=\"%.17gf\" core=\"%d\"/>\n", (long long)h,
			        FLOPS_PER_CORE, h >= E && h < E + M ? (int)m->cores_per_node : 1);
	for (int64_t r = 0; r < m->nres; r++) {
		if (r >= 2 * E + M && r < 2 * E + 2 * M)
			continue; /* the cores are the hosts' */
		fprintf(f, "<link id=\"r%lld\" bandwidth=\"%.17gBps\" latency=\"0s\"/>\n", (long long)r,
		        m->capacity[r]);
	}
	int64_t res[STRIDE];
	for (int64_t a = 0; a < E + M + m->ranks; a++)
		for (int64_t i = m->pair_off[a]; i < m->pair_off[a + 1]; i++) {
			const int64_t b = m->pair_dst[i];
			const int n = m->route(m->ctx, a, b, res);
			fprintf(f, "<route src=\"h%lld\" dst=\"h%lld\" symmetrical=\"NO\">", (long long)a,
			        (long long)b);
			for (int k = 0; k < n; k++)
				fprintf(f, "<link_ctn id=\"r%lld\"/>", (long long)res[k]);
			fprintf(f, "</route>\n");
		}
	fprintf(f, "</zone>\n</platform>\n");
	return !ferror(f);
}

static enum cs_status fail(struct cs_err *err, enum cs_status st, const char *what,
                           const char *path)
{
	err->status = st;
	snprintf(err->msg, sizeof err->msg, "SimGrid: %s%.400s", what, path);
	return st;
}

static const char *const sg_args[] = {
	"compsched",
	"--log=root.thres:critical",
	"--cfg=network/model:CM02",
	"--cfg=network/crosstraffic:0",
	"--cfg=network/TCP-gamma:0",
	/* the actors are small: no 8 MiB stacks to map and unmap per flow */
	"--cfg=contexts/stack-size:256",
#if defined(__SANITIZE_ADDRESS__)
	/* AddressSanitizer follows threads, not SimGrid's own stack switches */
	"--cfg=contexts/factory:thread",
#endif
};

/* Hosts PREFIX0 .. PREFIX(count-1) of the loaded platform, in a new array
 * (NULL for one the platform does not have). */
static sg_host_t *hosts(const char *prefix, int64_t count)
{
	sg_host_t *h = malloc((size_t)(count ? count : 1) * sizeof *h);
	for (int64_t a = 0; h && a < count; a++) {
		char name[32];
		snprintf(name, sizeof name, "%s%lld", prefix, (long long)a);
		h[a] = sg_host_by_name(name);
	}
	return h;
}

static void sg_start(void)
{
	char *argv[sizeof sg_args / sizeof *sg_args + 1];
	memcpy(argv, sg_args, sizeof sg_args);
	argv[sizeof sg_args / sizeof *sg_args] = NULL;
	int argc = (int)(sizeof sg_args / sizeof *sg_args);
	simgrid_init(&argc, argv);
}

/* SimGrid started on the platform write() gives, through a temporary
 * file (SimGrid reads its platform from a file named *.xml). */
static enum cs_status start(bool (*write)(FILE *f, const void *ctx), const void *ctx,
                            struct cs_err *err);

/* The module's check of routes (cs__sg_routes_fn): looked up by name. */
__attribute__((visibility("default"))) enum cs_status
cs_simgrid_cluster_routes(const char *topology, const char *params, int64_t nnodes, int maxhops,
                          int32_t *hops, int64_t *path, struct cs_err *err);

struct cluster {
	const char *topology, *params;
	int64_t nnodes;
};

static bool write_cluster(FILE *f, const void *ctx)
{
	const struct cluster *c = ctx;
	fprintf(f, "<?xml version='1.0'?>\n"
	           "<!DOCTYPE platform SYSTEM \"https://simgrid.org/simgrid.dtd\">\n"
	           "<platform version=\"4.1\">\n"
	           "<cluster id=\"c\" prefix=\"n\" suffix=\"\" radical=\"0-%lld\" speed=\"1f\" "
	           "bw=\"1e9Bps\" lat=\"0s\" topology=\"%s\" topo_parameters=\"%s\" "
	           "sharing_policy=\"SPLITDUPLEX\"/>\n</platform>\n",
	        (long long)c->nnodes - 1, c->topology, c->params);
	return !ferror(f);
}

enum cs_status cs_simgrid_cluster_routes(const char *topology, const char *params, int64_t nnodes,
                                         int maxhops, int32_t *hops, int64_t *path,
                                         struct cs_err *err)
{
	const struct cluster c = {topology, params, nnodes};
	enum cs_status st = start(write_cluster, &c, err);
	if (st != CS_OK)
		return st;
	sg_host_t *h = hosts("n", nnodes);
	if (!h)
		return fail(err, CS_ENOMEM, "out of memory", "");
	const bool torus = strcmp(topology, "TORUS") == 0;
	xbt_dynar_t links = xbt_dynar_new(sizeof(sg_link_t), NULL);
	for (int64_t a = 0; a < nnodes; a++)
		for (int64_t b = 0; b < nnodes; b++) {
			if (a == b)
				continue;
			xbt_dynar_reset(links);
			sg_host_get_route(h[a], h[b], links);
			const int64_t k = a * nnodes + b;
			const unsigned long n = xbt_dynar_length(links);
			hops[k] = (int32_t)n;
			for (unsigned long i = 0; torus && path && i < n && i < (unsigned long)maxhops; i++) {
				/* "c_link_from_X_to_Y_UP": X to Y; _DOWN: Y to X */
				const char *nm = sg_link_get_name(xbt_dynar_get_as(links, i, sg_link_t));
				long long x = -1, y = -1;
				char dirn[8] = "";
				if (sscanf(nm, "c_link_from_%lld_to_%lld_%7s", &x, &y, dirn) == 3)
					path[k * maxhops + (int64_t)i] = strcmp(dirn, "UP") == 0 ? y : x;
				else
					path[k * maxhops + (int64_t)i] = -1;
			}
		}
	xbt_dynar_free(&links);
	free(h);
	return CS_OK;
}

/* The interface this module was built with, which the library checks
 * before it calls anything else (network/net.h, CS__SG_INTERFACE). */
__attribute__((visibility("default"))) uint64_t cs_simgrid_interface(void);
uint64_t cs_simgrid_interface(void) { return CS__SG_INTERFACE; }

/* The module's one entry (cs__sg_run_fn): looked up by name. */
__attribute__((visibility("default"))) enum cs_status
cs_simgrid_run(const struct cs__sg_machine *m, void (*body)(void *ctx, const struct cs__engine *e),
               void *ctx, struct cs_err *err);
enum cs_status
cs_simgrid_run(const struct cs__sg_machine *m, void (*body)(void *ctx, const struct cs__engine *e),
               void *ctx, struct cs_err *err)
{
	enum cs_status st = start(write_machine, m, err);
	if (st != CS_OK)
		return st;
	G.endpoints = m->endpoints;
	G.nodes = m->nodes;
	G.flows.elem = sizeof(struct sg_flow);
	G.freel.elem = G.done.elem = sizeof(int64_t);
	G.host = hosts("h", m->endpoints + m->nodes + m->ranks);
	if (!G.host)
		return fail(err, CS_ENOMEM, "out of memory", "");
	if (m->ruled) {
		G.rule = m->rule;
		G.ruled = m->ruled;
		G.nflows = calloc((size_t)m->nres, sizeof *G.nflows);
		G.link = calloc((size_t)m->nres, sizeof *G.link);
		if (!G.nflows || !G.link)
			return fail(err, CS_ENOMEM, "out of memory", "");
	}
	G.body = body;
	G.ctx = ctx;
	sg_actor_create("ranks", G.host[m->driver], driver, 0, NULL);
	simgrid_run();
	/* SimGrid cannot be started twice in a process, but the arrays are
	 * this run's: freed here, not left to the process's exit */
	const bool oom = G.oom;
	free(G.flows.data);
	free(G.freel.data);
	free(G.done.data);
	free(G.host);
	free(G.nflows);
	free(G.link);
	G.flows = G.freel = G.done = (struct arr){0};
	G.host = NULL;
	G.nflows = NULL;
	G.link = NULL;
	if (oom)
		return fail(err, CS_ENOMEM, "out of memory timing the schedule", "");
	return CS_OK;
}

static enum cs_status start(bool (*write)(FILE *f, const void *ctx), const void *ctx,
                            struct cs_err *err)
{
	const char *tmp = getenv("TMPDIR");
	char dir[4000], path[4096];
	snprintf(dir, sizeof dir, "%s/compsched-simgrid-XXXXXX", tmp && *tmp ? tmp : "/tmp");
	if (!mkdtemp(dir))
		return fail(err, CS_EIO, "cannot create a directory ", dir);
	snprintf(path, sizeof path, "%s/platform.xml", dir);
	FILE *f = fopen(path, "w");
	bool ok = f && write(f, ctx);
	if (f && fclose(f) != 0)
		ok = false;
	if (ok) {
		sg_start();
		simgrid_load_platform(path);
	}
	unlink(path);
	rmdir(dir);
	return ok ? CS_OK : fail(err, CS_EIO, "cannot write the platform file ", path);
}
