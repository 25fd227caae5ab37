/* Helpers shared by the test files: planning with assertions, and the
 * structural checks every algorithm must pass.  Only public headers. */
#ifndef COMPSCHED_TEST_COMMON_H
#define COMPSCHED_TEST_COMMON_H

#include <check.h>
#include <malloc.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <compsched/compsched.h>

/* Check records the location of every passing ck_assert (a write to its
 * report file in fork mode), which dominated loops over a million records;
 * REQUIRE reaches Check only when the condition fails. */
#define REQUIRE(cond, ...)                  \
	do {                                    \
		if (!(cond))                        \
			ck_abort_msg(__VA_ARGS__);      \
	} while (0)
#define REQUIRE_I(a, op, b)                                                                \
	REQUIRE((a)op(b), "%s:%d: %s %s %s failed: %lld vs %lld", __FILE__, __LINE__, #a, #op, #b, \
	        (long long)(a), (long long)(b))

#define REQUIRE_T(cond) REQUIRE(cond, "%s:%d: %s", __FILE__, __LINE__, #cond)

static inline cs_schedule *plan_ok(const char *alg, int32_t n, int64_t w, int64_t h)
{
	struct cs_err err;
	cs_schedule *s = NULL;
	struct cs_plan_params p = {.algorithm = alg, .ranks = n, .width = w, .height = h};
	enum cs_status st = cs_plan(&p, &s, &err);
	REQUIRE(st == CS_OK, "%s N=%d P=%lldx%lld: %s", alg, (int)n, (long long)w,
	              (long long)h, err.msg);
	return s;
}

static inline cs_schedule *plan_order(const char *alg, int32_t n, int64_t w, int64_t h,
                                      const int32_t *order)
{
	struct cs_err err;
	cs_schedule *s = NULL;
	struct cs_plan_params p = {.algorithm = alg, .ranks = n, .width = w, .height = h, .order = order};
	ck_assert_msg(cs_plan(&p, &s, &err) == CS_OK, "%s N=%d: %s", alg, (int)n, err.msg);
	return s;
}

static inline void validate_ok(const cs_schedule *s)
{
	struct cs_err err;
	REQUIRE(cs_schedule_validate(s, &err) == CS_OK, "%s N=%d P=%lld: %s",
	              cs_schedule_algorithm(s), (int)cs_schedule_ranks(s),
	              (long long)cs_schedule_pixels(s), err.msg);
}

static inline int cmp_piece_begin(const void *a, const void *b)
{
	const struct cs_piece *x = a, *y = b;
	return (x->begin > y->begin) - (x->begin < y->begin);
}

/* final, sorted by begin, tiles [0, P) with non-empty pieces */
static inline void assert_final_partition(const cs_schedule *s)
{
	size_t n;
	const struct cs_piece *f = cs_schedule_final(s, &n);
	struct cs_piece *v = malloc((n ? n : 1) * sizeof *v);
	ck_assert_ptr_nonnull(v);
	memcpy(v, f, n * sizeof *v);
	qsort(v, n, sizeof *v, cmp_piece_begin);
	int64_t cur = 0;
	for (size_t i = 0; i < n; i++) {
		REQUIRE_I(v[i].begin, ==, cur);
		REQUIRE_I(v[i].begin, <, v[i].end);
		REQUIRE_I(v[i].rank, >=, 0);
		REQUIRE_I(v[i].rank, <, cs_schedule_ranks(s));
		cur = v[i].end;
	}
	REQUIRE_I(cur, ==, cs_schedule_pixels(s));
	free(v);
}

/* Every blend record of a rank takes exactly one source from each child of
 * the tree node whose group holds the rank at that stage. */
