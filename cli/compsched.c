/* compsched: the command-line tool.  Thin: it parses arguments, calls the
 * library through its public headers, and prints.  Bad input exits with
 * status 2 and one line on stderr; nothing partial lands under an output
 * name. */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#if defined(__GLIBC__) || defined(__linux__)
#include <malloc.h>
#endif
#include <math.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <compsched/compsched.h>

#include "cli.h"
#include "output.h"

/* ---- plan ------------------------------------------------------------- */

static const char *plan_help =
	"usage: compsched plan -a ALGO -n N -p PIXELS [--order ORDER] [-o FILE]\n"
	"Print the schedule of ALGO for N ranks and PIXELS (WxH or a count) as JSON.\n"
	"  -a, --algorithm ALGO  see `compsched algorithms`; auto picks the one with the\n"
	"                        lowest predicted T_comp under MODEL and says why on stderr\n"
	"  -n, --ranks N         1..1048576\n"
	"  -p, --pixels PIXELS   WxH (scanline order) or a pixel count\n"
	"      --order ORDER     visibility order front to back: front (default: rank 0\n"
	"                        in front), reverse, or a comma list of all N ranks\n"
	"  -o, --output FILE     write FILE (whole or not at all) instead of stdout\n"
	"      --k LIST          radix-k: the factors per round, e.g. 8,8,4 (product N)\n"
	"      --k-target K      radix-k: factor N near K (default 8)\n"
	"      --k-rule RULE     radix-k: how to factor N near K: minigraphics (default:\n"
	"                        the target, else the largest divisor below it, else the\n"
	"                        smallest above) or icet (IceT's: the divisor nearest K\n"
	"                        in [2, 2K), else one round of what remains)\n"
	"      --explain         with -a auto: every candidate and its predicted time\n"
	"      --rank R          print only rank R's slice (its messages, blends, groups\n"
	"                        and final pieces, with \"slice\": R; README, format)\n"
	"      --platform P      with -a auto: choose by the simulated time on platform P\n"
	"                        (`compsched time`), equation 10 shown beside it; also\n"
	"                        --engine, --ranks-per-node, --mapping, --send-order, --set\n"
	MODEL_HELP;

struct plan_args {
	const char *algorithm, *pixels, *order, *output, *ranks, *k, *k_target, *k_rule, *rank;
	struct cs_net net;
	bool model, explain; /* a MODEL option or --explain was given */
	struct platform_args pa; /* -a auto --platform: choose by simulated time */
};


static int get_plan_opts(int argc, char **argv, struct plan_args *a, const char *help,
                         bool file_ok, const char **file)
{
	static const struct option opts[] = {
		{"algorithm", required_argument, NULL, 'a'}, {"ranks", required_argument, NULL, 'n'},
		{"pixels", required_argument, NULL, 'p'},    {"order", required_argument, NULL, 'O'},
		{"output", required_argument, NULL, 'o'},    {"help", no_argument, NULL, 'h'},
		{"k", required_argument, NULL, 'K'},         {"k-target", required_argument, NULL, 'T'},
		{"k-rule", required_argument, NULL, 'U'},
		MODEL_OPTIONS,                               {"explain", no_argument, NULL, 'E'},
		{"rank", required_argument, NULL, 'W'},      PLATFORM_OPTIONS,
		{NULL, 0, NULL, 0}};
	int c;
	a->net = cs_net_default();
	opterr = 0;
	optind = 1;
	while ((c = getopt_long(argc, argv, ":a:n:p:o:h", opts, NULL)) != -1) {
		switch (c) {
		case 'a': a->algorithm = optarg; break;
		case 'n': a->ranks = optarg; break;
		case 'p': a->pixels = optarg; break;
		case 'O': a->order = optarg; break;
		case 'o': a->output = optarg; break;
		case 'K': a->k = optarg; break;
		case 'T': a->k_target = optarg; break;
		case 'U': a->k_rule = optarg; break;
		case 'E': a->explain = true; break;
		case 'W': a->rank = optarg; break;
		case 'L':
		case 'B':
		case 'R':
		case 'b':
			a->model = true;
			if (parse_model_opt(c, optarg, &a->net))
				return 2;
			break;
		PLATFORM_CASES:
			if (parse_platform_opt(c, optarg, &a->pa))
				return 2;
			break;
		case 'h': fputs(help, stdout); return -1;
		case ':': return fail("option %s needs a value; see --help", argv[optind - 1]);
		default: return fail("unknown option %s; see --help", argv[optind - 1]);
		}
	}
	if ((a->pa.nsets || a->pa.engine) && !a->pa.platform)
		return fail("platform overrides need --platform; see --help");
	if (a->pa.platform && (!a->algorithm || strcmp(a->algorithm, "auto") != 0))
		return fail("--platform applies to -a auto only");
	if (file_ok && optind < argc)
		*file = argv[optind++];
	if (optind < argc)
		return fail("unexpected argument '%s'; see --help", argv[optind]);
	return 0;
}

