/* The flow engine's speed (BENCHMARKS.md): one free-running cs_time_schedule
 * of a schedule on a platform, timed alone (planning excluded), or a sweep
 * of one algorithm over N = 1..NMAX, planning included.
 *   bench-network ALGO N PIXELS PLATFORM [ORDER] [simgrid]     one run
 *   bench-network --sweep ALGO NMAX PIXELS PLATFORM [ORDER] [simgrid]
 *                                                      every N in 1..NMAX
 * ORDER is plain, staggered or platform; simgrid times with SimGrid. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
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
	const bool sweep = argc > 1 && strcmp(argv[1], "--sweep") == 0;
	char **a = argv + sweep;
	if (argc - sweep < 5) {
		fprintf(stderr, "usage: bench-network [--sweep] ALGO N PIXELS PLATFORM [plain|staggered|platform] [simgrid]\n");
		return 2;
	}
	struct cs_err err;
	cs_platform *p;
	if (cs_platform_open(a[4], &p, &err) != CS_OK) {
		fprintf(stderr, "%s\n", err.msg);
		return 2;
	}
	struct cs_time_options o = {0};
	if (argc - sweep > 5)
		o.order = strcmp(a[5], "staggered") == 0 ? CS_ORDER_STAGGERED
		          : strcmp(a[5], "plain") == 0   ? CS_ORDER_PLAIN
		                                         : CS_ORDER_PLATFORM;
	if (argc - sweep > 6 && strcmp(a[6], "simgrid") == 0)
		o.engine = CS_ENGINE_SIMGRID;
	const int32_t nmax = atoi(a[2]);
	const int64_t px = atoll(a[3]);
	double t_engine = 0, t0 = now();
	int64_t flows = 0, recomputes = 0;
	double makespan = 0;
	for (int32_t n = sweep ? 1 : nmax; n <= nmax; n++) {
		struct cs_plan_params pp = {.algorithm = a[1], .ranks = n, .width = px,
			.height = 1};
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
		makespan = cs_timing_makespan(t);
		cs_timing_free(t);
		cs_schedule_free(s);
	}
	printf("%s%s %s N=%s%s P=%s: engine %.2f s, wall %.2f s, %lld flows, %lld recomputations, "
	       "last makespan %.6f s\n", o.engine == CS_ENGINE_SIMGRID ? "SimGrid " : "", a[4], a[1], sweep ? "1.." : "", a[2], a[3], t_engine,
	       now() - t0, (long long)flows, (long long)recomputes, makespan);
	cs_platform_free(p);
	return 0;
}
