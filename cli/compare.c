/* compsched compare: every algorithm side by side under the cost model, for
 * the rank counts a user is choosing between, and a plot of the predicted
 * time against N.  Rows are grouped by N so that the fastest algorithm of
 * each N can be marked before its rows print. */
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "scene.h"
#include "output.h"

static const char *compare_help =
	"usage: compsched compare -n LIST -p PIXELS [-a ALGO,...] [MODEL] [--format table|tsv]\n"
	"                         [-o FILE] [--plot FILE.png|FILE.svg] [--all]\n"
	"For every algorithm (default: all) and every N of LIST (counts and ranges A..B,\n"
	"comma-separated): stages, Nsendrecv, Psendrecv and Pblend (multiples of P,\n"
	"equation 9), messages, bytes on the network, and the predicted T_comp\n"
	"(equation 10) under MODEL.  `*` marks the fastest algorithm of each N\n"
	"(radix-k with its default factors; -a auto searches them).  An algorithm that\n"
	"cannot plan an N (binary-swap off powers of two) is left out of that N.\n"
	"  --format F  table (aligned, the default) or tsv\n"
	"  -o FILE     write the rows to FILE (whole or not at all) instead of stdout\n"
	"  --plot FILE each algorithm's predicted T_comp over the fastest at each N,\n"
	"              against N, drawn by gnuplot as PNG or SVG after FILE's extension:\n"
	"              one panel for the algorithms with at most 4 partners a rank\n"
	"              and stage, one for those with more\n"
	"With --platform P every schedule is also timed on the modeled machine P\n"
	"(`compsched time`, free running): a column `simulated (s)`, and `*` and the\n"
	"plot then go by that time; a schedule of more than 4194304 messages is not\n"
	"timed but given its lower bound (columns simulated `-`, bound), and one of\n"
	"more than 16777216 is not planned either (its size is the estimate).  Rows\n"
	"are timed from the lowest bound up, and one whose bound is above the fastest\n"
	"time already found is not timed (`not timed, lower bound B s, above the\n"
	"fastest's time`): it cannot be the fastest.  --all times every row.  A\n"
	"timing that reaches the flow engine's budget, 2^30 flow visits (radix-k's\n"
	"683-way round at N = 2049 on frontier), stops and the row keeps its bound\n"
	"(`not timed, ..., the engine stopped at its budget`); --force times it,\n"
	"--max-visits V sets the budget (0: none).  The\n"
	"tsv's last column, binding, names the term that gives the bound (the busiest\n"
	"NIC, link, cut or core, or a rank's stages one after another).\n"
	PLATFORM_HELP MODEL_HELP;
static const char *compare_help_images =
	"With --platform, --scene NAME or --images DIR times every schedule at what it\n"
	"sends for those images (`compsched traffic`: each message its bytes on the\n"
	"wire, each blend its pixels), each planned in the scene's view order; the\n"
	"bounds are the traffic's too (a schedule too large to plan then has none):\n"
	SCENE_HELP_IMAGES SCENE_HELP_RUN;

struct row {
	const char *algorithm;
	int32_t n, stages;
	int64_t nsendrecv, psendrecv, pblend, pixels_moved;
	size_t messages;
	double t_comp, simulated; /* simulated: -1 without --platform */
	bool best;
	int32_t max_partners; /* the most partners a rank has in one stage */
	/* too many messages to plan (CS_CHOOSE_MESSAGE_LIMIT: no equation 10)
	 * or, on a platform, to time (CS_CHOOSE_TIME_LIMIT): then `bound`, the
	 * lower bound on its time, stands in */
	bool unplanned, untimed;
	bool pruned; /* untimed because its bound is above another row's time */
	bool stopped; /* untimed because its timing reached the engine's budget */
	bool bounded; /* a bound found: not for a schedule too large to plan on images */
	double bound;
	char binding[sizeof ((struct cs_time_bound *)0)->binding]; /* the bound's term, in words */
};

