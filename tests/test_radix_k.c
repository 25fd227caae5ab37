/* Radix-k (planner/radix_k.c): binary swap and direct send as its two
 * extremes, byte for byte; rounds, groups and messages as Peterka et al.
 * state them; the default factors and both rules' lists. */
#include "common.h"

static cs_schedule *plan_k(int32_t n, int64_t w, int64_t h, const int32_t *k, size_t nk,
                           int32_t target, struct cs_err *err, enum cs_status *st)
{
	cs_schedule *s = NULL;
	struct cs_plan_params p = {.algorithm = "radix-k", .ranks = n, .width = w, .height = h,
		.k = k, .nk = nk, .k_target = target};
	*st = cs_plan(&p, &s, err);
	return s;
}

/* The JSON texts of a and b agree after the "algorithm" field, but for
 * the "parameters" radix-k writes (its factors): the header from "ranks"
 * to "pixels", and everything from "order" on. */
static bool same_after_algorithm(const cs_schedule *a, const cs_schedule *b)
{
	char *ja = NULL, *jb = NULL;
	size_t la, lb;
	if (cs_schedule_to_json(a, &ja, &la, NULL) != CS_OK || cs_schedule_to_json(b, &jb, &lb, NULL) != CS_OK) {
		free(ja);
		return false;
	}
	const char *ra = strstr(ja, "\"ranks\""), *rb = strstr(jb, "\"ranks\"");
	const char *oa = strstr(ja, "\n  \"order\""), *ob = strstr(jb, "\n  \"order\"");
	const char *pa = strstr(ja, "\n  \"parameters\""), *pb = strstr(jb, "\n  \"parameters\"");
	bool same = ra && rb && oa && ob;
	if (same) {
		const size_t ha = (size_t)((pa ? pa : oa) - ra), hb = (size_t)((pb ? pb : ob) - rb);
		same = ha == hb && strncmp(ra, rb, ha) == 0 && strcmp(oa, ob) == 0;
	}
	free(ja);
	free(jb);
	return same;
}

static void assert_same(const char *alg, int32_t n, int64_t w, int64_t h, const int32_t *k, size_t nk)
{
	struct cs_err err;
	enum cs_status st;
	cs_schedule *a = plan_k(n, w, h, k, nk, 0, &err, &st);
	REQUIRE(st == CS_OK, "N=%d: %s", (int)n, err.msg);
	cs_schedule *b = plan_ok(alg, n, w, h);
	REQUIRE(same_after_algorithm(a, b), "radix-k N=%d P=%lldx%lld differs from %s", (int)n,
	        (long long)w, (long long)h, alg);
	cs_schedule_free(a);
	cs_schedule_free(b);
}

static const int64_t sizes[3][2] = {{1024, 1024}, {1000, 1}, {7, 1}};

START_TEST(k2_is_binary_swap)
{
	int32_t k[16];
	for (int32_t i = 0; i < 16; i++)
		k[i] = 2;
	for (int32_t n = 2, levels = 1; n <= 1024; n *= 2, levels++)
		assert_same("binary-swap", n, sizes[_i][0], sizes[_i][1], k, (size_t)levels);
}
END_TEST

START_TEST(kn_is_direct_send)
{
	for (int32_t n = 2; n <= 200; n += (n < 40 ? 1 : 23)) {
		int32_t k = n;
		assert_same("direct-send", n, sizes[_i][0], sizes[_i][1], &k, 1);
	}
}
END_TEST

/* A round of k_i: N / k_i exchanges of k_i ranks, each rank sending k_i - 1
 * messages and blending one piece of k_i sources (Peterka et al., section
 * 3): N (k_i - 1) messages, N blend records, when every piece is non-empty. */
