/* compsched reproduce, the part on the modeled machine: the paper's
 * Figure 6 simulated on the xt4 preset (network/presets.c), its Figures 8
 * and 9 (2-3 swap per rank at N = 61, 127, 503, 1021), and direct send and
 * 2-3 swap under both send orders and two NIC depths.  Schedules are timed
 * by the flow engine (free running, the gather to rank 0 included where
 * the paper includes it) on as many threads as the machine has cores. */
#include <inttypes.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "output.h"

static const char *const algs[] = {"direct-send", "binary-swap", "reduced-binary-swap", "2-3-swap"};
enum { NALG = 4 };
static const int64_t sides[3] = {1024, 2048, 4096};

/* One timing to run. */
struct job {
	int si, a;       /* image side index, algorithm index */
	int32_t n;
	const char *order; /* NULL: the platform's */
	int32_t k;       /* tx/rx_inflight; 0: the platform's */
	bool gather, ranks; /* time the gather; keep the per-rank records */
	/* results */
	double exchange, total, gathered;
	double *rt;      /* ranks: n x (exchange, blend, gather) when asked */
	int rc;
	char err[CS_ERR_MSG_SIZE];
};

struct pool {
	struct job *jobs;
	size_t njobs, next;
	pthread_mutex_t lock;
	size_t done;
	bool tty;
};

static double max2(double a, double b) { return a > b ? a : b; }

/* The per-rank figures of the paper's Figure 8: exchange = the compositing
 * stages' time outside blending (communication and waiting), blend = time
 * blending, gather = the gather stage; their sum is when the rank is done. */
static void run_job(struct job *j)
{
	struct cs_err err;
	cs_platform *p = NULL;
	cs_schedule *s = NULL;
	cs_timing *t = NULL;
	const int64_t side = sides[j->si];
	struct cs_plan_params pp = {.algorithm = algs[j->a], .ranks = j->n, .width = side,
		.height = side};
	char v[16];
	snprintf(v, sizeof v, "%d", (int)j->k);
	enum cs_status st = cs_platform_preset("xt4", &p, &err);
	if (st == CS_OK && j->order)
		st = cs_platform_set(p, "send_order", j->order, &err);
	if (st == CS_OK && j->k)
		st = cs_platform_set(p, "tx_inflight", v, &err);
	if (st == CS_OK && j->k)
		st = cs_platform_set(p, "rx_inflight", v, &err);
	if (st == CS_OK)
		st = cs_plan(&pp, &s, &err);
	const struct cs_time_options o = {.gather = j->gather};
	if (st == CS_OK)
		st = cs_time_schedule(s, p, &o, &t, &err);
	if (st == CS_OK) {
		const int32_t ns = cs_timing_stages(t), nc = cs_schedule_stages(s);
		j->exchange = j->total = j->gathered = 0;
		for (int32_t r = 0; r < j->n; r++) {
			double ex = 0, bl = 0, done = 0;
			for (int32_t i = 1; i <= nc; i++) {
				const struct cs_rank_time *x = &cs_timing_ranks(t, i)[r];
				ex += max2(x->send_end, x->recv_end) - x->start;
				bl += x->blend_busy;
				done = x->end;
			}
			double ga = 0;
			if (ns > nc) {
				const struct cs_rank_time *x = &cs_timing_ranks(t, ns)[r];
				ga = x->end - x->start;
			}
			j->exchange = max2(j->exchange, ex);
			j->total = max2(j->total, done);
			j->gathered = max2(j->gathered, done + ga);
			if (j->rt) {
				j->rt[3 * r] = done - bl;
				j->rt[3 * r + 1] = bl;
				j->rt[3 * r + 2] = ga;
			}
		}
	}
	j->rc = st == CS_OK ? 0 : st == CS_ENOMEM ? 1 : 2;
	if (st != CS_OK)
		snprintf(j->err, sizeof j->err, "%s", err.msg);
	cs_timing_free(t);
	cs_schedule_free(s);
	cs_platform_free(p);
}

