/* cs_time_schedule()'s SimGrid engine (run.h): the same rank programs and
 * event loop as the flow engine, with SimGrid timing the flows.  SimGrid
 * runs once per process, so each timing forks a child (sg.c spawns and
 * reaps it) that writes the machine SimGrid is to model, runs the loop and
 * sends its results back through a pipe.  Built with SimGrid only. */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "run.h"

static int sg_route(void *ctx, int64_t a, int64_t b, int64_t *res)
{
	const struct sim *S = ctx;
	if (a >= S->nendpoints + S->nnodes) {
		const int64_t r = a - S->nendpoints - S->nnodes, d = b - S->nendpoints - S->nnodes;
		res[0] = cs__res_loop(&S->lay, S->node[r]);
		res[1] = cs__res_rank(&S->lay, r);
		res[2] = cs__res_rank(&S->lay, d);
		return 3;
	}
	if (a >= S->nendpoints) {
		res[0] = cs__res_loop(&S->lay, a - S->nendpoints);
		return 1;
	}
	return cs__run_nic_resources(S, a, b, res);
}

static void sg_body(void *ctx, const struct cs__engine *e) { cs__run_loop(ctx, e); }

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
	       cs__pipe_all(fd, S->rs, (size_t)S->n * sizeof *S->rs, out) &&
	       (!S->t->msgs ||
	        cs__pipe_all(fd, S->t->msgs, (size_t)S->t->nmsgs * sizeof *S->t->msgs, out));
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
enum cs_status cs__run_simgrid(struct sim *S, struct cs_err *err)
{
	/* the hosts, as cs__sg_machine has them */
	const int64_t R = S->p->loopback_per_rank ? S->n : 0, H = S->nendpoints + S->nnodes + R;
	int64_t *pr = malloc((size_t)(S->nm ? S->nm : 1) * 2 * sizeof *pr);
	int64_t *off = calloc((size_t)H + 1, sizeof *off);
	bool *used = calloc((size_t)H, sizeof *used);
	if (!pr || !off || !used) {
		free(pr);
		free(off);
		free(used);
		return cs__fail(err, CS_ENOMEM, "out of memory writing the SimGrid platform");
	}
	/* the host pairs that exchange messages, each once, by source: NIC to
	 * NIC between nodes, a node to itself inside one (rank to rank with
	 * loopback_per_rank) */
	const int64_t rank0 = S->nendpoints + S->nnodes;
	for (int64_t i = 0; i < S->nm; i++) {
		const struct msg *m = &S->m[i];
		pr[2 * i] = !m->intra ? S->nic[m->src] : R ? rank0 + m->src : S->nendpoints + S->node[m->src];
		pr[2 * i + 1] = !m->intra ? S->nic[m->dst] : R ? rank0 + m->dst : S->nendpoints + S->node[m->dst];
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
		used[pr[2 * i]] = used[pr[2 * i + 1]] = true;
		pr[i] = pr[2 * i + 1]; /* in place: i <= 2i + 1 */
	}
	/* the nodes' hosts blend (and host the driver: rank 0's node) */
	for (int64_t r = 0; r < S->n; r++)
		used[S->nendpoints + S->node[r]] = true;
	for (int64_t a = 0; a < H; a++)
		off[a + 1] += off[a];
	struct cs__sg_machine mc = {
		.endpoints = S->nendpoints, .nodes = S->nnodes, .ranks = R, .nres = S->nres,
		.capacity = S->capacity, .rule = S->rule, .ruled = S->ruled,
		.cores_per_node = S->p->cores_per_node, .pair_off = off, .pair_dst = pr, .used = used,
		.route = sg_route, .ctx = S, .driver = S->nendpoints + S->node[0],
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
	free(used);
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
