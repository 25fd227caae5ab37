/* compsched compare: every algorithm side by side under the cost model, for
 * the rank counts a user is choosing between, and a plot of the predicted
 * time against N.  Rows are grouped by N so that the fastest algorithm of
 * each N can be marked before its rows print. */
#include <getopt.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "output.h"

static const char *compare_help =
	"usage: compsched compare -n LIST -p PIXELS [-a ALGO,...] [MODEL] [--format table|tsv]\n"
	"                         [-o FILE] [--plot FILE.png|FILE.svg]\n"
	"For every algorithm (default: all) and every N of LIST (counts and ranges A..B,\n"
	"comma-separated): stages, Nsendrecv, Psendrecv and Pblend (multiples of P,\n"
	"equation 9), messages, bytes on the network, and the predicted T_comp\n"
	"(equation 10) under MODEL.  `*` marks the fastest algorithm of each N\n"
	"(radix-k with its default factors; -a auto searches them).  An algorithm that\n"
	"cannot plan an N (binary-swap off powers of two) is left out of that N.\n"
	"  --format F  table (aligned, the default) or tsv\n"
	"  -o FILE     write the rows to FILE (whole or not at all) instead of stdout\n"
	"  --plot FILE predicted T_comp against N for every algorithm, drawn by gnuplot\n"
	"              as PNG or SVG after FILE's extension\n"
	"With --platform P every schedule is also timed on the modeled machine P\n"
	"(`compsched time`, free running): a column `simulated (s)`, `*` then marks\n"
	"the fastest by that time, and the plot draws it (solid) over equation 10\n"
	"(dashed).\n" PLATFORM_HELP MODEL_HELP;

struct row {
	const char *algorithm;
	int32_t n, stages;
	int64_t nsendrecv, psendrecv, pblend, pixels_moved;
	size_t messages;
	double t_comp, simulated; /* simulated: -1 without --platform */
	bool best;
};

static int measure(const char *alg, int32_t n, int64_t w, int64_t h, const struct cs_net *net,
                   const cs_platform *pf, const struct cs_time_options *to, struct row *r)
{
	struct cs_plan_params pp = {.algorithm = alg, .ranks = n, .width = w, .height = h};
	struct cs_err err;
	cs_schedule *s;
	int rc = check_plan(&pp);
	if (rc)
		return rc;
	if (cs_plan(&pp, &s, &err) != CS_OK)
		return fail_err(&err);
	cs_cost *cost;
	struct cs_prediction pr;
	if (cs_cost_create(s, &cost, &err) != CS_OK || cs_cost_predict(cost, net, &pr, &err) != CS_OK) {
		cs_schedule_free(s);
		return fail_err(&err);
	}
	const struct cs_cost_totals *t = cs_cost_totals(cost);
	*r = (struct row){alg,          n,          t->stages,     t->nsendrecv, t->psendrecv,
	                  t->pblend,    t->pixels_moved, t->messages, pr.t_comp,    -1,    false};
	cs_cost_free(cost);
	if (pf) {
		cs_timing *tm;
		if (cs_time_schedule(s, pf, to, &tm, &err) != CS_OK) {
			cs_schedule_free(s);
			return fail_err(&err);
		}
		r->simulated = cs_timing_makespan(tm);
		cs_timing_free(tm);
	}
	cs_schedule_free(s);
	return 0;
}