/* radix-k's --k LIST (factors, each 2..N) and --k-target K */
static int parse_k(const struct plan_args *a, struct cs_plan_params *p, int32_t **k)
{
	*k = NULL;
	struct cs_err e;
	if (opt_k_given(a->algorithm, a->k, a->k_target, a->k_rule, &e))
		return fail_err(&e);
	if (a->k_rule && opt_k_rule(a->k_rule, &p->k_rule, &e))
		return fail_err(&e);
	if (a->k_target) {
		int64_t v;
		if (!parse_i64(a->k_target, 2, CS_MAX_RANKS, &v))
			return fail("--k-target: '%s' is not an integer in 2..%d", a->k_target,
			            (int)CS_MAX_RANKS);
		p->k_target = (int32_t)v;
	}
	if (!a->k)
		return 0;
	if (!(*k = malloc(CS_RADIX_K_MAX_FACTORS * sizeof **k)))
		return fail("out of memory");
	size_t nk;
	if (opt_factors(a->k, *k, &nk, &e)) {
		free(*k);
		*k = NULL;
		return fail_err(&e);
	}
	p->k = *k;
	p->nk = nk;
	return 0;
}

/* say: where -a auto's reason goes (NULL: nowhere) */
static int make_schedule(const struct plan_args *a, FILE *say, cs_schedule **s)
{
	if (!a->algorithm)
		return fail("-a ALGO is required; see `compsched algorithms`");
	if (a->explain && strcmp(a->algorithm, "auto") != 0)
		return fail("--explain applies to -a auto only");
	int32_t n;
	int64_t w, h;
	int32_t *order, *k;
	int rc = parse_plan(a->ranks, a->pixels, a->order, &n, &w, &h, &order);
	if (rc)
		return rc;
	struct cs_plan_params p = {.algorithm = a->algorithm, .ranks = n, .width = w, .height = h,
		.order = order};
	if ((rc = parse_k(a, &p, &k))) {
		free(order);
		return rc;
	}
	rc = plan_with(&p, &a->net, &a->pa, say, a->explain, s);
	free(order);
	free(k);
	return rc;
}

/* --rank R: replace *s by rank R's slice (on failure *s is freed). */
static int slice_arg(const char *rank, cs_schedule **s)
{
	if (!rank)
		return 0;
	int64_t r;
	const int32_t n = cs_schedule_ranks(*s);
	if (!parse_i64(rank, 0, n - 1, &r)) {
		cs_schedule_free(*s);
		*s = NULL;
		return fail("--rank: '%s' is not a rank of 0..%d", rank, (int)n - 1);
	}
	struct cs_err err;
	cs_schedule *t;
	enum cs_status st = cs_schedule_slice(*s, (int32_t)r, &t, &err);
	cs_schedule_free(*s);
	*s = st == CS_OK ? t : NULL;
	return st == CS_OK ? 0 : fail_err(&err);
}