START_TEST(rounds_groups_and_messages)
{
	static const struct {
		int32_t n;
		int32_t k[4];
		size_t nk;
	} cases[] = {{64, {8, 8}, 2}, {60, {3, 4, 5}, 3}, {96, {2, 6, 8}, 3}, {1000, {10, 10, 10}, 3},
	             {12, {12}, 1}};
	for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
		struct cs_err err;
		enum cs_status st;
		cs_schedule *s = plan_k(cases[c].n, 1024, 1024, cases[c].k, cases[c].nk, 0, &err, &st);
		ck_assert_msg(st == CS_OK, "%s", err.msg);
		validate_ok(s);
		ck_assert_int_eq(cs_schedule_stages(s), (int)cases[c].nk);
		int64_t block = 1;
		for (size_t i = 0; i < cases[c].nk; i++) {
			int32_t ki = cases[c].k[i];
			block *= ki;
			size_t nm, nb, ng;
			cs_schedule_messages(s, (int32_t)i + 1, &nm);
			const struct cs_blend *b = cs_schedule_blends(s, (int32_t)i + 1, &nb);
			const struct cs_group *g = cs_schedule_groups(s, (int32_t)i + 1, &ng);
			ck_assert_uint_eq(nm, (size_t)cases[c].n * (size_t)(ki - 1));
			ck_assert_uint_eq(nb, (size_t)cases[c].n);
			for (size_t j = 0; j < nb; j++)
				REQUIRE_I(b[j].nsources, ==, (uint32_t)ki);
			/* a group is a block of K_i depth-consecutive ranks */
			ck_assert_uint_eq(ng, (size_t)(cases[c].n / block));
			ck_assert_uint_eq(g[0].size, (uint32_t)block);
			cs_cost *cost;
			ck_assert_int_eq(cs_cost_create(s, &cost, &err), CS_OK);
			ck_assert_int_eq(cs_cost_stage(cost, (int32_t)i + 1)->max_partners, ki - 1);
			cs_cost_free(cost);
		}
		assert_final_partition(s);
		assert_one_source_per_child(s);
		cs_schedule_free(s);
	}
}
END_TEST

static void factors_are(int32_t n, int32_t target, const int32_t *want, size_t nwant)
{
	struct cs_err err;
	enum cs_status st;
	cs_schedule *s = plan_k(n, 64, 64, NULL, 0, target, &err, &st);
	ck_assert_msg(st == CS_OK, "%s", err.msg);
	ck_assert_int_eq(cs_schedule_stages(s), (int)nwant);
	for (size_t i = 0; i < nwant; i++) {
		size_t nb;
		const struct cs_blend *b = cs_schedule_blends(s, (int32_t)i + 1, &nb);
		ck_assert_msg(b[0].nsources == (uint32_t)want[i], "N=%d round %zu: k = %u, want %d", (int)n,
		              i + 1, b[0].nsources, (int)want[i]);
	}
	cs_schedule_free(s);
}

START_TEST(default_factors)
{
	factors_are(1000, 0, (const int32_t[]){8, 5, 5, 5}, 4);
	factors_are(1024, 0, (const int32_t[]){8, 8, 8, 2}, 4);
	factors_are(1009, 0, (const int32_t[]){1009}, 1); /* a prime: one round */
	factors_are(7, 0, (const int32_t[]){7}, 1);
	factors_are(22, 0, (const int32_t[]){2, 11}, 2);
	factors_are(1000, 4, (const int32_t[]){4, 2, 5, 5, 5}, 5);
	factors_are(64, 2, (const int32_t[]){2, 2, 2, 2, 2, 2}, 6);
	factors_are(1, 0, NULL, 0);
}
END_TEST


/* The two rules' lists, derived by hand from each project's code (at target
 * k = 8, both projects' default):
 * - miniGraphics, RadixK/Base/RadixKBase.cpp, generateK(): the target if it
 *   divides what remains; else counting down from target - 1, the first
 *   divisor above 1; else counting up from target + 1, the first divisor.
 * - IceT, src/strategies/radixk.c, radixkGetK(): the target if it divides;
 *   else BEGIN_PIVOT_FOR over [2, 2 target) from the target outwards
 *   (8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 15); else from 2 target up
 *   to (not including) floor(sqrt(rest)); else the rest as one round.
 * For example 100: miniGraphics tries 8, then 7, 6, 5: 5, leaving 20: 5,
 * leaving 4: 4; IceT tries 8, 7, 9, 6, 10: 10, leaving 10: 10. */