static void print_rows(FILE *f, const struct row *r, size_t nr, int64_t p, double bpp, bool tsv,
                       bool sim)
{
	if (tsv)
		fprintf(f, "ranks\talgorithm\tstages\tnsendrecv\tpsendrecv\tpblend\tmessages\tbytes_moved"
		           "\tt_comp%s\tfastest\n", sim ? "\tsimulated" : "");
	else
		fprintf(f, "%6s  %-25s %6s %9s %11s %9s %11s %12s %12s%s\n", "N", "algorithm", "stages",
		        "Nsendrecv", "Psendrecv/P", "Pblend/P", "messages", "network MB", "T_comp (s)",
		        sim ? " simulated (s)" : "");
	for (size_t i = 0; i < nr; i++) {
		const struct row *x = &r[i];
		const double bytes = (double)x->pixels_moved * bpp;
		if (tsv) {
			fprintf(f, "%d\t%s\t%d\t%" PRId64 "\t%.6f\t%.6f\t%zu\t%.0f\t%.6g", (int)x->n,
			        x->algorithm, (int)x->stages, x->nsendrecv, (double)x->psendrecv / (double)p,
			        (double)x->pblend / (double)p, x->messages, bytes, x->t_comp);
			if (sim)
				fprintf(f, "\t%.6g", x->simulated);
			fprintf(f, "\t%d\n", x->best);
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

static int plot_name_ok(const char *file)
{
	const char *ext = strrchr(file, '.');
	if (!ext || (strcmp(ext, ".svg") != 0 && strcmp(ext, ".png") != 0))
		return fail("--plot: '%s' must end in .png or .svg", file);
	if (strchr(file, '\'') || strchr(file, '\n'))
		return fail("--plot: '%s': a file name with quotes or newlines cannot go to gnuplot", file);
	return 0;
}

/* The plot: the rows as TSV in a private temporary directory, a generated
 * gnuplot script beside them, and the image written to a temporary name
 * that replaces FILE only when gnuplot succeeded. */
static int plot(const char *file, const struct row *r, size_t nr, const char *const *names,
                size_t nalg, int64_t w, int64_t h, const char *platform)
{
	const char *ext = strrchr(file, '.');
	const bool svg = strcmp(ext, ".svg") == 0;
	if (nr == 0)
		return fail("--plot: no algorithm of -a can plan any N of -n");
	char dir[] = "/tmp/compsched-compare-XXXXXX";
	if (!mkdtemp(dir))
		return write_failed(dir);
	char data[64], script[64];
	snprintf(data, sizeof data, "%s/rows.tsv", dir);
	snprintf(script, sizeof script, "%s/plot.gp", dir);
	int rc = 0;
	struct output img = {.f = NULL};
	FILE *d = fopen(data, "w"), *g = fopen(script, "w");
	if (!d || !g) {
		rc = write_failed(d ? script : data);
		goto out;
	}
	/* one data block per algorithm, so each draws as one unbroken line */
	for (size_t a = 0; a < nalg; a++) {
		for (size_t i = 0; i < nr; i++)
			if (r[i].algorithm == names[a])
				fprintf(d, "%d\t%.9g\t%.9g\n", (int)r[i].n, r[i].t_comp, r[i].simulated);
		fprintf(d, "\n\n");
	}
	if (!output_open(&img, file)) {
		rc = write_failed(file);
		goto out;
	}
	static const char *const colors[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
	                                     "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
	fprintf(g, "# generated by compsched compare\nset datafile separator '\\t'\n"
	           "set terminal %s noenhanced size 960,600\nset output '%s'\n",
	        svg ? "svg" : "pngcairo", img.tmp);
	if (platform)
		fprintf(g, "set title 'Simulated time on %s (solid) and equation 10 (dashed), %" PRId64
		           "x%" PRId64 " pixels'\n",
		        platform, w, h);
	else
		fprintf(g, "set title 'Predicted T_comp (equation 10), %" PRId64 "x%" PRId64 " pixels'\n",
		        w, h);
	fprintf(g, "set xlabel 'N (ranks)'\nset ylabel 'seconds'\nset logscale y\nset key outside right\n"
	           "set grid\n");
	int32_t lo = r[0].n, hi = r[0].n;
	for (size_t i = 1; i < nr; i++) {
		lo = r[i].n < lo ? r[i].n : lo;
		hi = r[i].n > hi ? r[i].n : hi;
	}
	if (lo < hi) /* the data's own range, not gnuplot's rounded one */
		fprintf(g, "set xrange [%d:%d]\n", (int)lo, (int)hi);
	fprintf(g, "plot");
	for (size_t a = 0; a < nalg; a++) {
		fprintf(g, "%s '%s' index %zu using 1:%d with linespoints lw 1.5 pt %zu ps 0.5 "
		           "lc rgb '%s' title '%s'",
		        a ? ", \\\n    " : " ", data, a, platform ? 3 : 2, 1 + a % 13, colors[a % 10],
		        names[a]);
		if (platform)
			fprintf(g, ", \\\n    '%s' index %zu using 1:2 with lines lw 1 dt 2 lc rgb '%s' notitle",
			        data, a, colors[a % 10]);
	}
	fputc('\n', g);
	if (fclose(d) != 0 || fclose(g) != 0) {
		d = g = NULL;
		rc = write_failed(data);
		goto out;
	}
	d = g = NULL;
	bool missing = false;
	if ((rc = run_gnuplot(script, &missing)) == 0 && missing)
		rc = fail("--plot needs gnuplot (apt-get install gnuplot-nox)");
	if (rc == 0 && !output_commit(&img))
		rc = write_failed(file);
out:
	if (rc && img.f)
		output_abort(&img);
	if (d)
		fclose(d);
	if (g)
		fclose(g);
	unlink(data);
	unlink(script);
	rmdir(dir);
	return rc;
}

static int compare(const char *ranks, const char *pixels, const char *algs, const char *format,
                   const char *output, const char *plot_file, const struct cs_net *netp,
                   const cs_platform *pf, const struct cs_time_options *to);

int cmd_compare(int argc, char **argv)
{
	static const struct option opts[] = {
		{"algorithm", required_argument, NULL, 'a'}, {"ranks", required_argument, NULL, 'n'},
		{"pixels", required_argument, NULL, 'p'},    {"format", required_argument, NULL, 'f'},
		{"output", required_argument, NULL, 'o'},    {"plot", required_argument, NULL, 'P'},
		MODEL_OPTIONS,                               {"help", no_argument, NULL, 'h'},
		PLATFORM_OPTIONS,                            {NULL, 0, NULL, 0}};
	const char *algs = NULL, *ranks = NULL, *pixels = NULL, *format = "table", *output = NULL,
	           *plot_file = NULL;
	struct platform_args pa = {0};
	struct cs_net net = cs_net_default();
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
		case 'P': plot_file = optarg; break;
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
		case 'h': fputs(compare_help, stdout); return 0;
		case ':': return fail("option %s needs a value; see --help", argv[optind - 1]);
		default: return fail("unknown option %s; see --help", argv[optind - 1]);
		}
	}
	if (optind < argc)
		return fail("unexpected argument '%s'; see --help", argv[optind]);
	cs_platform *pf;
	int rc = open_platform(&pa, &pf);
	if (rc)
		return rc;
	const struct cs_time_options to = {.bytes_per_pixel = net.bytes_per_pixel, .engine = pa.engine};
	rc = compare(ranks, pixels, algs, format, output, plot_file, &net, pf, &to);
	cs_platform_free(pf);
	return rc;
}

static int compare(const char *ranks, const char *pixels, const char *algs, const char *format,
                   const char *output, const char *plot_file, const struct cs_net *netp,
                   const cs_platform *pf, const struct cs_time_options *to)
{
	const struct cs_net net = *netp;
	int rc;
	if (!ranks)
		return fail("-n LIST is required (e.g. 7,100,513 or 1..1024)");
	if (plot_file && plot_name_ok(plot_file))
		return 2;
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
	for (size_t i = 0; i < nn && !rc; i++) {
		const size_t first = nr;
		for (size_t a = 0; a < nalg && !rc; a++) {
			if (cs_algorithm_supports(names[a], ns[i], NULL) != CS_OK)
				continue;
			if (!(rc = measure(names[a], ns[i], w, h, &net, pf, to, &rows[nr])))
				nr++;
		}
		size_t best = first;
		for (size_t j = first + 1; j < nr; j++)
			if (pf ? rows[j].simulated < rows[best].simulated : rows[j].t_comp < rows[best].t_comp)
				best = j;
		if (nr > first)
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