static int cmd_plan(int argc, char **argv)
{
	struct plan_args a = {0};
	int rc = get_plan_opts(argc, argv, &a, plan_help, false, NULL);
	if (rc)
		return rc < 0 ? 0 : rc;
	if (a.model && (!a.algorithm || strcmp(a.algorithm, "auto") != 0))
		return fail("MODEL options apply to -a auto only");
	cs_schedule *s = NULL;
	if ((rc = make_schedule(&a, stderr, &s)) || (rc = slice_arg(a.rank, &s)))
		return rc;
	struct output o;
	if (!output_open(&o, a.output)) {
		cs_schedule_free(s);
		return write_failed(a.output);
	}
	struct cs_err err;
	enum cs_status st = cs_schedule_write_json(s, o.f, &err);
	cs_schedule_free(s);
	if (st != CS_OK) {
		output_abort(&o);
		return fail_err(&err);
	}
	return output_commit(&o) ? 0 : write_failed(a.output);
}

/* ---- validate --------------------------------------------------------- */

static const char *validate_help =
	"usage: compsched validate FILE|-\n"
	"Load a schedule and check every rule of the format; print a one-line\n"
	"summary and exit 0, or name the first offending field and exit 2.\n";

static int load_arg(const char *file, cs_schedule **s)
{
	if (!file)
		return fail("a schedule FILE (or - for standard input) is required");
	return load_checked(file, s);
}

static int cmd_validate(int argc, char **argv)
{
	struct plan_args a = {0};
	const char *file = NULL;
	int rc = get_plan_opts(argc, argv, &a, validate_help, true, &file);
	if (rc)
		return rc < 0 ? 0 : rc;
	if (a.algorithm || a.ranks || a.pixels || a.order || a.output || a.k || a.k_target ||
	    a.k_rule || a.model || a.explain || a.pa.platform || a.rank)
		return fail("validate takes only a FILE; see --help");
	cs_schedule *s;
	if ((rc = load_arg(file, &s)))
		return rc;
	size_t nm = 0;
	for (int32_t i = 1; i <= cs_schedule_stages(s); i++) {
		size_t c;
		cs_schedule_messages(s, i, &c);
		nm += c;
	}
	printf("%s: valid %s schedule, %d ranks, %" PRId64 " pixels, %d stages, %zu messages\n",
	       strcmp(file, "-") ? file : "stdin", cs_schedule_algorithm(s), (int)cs_schedule_ranks(s),
	       cs_schedule_pixels(s), (int)cs_schedule_stages(s), nm);
	cs_schedule_free(s);
	return 0;
}

/* ---- cost ------------------------------------------------------------- */

static const char *cost_help =
	"usage: compsched cost FILE|- [MODEL]\n"
	"       compsched cost -a ALGO -n N -p PIXELS [--order ORDER] [--k LIST | --k-target K\n"
	"                      --k-rule RULE] [MODEL]   (radix-k's options: `compsched plan --help`)\n"
	"Per-stage cost table and totals of the paper's model (section 4.1).\n"
	"--rank R prints rank R's own costs per stage instead, and its equation 8 time.\n"
	"-a auto plans the algorithm with the lowest predicted T_comp under MODEL and\n"
	"says why (--explain: every candidate and its predicted time; --platform P:\n"
	"choose by the simulated time on P, as `compsched plan` says).\n" MODEL_HELP;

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

static int cmd_cost(int argc, char **argv)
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

/* ---- sweep ------------------------------------------------------------ */