static void *worker(void *arg)
{
	struct pool *pl = arg;
	for (;;) {
		pthread_mutex_lock(&pl->lock);
		size_t i = pl->next < pl->njobs ? pl->next++ : pl->njobs;
		pthread_mutex_unlock(&pl->lock);
		if (i == pl->njobs)
			return NULL;
		run_job(&pl->jobs[i]);
		pthread_mutex_lock(&pl->lock);
		pl->done++;
		if (pl->tty)
			fprintf(stderr, "\rcompsched reproduce: simulating on xt4 %zu/%zu", pl->done,
			        pl->njobs);
		pthread_mutex_unlock(&pl->lock);
	}
}

/* The engine's cost grows about as the square of N for direct send (N^2
 * messages); the longest first keeps the threads busy to the end. */
static double cost_of(const struct job *j)
{
	const double n = j->n;
	return j->a == 0 ? n * n * (1 + j->si) : n * 10;
}

static int by_cost(const void *x, const void *y)
{
	const double a = cost_of(x), b = cost_of(y);
	return (a < b) - (a > b);
}

/* Figure 6's sample of N: every N to 16, every 16th, every power of two
 * and its neighbours, and the N the paper names (61, 127, 503, 1021, the
 * protocol switches 131/132 and 524/525).  Direct send, whose N^2 messages
 * make it the engine's costliest, takes the powers of two and neighbours to
 * 513, every 128th, and the named N. */
static bool sampled(int a, int32_t n)
{
	static const int32_t named[] = {61, 127, 131, 132, 503, 524, 525, 1021, 1023, 1024};
	for (size_t i = 0; i < sizeof named / sizeof *named; i++)
		if (n == named[i])
			return true;
	bool pow_near = false;
	for (int32_t p = 2; p <= 1024; p *= 2)
		pow_near |= n == p || ((n == p - 1 || n == p + 1) && (a != 0 || p <= 512));
	if (a == 0)
		return n <= 8 || n % 128 == 0 || pow_near;
	return n <= 16 || n % 16 == 0 || pow_near;
}

static void say(char **buf, size_t *len, size_t *cap, const char *fmt, ...)
	__attribute__((format(printf, 4, 5)));
static void say(char **buf, size_t *len, size_t *cap, const char *fmt, ...)
{
	va_list ap;
	for (;;) {
		va_start(ap, fmt);
		int k = vsnprintf(*buf ? *buf + *len : NULL, *buf ? *cap - *len : 0, fmt, ap);
		va_end(ap);
		if (k < 0)
			return;
		if (*buf && *len + (size_t)k < *cap) {
			*len += (size_t)k;
			return;
		}
		size_t nc = (*cap ? *cap * 2 : 4096) + (size_t)k;
		char *q = realloc(*buf, nc);
		if (!q)
			return;
		*buf = q;
		*cap = nc;
	}
}

/* The result of the Figure 6 job (si, a, n), or NULL when not sampled. */
static const struct job *find(const struct job *jobs, size_t nj, int si, int a, int32_t n)
{
	for (size_t i = 0; i < nj; i++)
		if (jobs[i].si == si && jobs[i].a == a && jobs[i].n == n && !jobs[i].order &&
		    !jobs[i].k && !jobs[i].ranks)
			return &jobs[i];
	return NULL;
}

static int write_file(const char *dir, const char *name, const char *text)
{
	char path[4096];
	snprintf(path, sizeof path, "%s/%s", dir, name);
	FILE *f = fopen(path, "w");
	if (!f)
		return write_failed(path);
	fputs(text, f);
	return fclose(f) == 0 ? 0 : write_failed(path);
}

static const char fig6_plot[] =
	"set multiplot layout 3,2 title 'Figure 6, simulated on xt4 (flow engine: 8x8x8 torus, "
	"SeaStar2 NIC, MPI protocols)'\n"
	"set xlabel 'N'\nset key top left font ',8'\nset logscale y\n"
	"do for [s in '1024 2048 4096'] { do for [col in '4 5'] {\n"
	"  set title sprintf('%sx%s: %s', s, s, col eq '4' ? 'exchange time (s)' : 'total time (s)')\n"
	"  plot for [a in 'direct-send binary-swap reduced-binary-swap 2-3-swap'] "
	"'figure6-simulated.tsv' using ((strcol(1) eq s && strcol(2) eq a) ? $3 : NaN):(column(col+0)) "
	"with linespoints pt 7 ps 0.3 title a\n} }\nunset multiplot\n";

