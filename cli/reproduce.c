/* compsched reproduce: the paper's checkable figures in one command.
 * Plans every schedule, measures it with the library's cost model, writes
 * the data as TSV, plots it with gnuplot (generated scripts, run as a child
 * process), and prints the summary that REPRODUCTION.md records. */
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli.h"
#include "output.h"

extern char **environ;

static const char *reproduce_help =
	"usage: compsched reproduce [-o DIR] [--max-n N]\n"
	"Sweep N = 1..1024 (and the image sizes 1024^2, 2048^2, 4096^2 for Figure 6),\n"
	"write data (TSV), gnuplot plots (PNG and SVG) and summary.txt to DIR\n"
	"(default: reproduce), and print the summary: Figure 7, section 5's pixel\n"
	"figures, Table 1 against the schedules, Figure 6 under equation 8 with\n"
	"MPI's protocols, and Figures 6, 8 and 9 simulated on the xt4 platform (the\n"
	"flow engine of `compsched time`, on every core).\n"
	"  -o, --output DIR  output folder (created if missing)\n"
	"      --max-n N     sweep 1..N instead of 1..1024\n";

/* Figure 6's model: the paper's Cray XT4 (SeaStar2, Cray MPT).  Eager up
 * to MPICH_MAX_SHORT_MSG_SIZE = 128000 bytes (the machine's default, which
 * the paper names); above it a rendezvous costs one more round trip. */
#define EAGER_LIMIT 128000.0
#define RENDEZVOUS_EXTRA(net) (2 * (net).latency)

static const char *const algs[] = {"direct-send", "binary-swap", "reduced-binary-swap", "2-3-swap"};
enum { NALG = 4 };

struct progress {
	bool tty;
	long done, total;
	int shown;
};

static void tick(struct progress *p, const char *what)
{
	p->done++;
	if (!p->tty)
		return;
	int pct = (int)(100 * p->done / p->total);
	if (pct == p->shown && p->done != p->total)
		return;
	p->shown = pct;
	char bar[41];
	int k = pct * 40 / 100;
	memset(bar, '#', (size_t)k);
	memset(bar + k, ' ', (size_t)(40 - k));
	bar[40] = '\0';
	fprintf(stderr, "\rcompsched reproduce: [%s] %3d%% %-28s", bar, pct, what);
	if (p->done == p->total)
		fputs("\r\033[K", stderr);
}

static int clog2(int32_t n)
{
	int k = 0;
	while (((int64_t)1 << k) < n)
		k++;
	return k;
}

/* Table 1, per algorithm: Nsendrecv, Psendrecv / P, Pblend / P. */
static void table1(int a, int32_t n, double f[3])
{
	double N = n, c = clog2(n), pc = ldexp(1.0, (int)c);
	switch (a) {
	case 0: f[0] = N - 1, f[1] = 1 - 1 / N, f[2] = 1; break;
	case 1: f[0] = log2(N), f[1] = 1 - 1 / N, f[2] = 2 * (1 - 1 / N); break;
	case 2: f[0] = c + 1, f[1] = 2 - 1 / pc, f[2] = 2 * (2 - 1 / pc); break;
	default: f[0] = 4 * c, f[1] = 4.0 / 3, f[2] = 2; break;
	}
	if (n == 1)
		f[0] = f[1] = f[2] = 0;
}

static FILE *open_in(const char *dir, const char *name, char *path, size_t cap)
{
	snprintf(path, cap, "%s/%s", dir, name);
	return fopen(path, "w");
}

struct exceed {
	int alg;
	int32_t n;
	int q;
	double measured, formula;
};