static const char *sweep_help =
	"usage: compsched sweep -a ALGO[,ALGO...] -n A..B -p PIXELS [--format tsv|csv]\n"
	"                       [-o FILE] [--summary]\n"
	"One header row, then one row per algorithm and N.  A rank count an algorithm\n"
	"cannot plan (binary-swap and a non-power of two) is skipped in a range and\n"
	"refused when it is the only one.  psendrecv and pblend are multiples of P.\n"
	"  --summary  print per-algorithm figures: max and mean of psendrecv and\n"
	"             pblend; the mean of nsendrecv over ceil(log2 N), as the paper's\n"
	"             Table 1 and Figure 7 write it, and over the stage count\n"
	"             floor(log2 N); the share of per-stage partner maxima.  With -o\n"
	"             the table goes to FILE and the summary to stdout; without -o\n"
	"             only the summary is printed\n"
	"With --platform P each schedule is also timed on the modeled machine P\n"
	"(`compsched time`, free running, 16 bytes per pixel): columns t_sim and\n"
	"t_bound, its lower bound.  A schedule of more than 4194304 messages is not\n"
	"timed (t_sim -), one of more than 16777216 not planned either: its columns\n"
	"but messages (estimated) and t_bound are -.\n"
	PLATFORM_HELP;

struct summary {
	const char *algorithm;
	struct cs_sweep_stats st;
};

void print_sweep_stats(const char *algorithm, const struct cs_sweep_stats *u, int32_t lo,
                       int32_t hi, int64_t pixels)
{
	printf("%s, N = %d..%d, P = %" PRId64 ": %d schedules with at least one stage\n", algorithm,
	       (int)lo, (int)hi, pixels, (int)u->count);
	if (u->count == 0)
		return;
	printf("  psendrecv: max %.4f P (N = %d), mean %.4f P\n", u->psr_max, (int)u->psr_at,
	       u->psr_sum / u->count);
	printf("  pblend:    max %.4f P (N = %d), mean %.4f P\n", u->pb_max, (int)u->pb_at,
	       u->pb_sum / u->count);
	printf("  nsendrecv: max %" PRId64 " (N = %d), mean %.4f x ceil(log2 N) (%.4f x floor(log2 N))\n",
	       u->nsr_max, (int)u->nsr_max_at, u->nsr_ceil_sum / u->count,
	       u->nsr_floor_sum / u->count);
	printf("  per-stage partner maxima over %" PRId64 " stages:", u->stages);
	for (int k = 1; k <= 5; k++)
		if (u->partner_hist[k])
			printf(" %s%d: %.1f%%", k == 5 ? ">=" : "", k,
			       100.0 * (double)u->partner_hist[k] / (double)u->stages);
	printf("\n");
}

static int sweep(const char *algs, const char *ranks, const char *pixels, const char *format,
                 const char *output, bool summary, const cs_platform *pf, enum cs_engine engine);

static int cmd_sweep(int argc, char **argv)
{
	static const struct option opts[] = {
		{"algorithm", required_argument, NULL, 'a'}, {"ranks", required_argument, NULL, 'n'},
		{"pixels", required_argument, NULL, 'p'},    {"format", required_argument, NULL, 'f'},
		{"output", required_argument, NULL, 'o'},    {"summary", no_argument, NULL, 's'},
		{"help", no_argument, NULL, 'h'},            PLATFORM_OPTIONS,
		{NULL, 0, NULL, 0}};
	const char *algs = NULL, *ranks = NULL, *pixels = NULL, *format = "tsv", *output = NULL;
	bool summary = false;
	struct platform_args pa = {0};
	int c;
	opterr = 0;
	optind = 1;
	while ((c = getopt_long(argc, argv, ":a:n:p:o:h", opts, NULL)) != -1) {
		switch (c) {
		case 'a': algs = optarg; break;
		case 'n': ranks = optarg; break;
		case 'p': pixels = optarg; break;
		case 'f': format = optarg; break;
		case 'o': output = optarg; break;
		case 's': summary = true; break;
		PLATFORM_CASES:
			if (parse_platform_opt(c, optarg, &pa))
				return 2;
			break;
		case 'h': fputs(sweep_help, stdout); return 0;
		case ':': return fail("option %s needs a value; see --help", argv[optind - 1]);
		default: return fail("unknown option %s; see --help", argv[optind - 1]);
		}
	}
	if (optind < argc)
		return fail("unexpected argument '%s'; see --help", argv[optind]);
	cs_platform *pf;
	int rc = open_platform(&pa, &pf);
	if (!rc)
		rc = sweep(algs, ranks, pixels, format, output, summary, pf, pa.engine);
	cs_platform_free(pf);
	return rc;
}