/* Figures 8 and 9: one panel per N that was run (their rank counts). */
static void fig89_plot(char *buf, size_t cap, const int32_t *ns, size_t nn)
{
	size_t len = (size_t)snprintf(
		buf, cap,
		"set multiplot layout 2,2 title '2-3 swap per rank, simulated on xt4, 1024^2 (Figures 8 "
		"and 9)'\nset xlabel 'rank'\nset ylabel 'seconds'\nset key top left font ',8'\n"
		"set style fill solid\ndo for [n in '");
	for (size_t i = 0; i < nn && len < cap; i++)
		len += (size_t)snprintf(buf + len, cap - len, "%s%d", i ? " " : "", (int)ns[i]);
	if (len < cap)
		snprintf(buf + len, cap - len,
		         "'] {\n  set title sprintf('N = %%s', n)\n"
		         "  plot 'figures8-9.tsv' using ((strcol(1) eq n) ? $2 : NaN):($3+$4+$5) with "
		         "impulses lw 2 title 'gather', '' using ((strcol(1) eq n) ? $2 : NaN):($3+$4) with "
		         "impulses lw 2 title 'blend', '' using ((strcol(1) eq n) ? $2 : NaN):3 with "
		         "impulses lw 2 title 'exchange'\n}\nunset multiplot\n");
}

static int plots(const char *dir, const int32_t *ns89, size_t n89, bool *missing)
{
	char body89[1024];
	fig89_plot(body89, sizeof body89, ns89, n89);
	const struct {
		const char *name, *body, *size;
	} p[] = {{"figure6-simulated", fig6_plot, "1100,1200"}, {"figures8-9", body89, "1100,800"}};
	int rc = 0;
	/* no Figures 8 and 9 below N = 61 (--max-n) */
	for (size_t i = 0; i < (n89 ? 2u : 1u) && !rc && !*missing; i++)
		for (int k = 0; k < 2 && !rc && !*missing; k++) {
			char name[64], path[4096], text[4096];
			snprintf(name, sizeof name, "%s-%s.gp", p[i].name, k ? "svg" : "png");
			snprintf(text, sizeof text,
			         "# generated by compsched reproduce\ncd '%s'\nset datafile separator '\\t'\n"
			         "set terminal %s size %s\nset output '%s.%s'\n%s",
			         dir, k ? "svg" : "pngcairo", p[i].size, p[i].name, k ? "svg" : "png",
			         p[i].body);
			if ((rc = write_file(dir, name, text)))
				break;
			snprintf(path, sizeof path, "%s/%s", dir, name);
			rc = run_gnuplot(path, missing);
		}
	return rc;
}

