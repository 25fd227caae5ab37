/* The planner module: the algorithm table, cs_plan()'s argument checks, and
 * the invariants every algorithm owes for every N in 1..1024. */
#include "common.h"

static const int64_t sizes[][2] = {{1024, 1024}, {1000, 1}, {7, 1}};

static bool supported(const char *alg, int32_t n)
{
	return cs_algorithm_supports(alg, n, NULL) == CS_OK;
}

/* _i indexes algorithm x image size */
START_TEST(every_n_validates)
{
	const char *alg = cs_algorithm_name((size_t)_i / 3);
	const int64_t *wh = sizes[_i % 3];
	for (int32_t n = 1; n <= 1024; n = sweep_next(n, 1024)) {
		if (!supported(alg, n))
			continue;
		cs_schedule *s = plan_ok(alg, n, wh[0], wh[1]);
		REQUIRE_I(cs_schedule_ranks(s), ==, n);
		REQUIRE_I(cs_schedule_pixels(s), ==, wh[0] * wh[1]);
		validate_ok(s);
		assert_final_partition(s);
		assert_one_source_per_child(s);
		/* no empty records anywhere, and no more than cs_plan_size() said */
		int64_t msgs = 0, srcs = 0;
		for (int32_t st = 1; st <= cs_schedule_stages(s); st++) {
			size_t nm, nb;
			const struct cs_message *m = cs_schedule_messages(s, st, &nm);
			const struct cs_blend *b = cs_schedule_blends(s, st, &nb);
			for (size_t i = 0; i < nm; i++)
				REQUIRE_I(m[i].begin, <, m[i].end);
			for (size_t i = 0; i < nb; i++) {
				REQUIRE_I(b[i].begin, <, b[i].end);
				srcs += b[i].nsources;
			}
			msgs += (int64_t)nm;
		}
		struct cs_plan_params pp = {.algorithm = alg, .ranks = n, .width = wh[0],
			.height = wh[1]};
		struct cs_plan_size sz;
		ck_assert_int_eq(cs_plan_size(&pp, &sz, NULL), CS_OK);
		REQUIRE(msgs <= sz.messages, "%s N=%d: %lld messages > bound %lld", alg, (int)n,
		        (long long)msgs, (long long)sz.messages);
		REQUIRE(srcs <= sz.blend_sources, "%s N=%d: %lld blend sources > bound %lld", alg, (int)n,
		        (long long)srcs, (long long)sz.blend_sources);
		cs_schedule_free(s);
	}
}
END_TEST

START_TEST(table_lists_the_paper_algorithms)
{
	/* the paper's five, then those that came after */
	const char *want[] = {"2-3-swap", "binary-swap", "reduced-binary-swap", "padded-binary-swap",
	                      "direct-send", "radix-k", "tree", "telescoping-binary-swap",
	                      "234-swap"};
	REQUIRE_I(cs_algorithm_count(), ==, 9);
	for (size_t i = 0; i < 9; i++) {
		ck_assert_str_eq(cs_algorithm_name(i), want[i]);
		ck_assert_ptr_nonnull(cs_algorithm_summary(i));
	}
	ck_assert_ptr_null(cs_algorithm_name(9));
}
END_TEST

START_TEST(bad_arguments_are_refused)
{
	struct cs_err err;
	cs_schedule *s = (cs_schedule *)&err; /* must be reset to NULL */
	struct cs_plan_params p = {.algorithm = "2-3-swap", .ranks = 0, .width = 4, .height = 4};
	ck_assert_int_eq(cs_plan(&p, &s, &err), CS_EINVAL);
	ck_assert_ptr_null(s);
	ck_assert_ptr_nonnull(strstr(err.msg, "rank count 0"));
	p.ranks = CS_MAX_RANKS + 1;
	ck_assert_int_eq(cs_plan(&p, &s, &err), CS_ELIMIT);
	p.ranks = 4;
	p.width = 0;
	ck_assert_int_eq(cs_plan(&p, &s, &err), CS_EINVAL);
	p.width = (int64_t)1 << 30;
	p.height = (int64_t)1 << 30;
	ck_assert_int_eq(cs_plan(&p, &s, &err), CS_ELIMIT);
	p.width = p.height = 4;
	p.algorithm = "quad-swap";
	ck_assert_int_eq(cs_plan(&p, &s, &err), CS_EINVAL);
	ck_assert_ptr_nonnull(strstr(err.msg, "unknown algorithm 'quad-swap'"));
	ck_assert_ptr_nonnull(strstr(err.msg, "2-3-swap"));
	p.algorithm = "2-3-swap";
	const int32_t dup[4] = {0, 1, 1, 3}, out_of_range[4] = {0, 1, 2, 4};
	p.order = dup;
	ck_assert_int_eq(cs_plan(&p, &s, &err), CS_EINVAL);
	ck_assert_ptr_nonnull(strstr(err.msg, "order[2]: 1 is repeated"));
	p.order = out_of_range;
	ck_assert_int_eq(cs_plan(&p, &s, &err), CS_EINVAL);
	ck_assert_ptr_null(s);
}
END_TEST