static int sweep(const char *algs, const char *ranks, const char *pixels, const char *format,
                 const char *output, bool summary, const cs_platform *pf, enum cs_engine engine)
{
	if (!algs)
		return fail("-a ALGO[,ALGO...] is required; see `compsched algorithms`");
	if (!ranks)
		return fail("-n A..B is required");
	bool csv = strcmp(format, "csv") == 0;
	if (!csv && strcmp(format, "tsv") != 0)
		return fail("--format: '%s' is neither tsv nor csv", format);
	int32_t lo, hi;
	int64_t w, h;
	int rc = parse_rank_range(ranks, &lo, &hi);
	const struct cs_time_options to = {.engine = engine};
	if (!rc)
		rc = parse_pixels(pixels, &w, &h);
	if (rc)
		return rc;

	/* the algorithm list, checked before any output */
	const char *names[64];
	size_t nalg;
	char *list;
	if ((rc = parse_algorithms(algs, lo == hi ? lo : 0, names, &nalg, &list)))
		return rc;

	/* every plan's size, checked before any output */
	for (size_t ai = 0; ai < nalg && !rc; ai++)
		for (int32_t n = lo; n <= hi && !rc; n++) {
			struct cs_plan_params pp = {.algorithm = names[ai], .ranks = n, .width = w,
				.height = h};
			struct cs_plan_size z;
			if (cs_algorithm_supports(names[ai], n, NULL) == CS_OK &&
			    (cs_plan_size(&pp, &z, NULL) != CS_OK || z.messages <= CS_CHOOSE_MESSAGE_LIMIT))
				rc = check_plan(&pp);
		}
	if (rc) {
		free(list);
		return rc;
	}
	struct output o = {.f = NULL};
	bool table = output || !summary;
	if (table && !output_open(&o, output)) {
		free(list);
		return write_failed(output);
	}
	const char sep = csv ? ',' : '\t';
	if (table)
		fprintf(o.f,
		        "algorithm%cranks%cstages%cmax_partners_per_stage%cnsendrecv%cpsendrecv%cpblend"
		        "%crank_nsendrecv%crank_psendrecv%crank_pblend%cmessages%cpixels_moved%ct_comp%c"
		        "t_comp_rank%s\n",
		        sep, sep, sep, sep, sep, sep, sep, sep, sep, sep, sep, sep, sep,
		        pf ? (csv ? ",t_sim,t_bound" : "\tt_sim\tt_bound") : "");
	struct summary *sums = calloc((size_t)nalg, sizeof *sums);
	const size_t partners_size = 4096; /* planned schedules have at most 21 stages */
	char *partners = malloc(partners_size);
	if (!sums || !partners) {
		rc = fail("out of memory");
		goto out;
	}
	const struct cs_net net = cs_net_default();
	for (size_t ai = 0; ai < nalg; ai++) {
		struct summary *u = &sums[ai];
		u->algorithm = names[ai];
		for (int32_t n = lo; n <= hi; n++) {
			struct cs_err err;
			if (cs_algorithm_supports(names[ai], n, NULL) != CS_OK)
				continue;
			struct cs_plan_params pp = {.algorithm = names[ai], .ranks = n, .width = w,
				.height = h};
			cs_schedule *s;
			cs_cost *cost;
			struct cs_prediction pr;
			struct cs_plan_size z;
			if (cs_plan_size(&pp, &z, &err) != CS_OK) {
				rc = fail_err(&err);
				goto out;
			}
			if (z.messages > CS_CHOOSE_MESSAGE_LIMIT) {
				/* not planned: its size, and on a platform its bound */
				struct cs_time_bound b;
				if (pf && cs_time_bound_plan(&pp, pf, &to, &b, &err) != CS_OK) {
					rc = fail_err(&err);
					goto out;
				}
				if (table) {
					fprintf(o.f, "%s%c%d", names[ai], sep, (int)n);
					for (int k = 0; k < 8; k++)
						fprintf(o.f, "%c-", sep);
					fprintf(o.f, "%c%" PRId64 "%c-%c-%c-", sep, z.messages, sep, sep, sep);
					if (pf)
						fprintf(o.f, "%c-%c%.6g", sep, sep, b.makespan);
					fputc('\n', o.f);
				}
				continue;
			}
			if (cs_plan(&pp, &s, &err) != CS_OK) {
				rc = fail_err(&err);
				goto out;
			}
			if (cs_cost_create(s, &cost, &err) != CS_OK) {
				cs_schedule_free(s);
				rc = fail_err(&err);
				goto out;
			}
			cs_cost_predict(cost, &net, &pr, NULL);
			const struct cs_cost_totals *t = cs_cost_totals(cost);
			const double p = (double)cs_schedule_pixels(s);
			size_t len = 0;
			partners[0] = '\0';
			for (int32_t i = 1; i <= t->stages && len < partners_size; i++)
				len += (size_t)snprintf(partners + len, partners_size - len, "%s%d", i > 1 ? "," : "",
				                        (int)cs_cost_stage(cost, i)->max_partners);
			cs_sweep_stats_add(&u->st, cost);
			const double psr = (double)t->psendrecv / p, pb = (double)t->pblend / p;
			double t_sim = -1;
			struct cs_time_bound b = {0};
			if (pf && (cs_time_bound(s, pf, &to, &b, &err) != CS_OK)) {
				cs_cost_free(cost);
				cs_schedule_free(s);
				rc = fail_err(&err);
				goto out;
			}
			if (pf && (int64_t)t->messages <= CS_CHOOSE_TIME_LIMIT) {
				cs_timing *tm;
				if (cs_time_schedule(s, pf, &to, &tm, &err) != CS_OK) {
					cs_cost_free(cost);
					cs_schedule_free(s);
					rc = fail_err(&err);
					goto out;
				}
				t_sim = cs_timing_makespan(tm);
				cs_timing_free(tm);
			}
			if (table)
				fprintf(o.f,
				        "%s%c%d%c%d%c%s%s%s%c%" PRId64 "%c%.6f%c%.6f%c%" PRId64
				        "%c%.6f%c%.6f%c%zu%c%.6f%c%.6g%c%.6g",
				        names[ai], sep, (int)n, sep, (int)t->stages, sep,
				        csv && t->stages > 1 ? "\"" : "", partners,
				        csv && t->stages > 1 ? "\"" : "", sep, t->nsendrecv, sep, psr, sep, pb, sep,
				        t->rank_nsendrecv, sep, (double)t->rank_psendrecv / p, sep,
				        (double)t->rank_pblend / p, sep, t->messages, sep,
				        (double)t->pixels_moved / p, sep, pr.t_comp, sep, pr.t_comp_rank);
			if (table && pf && t_sim >= 0)
				fprintf(o.f, "%c%.6g%c%.6g", sep, t_sim, sep, b.makespan);
			else if (table && pf)
				fprintf(o.f, "%c-%c%.6g", sep, sep, b.makespan);
			if (table)
				fputc('\n', o.f);
			cs_cost_free(cost);
			cs_schedule_free(s);
		}
	}
	if (table && !output_commit(&o)) {
		rc = write_failed(output);
		goto out;
	}
	table = false;
	if (summary)
		for (size_t ai = 0; ai < nalg; ai++)
			print_sweep_stats(sums[ai].algorithm, &sums[ai].st, lo, hi, w * h);
out:
	if (table)
		output_abort(&o);
	free(sums);
	free(partners);
	free(list);
	return rc;
}

