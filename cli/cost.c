/* compsched cost: the paper's cost model (section 4.1) of one schedule,
 * per stage and in total, or of one rank (--rank). */
#include <getopt.h>
#include <inttypes.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <compsched/compsched.h>

#include "cli.h"
#include "output.h"
#include "plan.h"

static const char *cost_help =
	"usage: compsched cost FILE|- [MODEL]\n"
	"       compsched cost -a ALGO -n N -p PIXELS [--order ORDER] [--k LIST | --k-target K\n"
	"                      --k-rule RULE] [MODEL]   (radix-k's options: `compsched plan --help`)\n"
	"Per-stage cost table and totals of the paper's model (section 4.1).\n"
	"--rank R prints rank R's own costs per stage instead, and its equation 8 time.\n"
	"-a auto plans the algorithm with the lowest predicted T_comp under MODEL and\n"
	"says why (--explain: every candidate and its predicted time; --platform P:\n"
	"choose by the simulated time on P, as `compsched plan` says; with --scene\n"
	"NAME or --images DIR too, at what each candidate sends for those images).\n" MODEL_HELP;

/* cost --rank: the slice's own rank, row by row (its costs are exact on
 * the slice: all its records are there). */
static int print_rank_cost(const cs_schedule *s, const cs_cost *cost, const struct cs_net *net)
{
	const int32_t r = cs_schedule_slice_rank(s);
	const double p = (double)cs_schedule_pixels(s);
	printf("%s, rank %d of %d (depth %d), %" PRId64 " pixels (%" PRId64 "x%" PRId64 ")\n",
	       cs_schedule_algorithm(s), (int)r, (int)cs_schedule_ranks(s),
	       (int)cs_schedule_depth(s, r), cs_schedule_pixels(s), cs_schedule_width(s),
	       cs_schedule_height(s));
	printf("%5s %6s %6s %6s %9s %11s %11s %11s %11s\n", "stage", "sends", "recvs", "blends",
	       "partners", "psend/P", "precv/P", "psendrecv/P", "pblend/P");
	int64_t nsr = 0, psr = 0, pb = 0;
	for (int32_t i = 1; i <= cs_schedule_stages(s); i++) {
		const struct cs_rank_stage q = cs_schedule_rank(s, i, r);
		const struct cs_rank_cost *rc = &cs_cost_stage_ranks(cost, i)[r];
		const int32_t partners = rc->nsend > rc->nrecv ? rc->nsend : rc->nrecv;
		const int64_t m = rc->psend > rc->precv ? rc->psend : rc->precv;
		printf("%5d %6zu %6zu %6zu %9d %11.6f %11.6f %11.6f %11.6f\n", (int)i, q.nsends,
		       q.nrecvs, q.nblends, (int)partners, (double)rc->psend / p, (double)rc->precv / p,
		       (double)m / p, (double)rc->pblend / p);
		nsr += partners;
		psr += m;
		pb += rc->pblend;
	}
	printf("Nsendrecv %" PRId64 "   Psendrecv %.6f P   Pblend %.6f P\n", nsr, (double)psr / p,
	       (double)pb / p);
	printf("model: l_sendrecv %g s, B_sendrecv %g B/s, B_blend %g B/s, %g bytes/pixel\n",
	       net->latency, net->bandwidth, net->blend_rate, net->bytes_per_pixel);
	printf("T_comp of rank %d (equation 8) %.6f s\n", (int)r, cs_cost_rank_time(cost, r, net));
	return fflush(stdout) == 0 ? 0 : write_failed(NULL);
}

int cmd_cost(int argc, char **argv)
{
	struct plan_args a = {0};
	const char *file = NULL;
	int rc = get_plan_opts(argc, argv, &a, cost_help, true, &file);
	if (rc)
		return rc < 0 ? 0 : rc;
	if (a.output)
		return fail("cost prints to standard output; -o does not apply");
	const struct cs_net net = a.net;
	cs_schedule *s = NULL;
	if (file && (a.algorithm || a.ranks || a.pixels || a.order || a.k || a.k_target || a.k_rule ||
	             a.explain))
		return fail("give either a schedule FILE or -a/-n/-p, not both");
	if ((rc = file ? load_arg(file, &s) : make_schedule(&a, stdout, &s)) ||
	    (rc = slice_arg(a.rank, &s)))
		return rc;
	struct cs_err err;
	cs_cost *cost;
	struct cs_prediction pr;
	if (cs_cost_create(s, &cost, &err) != CS_OK) {
		cs_schedule_free(s);
		return fail_err(&err);
	}
	if (cs_cost_predict(cost, &net, &pr, &err) != CS_OK) {
		cs_cost_free(cost);
		cs_schedule_free(s);
		return fail_err(&err);
	}
	if (cs_schedule_slice_rank(s) >= 0) { /* --rank, or a slice's file */
		rc = print_rank_cost(s, cost, &net);
		cs_cost_free(cost);
		cs_schedule_free(s);
		return rc;
	}
	const double p = (double)cs_schedule_pixels(s);
	printf("%s, %d ranks, %" PRId64 " pixels (%" PRId64 "x%" PRId64 ")\n", cs_schedule_algorithm(s),
	       (int)cs_schedule_ranks(s), cs_schedule_pixels(s), cs_schedule_width(s),
	       cs_schedule_height(s));
	printf("%5s %9s %6s %6s %9s %11s %11s %11s %11s\n", "stage", "messages", "nsend", "nrecv",
	       "partners", "psend/P", "precv/P", "psendrecv/P", "pblend/P");
	const struct cs_cost_totals *t = cs_cost_totals(cost);
	for (int32_t i = 1; i <= t->stages; i++) {
		const struct cs_stage_cost *sc = cs_cost_stage(cost, i);
		printf("%5d %9zu %6d %6d %9d %11.6f %11.6f %11.6f %11.6f\n", (int)i, sc->messages,
		       (int)sc->max_nsend, (int)sc->max_nrecv, (int)sc->max_partners,
		       (double)sc->max_psend / p, (double)sc->max_precv / p,
		       (double)sc->max_psendrecv / p, (double)sc->max_pblend / p);
	}
	printf("per-stage maxima are over ranks; totals sum them over stages (equation 9)\n");
	printf("Nsendrecv %" PRId64 "   Psendrecv %.6f P   Pblend %.6f P\n", t->nsendrecv,
	       (double)t->psendrecv / p, (double)t->pblend / p);
	printf("busiest rank: Nsendrecv %" PRId64 "   Psendrecv %.6f P   Pblend %.6f P\n",
	       t->rank_nsendrecv, (double)t->rank_psendrecv / p, (double)t->rank_pblend / p);
	printf("network: %zu messages, %.6f P moved in all\n", t->messages,
	       (double)t->pixels_moved / p);
	printf("model: l_sendrecv %g s, B_sendrecv %g B/s, B_blend %g B/s, %g bytes/pixel\n",
	       net.latency, net.bandwidth, net.blend_rate, net.bytes_per_pixel);
	printf("T_comp (equation 10) %.6f s = latency %.6f + transfer %.6f + blend %.6f\n", pr.t_comp,
	       pr.t_latency, pr.t_transfer, pr.t_blend);
	printf("T_comp of the slowest rank (equation 8) %.6f s\n", pr.t_comp_rank);
	cs_cost_free(cost);
	cs_schedule_free(s);
	return fflush(stdout) == 0 ? 0 : write_failed(NULL);
}