static inline void assert_one_source_per_child(const cs_schedule *s)
{
	const int32_t n = cs_schedule_ranks(s);
	size_t nn;
	uint32_t root;
	const struct cs_tree_node *t = cs_schedule_tree(s, &nn, &root);
	int32_t *depth = malloc((size_t)n * sizeof *depth);
	int32_t *first = malloc(nn * sizeof *first), *last = malloc(nn * sizeof *last);
	int32_t *node_of = malloc((size_t)n * sizeof *node_of);
	uint32_t *stack = malloc((nn + 1) * sizeof *stack);
	ck_assert(depth && first && last && node_of && stack);
	for (int32_t i = 0; i < n; i++)
		depth[cs_schedule_order(s)[i]] = i;
	/* leaf spans: children are created before parents, so one pass upwards
	 * in creation order is not guaranteed; use an explicit post-order */
	for (size_t i = 0; i < nn; i++)
		first[i] = -1;
	size_t sp = 0;
	stack[sp++] = root;
	while (sp) {
		uint32_t x = stack[sp - 1];
		if (t[x].nchildren == 0) {
			first[x] = last[x] = depth[t[x].rank];
			sp--;
			continue;
		}
		bool ready = true;
		for (uint32_t c = 0; c < t[x].nchildren; c++)
			if (first[t[x].children[c]] < 0) {
				stack[sp++] = t[x].children[c];
				ready = false;
			}
		if (!ready)
			continue;
		first[x] = first[t[x].children[0]];
		last[x] = last[t[x].children[t[x].nchildren - 1]];
		sp--;
	}
	for (int32_t st = 1; st <= cs_schedule_stages(s); st++) {
		for (int32_t r = 0; r < n; r++)
			node_of[r] = -1;
		size_t ng;
		const struct cs_group *g = cs_schedule_groups(s, st, &ng);
		for (size_t i = 0; i < nn; i++)
			if (t[i].stage == st)
				for (uint32_t j = 0; j < g[t[i].group].size; j++)
					node_of[g[t[i].group].ranks[j]] = (int32_t)i;
		size_t nb;
		const struct cs_blend *b = cs_schedule_blends(s, st, &nb);
		for (size_t i = 0; i < nb; i++) {
			int32_t x = node_of[b[i].rank];
			REQUIRE_I(x, >=, 0);
			REQUIRE_I(b[i].nsources, ==, t[x].nchildren);
			for (uint32_t k = 0; k < b[i].nsources; k++) {
				uint32_t c = t[x].children[k];
				int32_t d = depth[b[i].sources[k]];
				REQUIRE(d >= first[c] && d <= last[c],
				              "%s N=%d stage %d blend %zu: source %u (rank %d) is not under "
				              "child %u", cs_schedule_algorithm(s), (int)n, (int)st, i, k,
				              (int)b[i].sources[k], k);
			}
		}
	}
	free(depth);
	free(first);
	free(last);
	free(node_of);
	free(stack);
}

static inline char *json_of(const cs_schedule *s)
{
	char *text;
	size_t len;
	struct cs_err err;
	ck_assert_msg(cs_schedule_to_json(s, &text, &len, &err) == CS_OK, "%s", err.msg);
	ck_assert_uint_eq(strlen(text), len);
	return text;
}

/* alg plans, for N ranks, the very schedule binary swap does: the JSON
 * texts agree byte for byte after the "algorithm" field. */
static inline void assert_same_as_binary_swap(const char *alg, int32_t n, int64_t w, int64_t h)
{
	cs_schedule *a = plan_ok(alg, n, w, h), *b = plan_ok("binary-swap", n, w, h);
	char *ja = json_of(a), *jb = json_of(b);
	const char *ra = strstr(ja, "\"ranks\""), *rb = strstr(jb, "\"ranks\"");
	ck_assert(ra && rb);
	ck_assert_msg(strcmp(ra, rb) == 0, "%s N=%d P=%lldx%lld differs from binary swap", alg, (int)n,
	              (long long)w, (long long)h);
	free(ja);
	free(jb);
	cs_schedule_free(a);
	cs_schedule_free(b);
}

static inline char *read_text(const char *path)
{
	FILE *f = fopen(path, "rb");
	ck_assert_msg(f != NULL, "cannot open %s", path);
	fseek(f, 0, SEEK_END);
	long len = ftell(f);
	fseek(f, 0, SEEK_SET);
	char *buf = malloc((size_t)len + 1);
	ck_assert_ptr_nonnull(buf);
	ck_assert_uint_eq(fread(buf, 1, (size_t)len, f), (size_t)len);
	buf[len] = '\0';
	fclose(f);
	return buf;
}

/* A preset platform, and one of its fields set, failing the test on error. */
static inline cs_platform *preset_ok(const char *name)
{
	cs_platform *p = NULL;
	struct cs_err err;
	ck_assert_msg(cs_platform_preset(name, &p, &err) == CS_OK, "%s: %s", name, err.msg);
	return p;
}

static inline void set_ok(cs_platform *p, const char *key, const char *value)
{
	struct cs_err err;
	ck_assert_msg(cs_platform_set(p, key, value, &err) == CS_OK, "%s=%s: %s", key, value, err.msg);
}