/* ---- main ------------------------------------------------------------- */

static int cmd_algorithms(int argc, char **argv)
{
	if (argc == 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
		fputs("usage: compsched algorithms\n"
		      "List the algorithms, a line each: the name -a takes and what it is.\n",
		      stdout);
		return 0;
	}
	if (argc > 1)
		return fail("algorithms takes no arguments");
	for (size_t i = 0; i < cs_algorithm_count(); i++)
		printf("%-24s %s\n", cs_algorithm_name(i), cs_algorithm_summary(i));
	printf("%-24s %s\n", "auto",
	       "plan/cost/simulate/dot/matrix: the one above with the lowest predicted T_comp");
	return 0;
}

/* Every command, in the order the main help lists them. */
static const struct {
	const char *name, *summary;
	int (*run)(int, char **);
} commands[] = {
	{"reproduce", "the paper's Figure 7 and Table 1 statistics, plots and a summary",
	 cmd_reproduce},
	{"plan", "print the schedule of an algorithm as JSON", cmd_plan},
	{"validate", "check a schedule file against every rule of the format", cmd_validate},
	{"cost", "per-stage costs and the paper's predicted time for a schedule", cmd_cost},
	{"sweep", "cost figures for algorithms over a range of rank counts", cmd_sweep},
	{"compare", "every algorithm side by side under the model, and a plot", cmd_compare},
	{"simulate", "run a schedule on images in memory: the composite and its error",
	 cmd_simulate},
	{"time", "a schedule timed on a modeled network (link and NIC contention)", cmd_time},
	{"dot", "a schedule's compositing tree as Graphviz (DOT, SVG, PNG)", cmd_dot},
	{"matrix", "a schedule's communication matrix, per stage or summed", cmd_matrix},
	{"platform", "list the network presets, or print one in the platform text form",
	 cmd_platform},
	{"algorithms", "list the algorithms", cmd_algorithms},
};