/* One row (cs_sweep_row: planned, equation 10 and, on a platform, the
 * bound), timed on the platform too unless `bound_only` (then time_row()
 * times it, or not).  Too many messages to plan (CS_CHOOSE_MESSAGE_LIMIT:
 * no equation 10) or, on a platform, to time (CS_CHOOSE_TIME_LIMIT): the
 * bound stands in. */
static int measure(const char *alg, int32_t n, int64_t w, int64_t h, const int32_t *order,
                   const struct cs_net *net, const cs_platform *pf,
                   const struct cs_time_options *to, bool bound_only, struct row *r)
{
	struct cs_plan_params pp = {.algorithm = alg, .ranks = n, .width = w, .height = h,
	                            .order = order};
	struct cs_err err;
	struct cs_plan_size z;
	if (cs_plan_size(&pp, &z, &err) != CS_OK)
		return fail_err(&err);
	int rc;
	if (z.messages <= CS_CHOOSE_MESSAGE_LIMIT && (rc = check_plan(&pp)))
		return rc;
	struct cs_sweep_row x;
	if (cs_sweep_row(&pp, net, pf, to, !bound_only, &x, NULL, &err) != CS_OK)
		return fail_err(&err);
	const struct cs_cost_totals *t = &x.totals;
	*r = (struct row){.algorithm = alg, .n = n, .stages = t->stages, .nsendrecv = t->nsendrecv,
	                  .psendrecv = t->psendrecv, .pblend = t->pblend,
	                  .pixels_moved = t->pixels_moved, .messages = (size_t)x.messages,
	                  .t_comp = x.planned ? x.predicted.t_comp : -1,
	                  .simulated = x.timed ? x.t_sim : -1, .unplanned = !x.planned,
	                  .untimed = pf && (!x.planned || x.messages > CS_CHOOSE_TIME_LIMIT ||
	                                    x.stopped),
	                  .stopped = x.stopped};
	for (int32_t st = 0; st < t->stages; st++)
		r->max_partners = x.max_partners[st] > r->max_partners ? x.max_partners[st] : r->max_partners;
	if (pf) {
		r->bounded = x.bounded;
		r->bound = x.bound.makespan;
		snprintf(r->binding, sizeof r->binding, "%s", x.bound.binding);
	}
	return 0;
}

/* The engine's time of a row measured bound_only: planned again (the
 * schedules of one N are not all held at once: at N = 65536 they are
 * hundreds of MiB each). */
static int time_row(struct row *r, int64_t w, int64_t h, const int32_t *order,
                    const cs_platform *pf, const struct cs_time_options *to)
{
	struct cs_plan_params pp = {.algorithm = r->algorithm, .ranks = r->n, .width = w, .height = h,
	                            .order = order};
	struct cs_err err;
	cs_schedule *s;
	if (cs_plan(&pp, &s, &err) != CS_OK)
		return fail_err(&err);
	cs_timing *tm;
	enum cs_status st = cs_time_schedule(s, pf, to, &tm, &err);
	cs_schedule_free(s);
	if (st == CS_ESTOPPED) {
		/* the engine's budget: its bound stands for it */
		r->untimed = r->stopped = true;
		return 0;
	}
	if (st != CS_OK)
		return fail_err(&err);
	r->simulated = cs_timing_makespan(tm);
	cs_timing_free(tm);
	return 0;
}

static int by_bound(const void *a, const void *b)
{
	const struct row *x = *(const struct row *const *)a, *y = *(const struct row *const *)b;
	return (x->bound > y->bound) - (x->bound < y->bound);
}