int cmd_reproduce(int argc, char **argv)
{
	static const struct option opts[] = {{"output", required_argument, NULL, 'o'},
	                                     {"max-n", required_argument, NULL, 'm'},
	                                     {"help", no_argument, NULL, 'h'},
	                                     {NULL, 0, NULL, 0}};
	const char *dir = "reproduce";
	int64_t maxn = 1024;
	int c;
	opterr = 0;
	optind = 1;
	while ((c = getopt_long(argc, argv, ":o:h", opts, NULL)) != -1) {
		switch (c) {
		case 'o': dir = optarg; break;
		case 'm':
			if (!parse_i64(optarg, 2, 4096, &maxn))
				return fail("--max-n: '%s' is not a rank count in 2..4096", optarg);
			break;
		case 'h': fputs(reproduce_help, stdout); return 0;
		case ':': return fail("option %s needs a value; see --help", argv[optind - 1]);
		default: return fail("unknown option %s; see --help", argv[optind - 1]);
		}
	}
	if (optind < argc)
		return fail("unexpected argument '%s'; see --help", argv[optind]);
	if (mkdir(dir, 0777) != 0 && errno != EEXIST)
		return fail("cannot create %s: %s", dir, strerror(errno));
	struct stat sb;
	if (stat(dir, &sb) != 0 || !S_ISDIR(sb.st_mode))
		return fail("%s is not a folder", dir);

	const int32_t hi = (int32_t)maxn;
	static const int64_t sides[3] = {1024, 2048, 4096};
	char path[4096];
	FILE *f7 = open_in(dir, "figure7.tsv", path, sizeof path);
	FILE *t1 = f7 ? open_in(dir, "table1.tsv", path, sizeof path) : NULL;
	FILE *f6 = t1 ? open_in(dir, "figure6.tsv", path, sizeof path) : NULL;
	if (!f7 || !t1 || !f6) {
		int rc = write_failed(path);
		if (f7)
			fclose(f7);
		if (t1)
			fclose(t1);
		return rc;
	}
	fprintf(f7, "ranks\tstages\tceil_log2\tfloor_log2\tnsendrecv\tbound_4ceil\tpsendrecv_P\tpblend_P"
	            "\tpartners_per_stage\n");
	fprintf(t1, "algorithm\tranks\tnsendrecv\tnsendrecv_paper\tpsendrecv_P\tpsendrecv_paper\t"
	            "pblend_P\tpblend_paper\tabove_paper\n");
	fprintf(f6, "side\talgorithm\tranks\tt_exchange\tt_total\n");

	struct cs_net net = cs_net_default();
	struct cs_sweep_stats st23 = {0};
	struct exceed *ex = NULL;
	size_t nex = 0, excap = 0, nround = 0, round_by[NALG] = {0};
	double drop_at[3][NALG] = {{0}};
	double *ttot = calloc((size_t)3 * NALG * ((size_t)hi + 1), sizeof *ttot);
	if (!ttot) {
		fclose(f7);
		fclose(t1);
		fclose(f6);
		return fail("out of memory");
	}
#define TT(si, a, n) ttot[((size_t)(si) * NALG + (size_t)(a)) * ((size_t)hi + 1) + (size_t)(n)]
	struct progress pg = {isatty(2) != 0, 0, 3L * NALG * hi, -1};
	int rc = 0;
	for (int si = 0; si < 3 && !rc; si++) {
		const int64_t side = sides[si], P = side * side;
		for (int a = 0; a < NALG && !rc; a++) {
			double prev = 0;
			char what[64];
			snprintf(what, sizeof what, "%s %lldx%lld", algs[a], (long long)side, (long long)side);
			for (int32_t n = 1; n <= hi; n++) {
				tick(&pg, what);
				if (cs_algorithm_supports(algs[a], n, NULL) != CS_OK)
					continue;
				struct cs_plan_params pp = {.algorithm = algs[a], .ranks = n,
					.width = side, .height = side};
				cs_schedule *s;
				struct cs_err err;
				if (cs_plan(&pp, &s, &err) != CS_OK) {
					rc = fail_err(&err);
					break;
				}
				struct cs_protocol_time pt;
				cs_predict_protocol(s, &net, EAGER_LIMIT, RENDEZVOUS_EXTRA(net), &pt, NULL);
				fprintf(f6, "%lld\t%s\t%d\t%.6g\t%.6g\n", (long long)side, algs[a], (int)n,
				        pt.t_exchange, pt.t_total);
				/* the first N where the time falls by more than 5% with one
				 * more rank: a protocol switch, not piece rounding */
				if (n > 1 && pt.t_total < 0.95 * prev && drop_at[si][a] == 0)
					drop_at[si][a] = n;
				prev = pt.t_total;
				TT(si, a, n) = pt.t_total;
				if (si == 0) {
					cs_cost *cost;
					if (cs_cost_create(s, &cost, &err) != CS_OK) {
						cs_schedule_free(s);
						rc = fail_err(&err);
						break;
					}
					const struct cs_cost_totals *t = cs_cost_totals(cost);
					double m[3] = {(double)t->nsendrecv, (double)t->psendrecv / (double)P,
					               (double)t->pblend / (double)P};
					double fm[3];
					table1(a, n, fm);
					/* Pieces are whole pixels, so a rank's pixel counts may
					 * exceed a formula in fractions of P by up to a pixel per
					 * piece it sends, receives or blends: per stage at most
					 * its partners or sources.  That is rounding, not a
					 * broken bound. */
					int64_t round_px = 0;
					for (int32_t i = 1; i <= t->stages; i++) {
						const struct cs_stage_cost *sc = cs_cost_stage(cost, i);
						size_t nb;
						const struct cs_blend *bl = cs_schedule_blends(s, i, &nb);
						uint32_t k = 1;
						for (size_t j = 0; j < nb; j++)
							k = bl[j].nsources > k ? bl[j].nsources : k;
						round_px += (sc->max_partners > (int32_t)k ? sc->max_partners : (int32_t)k);
					}
					/* above_paper: which quantities exceed the formula, "r"
					 * by rounding, "!" beyond it, "-" where none does */
					char above[16] = "";
					for (int q = 0; q < 3; q++) {
						static const char *qs[] = {"N", "Psr", "Pbl"};
						double slack = q == 0 ? 1e-9 : (double)round_px / (double)P + 1e-12;
						if (m[q] > fm[q] + 1e-12) {
							size_t l = strlen(above);
							snprintf(above + l, sizeof above - l, "%s%s%s", l ? "," : "", qs[q],
							         m[q] <= fm[q] + slack ? "(r)" : "(!)");
						}
						if (m[q] > fm[q] + 1e-12 && m[q] <= fm[q] + slack) {
							nround++;
							round_by[a]++;
						} else if (m[q] > fm[q] + slack) {
							if (nex == excap) {
								excap = excap ? 2 * excap : 64;
								struct exceed *v = realloc(ex, excap * sizeof *v);
								if (!v) {
									cs_cost_free(cost);
									cs_schedule_free(s);
									rc = fail("out of memory");
									break;
								}
								ex = v;
							}
							ex[nex++] = (struct exceed){a, n, q, m[q], fm[q]};
						}
					}
					fprintf(t1, "%s\t%d\t%.0f\t%.6g\t%.6f\t%.6f\t%.6f\t%.6f\t%s\n", algs[a], (int)n,
					        m[0], fm[0], m[1], fm[1], m[2], fm[2], above[0] ? above : "-");
					if (a == 3) {
						cs_sweep_stats_add(&st23, cost);
						fprintf(f7, "%d\t%d\t%d\t%d\t%" PRId64 "\t%d\t%.6f\t%.6f\t", (int)n,
						        (int)t->stages, clog2(n), t->stages, t->nsendrecv, 4 * clog2(n),
						        m[1], m[2]);
						for (int32_t i = 1; i <= t->stages; i++)
							fprintf(f7, "%s%d", i > 1 ? "," : "", (int)cs_cost_stage(cost, i)->max_partners);
						fputc('\n', f7);
					}
					cs_cost_free(cost);
				}
				cs_schedule_free(s);
			}
		}
	}
	bool werr = ferror(f7) || ferror(t1) || ferror(f6);
	werr |= fclose(f7) != 0;
	werr |= fclose(t1) != 0;
	werr |= fclose(f6) != 0;
	if (!rc && werr)
		rc = fail("cannot write the data files in %s", dir);
	if (rc) {
		free(ex);
		free(ttot);
		return rc;
	}

	/* Plots: one generated gnuplot script per figure, PNG and SVG each. */
	static const struct {
		const char *name, *body;
	} plots[] = {
		{"figure7",
		 "set title 'Figure 7: 2-3 swap, maximum number of communications (1024^2)'\n"
		 "set xlabel 'N'\nset ylabel 'Nsendrecv'\nset key top left\n"
		 "plot 'figure7.tsv' using 1:6 with lines lw 2 title '4 x ceil(log2 N) (Table 1)', "
		 "'' using 1:5 with points pt 7 ps 0.4 title 'measured', "
		 "'' using 1:(1.98*$3) with lines dt 2 title 'paper average 1.98 x ceil(log2 N)', "
		 "'' using 1:(1.98*$4) with lines dt 3 title '1.98 x floor(log2 N)'\n"},
		{"section5",
		 "set title 'Section 5: 2-3 swap pixels per rank (1024^2), in P'\n"
		 "set xlabel 'N'\nset ylabel 'multiple of P'\nset key bottom right\nset yrange [0:2.2]\n"
		 "plot 'figure7.tsv' using 1:7 with points pt 7 ps 0.4 title 'Psendrecv', "
		 "'' using 1:8 with points pt 7 ps 0.4 title 'Pblend', "
		 "4.0/3 with lines dt 2 title '4/3 (section 4.4)', 2 with lines dt 3 title '2'\n"},
		{"figure6",
		 "set multiplot layout 3,2 title 'Figure 6, modeled (Cray XT4-like: 7 us, 1.6 GB/s, eager <= 128000 B)'\n"
		 "set xlabel 'N'\nset key top left font ',8'\nset logscale y\n"
		 "do for [s in '1024 2048 4096'] { do for [col in '4 5'] {\n"
		 "  set title sprintf('%sx%s: %s', s, s, col eq '4' ? 'exchange time (s)' : 'total time (s)')\n"
		 "  plot for [a in 'direct-send binary-swap reduced-binary-swap 2-3-swap'] "
		 "'figure6.tsv' using ((strcol(1) eq s && strcol(2) eq a) ? $3 : NaN):(column(col+0)) "
		 "with points pt 7 ps 0.3 title a\n} }\nunset multiplot\n"},
	};
	bool missing = false;
	for (size_t i = 0; i < sizeof plots / sizeof plots[0] && !rc && !missing; i++) {
		for (int k = 0; k < 2 && !rc && !missing; k++) {
			char script[64];
			snprintf(script, sizeof script, "%s-%s.gp", plots[i].name, k ? "svg" : "png");
			FILE *g = open_in(dir, script, path, sizeof path);
			if (!g) {
				rc = write_failed(path);
				break;
			}
			bool six = strcmp(plots[i].name, "figure6") == 0;
			fprintf(g, "# generated by compsched reproduce\ncd '%s'\nset datafile separator '\\t'\n"
			           "set terminal %s size %s\nset output '%s.%s'\n%s",
			        dir, k ? "svg" : "pngcairo", six ? (k ? "1100,1200" : "1100,1200") : "900,540",
			        plots[i].name, k ? "svg" : "png", plots[i].body);
			if (fclose(g) != 0)
				rc = write_failed(path);
			else
				rc = run_gnuplot(path, &missing);
		}
	}

	/* Figure 6, 8 and 9 on the modeled machine (reproduce_net.c) */
	char *net_summary = NULL;
	if (!rc)
		rc = reproduce_network(dir, hi, &net_summary);

	/* The summary, printed and kept. */
	FILE *sum = rc ? NULL : open_in(dir, "summary.txt", path, sizeof path);
	if (!rc && !sum)
		rc = write_failed(path);
	for (int pass = 0; pass < 2 && !rc; pass++) {
		FILE *o = pass ? stdout : sum;
		const struct cs_sweep_stats *u = &st23;
		fprintf(o, "compsched reproduce, N = 1..%d (Yu, Wang, Ma: 2-3 swap, SC08)\n\n", (int)hi);
		fprintf(o, "Figure 7 (2-3 swap, 1024^2): Nsendrecv, equation 9, per N\n");
		fprintf(o, "  max %" PRId64 " at N = %d; never above 4 x ceil(log2 N)\n", u->nsr_max,
		        (int)u->nsr_max_at);
		fprintf(o, "  mean %.4f x ceil(log2 N), %.4f x floor(log2 N) (paper: 1.98 x ceil(log2 N))\n",
		        u->nsr_ceil_sum / u->count, u->nsr_floor_sum / u->count);
		fprintf(o, "  per-stage maxima over %" PRId64 " stages: 1: %.1f%%, 2: %.1f%%, 3: %.1f%%, "
		           "4: %.1f%% (paper: about 80%% one or two)\n",
		        u->stages, 100.0 * (double)u->partner_hist[1] / (double)u->stages,
		        100.0 * (double)u->partner_hist[2] / (double)u->stages,
		        100.0 * (double)u->partner_hist[3] / (double)u->stages,
		        100.0 * (double)u->partner_hist[4] / (double)u->stages);
		fprintf(o, "\nSection 5 (2-3 swap, 1024^2), in P\n");
		fprintf(o, "  Psendrecv max %.4f (N = %d), mean %.4f (paper: 1.23, 1.19)\n", u->psr_max,
		        (int)u->psr_at, u->psr_sum / u->count);
		fprintf(o, "  Pblend    max %.4f (N = %d), mean %.4f (paper: 2.0, 1.80)\n", u->pb_max,
		        (int)u->pb_at, u->pb_sum / u->count);
		fprintf(o, "\nTable 1 against the schedules (1024^2, every N): %zu values above the paper's "
		           "formula by integer rounding (at most a pixel per piece), %zu beyond that\n",
		        nround, nex);
		for (int a = 0; a < NALG; a++)
			fprintf(o, "  %s: %zu by rounding\n", algs[a], round_by[a]);
		static const char *qn[] = {"Nsendrecv", "Psendrecv/P", "Pblend/P"};
		size_t shown = 0;
		for (size_t i = 0; i < nex && shown < 12; i++, shown++)
			fprintf(o, "  %s N = %d: %s %.6g > %.6g\n", algs[ex[i].alg], (int)ex[i].n, qn[ex[i].q],
			        ex[i].measured, ex[i].formula);
		if (nex > shown)
			fprintf(o, "  ... %zu more in table1.tsv\n", nex - shown);
		fprintf(o, "\nFigure 6, modeled (latency %g s, %g B/s, blend %g B/s, %g B/pixel, eager <= "
		           "%.0f B, rendezvous +%g s)\n",
		        net.latency, net.bandwidth, net.blend_rate, net.bytes_per_pixel, EAGER_LIMIT,
		        RENDEZVOUS_EXTRA(net));
		for (int si = 0; si < 3; si++) {
			if (drop_at[si][0] != 0)
				fprintf(o, "  %lldx%lld: direct send drops from N = %d to %d (paper: 131 to 132 at "
				           "1024^2, 524 to 525 at 2048^2)\n",
				        (long long)sides[si], (long long)sides[si], (int)drop_at[si][0] - 1,
				        (int)drop_at[si][0]);
			else
				fprintf(o, "  %lldx%lld: no direct-send drop up to N = %d\n", (long long)sides[si],
				        (long long)sides[si], (int)hi);
		}
		for (int si = 0; si < 3; si++) {
			/* section 5: 2-3 swap at most twice binary swap (on the power of
			 * two below), and against reduced binary swap */
			double worst = 0;
			int32_t worst_at = 0, faster = 0, npow = 0, ds_wins = 0;
			for (int32_t n = 3; n <= hi; n++) {
				if ((n & (n - 1)) == 0)
					continue;
				npow++;
				int32_t p2 = 1;
				while (p2 * 2 <= n)
					p2 *= 2;
				double r = TT(si, 3, n) / TT(si, 1, p2);
				if (r > worst) {
					worst = r;
					worst_at = n;
				}
				faster += TT(si, 3, n) < TT(si, 2, n);
				ds_wins += TT(si, 0, n) < TT(si, 3, n);
			}
			fprintf(o, "  %lldx%lld: 2-3 swap / binary swap at the power of two below: at most %.3f "
			           "(N = %d; paper: at most 2); faster than reduced binary swap at %d of %d N; "
			           "direct send faster than 2-3 swap at %d of %d N\n",
			        (long long)sides[si], (long long)sides[si], worst, (int)worst_at, (int)faster,
			        (int)npow, (int)ds_wins, (int)npow);
		}
		if (net_summary)
			fputs(net_summary, o);
		if (missing)
			fprintf(o, "\nplots skipped: gnuplot not found (apt-get install gnuplot-nox)\n");
		else
			fprintf(o, "\ndata, plots and this summary: %s/\n", dir);
	}
	if (sum && fclose(sum) != 0 && !rc)
		rc = write_failed(path);
	free(net_summary);
	free(ex);
	free(ttot);
	return rc;
}