int main(int argc, char **argv)
{
#ifdef M_TRIM_THRESHOLD
	/* A sweep plans and frees thousands of schedules of megabytes each; with
	 * glibc's defaults every one comes from fresh mmap'd or trimmed pages and
	 * page faults cost more than the planning (seen with perf: most of the
	 * time went to faults in the kernel). */
	mallopt(M_MMAP_THRESHOLD, 32 << 20); /* glibc's maximum on 64-bit */
	mallopt(M_TRIM_THRESHOLD, 1 << 30);
	mallopt(M_TOP_PAD, 64 << 20);
#endif
	if (argc < 2)
		return fail("a command is required; see --help");
	const char *c = argv[1];
	if (strcmp(c, "--help") == 0 || strcmp(c, "-h") == 0 || strcmp(c, "help") == 0) {
		/* from the table main() dispatches on, so a command cannot go unlisted */
		fputs("usage: compsched COMMAND [OPTIONS]\n"
		      "Image compositing schedules for sort-last parallel rendering, as data.\n"
		      "Commands:\n",
		      stdout);
		for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
			printf("  %-11s %s\n", commands[i].name, commands[i].summary);
		fputs("`compsched COMMAND --help` describes each command.\n", stdout);
		return 0;
	}
	if (strcmp(c, "--version") == 0) {
		printf("compsched %s\n", COMPSCHED_VERSION);
		return 0;
	}
	for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
		if (strcmp(c, commands[i].name) == 0) {
			static char name[64];
			snprintf(name, sizeof name, "compsched %s", c);
			cmd = name;
			return commands[i].run(argc - 1, argv + 1);
		}
	return fail("unknown command '%s'; see --help", c);
}
