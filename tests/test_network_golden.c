/* The flow engine against its own past: tests/network/golden.tsv holds the
 * timings the engine gave before it was rebuilt for scale (issue 25, the
 * engine of commit 2fd9430), for every preset, every algorithm and a
 * sample of N up to 1024, free running and in lockstep, with and without
 * the gather.  The rebuilt engine must give the same times within 1e-9
 * relative: the max-min allocation is unique, but a rate recomputed over a
 * smaller set of flows can differ from the old one in its last bits, and
 * flows that then end within rounding of each other may be taken in
 * another order (docs/network.md, "Sharing").  The test reports how many
 * cases agree to the bit.
 *
 *   test_network_golden                 the check (CS_SWEEP_STRIDE: every k-th case)
 *   test_network_golden --write FILE    the table from this build's engine */
#include <errno.h>
#include <math.h>

#include "common.h"

static const char *const presets[] = {"xt4", "fat-tree", "dragonfly", "crossbar", "here"};
static const char *const algorithms[] = {"2-3-swap", "binary-swap", "reduced-binary-swap",
                                         "padded-binary-swap", "direct-send", "radix-k", "tree",
                                         "telescoping-binary-swap", "234-swap"};
static const int32_t ns[] = {1,  2,  3,  4,   5,   6,   7,   8,   9,   12,  13,  16,
                             17, 24, 31, 32,  33,  48,  61,  64,  65,  100, 127, 128,
                             129, 255, 256, 257, 500, 511, 512, 513, 1000, 1023, 1024};

/* One case of the table. */
struct gcase {
	const char *preset, *alg;
	int32_t n;
	bool lockstep, gather;
};

/* Direct send and radix-k's wide rounds are N^2 messages: their sample
 * stops at 256 and 512, where one timing takes seconds. */
static bool in_sample(const char *alg, int32_t n)
{
	if (strcmp(alg, "direct-send") == 0)
		return n <= 256;
	if (strcmp(alg, "radix-k") == 0)
		return n <= 512;
	return true;
}

/* The preset as the table was written from it: `here` has since taken
 * loopback_per_rank = yes, a loopback_latency_by_ranks table, a copy_rate,
 * a loopback_alltoall_by_ranks table, loopback_progress = calls, then
 * both, blend_cost = joins and a blend_run_cost (model changes, not the
 * engine's: test_network's loopback_per_rank, loopback_by_ranks,
 * loopback_alltoall_by_ranks, progress_in_calls, progress_both,
 * blend_cost_joins and blend_run_cost, test_traffic's
 * packed_messages_cost_their_copy check them), so the engine is checked on
 * here without them. */
static cs_platform *golden_preset(const char *name)
{
	struct cs_err err;
	cs_platform *p;
	REQUIRE(cs_platform_preset(name, &p, &err) == CS_OK, "%s", err.msg);
	REQUIRE(cs_platform_set(p, "loopback_per_rank", "no", &err) == CS_OK, "%s", err.msg);
	REQUIRE(cs_platform_set(p, "loopback_latency_by_ranks", "", &err) == CS_OK, "%s", err.msg);
	REQUIRE(cs_platform_set(p, "copy_rate", "0", &err) == CS_OK, "%s", err.msg);
	REQUIRE(cs_platform_set(p, "loopback_alltoall_by_ranks", "", &err) == CS_OK, "%s", err.msg);
	REQUIRE(cs_platform_set(p, "loopback_progress", "async", &err) == CS_OK, "%s", err.msg);
	REQUIRE(cs_platform_set(p, "blend_cost", "input", &err) == CS_OK, "%s", err.msg);
	REQUIRE(cs_platform_set(p, "blend_run_cost", "0", &err) == CS_OK, "%s", err.msg);
	return p;
}

/* The makespan of a case with one field of the preset set to `value`. */
static double makespan_with(const struct gcase *c, const char *key, double value)
{
	struct cs_err err;
	cs_schedule *s;
	struct cs_plan_params pp = {.algorithm = c->alg, .ranks = c->n, .width = 512, .height = 512};
	REQUIRE(cs_plan(&pp, &s, &err) == CS_OK, "%s", err.msg);
	cs_platform *p = golden_preset(c->preset);
	char v[40];
	snprintf(v, sizeof v, "%.17g", value);
	REQUIRE(cs_platform_set(p, key, v, &err) == CS_OK, "%s", err.msg);
	struct cs_time_options o = {.lockstep = c->lockstep, .gather = c->gather};
	cs_timing *t;
	REQUIRE(cs_time_schedule(s, p, &o, &t, &err) == CS_OK, "%s", err.msg);
	const double m = cs_timing_makespan(t);
	cs_timing_free(t);
	cs_platform_free(p);
	cs_schedule_free(s);
	return m;
}

/* How far the case's makespan moves when a bandwidth of the machine moves
 * by one unit in the last place, up or down: above 1e-9 the case is
 * chaotic (NIC queues of one slot, where which of two messages ending
 * within rounding goes first decides what follows), and no engine whose
 * rounding differs in any way can reproduce it closer than that. */
