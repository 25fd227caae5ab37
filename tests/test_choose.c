/* cs_plan_auto() (planner/choose.c): the chosen schedule is the fastest
 * candidate under the model, the candidates are every algorithm that takes
 * N plus radix-k's distinct factor lists of both rules, ranked by T_comp with
 * ties in table order, and the model's extremes pick what the model says
 * they should. */
#include <math.h>

#include "common.h"

static double predict(const cs_schedule *s, const struct cs_net *net)
{
	cs_cost *c;
	struct cs_prediction pr;
	ck_assert_int_eq(cs_cost_create(s, &c, NULL), CS_OK);
	ck_assert_int_eq(cs_cost_predict(c, net, &pr, NULL), CS_OK);
	cs_cost_free(c);
	return pr.t_comp;
}

static cs_schedule *choose(int32_t n, int64_t w, int64_t h, const struct cs_net *net,
                           struct cs_choice *why)
{
	struct cs_plan_params p = {.algorithm = "auto", .ranks = n, .width = w, .height = h};
	cs_schedule *s = NULL;
	struct cs_err err;
	ck_assert_msg(cs_plan_auto(&p, net, why, &s, &err) == CS_OK, "N=%d: %s", (int)n, err.msg);
	ck_assert_ptr_nonnull(s);
	return s;
}

START_TEST(chosen_is_fastest_and_candidates_are_ranked)
{
	static const int32_t ns[] = {1, 2, 3, 7, 8, 12, 64, 100, 513, 1000, 1024};
	const struct cs_net net = cs_net_default();
	struct cs_choice w;
	for (size_t t = 0; t < sizeof ns / sizeof ns[0]; t++) {
		const int32_t n = ns[t];
		cs_schedule *s = choose(n, 1024, 1024, &net, &w);
		REQUIRE_I(w.count, >=, 1);
		ck_assert_str_eq(cs_schedule_algorithm(s), w.c[0].algorithm);
		const double best = predict(s, &net);
		ck_assert_double_eq(best, w.c[0].predicted.t_comp);
		size_t algs = 0;
		for (size_t i = 0; i < cs_algorithm_count(); i++)
			algs += cs_algorithm_supports(cs_algorithm_name(i), n, NULL) == CS_OK;
		size_t radix = 0;
		for (size_t i = 0; i < w.count; i++) {
			const struct cs_candidate *c = &w.c[i];
			ck_assert(!c->skipped);
			if (i > 0)
				ck_assert(c->predicted.t_comp >= w.c[i - 1].predicted.t_comp);
			if (strcmp(c->algorithm, "radix-k") == 0) {
				radix++;
				int64_t prod = 1;
				for (size_t j = 0; j < c->nk; j++)
					prod *= c->k[j];
				REQUIRE_I(prod, ==, n);
				for (size_t j = 0; j < w.count; j++) /* distinct factor lists */
					ck_assert(j == i || strcmp(w.c[j].algorithm, "radix-k") != 0 ||
					          w.c[j].nk != c->nk ||
					          memcmp(w.c[j].k, c->k, c->nk * sizeof *c->k) != 0);
			} else {
				/* the candidate's figures are its schedule's */
				cs_schedule *o = plan_ok(c->algorithm, n, 1024, 1024);
				ck_assert_double_eq(predict(o, &net), c->predicted.t_comp);
				REQUIRE_I(cs_schedule_stages(o), ==, c->stages);
				cs_schedule_free(o);
			}
		}
		REQUIRE_I(radix, >=, 1);
		REQUIRE_I(w.count, ==, algs - 1 + radix);
		/* both rules' lists at every target 2..64 are among them */
		for (int rule = 0; rule < CS_K_RULE_COUNT; rule++)
			for (int32_t target = 2; target <= 64; target++) {
				int32_t k[CS_RADIX_K_MAX_FACTORS];
				size_t nk = cs_radix_k_factors(n, target, (enum cs_k_rule)rule, k);
				bool found = false;
				for (size_t i = 0; i < w.count && !found; i++)
					found = strcmp(w.c[i].algorithm, "radix-k") == 0 && w.c[i].nk == nk &&
					        memcmp(w.c[i].k, k, nk * sizeof *k) == 0;
				REQUIRE(found, "N = %d: %s's list at target %d is no candidate", (int)n,
				        cs_k_rule_name((enum cs_k_rule)rule), (int)target);
			}
		cs_schedule_free(s);
	}
}
END_TEST

START_TEST(extremes_of_the_model)
{
	/* latency only: the fewest messages per stage summed, 2-3 swap first of
	 * the log2 N ties (the table's order) */
	struct cs_net net = cs_net_default();
	net.latency = 1.0;
	net.bandwidth = net.blend_rate = 1e30;
	struct cs_choice w;
	cs_schedule *s = choose(1024, 1024, 1024, &net, &w);
	ck_assert_str_eq(cs_schedule_algorithm(s), "2-3-swap");
	ck_assert_double_eq_tol(w.c[0].predicted.t_comp, 10.0, 1e-9);
	cs_schedule_free(s);
	/* blending only: one pass over every layer, direct send's P */
	net = cs_net_default();
	net.latency = 0;
	net.bandwidth = 1e30;
	s = choose(100, 1024, 1024, &net, &w);
	ck_assert_str_eq(cs_schedule_algorithm(s), "direct-send");
	cs_schedule_free(s);
	/* the why argument may be NULL */
	struct cs_plan_params p = {.algorithm = "auto", .ranks = 9, .width = 64, .height = 64};
	ck_assert_int_eq(cs_plan_auto(&p, &net, NULL, &s, NULL), CS_OK);
	cs_schedule_free(s);
}
END_TEST

START_TEST(large_n_skips_quadratic_candidates)
{
	const struct cs_net net = cs_net_default();
	struct cs_choice w;
	cs_schedule *s = choose(5000, 1000, 1, &net, &w);
	bool direct_skipped = false;
	for (size_t i = 0; i < w.count; i++) {
		const struct cs_candidate *c = &w.c[i];
		if (strcmp(c->algorithm, "direct-send") == 0) {
			direct_skipped = c->skipped;
			REQUIRE_I(c->messages, ==, (int64_t)5000 * 4999);
			REQUIRE_I(i, ==, w.count - 1); /* skipped ones last */
		}
	}
	ck_assert(direct_skipped);
	ck_assert_str_ne(cs_schedule_algorithm(s), "direct-send");
	cs_schedule_free(s);
	/* bad N is refused like cs_plan refuses it */
	struct cs_plan_params p = {.algorithm = "auto", .ranks = 0, .width = 64, .height = 64};
	struct cs_err err;
	s = (cs_schedule *)&err;
	ck_assert_int_eq(cs_plan_auto(&p, &net, &w, &s, &err), CS_EINVAL);
	ck_assert_ptr_null(s);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("choose");
	TCase *tc = tcase_create("choose");
	tcase_set_timeout(tc, 300);
	tcase_add_test(tc, chosen_is_fastest_and_candidates_are_ranked);
	tcase_add_test(tc, extremes_of_the_model);
	tcase_add_test(tc, large_n_skips_quadratic_candidates);
	suite_add_tcase(s, tc);
	return run_suite(s);
}
