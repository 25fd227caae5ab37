/* Reduced binary swap (planner/reduced_binary_swap.c), section 3.1. */
#include "common.h"

static int32_t ceil_log2(int32_t n)
{
	int32_t k = 0;
	while (((int64_t)1 << k) < n)
		k++;
	return k;
}

/* Stage 1 sends the N - 2^(K-1) extra images whole to depth-adjacent
 * partners; then binary swap runs on 2^(K-1) ranks: K stages, and
 * Psendrecv = P + P (1 - 2^-(K-1)), Pblend = 2 P + 2 P (1 - 2^-(K-1)). */
START_TEST(reduction_then_binary_swap)
{
	const int64_t p = 1024 * 1024;
	for (int32_t n = 3; n <= 1024; n++) {
		if ((n & (n - 1)) == 0)
			continue;
		const int32_t k = ceil_log2(n), base = 1 << (k - 1), extra = n - base;
		cs_schedule *s = plan_ok("reduced-binary-swap", n, 1024, 1024);
		REQUIRE_I(cs_schedule_stages(s), ==, k);
		size_t nm;
		const struct cs_message *m = cs_schedule_messages(s, 1, &nm);
		REQUIRE_I(nm, ==, (size_t)extra);
		for (size_t i = 0; i < nm; i++) {
			REQUIRE_I(m[i].src, ==, m[i].dst + 1); /* default order: depth = rank */
			REQUIRE_I(m[i].dst % 2, ==, 0);
			REQUIRE_I(m[i].end - m[i].begin, ==, p);
		}
		cs_cost *c;
		REQUIRE_I(cs_cost_create(s, &c, NULL), ==, CS_OK);
		const struct cs_cost_totals *t = cs_cost_totals(c);
		REQUIRE_I(t->nsendrecv, ==, k);
		REQUIRE_I(t->psendrecv, ==, p + p - p / base);
		REQUIRE_I(t->pblend, ==, 2 * p + 2 * (p - p / base));
		/* the senders idle from stage 2 on: about half the ranks at 2^K - 1 */
		int32_t busy = 0;
		const struct cs_rank_cost *rc = cs_cost_stage_ranks(c, 2);
		for (int32_t r = 0; r < n; r++)
			busy += rc[r].psend > 0;
		REQUIRE_I(busy, ==, base);
		cs_cost_free(c);
		cs_schedule_free(s);
	}
}
END_TEST

START_TEST(power_of_two_is_binary_swap)
{
	for (int32_t n = 1; n <= 256; n *= 2)
		assert_same_as_binary_swap("reduced-binary-swap", n, 33, 3);
}
END_TEST

int main(void)
{
	Suite *suite = suite_create("reduced-binary-swap");
	TCase *tc = tcase_create("paper");
	tcase_set_timeout(tc, 300);
	tcase_add_test(tc, reduction_then_binary_swap);
	tcase_add_test(tc, power_of_two_is_binary_swap);
	suite_add_tcase(suite, tc);
	return run_suite(suite);
}
