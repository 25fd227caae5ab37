/* Telescoping binary swap (planner/telescoping.c): binary swap at powers of
 * two, ceil(log2 N) stages, and the telescoping stage as Moreland et al.
 * describe it: each owner of a piece of the 2^k block receives that piece
 * from exactly one rank of the remainder and blends it behind its own. */
#include "common.h"

static const int64_t sizes[3][2] = {{1024, 1024}, {1000, 1}, {7, 1}};

START_TEST(powers_of_two_are_binary_swap)
{
	for (int32_t n = 1; n <= 1024; n *= 2)
		assert_same_as_binary_swap("telescoping-binary-swap", n, sizes[_i][0], sizes[_i][1]);
}
END_TEST

START_TEST(telescoping_stage)
{
	for (int32_t n = 1; n <= 300; n++) {
		cs_schedule *s = plan_ok("telescoping-binary-swap", n, 1024, 1024);
		int32_t stages = 0, k = 0;
		while (((int64_t)1 << stages) < n)
			stages++;
		while (((int64_t)2 << k) <= n)
			k++;
		REQUIRE_I(cs_schedule_stages(s), ==, stages);
		size_t nf;
		cs_schedule_final(s, &nf);
		REQUIRE_I(nf, ==, (size_t)1 << k); /* the 2^k block's pieces */
		if ((n & (n - 1)) != 0) {
			/* the last stage: one message to each of the 2^k owners */
			size_t nm, nb;
			const struct cs_message *m = cs_schedule_messages(s, stages, &nm);
			const struct cs_blend *b = cs_schedule_blends(s, stages, &nb);
			int32_t *got = calloc((size_t)n, sizeof *got);
			for (size_t i = 0; i < nm; i++)
				got[m[i].dst]++;
			size_t owners = 0;
			for (int32_t r = 0; r < n; r++) {
				REQUIRE_I(got[r], <=, 1);
				owners += got[r] == 1;
			}
			/* a nested remainder telescopes into its own front block at an
			 * earlier stage, so the last stage is the top block's alone */
			REQUIRE_I(owners, ==, (size_t)1 << k);
			REQUIRE_I(nb, ==, owners);
			for (size_t i = 0; i < nb; i++)
				REQUIRE_I(b[i].nsources, ==, 2);
			free(got);
		}
		assert_one_source_per_child(s);
		assert_final_partition(s);
		cs_schedule_free(s);
	}
}
END_TEST

int main(void)
{
	Suite *s = suite_create("telescoping");
	TCase *tc = tcase_create("telescoping");
	tcase_set_timeout(tc, 300);
	tcase_add_loop_test(tc, powers_of_two_are_binary_swap, 0, 3);
	tcase_add_test(tc, telescoping_stage);
	suite_add_tcase(s, tc);
	return run_suite(s);
}