static double sensitivity(const struct gcase *c, double makespan)
{
	static const char *const keys[] = {"injection_bandwidth", "ejection_bandwidth",
	                                   "link_bandwidth"};
	struct cs_err err;
	cs_platform *p = golden_preset(c->preset);
	double d = 0;
	for (size_t k = 0; k < sizeof keys / sizeof *keys; k++) {
		/* the preset's value, read back from its text form */
		char *text = NULL;
		size_t len = 0;
		FILE *mem = open_memstream(&text, &len);
		REQUIRE(mem && cs_platform_write(p, mem, &err) == CS_OK, "%s", err.msg);
		fclose(mem);
		char want[64];
		snprintf(want, sizeof want, "\n%s = ", keys[k]);
		const char *at = strstr(text, want);
		REQUIRE(at != NULL, "%s not in the preset's text", keys[k]);
		const double v = strtod(at + strlen(want), NULL);
		free(text);
		for (int dir = -1; dir <= 1; dir += 2) {
			const double m = makespan_with(c, keys[k], nextafter(v, dir < 0 ? 0 : INFINITY));
			d = fmax(d, fabs(m - makespan) / makespan);
		}
	}
	cs_platform_free(p);
	return d;
}

/* The line of one case, or false when the algorithm cannot plan N. */
static bool line_of(const struct gcase *c, char *buf, size_t cap)
{
	struct cs_err err;
	cs_schedule *s;
	struct cs_plan_params pp = {.algorithm = c->alg, .ranks = c->n, .width = 512, .height = 512};
	if (cs_plan(&pp, &s, &err) != CS_OK)
		return false;
	cs_platform *p = golden_preset(c->preset);
	struct cs_time_options o = {.lockstep = c->lockstep, .gather = c->gather};
	cs_timing *t;
	REQUIRE(cs_time_schedule(s, p, &o, &t, &err) == CS_OK, "%s %s N=%d: %s", c->preset, c->alg,
	        (int)c->n, err.msg);
	size_t w = (size_t)snprintf(buf, cap, "%s\t%s\t%d\t%s\t%d\t%.17g\t", c->preset, c->alg,
	                            (int)c->n, c->lockstep ? "lockstep" : "free", (int)c->gather,
	                            cs_timing_makespan(t));
	double sum = 0;
	for (int32_t st = 1; st <= cs_timing_stages(t); st++) {
		const struct cs_stage_time *x = cs_timing_stage(t, st);
		w += (size_t)snprintf(buf + w, cap - w, "%s%.17g,%.17g,%.17g,%.17g", st > 1 ? ";" : "",
		                      x->end, x->exchange, x->blend, x->slowest);
		const struct cs_rank_time *r = cs_timing_ranks(t, st);
		for (int32_t k = 0; k < c->n; k++)
			sum += r[k].end + r[k].send_end + r[k].recv_end + r[k].blend_end;
	}
	snprintf(buf + w, cap - w, "%s\t%.17g", cs_timing_stages(t) ? "" : "-", sum);
	cs_timing_free(t);
	cs_platform_free(p);
	cs_schedule_free(s);
	return true;
}

/* Every case, in the table's order, through fn. */
static void each_case(void (*fn)(const struct gcase *c, void *ctx), void *ctx)
{
	for (size_t pi = 0; pi < sizeof presets / sizeof *presets; pi++)
		for (size_t ai = 0; ai < sizeof algorithms / sizeof *algorithms; ai++)
			for (size_t ni = 0; ni < sizeof ns / sizeof *ns; ni++) {
				if (!in_sample(algorithms[ai], ns[ni]))
					continue;
				for (int mode = 0; mode < 3; mode++) {
					/* the gather on the free run, up to 128 ranks */
					if (mode == 2 && ns[ni] > 128)
						continue;
					struct gcase c = {presets[pi], algorithms[ai], ns[ni], mode == 1, mode == 2};
					fn(&c, ctx);
				}
			}
}

static void write_one(const struct gcase *c, void *ctx)
{
	static char buf[1 << 20];
	if (line_of(c, buf, sizeof buf))
		fprintf(ctx, "%s\n", buf);
}

/* ---- the check ---------------------------------------------------------- */

static bool close_to(double a, double b)
{
	return fabs(a - b) <= 1e-9 * fmax(fabs(a), fabs(b)) + 1e-300;
}

/* The numbers of a line after its five key fields, in order. */
static size_t numbers(const char *line, double *v, size_t cap)
{
	const char *s = line;
	for (int k = 0; k < 5 && s; k++) {
		s = strchr(s, '\t');
		if (s)
			s++;
	}
	size_t n = 0;
	while (s && *s && n < cap) {
		char *end;
		errno = 0;
		double x = strtod(s, &end);
		if (end == s) { /* "-": no stages */
			s++;
			continue;
		}
		v[n++] = x;
		s = end;
		while (*s == ',' || *s == ';' || *s == '\t')
			s++;
	}
	return n;
}

struct checker {
	FILE *golden;
	size_t index, stride, checked, identical, chaotic, lineno;
	char *want, *got;
	double *a, *b;
};