static void print_rows(FILE *f, const struct row *r, size_t nr, int64_t p, double bpp, bool tsv,
                       bool sim)
{
	if (tsv)
		fprintf(f, "ranks\talgorithm\tstages\tnsendrecv\tpsendrecv\tpblend\tmessages\tbytes_moved"
		           "\tt_comp%s\tfastest%s\n", sim ? "\tsimulated\tbound" : "", sim ? "\tbinding" : "");
	else
		fprintf(f, "%6s  %-25s %6s %9s %11s %9s %11s %12s %12s%s\n", "N", "algorithm", "stages",
		        "Nsendrecv", "Psendrecv/P", "Pblend/P", "messages", "network MB", "T_comp (s)",
		        sim ? " simulated (s)" : "");
	for (size_t i = 0; i < nr; i++) {
		const struct row *x = &r[i];
		const double bytes = (double)x->pixels_moved * bpp;
		if (x->unplanned || x->untimed) {
			/* too large to plan (its size estimated) or to time: its bound */
			char b[48] = "";
			if (x->untimed)
				snprintf(b, sizeof b, x->bounded ? "%.6g" : "-", x->bound);
			if (tsv && x->unplanned)
				fprintf(f, "%d\t%s\t-\t-\t-\t-\t%zu\t-\t-%s%s\t0%s%s\n", (int)x->n, x->algorithm,
				        x->messages, sim ? "\t-\t" : "", b, sim ? "\t" : "", x->binding);
			else if (tsv)
				fprintf(f, "%d\t%s\t%d\t%" PRId64 "\t%.6f\t%.6f\t%zu\t%.0f\t%.6g\t-\t%s\t0\t%s\n",
				        (int)x->n, x->algorithm, (int)x->stages, x->nsendrecv,
				        (double)x->psendrecv / (double)p, (double)x->pblend / (double)p,
				        x->messages, bytes, x->t_comp, b, x->binding);
			else if (x->unplanned && sim && !x->bounded)
				fprintf(f, "%6d  %-25s not planned: about %zu messages; no bound on the images "
				           "(their traffic needs the schedule)\n",
				        (int)x->n, x->algorithm, x->messages);
			else if (x->unplanned)
				fprintf(f, "%6d  %-25s not planned: about %zu messages%s%s%s\n", (int)x->n,
				        x->algorithm, x->messages, sim ? "; lower bound " : "", b, sim ? " s" : "");
			else
				fprintf(f, "%6d  %-25s %6d %9" PRId64 " %11.4f %9.4f %11zu %12.3f %12.6f  not "
				           "timed, lower bound %s s%s\n",
				        (int)x->n, x->algorithm, (int)x->stages, x->nsendrecv,
				        (double)x->psendrecv / (double)p, (double)x->pblend / (double)p,
				        x->messages, bytes / 1e6, x->t_comp, b,
				        x->pruned    ? ", above the fastest's time"
				        : x->stopped ? ", the engine stopped at its budget"
				                     : "");
			continue;
		}
		if (tsv) {
			fprintf(f, "%d\t%s\t%d\t%" PRId64 "\t%.6f\t%.6f\t%zu\t%.0f\t%.6g", (int)x->n,
			        x->algorithm, (int)x->stages, x->nsendrecv, (double)x->psendrecv / (double)p,
			        (double)x->pblend / (double)p, x->messages, bytes, x->t_comp);
			if (sim)
				fprintf(f, "\t%.6g\t%.6g", x->simulated, x->bound);
			fprintf(f, "\t%d", x->best);
			if (sim)
				fprintf(f, "\t%s", x->binding);
			fputc('\n', f);
		} else {
			fprintf(f, "%6d %c%-25s %6d %9" PRId64 " %11.4f %9.4f %11zu %12.3f %12.6f", (int)x->n,
			        x->best ? '*' : ' ', x->algorithm, (int)x->stages, x->nsendrecv,
			        (double)x->psendrecv / (double)p, (double)x->pblend / (double)p, x->messages,
			        bytes / 1e6, x->t_comp);
			if (sim)
				fprintf(f, " %13.6f", x->simulated);
			fputc('\n', f);
		}
	}
}

/* The plot: the rows as TSV in a private temporary directory, a generated
 * gnuplot script beside them, and the image written to a temporary name
 * that replaces FILE only when gnuplot succeeded. */