int reproduce_network(const char *dir, int32_t hi, char **summary)
{
	*summary = NULL;
	/* the jobs: Figure 6's sample, Figures 8 and 9, the orders */
	size_t cap = 4096, nj = 0;
	struct job *jobs = calloc(cap, sizeof *jobs);
	if (!jobs)
		return fail("out of memory");
	for (int si = 0; si < 3; si++)
		for (int a = 0; a < NALG; a++)
			for (int32_t n = 1; n <= hi; n++)
				if (sampled(a, n) && cs_algorithm_supports(algs[a], n, NULL) == CS_OK && nj < cap)
					jobs[nj++] = (struct job){.si = si, .a = a, .n = n};
	static const int32_t fig89[] = {61, 127, 503, 1021};
	for (size_t i = 0; i < 4; i++)
		if (fig89[i] <= hi && nj < cap) {
			jobs[nj] = (struct job){.a = 3, .n = fig89[i], .gather = true, .ranks = true};
			jobs[nj].rt = malloc((size_t)fig89[i] * 3 * sizeof *jobs[nj].rt);
			if (!jobs[nj++].rt) {
				free(jobs);
				return fail("out of memory");
			}
		}
	/* send order and NIC depth: which the paper's code likely had (K = 1,
	 * plain) against the others, at N = 128 (1024^2) */
	static const char *const orders[] = {"plain", "staggered"};
	if (128 <= hi)
		for (int a = 0; a < NALG; a += 3)
			for (int o = 0; o < 2; o++)
				for (int32_t k = 1; k <= 4; k *= 4)
					jobs[nj++] = (struct job){.a = a, .n = 128, .order = orders[o], .k = k};
	qsort(jobs, nj, sizeof *jobs, by_cost);

	struct pool pl = {jobs, nj, 0, PTHREAD_MUTEX_INITIALIZER, 0, isatty(2) != 0};
	long cores = sysconf(_SC_NPROCESSORS_ONLN);
	int nt = cores < 1 ? 1 : cores > 16 ? 16 : (int)cores;
	pthread_t th[16];
	int started = 0;
	for (int i = 0; i < nt; i++)
		started += pthread_create(&th[started], NULL, worker, &pl) == 0;
	if (started == 0)
		worker(&pl);
	for (int i = 0; i < started; i++)
		pthread_join(th[i], NULL);
	if (pl.tty)
		fputs("\r\033[K", stderr);
	int rc = 0;
	for (size_t i = 0; i < nj && !rc; i++)
		if (jobs[i].rc)
			rc = jobs[i].rc == 1 ? (fail("out of memory"), 1) : fail("%s", jobs[i].err);

	/* data */
	char *t6 = NULL, *t89 = NULL, *s = NULL;
	size_t l6 = 0, c6 = 0, l89 = 0, c89 = 0, ls = 0, cs = 0;
	say(&t6, &l6, &c6, "side\talgorithm\tranks\tt_exchange\tt_total\n");
	for (int si = 0; si < 3 && !rc; si++)
		for (int a = 0; a < NALG; a++)
			for (int32_t n = 1; n <= hi; n++) {
				const struct job *j = find(jobs, nj, si, a, n);
				if (j)
					say(&t6, &l6, &c6, "%lld\t%s\t%d\t%.6g\t%.6g\n", (long long)sides[si], algs[a],
					    (int)n, j->exchange, j->total);
			}
	say(&t89, &l89, &c89, "ranks\trank\tt_exchange\tt_blend\tt_gather\tt_total\n");
	say(&s, &ls, &cs,
	    "\nFigure 6, simulated on xt4 (flow engine, free running; docs/network.md): total and\n"
	    "exchange time at a sample of N (every N to 16, every 16th, powers of two and\n"
	    "their neighbours, and the N the paper names; direct send: to 8, every 128th,\n"
	    "powers of two and neighbours to 513, and the named N)\n");
	for (int si = 0; si < 3 && !rc; si++) {
		const int64_t side = sides[si];
		int ds_wins = 0, npow = 0, faster = 0, nrb = 0;
		double worst = 0, lo23 = INFINITY, hi23 = 0;
		int32_t worst_at = 0;
		for (int32_t n = 2; n <= hi; n++) {
			const struct job *d = find(jobs, nj, si, 0, n), *t = find(jobs, nj, si, 3, n),
			                 *r = find(jobs, nj, si, 2, n);
			if (t) {
				lo23 = t->total < lo23 ? t->total : lo23;
				hi23 = max2(hi23, t->total);
			}
			if (d && t) {
				npow++;
				ds_wins += d->total < t->total;
			}
			if (t && r && (n & (n - 1))) {
				nrb++;
				faster += t->total < r->total;
			}
			int32_t p2 = 1;
			while (p2 * 2 <= n)
				p2 *= 2;
			const struct job *b = find(jobs, nj, si, 1, p2);
			if (t && b && (n & (n - 1)) && t->total / b->total > worst) {
				worst = t->total / b->total;
				worst_at = n;
			}
		}
		const struct job *d1 = find(jobs, nj, si, 0, hi), *t1 = find(jobs, nj, si, 3, hi);
		say(&s, &ls, &cs,
		    "  %lldx%lld: direct send faster than 2-3 swap at %d of %d N; at N = %d direct send "
		    "%.4g s, 2-3 swap %.4g s (%.2fx); 2-3 swap from %.4g to %.4g s over N = 2..%d; at most "
		    "%.3fx binary swap at the power of two below (N = %d); faster than reduced binary swap "
		    "at %d of %d N\n",
		    (long long)side, (long long)side, ds_wins, npow, (int)hi, d1 ? d1->total : NAN,
		    t1 ? t1->total : NAN, d1 && t1 ? d1->total / t1->total : NAN, lo23, hi23, (int)hi,
		    worst, (int)worst_at, faster, nrb);
		for (int32_t m = 131; m <= 524; m += 393) {
			const struct job *x = find(jobs, nj, si, 0, m), *y = find(jobs, nj, si, 0, m + 1);
			if (x && y && si == (m == 131 ? 0 : 1))
				say(&s, &ls, &cs,
				    "  %lldx%lld: direct send at N = %d: %.4g s, at %d: %.4g s (%+.1f%%; paper: "
				    "a sudden drop, the eager protocol from %d on)\n",
				    (long long)side, (long long)side, (int)m, x->total, (int)m + 1, y->total,
				    100 * (y->total / x->total - 1), (int)m + 1);
		}
	}
	say(&s, &ls, &cs,
	    "\nFigures 8 and 9, simulated (2-3 swap, 1024^2, per rank T = exchange + blend + "
	    "gather to rank 0)\n");
	static const int paper_ratio[] = {43, 52, 50, 57};
	for (size_t i = 0; i < 4; i++)
		for (size_t k = 0; k < nj && !rc; k++) {
			const struct job *j = &jobs[k];
			if (!j->ranks || j->n != fig89[i])
				continue;
			double tmax = 0, tmin = INFINITY;
			for (int32_t r = 0; r < j->n; r++) {
				const double *x = &j->rt[3 * r];
				const double tt = x[0] + x[1] + x[2];
				tmax = max2(tmax, tt);
				tmin = tt < tmin ? tt : tmin;
				say(&t89, &l89, &c89, "%d\t%d\t%.6g\t%.6g\t%.6g\t%.6g\n", (int)j->n, (int)r, x[0],
				    x[1], x[2], tt);
			}
			say(&s, &ls, &cs,
			    "  N = %4d: T from %.4g to %.4g s, difference ratio (max T - min T) / max T = "
			    "%.0f%% (paper: %d%%)\n",
			    (int)j->n, tmin, tmax, 100 * (tmax - tmin) / tmax, paper_ratio[i]);
		}
	say(&s, &ls, &cs,
	    "\nSend order and NIC depth (xt4, N = 128, 1024^2; total time, s): the paper's code most "
	    "likely\nposted in plain order with one message in flight per NIC (K = 1)\n");
	say(&s, &ls, &cs, "  %-12s %-10s %12s %12s\n", "algorithm", "order", "K = 1", "K = 4");
	for (int a = 0; a < NALG; a += 3)
		for (int o = 0; o < 2; o++) {
			double v[2] = {NAN, NAN};
			for (size_t k = 0; k < nj; k++)
				if (jobs[k].a == a && jobs[k].order == orders[o])
					v[jobs[k].k == 4] = jobs[k].total;
			if (128 <= hi)
				say(&s, &ls, &cs, "  %-12s %-10s %12.6f %12.6f\n", algs[a], orders[o], v[0], v[1]);
		}
	if (!rc && (!t6 || !t89 || !s))
		rc = fail("out of memory");
	if (!rc)
		rc = write_file(dir, "figure6-simulated.tsv", t6);
	if (!rc)
		rc = write_file(dir, "figures8-9.tsv", t89);
	bool missing = false;
	int32_t ns89[4];
	size_t n89 = 0;
	for (size_t i = 0; i < 4; i++)
		if (fig89[i] <= hi)
			ns89[n89++] = fig89[i];
	if (!rc)
		rc = plots(dir, ns89, n89, &missing);
	free(t6);
	free(t89);
	for (size_t i = 0; i < nj; i++)
		free(jobs[i].rt);
	free(jobs);
	if (rc) {
		free(s);
		return rc;
	}
	*summary = s;
	return 0;
}
