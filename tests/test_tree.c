/* The binary compositing tree (planner/tree.c): ceil(log2 N) stages,
 * whole images sent up depth-adjacent pairs, N - 1 messages in all, the
 * image on the front rank. */
#include "common.h"

START_TEST(whole_images_up_a_binary_tree)
{
	for (int32_t n = 1; n <= 300; n++) {
		cs_schedule *s = plan_ok("tree", n, 40, 30);
		const int64_t p = 1200;
		int32_t stages = 0;
		while (((int64_t)1 << stages) < n)
			stages++;
		REQUIRE_I(cs_schedule_stages(s), ==, stages);
		size_t total = 0;
		int32_t alive = n;
		for (int32_t st = 1; st <= stages; st++) {
			size_t nm, nb;
			const struct cs_message *m = cs_schedule_messages(s, st, &nm);
			const struct cs_blend *b = cs_schedule_blends(s, st, &nb);
			REQUIRE_I(nm, ==, (size_t)(alive / 2)); /* pairs of survivors */
			REQUIRE_I(nb, ==, nm);
			for (size_t i = 0; i < nm; i++) {
				REQUIRE_I(m[i].begin, ==, 0);
				REQUIRE_I(m[i].end, ==, p);
				REQUIRE_I(b[i].nsources, ==, 2);
			}
			total += nm;
			alive -= alive / 2;
		}
		REQUIRE_I(total, ==, (size_t)n - 1);
		size_t nf;
		const struct cs_piece *f = cs_schedule_final(s, &nf);
		REQUIRE_I(nf, ==, 1);
		REQUIRE_I(f[0].rank, ==, cs_schedule_order(s)[0]);
		assert_one_source_per_child(s);
		cs_cost *c;
		struct cs_err err;
		ck_assert_int_eq(cs_cost_create(s, &c, &err), CS_OK);
		/* the classic costs: one partner, P sent and 2P blended a stage */
		REQUIRE_I(cs_cost_totals(c)->nsendrecv, ==, stages);
		REQUIRE_I(cs_cost_totals(c)->psendrecv, ==, stages * p);
		REQUIRE_I(cs_cost_totals(c)->pblend, ==, 2 * stages * p);
		cs_cost_free(c);
		cs_schedule_free(s);
	}
}
END_TEST

START_TEST(depth_pairs_in_any_order)
{
	const int32_t order[6] = {3, 5, 0, 1, 4, 2};
	cs_schedule *s = plan_order("tree", 6, 10, 10, order);
	validate_ok(s);
	size_t nb;
	const struct cs_blend *b = cs_schedule_blends(s, 1, &nb);
	ck_assert_uint_eq(nb, 3);
	/* stage 1 pairs depth positions (0,1), (2,3), (4,5): front rank blends */
	ck_assert_int_eq(b[0].rank, 0);
	ck_assert_int_eq(b[0].sources[0], 0);
	ck_assert_int_eq(b[0].sources[1], 1);
	ck_assert_int_eq(b[1].rank, 3);
	ck_assert_int_eq(b[1].sources[1], 5);
	ck_assert_int_eq(b[2].rank, 4);
	ck_assert_int_eq(b[2].sources[1], 2);
	cs_schedule_free(s);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("tree");
	TCase *tc = tcase_create("tree");
	tcase_set_timeout(tc, 300);
	tcase_add_test(tc, whole_images_up_a_binary_tree);
	tcase_add_test(tc, depth_pairs_in_any_order);
	suite_add_tcase(s, tc);
	return run_suite(s);
}