static void check_one(const struct gcase *c, void *ctx)
{
	struct checker *k = ctx;
	const size_t cap = 1 << 20;
	/* the cases the golden has no line for, known without planning them */
	if (cs_algorithm_supports(c->alg, c->n, NULL) != CS_OK)
		return;
	k->lineno++;
	REQUIRE(fgets(k->want, (int)cap, k->golden), "golden.tsv ends before line %zu (%s %s N=%d)",
	        k->lineno, c->preset, c->alg, (int)c->n);
	k->want[strcspn(k->want, "\n")] = 0;
	/* a case left out of the sample is not timed, but its line must still
	 * be its own */
	char name[256];
	snprintf(name, sizeof name, "%s\t%s\t%d\t%s\t%d\t", c->preset, c->alg, (int)c->n,
	         c->lockstep ? "lockstep" : "free", (int)c->gather);
	REQUIRE(strncmp(k->want, name, strlen(name)) == 0, "line %zu: case '%s', golden '%.*s'",
	        k->lineno, name, (int)strlen(name), k->want);
	if (k->index++ % k->stride)
		return;
	REQUIRE(line_of(c, k->got, cap), "%s N=%d: supported but not planned", c->alg, (int)c->n);
	k->checked++;
	if (strcmp(k->want, k->got) == 0) {
		k->identical++;
		return;
	}
	/* the key fields must match to the letter, the numbers within 1e-9 */
	size_t key = 0;
	for (int f = 0; f < 5; f++)
		key += strcspn(k->want + key, "\t") + 1;
	REQUIRE(strncmp(k->want, k->got, key) == 0, "line %zu: case '%.*s', golden '%.*s'",
	        k->lineno, (int)key, k->got, (int)key, k->want);
	size_t na = numbers(k->want, k->a, cap / 8), nb = numbers(k->got, k->b, cap / 8);
	REQUIRE(na == nb, "line %zu (%.*s): %zu numbers, golden %zu", k->lineno, (int)key, k->got, nb,
	        na);
	bool close = true;
	for (size_t i = 0; i < na; i++)
		close = close && close_to(k->a[i], k->b[i]);
	if (close)
		return;
	/* Beyond 1e-9 only where the case is chaotic, and then by no more than
	 * twice what a change of one unit in the last place of a bandwidth
	 * does to this engine's own makespan. */
	const double d = sensitivity(c, k->b[0]);
	const double off = fabs(k->a[0] - k->b[0]) / fmax(k->a[0], k->b[0]);
	REQUIRE(d > 1e-9 && off <= 2 * d,
	        "line %zu (%.*s): makespan %.17g, golden %.17g (relative %.3g); a bandwidth moved by "
	        "one ulp moves it by %.3g", k->lineno, (int)key, k->got, k->b[0], k->a[0], off, d);
	printf("network golden: %.*s: makespan %.3g off the golden, where one ulp of a bandwidth "
	       "moves it by %.3g\n", (int)key - 1, k->got, off, d);
	k->chaotic++;
}

START_TEST(same_as_before)
{
	const char *dir = getenv("CS_SOURCE_DIR");
	char path[4096];
	snprintf(path, sizeof path, "%s/tests/network/golden.tsv", dir ? dir : ".");
	struct checker k = {.stride = 1};
	k.golden = fopen(path, "r");
	ck_assert_msg(k.golden != NULL, "%s: %s", path, strerror(errno));
	const char *st = getenv("CS_SWEEP_STRIDE");
	if (st && atoi(st) > 1)
		k.stride = (size_t)atoi(st);
	k.want = malloc(1 << 20);
	k.got = malloc(1 << 20);
	k.a = malloc((1 << 20) / 8 * sizeof *k.a);
	k.b = malloc((1 << 20) / 8 * sizeof *k.b);
	ck_assert(k.want && k.got && k.a && k.b);
	each_case(check_one, &k);
	REQUIRE(!fgets(k.want, 1 << 20, k.golden), "golden.tsv has lines after %zu", k.lineno);
	printf("network golden: %zu cases checked: %zu identical to the bit, %zu chaotic (above), "
	       "the other %zu within 1e-9\n", k.checked, k.identical, k.chaotic,
	       k.checked - k.identical - k.chaotic);
	fclose(k.golden);
	free(k.want);
	free(k.got);
	free(k.a);
	free(k.b);
}
END_TEST

int main(int argc, char **argv)
{
	if (argc == 3 && strcmp(argv[1], "--write") == 0) {
		FILE *f = fopen(argv[2], "w");
		if (!f) {
			fprintf(stderr, "%s: %s\n", argv[2], strerror(errno));
			return 2;
		}
		each_case(write_one, f);
		return fclose(f) == 0 ? 0 : 1;
	}
	Suite *s = suite_create("network-golden");
	TCase *tc = tcase_create("golden");
	tcase_set_timeout(tc, 3000);
	tcase_add_test(tc, same_as_before);
	suite_add_tcase(s, tc);
	SRunner *r = srunner_create(s);
	srunner_run_all(r, CK_NORMAL);
	int failed = srunner_ntests_failed(r);
	srunner_free(r);
	return failed ? 1 : 0;
}