/* The step of the every-N sweeps: 1 (every N), unless CS_SWEEP_STRIDE asks
 * for a sample.  .ci/run sets it for the sanitizer run, where the full
 * sweeps of the normal run would take most of the CI budget to re-check
 * the same code paths; the last N of a sweep is always included. */
static inline int32_t sweep_stride(void)
{
	const char *v = getenv("CS_SWEEP_STRIDE");
	long k = v ? strtol(v, NULL, 10) : 1;
	return k >= 1 && k <= 1024 ? (int32_t)k : 1;
}
static inline int32_t sweep_next(int32_t n, int32_t hi)
{
	const int32_t k = sweep_stride();
	return n < hi && n + k > hi ? hi : n + k;
}

static inline const char *source_dir(void)
{
	const char *d = getenv("CS_SOURCE_DIR");
	return d ? d : ".";
}

static inline int run_suite(Suite *suite)
{
	/* Keep freed memory for reuse: the tests plan thousands of schedules,
	 * and fresh pages cost more than the planning (see cli/compsched.c). */
	mallopt(M_MMAP_THRESHOLD, 32 << 20);
	mallopt(M_TRIM_THRESHOLD, 1 << 30);
	SRunner *sr = srunner_create(suite);
	srunner_run_all(sr, CK_ENV);
	int failed = srunner_ntests_failed(sr);
	srunner_free(sr);
	return failed == 0 ? 0 : 1;
}

/* The links of a stage, (src, dst) with all of their ranges: the
 * messages the network model and compsched-mpi send, one a link; stage
 * stages + 1 is the gather of the final pieces to rank 0.  seen (N x N,
 * the caller's) marks them; their count. */
static inline int64_t schedule_links(const cs_schedule *s, int32_t stage, bool *seen)
{
	const int32_t n = cs_schedule_ranks(s);
	memset(seen, 0, (size_t)n * (size_t)n * sizeof *seen);
	int64_t k = 0;
	if (stage > cs_schedule_stages(s)) {
		size_t nf;
		const struct cs_piece *f = cs_schedule_final(s, &nf);
		for (size_t i = 0; i < nf; i++)
			if (f[i].rank != 0 && !seen[f[i].rank * n]) {
				seen[f[i].rank * n] = true;
				k++;
			}
		return k;
	}
	size_t nm;
	const struct cs_message *m = cs_schedule_messages(s, stage, &nm);
	for (size_t i = 0; i < nm; i++)
		if (!seen[m[i].src * n + m[i].dst]) {
			seen[m[i].src * n + m[i].dst] = true;
			k++;
		}
	return k;
}

/* The manual pages (docs/man/manpage.py) against the help they come from. */
/* A page the build wrote (docs/man, $COMPSCHED_MAN). */
static inline char *man_page(const char *name)
{
	const char *dir = getenv("COMPSCHED_MAN");
	ck_assert_msg(dir != NULL, "COMPSCHED_MAN is not set");
	char path[512];
	snprintf(path, sizeof path, "%s/%s", dir, name);
	return read_text(path);
}

/* Text as roff: the backslash as \e, a hyphen as \- (manpage.py's esc). */
static inline void roff_escape(const char *s, size_t len, char *out, size_t cap)
{
	size_t k = 0;
	for (size_t i = 0; i < len && k + 3 < cap; i++) {
		if (s[i] == '\\' || s[i] == '-') {
			out[k++] = '\\';
			out[k++] = s[i] == '-' ? '-' : 'e';
		} else {
			out[k++] = s[i];
		}
	}
	out[k] = 0;
}

/* Every option line of a help ("  -x, --long ARG   what") is an entry
 * ".B -x, --long ARG" of the page; the count of them. */
static inline int options_in_page(const char *help, const char *page, const char *what)
{
	int options = 0;
	for (const char *l = help; *l; l = strchr(l, '\n') ? strchr(l, '\n') + 1 : l + strlen(l)) {
		const char *a = l;
		while (*a == ' ')
			a++;
		if (a == l || a - l > 8 || *a != '-')
			continue;
		const char *eol = strchr(a, '\n') ? strchr(a, '\n') : a + strlen(a);
		const char *z = strstr(a, "  ");
		if (!z || z > eol)
			z = eol;
		char spec[256], want[300];
		roff_escape(a, (size_t)(z - a), spec, sizeof spec);
		snprintf(want, sizeof want, "\n.B %s\n", spec);
		REQUIRE(strstr(page, want) != NULL, "%s: the page lacks the option '%.*s'", what,
		        (int)(z - a), a);
		options++;
	}
	return options;
}

#endif
