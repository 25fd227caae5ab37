/* Direct send (planner/direct_send.c), section 4.2. */
#include "common.h"

/* Equations 11-13 with P divisible by N: Nsendrecv = N - 1,
 * Psendrecv = P (1 - 1/N), Pblend = P; N (N - 1) messages. */
START_TEST(section_4_2_costs)
{
	const int32_t ns[] = {2, 4, 8, 16, 64, 128, 256, 512, 1024};
	const int64_t p = 1024 * 1024;
	for (size_t i = 0; i < sizeof ns / sizeof ns[0]; i++) {
		const int32_t n = ns[i];
		cs_schedule *s = plan_ok("direct-send", n, 1024, 1024);
		cs_cost *c;
		REQUIRE_I(cs_cost_create(s, &c, NULL), ==, CS_OK);
		const struct cs_cost_totals *t = cs_cost_totals(c);
		REQUIRE_I(t->stages, ==, 1);
		REQUIRE_I(t->nsendrecv, ==, n - 1);
		REQUIRE_I(t->psendrecv, ==, p - p / n);
		REQUIRE_I(t->pblend, ==, p);
		REQUIRE_I(t->messages, ==, (size_t)n * (size_t)(n - 1));
		cs_cost_free(c);
		cs_schedule_free(s);
	}
}
END_TEST

START_TEST(rank_p_owns_piece_p)
{
	const int32_t order[5] = {3, 1, 4, 0, 2};
	cs_schedule *s = plan_order("direct-send", 5, 10, 1, order);
	validate_ok(s);
	size_t nf, nb;
	const struct cs_piece *f = cs_schedule_final(s, &nf);
	ck_assert_uint_eq(nf, 5);
	for (size_t i = 0; i < nf; i++) {
		ck_assert_int_eq(f[i].rank, (int32_t)i);
		ck_assert_int_eq(f[i].begin, 2 * (int64_t)i);
	}
	const struct cs_blend *b = cs_schedule_blends(s, 1, &nb);
	ck_assert_uint_eq(nb, 5);
	for (size_t i = 0; i < nb; i++)
		ck_assert_int_eq(memcmp(b[i].sources, order, sizeof order), 0);
	cs_schedule_free(s);
}
END_TEST

START_TEST(one_rank_needs_no_stage)
{
	cs_schedule *s = plan_ok("direct-send", 1, 8, 8);
	ck_assert_int_eq(cs_schedule_stages(s), 0);
	size_t nf;
	const struct cs_piece *f = cs_schedule_final(s, &nf);
	ck_assert_uint_eq(nf, 1);
	ck_assert_int_eq(f[0].end, 64);
	validate_ok(s);
	cs_schedule_free(s);
}
END_TEST

int main(void)
{
	Suite *suite = suite_create("direct-send");
	TCase *tc = tcase_create("paper");
	tcase_set_timeout(tc, 300);
	tcase_add_test(tc, section_4_2_costs);
	tcase_add_test(tc, rank_p_owns_piece_p);
	tcase_add_test(tc, one_rank_needs_no_stage);
	suite_add_tcase(suite, tc);
	return run_suite(suite);
}