START_TEST(both_rules)
{
	static const struct {
		int32_t n;
		int32_t mg[8], icet[8];
	} want[] = {
		{9, {3, 3}, {9}},
		{18, {6, 3}, {9, 2}},
		{64, {8, 8}, {8, 8}},
		{100, {5, 5, 4}, {10, 10}},
		{323, {17, 19}, {323}},
		{1000, {8, 5, 5, 5}, {8, 5, 5, 5}},
		{1024, {8, 8, 8, 2}, {8, 8, 8, 2}},
		/* IceT's strict bound: 17^2 = 289 has no divisor in [16, 17) */
		{289, {17, 17}, {289}},
		{1, {0}, {0}},
	};
	for (size_t i = 0; i < sizeof want / sizeof want[0]; i++)
		for (int rule = 0; rule < CS_K_RULE_COUNT; rule++) {
			const int32_t *w = rule == CS_K_RULE_ICET ? want[i].icet : want[i].mg;
			size_t nw = 0;
			while (nw < 8 && w[nw])
				nw++;
			int32_t k[CS_RADIX_K_MAX_FACTORS];
			size_t nk = cs_radix_k_factors(want[i].n, 8, (enum cs_k_rule)rule, k);
			REQUIRE(nk == nw, "N = %d, %s: %zu factors, want %zu", (int)want[i].n,
			        cs_k_rule_name((enum cs_k_rule)rule), nk, nw);
			for (size_t j = 0; j < nk; j++)
				REQUIRE(k[j] == w[j], "N = %d, %s: k%zu = %d, want %d", (int)want[i].n,
				        cs_k_rule_name((enum cs_k_rule)rule), j + 1, (int)k[j], (int)w[j]);
			/* and the planner follows the rule: one stage per factor */
			cs_schedule *s;
			struct cs_err err;
			struct cs_plan_params p = {.algorithm = "radix-k", .ranks = want[i].n, .width = 64,
			                           .height = 1, .k_rule = (enum cs_k_rule)rule};
			REQUIRE(cs_plan(&p, &s, &err) == CS_OK, "%s", err.msg);
			REQUIRE_I(cs_schedule_stages(s), ==, (int32_t)nk);
			for (size_t j = 0; j < nk; j++) {
				size_t nb;
				const struct cs_blend *b = cs_schedule_blends(s, (int32_t)j + 1, &nb);
				REQUIRE_I(b[0].nsources, ==, (uint32_t)k[j]);
			}
			cs_schedule_free(s);
		}
	/* every list multiplies to N, for every N up to 2000 and several targets */
	for (int32_t n = 1; n <= 2000; n++)
		for (int32_t t = 2; t <= 32; t += 5)
			for (int rule = 0; rule < CS_K_RULE_COUNT; rule++) {
				int32_t k[CS_RADIX_K_MAX_FACTORS];
				size_t nk = cs_radix_k_factors(n, t, (enum cs_k_rule)rule, k);
				int64_t prod = 1;
				for (size_t j = 0; j < nk; j++) {
					REQUIRE_T(k[j] >= 2);
					prod *= k[j];
				}
				REQUIRE(prod == n, "N = %d, target %d, rule %d: product %lld", (int)n, (int)t,
				        rule, (long long)prod);
			}
	/* names both ways, and a bad one */
	enum cs_k_rule r;
	struct cs_err err;
	ck_assert_int_eq(cs_k_rule_from_name("icet", &r, &err), CS_OK);
	ck_assert_int_eq(r, CS_K_RULE_ICET);
	ck_assert_str_eq(cs_k_rule_name(CS_K_RULE_MINIGRAPHICS), "minigraphics");
	ck_assert_int_eq(cs_k_rule_from_name("IceT", &r, &err), CS_EINVAL);
	ck_assert_str_eq(err.msg, "'IceT' is not a radix-k rule: minigraphics or icet");
	ck_assert_ptr_null(cs_k_rule_name((enum cs_k_rule)7));
	ck_assert_uint_eq(cs_radix_k_factors(12, 1, CS_K_RULE_ICET, (int32_t[32]){0}), 0);
}
END_TEST

START_TEST(bad_factors)
{
	struct cs_err err;
	enum cs_status st;
	cs_schedule *s = plan_k(8, 64, 64, (const int32_t[]){2, 3}, 2, 0, &err, &st);
	ck_assert_int_eq(st, CS_EINVAL);
	ck_assert_ptr_null(s);
	ck_assert_str_eq(err.msg, "radix-k factors multiply to 6, not N = 8");
	plan_k(8, 64, 64, (const int32_t[]){8, 1}, 2, 0, &err, &st);
	ck_assert_int_eq(st, CS_EINVAL);
	ck_assert_str_eq(err.msg, "radix-k factor k2 = 1: factors must be >= 2");
	plan_k(8, 64, 64, (const int32_t[]){4, 4}, 2, 0, &err, &st);
	ck_assert_str_eq(err.msg, "radix-k factors multiply to more than 16, not N = 8");
	plan_k(8, 64, 64, NULL, 0, 1, &err, &st);
	ck_assert_int_eq(st, CS_EINVAL);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("radix-k");
	TCase *tc = tcase_create("radix-k");
	tcase_set_timeout(tc, 600);
	tcase_add_loop_test(tc, k2_is_binary_swap, 0, 3);
	tcase_add_loop_test(tc, kn_is_direct_send, 0, 3);
	tcase_add_test(tc, rounds_groups_and_messages);
	tcase_add_test(tc, default_factors);
	tcase_add_test(tc, both_rules);
	tcase_add_test(tc, bad_factors);
	suite_add_tcase(s, tc);
	return run_suite(s);
}