/* A custom visibility order: leaves follow it, and blends list sources in
 * it, for every algorithm (the validator checks layer adjacency). */
START_TEST(custom_order_is_respected)
{
	const char *alg = cs_algorithm_name((size_t)_i);
	for (int32_t n = 1; n <= 40; n++) {
		if (!supported(alg, n))
			continue;
		int32_t *order = malloc((size_t)n * sizeof *order);
		ck_assert_ptr_nonnull(order);
		/* a fixed shuffle: multiply by a unit modulo n */
		int32_t step = 1;
		for (int32_t c = n / 2 + 1; c < n; c++) {
			int32_t a = c, b = n;
			while (b) {
				int32_t t = a % b;
				a = b;
				b = t;
			}
			if (a == 1) {
				step = c;
				break;
			}
		}
		for (int32_t i = 0; i < n; i++)
			order[i] = (int32_t)(((int64_t)i * step + 3) % n);
		cs_schedule *s = plan_order(alg, n, 97, 3, order);
		validate_ok(s);
		REQUIRE_T(memcmp(cs_schedule_order(s), order, (size_t)n * sizeof *order) == 0);
		assert_one_source_per_child(s);
		size_t nn;
		uint32_t root;
		const struct cs_tree_node *t = cs_schedule_tree(s, &nn, &root);
		/* the front-most rank is the leftmost leaf */
		uint32_t x = root;
		while (t[x].nchildren)
			x = t[x].children[0];
		REQUIRE_I(t[x].rank, ==, order[0]);
		cs_schedule_free(s);
		free(order);
	}
}
END_TEST

/* With no arguments, everything; "api", the API cases; "every-n ALGO I",
 * one algorithm at image size I (0..2), so that Meson can spread the
 * sweep, the suite's longest test, over the machine's cores. */
int main(int argc, char **argv)
{
	Suite *suite = suite_create("planner");
	const bool all = argc < 2;
	if (all || strcmp(argv[1], "every-n") == 0) {
		int lo = 0, hi = (int)cs_algorithm_count() * 3;
		if (!all) {
			size_t a = 0;
			while (a < cs_algorithm_count() && argc == 4 && strcmp(cs_algorithm_name(a), argv[2]))
				a++;
			if (argc != 4 || a == cs_algorithm_count() || atoi(argv[3]) < 0 || atoi(argv[3]) > 2) {
				fprintf(stderr, "usage: test_planner [api | every-n ALGO 0|1|2]\n");
				return 2;
			}
			lo = (int)a * 3 + atoi(argv[3]);
			hi = lo + 1;
		}
		TCase *tc = tcase_create("every-n");
		tcase_set_timeout(tc, 1200);
		tcase_add_loop_test(tc, every_n_validates, lo, hi);
		suite_add_tcase(suite, tc);
	}
	if (all || strcmp(argv[1], "api") == 0) {
		TCase *tc = tcase_create("api");
		tcase_add_test(tc, table_lists_the_paper_algorithms);
		tcase_add_test(tc, bad_arguments_are_refused);
		tcase_add_loop_test(tc, custom_order_is_respected, 0, (int)cs_algorithm_count());
		suite_add_tcase(suite, tc);
	}
	return run_suite(suite);
}
