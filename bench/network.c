/* The flow engine's speed (BENCHMARKS.md): one cs_time_schedule of a
 * schedule on a platform, timed alone (planning excluded), or a sweep of
 * one algorithm over N = 1..NMAX, planning included.
 *   bench-network [OPTIONS] ALGO N PIXELS PLATFORM           one run
 *   bench-network --sweep [OPTIONS] ALGO NMAX PIXELS PLATFORM every N in 1..NMAX
 * OPTIONS: --order plain|staggered (the platform's by default), --lockstep,
 * --simgrid (time with SimGrid), --k-rule minigraphics|icet (radix-k's
 * factors of N).  Prints the engine's seconds, the wall
 * seconds, flows, recomputations, the flows those refilled (visits,
 * cs_timing_visits), the makespan, and the process's peak resident
 * memory. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include <compsched/compsched.h>

static double now(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(int argc, char **argv)
{
	bool sweep = false;
	struct cs_time_options o = {0};
	enum cs_k_rule rule = CS_K_RULE_MINIGRAPHICS;
	int i = 1;
	for (; i < argc && strncmp(argv[i], "--", 2) == 0; i++) {
		if (strcmp(argv[i], "--sweep") == 0)
			sweep = true;
		else if (strcmp(argv[i], "--lockstep") == 0)
			o.lockstep = true;
		else if (strcmp(argv[i], "--simgrid") == 0)
			o.engine = CS_ENGINE_SIMGRID;
		else if (strcmp(argv[i], "--order") == 0 && i + 1 < argc) {
			i++;
			o.order = strcmp(argv[i], "staggered") == 0 ? CS_ORDER_STAGGERED : CS_ORDER_PLAIN;
		} else if (strcmp(argv[i], "--k-rule") == 0 && i + 1 < argc) {
			struct cs_err e;
			if (cs_k_rule_from_name(argv[++i], &rule, &e) != CS_OK) {
				fprintf(stderr, "bench-network: %s\n", e.msg);
				return 2;
			}
		} else {
			fprintf(stderr, "bench-network: unknown option %s\n", argv[i]);
			return 2;
		}
	}
	if (argc - i != 4) {
		fprintf(stderr, "usage: bench-network [--sweep] [--lockstep] [--simgrid] [--order O] "
		                "[--k-rule R] ALGO N PIXELS PLATFORM\n");
		return 2;
	}
	char **a = argv + i;
	struct cs_err err;
	cs_platform *p;
	if (cs_platform_open(a[3], &p, &err) != CS_OK) {
		fprintf(stderr, "%s\n", err.msg);
		return 2;
	}
	const int32_t nmax = atoi(a[1]);
	const int64_t px = atoll(a[2]);
	double t_engine = 0, t0 = now();
	int64_t flows = 0, recomputes = 0, visits = 0;
	double makespan = 0;
	for (int32_t n = sweep ? 1 : nmax; n <= nmax; n++) {
		struct cs_plan_params pp = {.algorithm = a[0], .ranks = n, .width = px, .height = 1,
		                            .k_rule = rule};
		cs_schedule *s;
		if (cs_plan(&pp, &s, &err) != CS_OK) {
			fprintf(stderr, "%s\n", err.msg);
			return 2;
		}
		cs_timing *t;
		double e0 = now();
		if (cs_time_schedule(s, p, &o, &t, &err) != CS_OK) {
			fprintf(stderr, "%s\n", err.msg);
			return 2;
		}
		t_engine += now() - e0;
		flows += cs_timing_flows(t);
		recomputes += cs_timing_recomputes(t);
		visits += cs_timing_visits(t);
		makespan = cs_timing_makespan(t);
		cs_timing_free(t);
		cs_schedule_free(s);
	}
	struct rusage ru;
	getrusage(RUSAGE_SELF, &ru);
	printf("%s%s %s%s N=%s%s P=%s%s: engine %.2f s, wall %.2f s, %lld flows, %lld recomputations, "
	       "%lld visits, last makespan %.9f s, peak RSS %.0f MiB\n",
	       o.engine == CS_ENGINE_SIMGRID ? "SimGrid " : "", a[3], a[0],
	       strcmp(a[0], "radix-k") == 0 ? (rule == CS_K_RULE_ICET ? " (icet)" : " (minigraphics)") : "",
	       sweep ? "1.." : "", a[1],
	       a[2], o.lockstep ? " lockstep" : "", t_engine, now() - t0, (long long)flows,
	       (long long)recomputes, (long long)visits, makespan, (double)ru.ru_maxrss / 1024);
	cs_platform_free(p);
	return 0;
}
