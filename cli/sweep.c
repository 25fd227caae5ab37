/* compsched sweep: cost figures of algorithms over a range of N, a row
 * each (cs_sweep_row, the one measurement every sweep prints), and section
 * 5's summary statistics. */
#include <getopt.h>
#include <inttypes.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <compsched/compsched.h>

#include "cli.h"
#include "output.h"
#include "scene.h"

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
	"timed (t_sim -), nor one whose timing reaches the flow engine's budget of\n"
	"2^30 flow visits (--max-visits V sets it, 0 or --force: none); one of more\n"
	"than 16777216 messages is not planned either: its columns but messages\n"
	"(estimated) and t_bound are -.\n"
	PLATFORM_HELP
	"With --platform, --scene NAME or --images DIR (and the options below) times\n"
	"each schedule at what it sends for those images (`compsched traffic`),\n"
	"planned in the scene's view order; t_bound is the traffic's bound (- for a\n"
	"schedule too large to plan):\n"
	SCENE_HELP_IMAGES SCENE_HELP_RUN;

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
                 const char *output, bool summary, const cs_platform *pf, enum cs_engine engine,
                 int64_t visits, const struct scene_args *sc);

int cmd_sweep(int argc, char **argv)
{
	static const struct option opts[] = {
		{"algorithm", required_argument, NULL, 'a'}, {"ranks", required_argument, NULL, 'n'},
		{"pixels", required_argument, NULL, 'p'},    {"format", required_argument, NULL, 'f'},
		{"output", required_argument, NULL, 'o'},    {"summary", no_argument, NULL, 's'},
		{"help", no_argument, NULL, 'h'},            PLATFORM_OPTIONS,
		{"force", no_argument, NULL, 'F'},
		SCENE_OPTIONS,                               {NULL, 0, NULL, 0}};
	const char *algs = NULL, *ranks = NULL, *pixels = NULL, *format = "tsv", *output = NULL;
	bool summary = false, force = false;
	struct platform_args pa = {0};
	struct scene_args sc = scene_args_default();
	int c, rc;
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
		case 'F': force = true; break;
		PLATFORM_CASES:
			if (parse_platform_opt(c, optarg, &pa))
				return 2;
			break;
		SCENE_CASES:
			if ((rc = scene_opt(c, optarg, &sc)))
				return rc;
			break;
		case 'h': fputs(sweep_help, stdout); return 0;
		case ':': return fail("option %s needs a value; see --help", argv[optind - 1]);
		default: return fail("unknown option %s; see --help", argv[optind - 1]);
		}
	}
	if (optind < argc)
		return fail("unexpected argument '%s'; see --help", argv[optind]);
	if ((rc = scene_check(&sc)))
		return rc;
	if (sc.any && !pa.platform)
		return fail("--scene and --images time on a platform: give --platform");
	cs_platform *pf;
	rc = open_platform(&pa, &pf);
	if (!rc)
		rc = sweep(algs, ranks, pixels, format, output, summary, pf, pa.engine, platform_visits(&pa, force),
		           sc.any ? &sc : NULL);
	cs_platform_free(pf);
	return rc;
}

static int sweep(const char *algs, const char *ranks, const char *pixels, const char *format,
                 const char *output, bool summary, const cs_platform *pf, enum cs_engine engine,
                 int64_t visits, const struct scene_args *sc)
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
	struct cs_time_options to = {.engine = engine, .max_visits = visits};
	struct cs_sim_options so;
	if (!rc)
		rc = parse_pixels(pixels, &w, &h);
	if (!rc && sc)
		rc = scene_sim_options(sc, &so);
	if (!rc && sc && sc->images && lo != hi)
		rc = fail("--images holds one N of images: give -n that N alone");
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
			/* on the images: this N's, the schedule in the scene's order */
			int32_t *order = NULL;
			cs_layers *layers = NULL;
			if (sc && ((rc = scene_order(sc, n, w, h, &order)) ||
			           (rc = scene_layers_for(sc, n, w, h, order, &layers)))) {
				free(order);
				goto out;
			}
			pp.order = order;
			to.layers = layers;
			to.sim = sc ? &so : NULL;
			struct cs_sweep_row row;
			cs_cost *cost;
			const enum cs_status rst = cs_sweep_row(&pp, &net, pf, &to, true, &row, &cost, &err);
			cs_layers_free(layers);
			free(order);
			if (rst != CS_OK) {
				rc = fail_err(&err);
				goto out;
			}
			if (!row.planned) {
				/* not planned: its size, and on a platform its bound */
				if (table) {
					fprintf(o.f, "%s%c%d", names[ai], sep, (int)n);
					for (int k = 0; k < 8; k++)
						fprintf(o.f, "%c-", sep);
					fprintf(o.f, "%c%" PRId64 "%c-%c-%c-", sep, row.messages, sep, sep, sep);
					if (pf && !row.bounded)
						fprintf(o.f, "%c-%c-", sep, sep);
					else if (pf)
						fprintf(o.f, "%c-%c%.6g", sep, sep, row.bound.makespan);
					fputc('\n', o.f);
				}
				continue;
			}
			cs_sweep_stats_add(&u->st, cost);
			cs_cost_free(cost);
			const struct cs_cost_totals *t = &row.totals;
			const struct cs_prediction pr = row.predicted;
			const double p = (double)(w * h);
			size_t len = 0;
			partners[0] = '\0';
			for (int32_t i = 1; i <= t->stages && len < partners_size; i++)
				len += (size_t)snprintf(partners + len, partners_size - len, "%s%d", i > 1 ? "," : "",
				                        (int)row.max_partners[i - 1]);
			const double psr = (double)t->psendrecv / p, pb = (double)t->pblend / p;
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
			if (table && pf && row.timed)
				fprintf(o.f, "%c%.6g%c%.6g", sep, row.t_sim, sep, row.bound.makespan);
			else if (table && pf)
				fprintf(o.f, "%c-%c%.6g", sep, sep, row.bound.makespan);
			if (table)
				fputc('\n', o.f);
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
