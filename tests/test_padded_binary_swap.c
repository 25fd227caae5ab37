/* Padded binary swap (planner/padded_binary_swap.c), section 3.1. */
#include "common.h"

/* "in the worst case where N = 2^(K-1) + 1, the (2^(K-1) + 1)th processor
 * will be idle in all but the last compositing stages.  In the last stage
 * [it] will communicate with all the other 2^(K-1) processors and be
 * responsible for compositing half of the final image." */
START_TEST(worst_case_last_rank)
{
	for (int32_t k = 2; k <= 10; k++) {
		const int32_t n = (1 << (k - 1)) + 1, last = n - 1;
		cs_schedule *s = plan_ok("padded-binary-swap", n, 1024, 1024);
		validate_ok(s);
		REQUIRE_I(cs_schedule_stages(s), ==, k);
		cs_cost *c;
		REQUIRE_I(cs_cost_create(s, &c, NULL), ==, CS_OK);
		for (int32_t st = 1; st < k; st++) {
			const struct cs_rank_cost *rc = &cs_cost_stage_ranks(c, st)[last];
			REQUIRE_I(rc->nsend + rc->nrecv, ==, 0);
			REQUIRE_I(rc->pblend, ==, 0);
		}
		const struct cs_rank_cost *rc = &cs_cost_stage_ranks(c, k)[last];
		REQUIRE_I(rc->nsend, ==, n - 1);
		REQUIRE_I(rc->nrecv, ==, n - 1);
		size_t nf;
		const struct cs_piece *f = cs_schedule_final(s, &nf);
		int64_t owned = 0;
		for (size_t i = 0; i < nf; i++)
			if (f[i].rank == last)
				owned += f[i].end - f[i].begin;
		REQUIRE_I(owned, ==, 1024 * 1024 / 2);
		cs_cost_free(c);
		cs_schedule_free(s);
	}
}
END_TEST

START_TEST(power_of_two_is_binary_swap)
{
	for (int32_t n = 1; n <= 256; n *= 2)
		assert_same_as_binary_swap("padded-binary-swap", n, 33, 3);
}
END_TEST

/* Every real rank stays in a group at every stage and the stage count is
 * ceil(log2 N): the complete tree has K+1 levels. */
START_TEST(stages_and_groups)
{
	for (int32_t n = 2; n <= 300; n++) {
		int32_t k = 0;
		while ((1 << k) < n)
			k++;
		cs_schedule *s = plan_ok("padded-binary-swap", n, 100, 1);
		REQUIRE_I(cs_schedule_stages(s), ==, k);
		for (int32_t st = 1; st <= k; st++) {
			size_t ng, entries = 0;
			const struct cs_group *g = cs_schedule_groups(s, st, &ng);
			for (size_t i = 0; i < ng; i++)
				entries += g[i].size;
			/* slots of the non-empty blocks of size 2^st */
			REQUIRE_I(entries, ==, (size_t)((n + (1 << st) - 1) >> st) << st);
		}
		cs_schedule_free(s);
	}
}
END_TEST

int main(void)
{
	Suite *suite = suite_create("padded-binary-swap");
	TCase *tc = tcase_create("paper");
	tcase_set_timeout(tc, 300);
	tcase_add_test(tc, worst_case_last_rank);
	tcase_add_test(tc, power_of_two_is_binary_swap);
	tcase_add_test(tc, stages_and_groups);
	suite_add_tcase(suite, tc);
	return run_suite(suite);
}
