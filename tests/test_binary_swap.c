/* Binary swap (planner/binary_swap.c): section 4.3's exact costs and the
 * refusal of other rank counts. */
#include "common.h"

START_TEST(refuses_non_powers_of_two)
{
	struct cs_err err;
	const int32_t bad[] = {3, 5, 6, 7, 12, 1000, 1023};
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
		cs_schedule *s;
		struct cs_plan_params p = {.algorithm = "binary-swap", .ranks = bad[i],
			.width = 64, .height = 64};
		ck_assert_int_eq(cs_plan(&p, &s, &err), CS_EUNSUPPORTED);
		ck_assert_ptr_null(s);
		/* the message names the algorithms that take any N */
		ck_assert_ptr_nonnull(strstr(err.msg, "power-of-two"));
		ck_assert_ptr_nonnull(strstr(err.msg, "2-3-swap"));
		ck_assert_ptr_nonnull(strstr(err.msg, "reduced-binary-swap"));
		ck_assert_ptr_nonnull(strstr(err.msg, "direct-send"));
	}
}
END_TEST

/* Equations 14-16 with P divisible by N: Nsendrecv = log2 N,
 * Psendrecv = P (1 - 1/N), Pblend = 2 P (1 - 1/N); every stage one partner
 * and P/2^i pixels each way. */
START_TEST(section_4_3_costs)
{
	const int64_t p = 1024 * 1024;
	for (int32_t k = 0; k <= 12; k++) {
		const int32_t n = (int32_t)1 << k;
		cs_schedule *s = plan_ok("binary-swap", n, 1024, 1024);
		validate_ok(s);
		cs_cost *c;
		ck_assert_int_eq(cs_cost_create(s, &c, NULL), CS_OK);
		const struct cs_cost_totals *t = cs_cost_totals(c);
		ck_assert_int_eq(t->stages, k);
		ck_assert_int_eq(t->nsendrecv, k);
		ck_assert_int_eq(t->psendrecv, p - p / n);
		ck_assert_int_eq(t->pblend, 2 * (p - p / n));
		for (int32_t i = 1; i <= k; i++) {
			const struct cs_stage_cost *sc = cs_cost_stage(c, i);
			const struct cs_rank_cost *rc = cs_cost_stage_ranks(c, i);
			for (int32_t r = 0; r < n; r++) {
				REQUIRE_I(rc[r].nsend, ==, 1);
				REQUIRE_I(rc[r].nrecv, ==, 1);
				REQUIRE_I(rc[r].psend, ==, p >> i);
				REQUIRE_I(rc[r].precv, ==, p >> i);
				REQUIRE_I(rc[r].pblend, ==, 2 * (p >> i));
			}
			ck_assert_uint_eq(sc->messages, (size_t)n);
		}
		cs_cost_free(c);
		cs_schedule_free(s);
	}
}
END_TEST

/* The partner at stage i is the rank whose depth differs in bit i-1, and
 * the front one keeps the lower half (the convention 2-3 swap reduces to). */
START_TEST(partners_and_halves)
{
	const int32_t n = 16;
	const int32_t order[16] = {5, 3, 0, 12, 7, 1, 9, 15, 2, 14, 4, 11, 8, 6, 13, 10};
	cs_schedule *s = plan_order("binary-swap", n, 64, 1, order);
	validate_ok(s);
	int32_t depth[16];
	for (int32_t i = 0; i < n; i++)
		depth[order[i]] = i;
	for (int32_t st = 1; st <= 4; st++) {
		size_t nm;
		const struct cs_message *m = cs_schedule_messages(s, st, &nm);
		ck_assert_uint_eq(nm, 16);
		for (size_t i = 0; i < nm; i++) {
			ck_assert_int_eq(depth[m[i].src] ^ depth[m[i].dst], 1 << (st - 1));
			ck_assert_int_eq(m[i].end - m[i].begin, 64 >> st);
		}
		size_t nb;
		const struct cs_blend *b = cs_schedule_blends(s, st, &nb);
		for (size_t i = 0; i < nb; i++) {
			ck_assert_uint_eq(b[i].nsources, 2);
			ck_assert_int_lt(depth[b[i].sources[0]], depth[b[i].sources[1]]);
		}
	}
	cs_schedule_free(s);
}
END_TEST

int main(void)
{
	Suite *suite = suite_create("binary-swap");
	TCase *tc = tcase_create("paper");
	tcase_set_timeout(tc, 300);
	tcase_add_test(tc, refuses_non_powers_of_two);
	tcase_add_test(tc, section_4_3_costs);
	tcase_add_test(tc, partners_and_halves);
	suite_add_tcase(suite, tc);
	return run_suite(suite);
}