static int plot(const char *file, const struct row *r, size_t nr, const char *const *names,
                size_t nalg, int64_t w, int64_t h, const char *platform)
{
	if (nr == 0)
		return fail("--plot: no algorithm of -a can plan any N of -n");
	struct plot pl;
	int rc = plot_open(&pl, file);
	if (rc)
		return rc;
	FILE *d = pl.d, *g = pl.g;
	/* Nine lines of absolute times on one log axis are a smear where they
	 * matter: each point is the algorithm's time over the fastest at that
	 * N (the yardstick the rows rank by), points without lines, in two
	 * panels: the algorithms that never give a rank more than 4 partners in
	 * a stage at the N drawn, and those that do (direct send and radix-k's
	 * wide rounds, and padded and telescoping binary swap's stand-in
	 * ranks). */
	const bool sim = platform != NULL;
	int32_t lo = r[0].n, hi = r[0].n;
	for (size_t i = 1; i < nr; i++) {
		lo = r[i].n < lo ? r[i].n : lo;
		hi = r[i].n > hi ? r[i].n : hi;
	}
	double *fastest = malloc(((size_t)hi + 1) * sizeof *fastest);
	bool *wide = calloc(nalg ? nalg : 1, sizeof *wide);
	if (!fastest || !wide) {
		free(fastest);
		free(wide);
		return plot_finish(&pl, fail("out of memory"), NULL);
	}
	for (size_t i = 0; i < nr; i++)
		fastest[r[i].n] = INFINITY;
	for (size_t i = 0; i < nr; i++) {
		if (r[i].unplanned || r[i].untimed)
			continue; /* no time to draw */
		const double t = sim ? r[i].simulated : r[i].t_comp;
		fastest[r[i].n] = t < fastest[r[i].n] ? t : fastest[r[i].n];
	}
	size_t nwide = 0;
	for (size_t a = 0; a < nalg; a++) {
		for (size_t i = 0; i < nr; i++)
			if (r[i].algorithm == names[a] && !r[i].unplanned && !r[i].untimed) {
				const double t = sim ? r[i].simulated : r[i].t_comp, f = fastest[r[i].n];
				/* at N = 1 every time is 0: every algorithm ties */
				fprintf(d, "%d\t%.9g\n", (int)r[i].n, f > 0 ? t / f : 1.0);
				wide[a] = wide[a] || r[i].max_partners > 4;
			}
		nwide += wide[a];
		fprintf(d, "\n\n");
	}
	free(fastest);
	static const char *const colors[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
	                                     "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
	const size_t panels = (size_t)(nwide > 0) + (size_t)(nwide < nalg);
	fprintf(g, "# generated by compsched compare\nset datafile separator '\\t'\n"
	           "set terminal %s noenhanced size 960,%d\nset output '%s'\n",
	        pl.svg ? "svg" : "pngcairo", panels == 2 ? 900 : 560, pl.img.tmp);
	if (sim)
		fprintf(g, "set multiplot layout %zu,1 title 'Simulated time on %s over the fastest at "
		           "each N, %" PRId64 "x%" PRId64 " pixels'\n",
		        panels, platform, w, h);
	else
		fprintf(g, "set multiplot layout %zu,1 title 'Predicted T_comp (equation 10) over the "
		           "fastest at each N, %" PRId64 "x%" PRId64 " pixels'\n",
		        panels, w, h);
	/* fixed margins: the panels' N axes line up whatever their keys' width */
	fprintf(g, "set xlabel 'N (ranks)'\nset ylabel 'time / fastest'\nset logscale y\n"
	           "set yrange [1:*]\nset key outside right\nset grid\n"
	           "set lmargin at screen 0.08\nset rmargin at screen 0.70\n");
	if (lo < hi) /* the data's own range, not gnuplot's rounded one */
		fprintf(g, "set xrange [%d:%d]\n", (int)lo, (int)hi);
	for (int panel = 0; panel < 2; panel++) {
		const bool want = panel == 1;
		if ((want ? nwide : nalg - nwide) == 0)
			continue;
		fprintf(g, "set title '%s'\nplot",
		        want ? "more than 4 partners for some rank in some stage"
		             : "at most 4 partners for every rank in every stage");
		bool first = true;
		for (size_t a = 0; a < nalg; a++) {
			if (wide[a] != want)
				continue;
			fprintf(g, "%s '%s' index %zu using 1:2 with points pt %zu ps 0.6 lc rgb '%s' "
			           "title '%s'",
			        first ? " " : ", \\\n    ", pl.data, a, 1 + a % 13, colors[a % 10], names[a]);
			first = false;
		}
		fputc('\n', g);
	}
	fputs("unset multiplot", g);
	free(wide);
	fputc('\n', g);
	return plot_finish(&pl, 0, "--plot");
}

static int compare(const char *ranks, const char *pixels, const char *algs, const char *format,
                   const char *output, const char *plot_file, const struct cs_net *netp,
                   const cs_platform *pf, const struct cs_time_options *to,
                   const struct scene_args *sc, bool all);

int cmd_compare(int argc, char **argv)
{
	static const struct option opts[] = {
		{"algorithm", required_argument, NULL, 'a'}, {"ranks", required_argument, NULL, 'n'},
		{"pixels", required_argument, NULL, 'p'},    {"format", required_argument, NULL, 'f'},
		{"output", required_argument, NULL, 'o'},    {"plot", required_argument, NULL, 'P'},
		{"all", no_argument, NULL, 'A'},             {"force", no_argument, NULL, 'F'},
		MODEL_OPTIONS,                               {"help", no_argument, NULL, 'h'},
		PLATFORM_OPTIONS,                            SCENE_OPTIONS,
		{NULL, 0, NULL, 0}};
	const char *algs = NULL, *ranks = NULL, *pixels = NULL, *format = "table", *output = NULL,
	           *plot_file = NULL;
	bool all = false, force = false;
	struct platform_args pa = {0};
	struct cs_net net = cs_net_default();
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
		case 'P': plot_file = optarg; break;
		case 'A': all = true; break;
		case 'F': force = true; break;
		case 'L':
		case 'B':
		case 'R':
		case 'b':
			if (parse_model_opt(c, optarg, &net))
				return 2;
			break;
		PLATFORM_CASES:
			if (parse_platform_opt(c, optarg, &pa))
				return 2;
			break;
		SCENE_CASES:
			if ((rc = scene_opt(c, optarg, &sc)))
				return rc;
			break;
		case 'h':
			fputs(compare_help, stdout);
			fputs(compare_help_images, stdout);
			return 0;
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
	if ((rc = open_platform(&pa, &pf)))
		return rc;
	const struct cs_time_options to = {.bytes_per_pixel = sc.any ? 0 : net.bytes_per_pixel,
	                                   .engine = pa.engine,
	                                   .max_visits = platform_visits(&pa, force)};
	rc = compare(ranks, pixels, algs, format, output, plot_file, &net, pf, &to,
	             sc.any ? &sc : NULL, all);
	cs_platform_free(pf);
	return rc;
}

static int compare(const char *ranks, const char *pixels, const char *algs, const char *format,
                   const char *output, const char *plot_file, const struct cs_net *netp,
                   const cs_platform *pf, const struct cs_time_options *to,
                   const struct scene_args *sc, bool all)
{
	const struct cs_net net = *netp;
	struct cs_sim_options so;
	int rc;
	if (sc && (rc = scene_sim_options(sc, &so)))
		return rc;
	if (!ranks)
		return fail("-n LIST is required (e.g. 7,100,513 or 1..1024)");
	struct cs_err perr;
	if (plot_file && opt_plot_file("--plot", plot_file, &perr))
		return fail_err(&perr);
	const bool tsv = strcmp(format, "tsv") == 0;
	if (!tsv && strcmp(format, "table") != 0)
		return fail("--format: '%s' is neither table nor tsv", format);
	int64_t w, h;
	int32_t *ns;
	size_t nn;
	rc = parse_rank_list(ranks, &ns, &nn);
	if (!rc && (rc = parse_pixels(pixels, &w, &h)))
		free(ns);
	if (rc)
		return rc;

	/* the algorithms, checked before any output */
	const char *names[64];
	size_t nalg = 0;
	char *list = NULL;
	if (!algs)
		for (size_t i = 0; i < cs_algorithm_count() && i < 64; i++)
			names[nalg++] = cs_algorithm_name(i);
	else
		rc = parse_algorithms(algs, nn == 1 ? ns[0] : 0, names, &nalg, &list);
	struct row *rows = rc ? NULL : malloc(nn * nalg * sizeof *rows);
	if (!rc && !rows)
		rc = fail("out of memory");
	size_t nr = 0;
	if (!rc && sc && sc->images && nn > 1)
		rc = fail("--images holds one N of images: give -n that N alone");
	for (size_t i = 0; i < nn && !rc; i++) {
		const size_t first = nr;
		/* the scene's images at this N, every schedule in its view order */
		int32_t *order = NULL;
		cs_layers *layers = NULL;
		struct cs_time_options tn = *to;
		if (sc && !(rc = scene_order(sc, ns[i], w, h, &order)) &&
		    !(rc = scene_layers_for(sc, ns[i], w, h, order, &layers)) && !(rc = scene_keep(layers))) {
			tn.layers = layers;
			tn.sim = &so;
		}
		for (size_t a = 0; a < nalg && !rc; a++) {
			if (cs_algorithm_supports(names[a], ns[i], NULL) != CS_OK)
				continue;
			if (!(rc = measure(names[a], ns[i], w, h, order, &net, pf, &tn, pf && !all, &rows[nr])))
				nr++;
		}
		if (!rc && pf && !all) {
			/* timed from the lowest bound up; a row whose bound is above
			 * the fastest time so far cannot be the fastest and is not
			 * timed (it keeps its bound): the `*` is the one timing every
			 * row would give */
			const struct row *by[64];
			size_t k = 0;
			for (size_t j = first; j < nr; j++)
				if (!rows[j].untimed)
					by[k++] = &rows[j];
			qsort(by, k, sizeof *by, by_bound);
			double fastest = INFINITY;
			for (size_t j = 0; j < k && !rc; j++) {
				struct row *x = &rows[by[j] - rows];
				if (x->bound > fastest) {
					x->untimed = x->pruned = true;
					continue;
				}
				rc = time_row(x, w, h, order, pf, &tn);
				if (!x->stopped)
					fastest = fmin(fastest, x->simulated);
			}
		}
		cs_layers_free(layers);
		free(order);
		size_t best = nr;
		for (size_t j = first; j < nr; j++) {
			if (rows[j].unplanned || rows[j].untimed)
				continue;
			if (best == nr ||
			    (pf ? rows[j].simulated < rows[best].simulated : rows[j].t_comp < rows[best].t_comp))
				best = j;
		}
		if (best < nr)
			rows[best].best = true;
	}
	/* the plot first: a failing one leaves no table behind either */
	if (!rc && plot_file)
		rc = plot(plot_file, rows, nr, names, nalg, w, h, pf ? cs_platform_name(pf) : NULL);
	if (!rc) {
		struct output o;
		if (!output_open(&o, output)) {
			rc = write_failed(output);
		} else {
			if (sc && !tsv) {
				char desc[400];
				scene_describe(sc, desc, sizeof desc);
				fprintf(o.f, "simulated at what each schedule sends for the images (%s); "
				             "Psendrecv, Pblend and network MB are every pixel's\n", desc);
			}
			print_rows(o.f, rows, nr, w * h, net.bytes_per_pixel, tsv, pf != NULL);
			if (!output_commit(&o))
				rc = write_failed(output);
		}
	}
	free(rows);
	free(list);
	free(ns);
	return rc;
}
