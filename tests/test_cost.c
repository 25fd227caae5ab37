/* The cost model (planner/cost.c), section 4.1, on a schedule small enough
 * to work by hand: 2-3 swap, N = 5, P = 10 (the base of test_validate.c).
 *
 * Stage 1: groups (0 1), (2 3 4) with pieces [0,5) [5,10) and [0,3) [3,6)
 * [6,10).  Rank 4 sends [0,3) to 2 and [3,6) to 3 (6 pixels), receives
 * [6,10) from 2 and 3 (8 pixels) and blends 4 pixels x 3 sources = 12.
 * Stage 2: one group 2 0 3 1 4 with pieces of 2. */
#include "common.h"

static const struct cs_rank_cost want1[5] = {
	{1, 1, 5, 5, 10}, {1, 1, 5, 5, 10}, {2, 2, 7, 6, 9}, {2, 2, 7, 6, 9}, {2, 2, 6, 8, 12}};
static const struct cs_rank_cost want2[5] = {
	{2, 2, 3, 2, 4}, {2, 1, 3, 2, 4}, {1, 1, 1, 2, 4}, {1, 2, 1, 2, 4}, {1, 1, 2, 2, 4}};

static void same_rank_cost(const struct cs_rank_cost *a, const struct cs_rank_cost *b, int r)
{
	ck_assert_msg(a->nsend == b->nsend && a->nrecv == b->nrecv && a->psend == b->psend &&
	                  a->precv == b->precv && a->pblend == b->pblend,
	              "rank %d: got %d %d %lld %lld %lld", r, (int)a->nsend, (int)a->nrecv,
	              (long long)a->psend, (long long)a->precv, (long long)a->pblend);
}

START_TEST(worked_example)
{
	cs_schedule *s = plan_ok("2-3-swap", 5, 10, 1);
	cs_cost *c;
	ck_assert_int_eq(cs_cost_create(s, &c, NULL), CS_OK);
	ck_assert_int_eq(cs_cost_ranks(c), 5);
	ck_assert_int_eq(cs_cost_pixels(c), 10);
	for (int r = 0; r < 5; r++) {
		same_rank_cost(&cs_cost_stage_ranks(c, 1)[r], &want1[r], r);
		same_rank_cost(&cs_cost_stage_ranks(c, 2)[r], &want2[r], r);
	}
	const struct cs_stage_cost *s1 = cs_cost_stage(c, 1), *s2 = cs_cost_stage(c, 2);
	ck_assert_uint_eq(s1->messages, 8);
	ck_assert_int_eq(s1->max_partners, 2);
	ck_assert_int_eq(s1->max_psend, 7);
	ck_assert_int_eq(s1->max_precv, 8);
	ck_assert_int_eq(s1->max_psendrecv, 8);
	ck_assert_int_eq(s1->max_pblend, 12);
	ck_assert_int_eq(s1->pixels_moved, 30);
	ck_assert_uint_eq(s2->messages, 7);
	ck_assert_int_eq(s2->max_psendrecv, 3);
	ck_assert_int_eq(s2->pixels_moved, 10);
	ck_assert_ptr_null(cs_cost_stage(c, 3));
	ck_assert_ptr_null(cs_cost_stage_ranks(c, 0));
	/* equation 9, and the busiest rank's own sums */
	const struct cs_cost_totals *t = cs_cost_totals(c);
	ck_assert_int_eq(t->nsendrecv, 4);
	ck_assert_int_eq(t->psendrecv, 11);
	ck_assert_int_eq(t->pblend, 16);
	ck_assert_int_eq(t->rank_nsendrecv, 4);  /* rank 3: 2 + 2 */
	ck_assert_int_eq(t->rank_psendrecv, 10); /* rank 4: 8 + 2 */
	ck_assert_int_eq(t->rank_pblend, 16);    /* rank 4: 12 + 4 */
	ck_assert_int_eq(t->pixels_moved, 40);
	ck_assert_uint_eq(t->messages, 15);

	/* equation 10 with unit parameters is the sum of the three terms; the
	 * per-rank equation 8 is worst for rank 4: max(2+6, 2+8) + 12 + max(1+2,
	 * 1+2) + 4 = 29 */
	struct cs_net unit = {1, 1, 1, 1};
	struct cs_prediction pr;
	ck_assert_int_eq(cs_cost_predict(c, &unit, &pr, NULL), CS_OK);
	ck_assert_double_eq(pr.t_latency, 4);
	ck_assert_double_eq(pr.t_transfer, 11);
	ck_assert_double_eq(pr.t_blend, 16);
	ck_assert_double_eq(pr.t_comp, 31);
	ck_assert_double_eq(pr.t_comp_rank, 29);
	/* bytes per pixel scale the pixel terms only */
	struct cs_net net = {2e-6, 1e9, 5e8, 16};
	ck_assert_int_eq(cs_cost_predict(c, &net, &pr, NULL), CS_OK);
	ck_assert_double_eq_tol(pr.t_comp, 4 * 2e-6 + 11 * 16 / 1e9 + 16 * 16 / 5e8, 1e-15);
	ck_assert(pr.t_comp_rank <= pr.t_comp);
	cs_cost_free(c);
	cs_schedule_free(s);
}
END_TEST

START_TEST(bad_parameters)
{
	cs_schedule *s = plan_ok("direct-send", 3, 3, 1);
	cs_cost *c;
	ck_assert_int_eq(cs_cost_create(s, &c, NULL), CS_OK);
	struct cs_prediction pr;
	struct cs_err err;
	struct cs_net net = cs_net_default();
	net.bandwidth = 0;
	ck_assert_int_eq(cs_cost_predict(c, &net, &pr, &err), CS_EINVAL);
	ck_assert_ptr_nonnull(strstr(err.msg, "positive bandwidth"));
	net = cs_net_default();
	net.latency = -1;
	ck_assert_int_eq(cs_cost_predict(c, &net, &pr, &err), CS_EINVAL);
	cs_cost_free(c);
	cs_cost_free(NULL);
	cs_schedule_free(s);
}
END_TEST

/* Equation 8 <= equation 10 for every schedule (eq. 10 takes every maximum
 * separately), and N = 1 costs nothing. */
START_TEST(bound_holds)
{
	const struct cs_net net = cs_net_default();
	for (size_t a = 0; a < cs_algorithm_count(); a++)
		for (int32_t n = 1; n <= 100; n++) {
			if (cs_algorithm_supports(cs_algorithm_name(a), n, NULL) != CS_OK)
				continue;
			cs_schedule *s = plan_ok(cs_algorithm_name(a), n, 640, 480);
			cs_cost *c;
			struct cs_prediction pr;
			REQUIRE_I(cs_cost_create(s, &c, NULL), ==, CS_OK);
			REQUIRE_I(cs_cost_predict(c, &net, &pr, NULL), ==, CS_OK);
			REQUIRE(pr.t_comp_rank <= pr.t_comp * (1 + 1e-12), "%s N=%d: %g > %g",
			        cs_algorithm_name(a), (int)n, pr.t_comp_rank, pr.t_comp);
			if (n == 1)
				REQUIRE_T(pr.t_comp == 0);
			cs_cost_free(c);
			cs_schedule_free(s);
		}
}
END_TEST

int main(void)
{
	Suite *suite = suite_create("cost");
	TCase *tc = tcase_create("model");
	tcase_add_test(tc, worked_example);
	tcase_add_test(tc, bad_parameters);
	tcase_add_test(tc, bound_holds);
	suite_add_tcase(suite, tc);
	return run_suite(suite);
}
