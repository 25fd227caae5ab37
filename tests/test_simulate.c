/* The simulator (simulator/simulate.c): every algorithm against the float64
 * reference within the documented bound, bit-identity where association
 * orders agree, windows and sparsity that change no bit, traffic that
 * matches the schedule, and the skip thresholds' error. */
#include <math.h>

#include "common.h"

static cs_layers *scene(const char *name, const cs_schedule *s, double coverage)
{
	struct cs_err err;
	cs_layers *l = NULL;
	struct cs_scene_params p = {name, cs_schedule_ranks(s), cs_schedule_width(s),
	                            cs_schedule_height(s), 7, coverage, cs_schedule_order(s)};
	REQUIRE(cs_layers_scene(&p, &l, &err) == CS_OK, "%s: %s", name, err.msg);
	return l;
}

static cs_sim_result *sim(const cs_schedule *s, cs_layers *l, const struct cs_sim_options *o)
{
	struct cs_err err;
	cs_sim_result *r = NULL;
	REQUIRE(cs_simulate(s, l, o, &r, &err) == CS_OK, "%s N=%d: %s", cs_schedule_algorithm(s),
	        (int)cs_schedule_ranks(s), err.msg);
	return r;
}

static size_t image_bytes(const cs_schedule *s) { return (size_t)cs_schedule_pixels(s) * 16; }

/* The bound holds, the error is no larger than it, and the image is
 * premultiplied and finite. */
static void check_bound(const cs_schedule *s, const cs_sim_result *r)
{
	const struct cs_sim_error *e = cs_sim_error_of(r, CS_SIM_SCHEDULE);
	REQUIRE(cs_sim_bound_ratio(r) <= 1.0, "%s N=%d P=%lld: error/bound %g (max error %g)",
	        cs_schedule_algorithm(s), (int)cs_schedule_ranks(s), (long long)cs_schedule_pixels(s),
	        cs_sim_bound_ratio(r), e->max_abs);
	REQUIRE(e->max_abs <= cs_sim_bound(r), "max error %g > bound %g", e->max_abs, cs_sim_bound(r));
	const float *img = cs_sim_image(r);
	for (int64_t i = 0; i < cs_schedule_pixels(s); i++) {
		const float *p = img + 4 * i;
		REQUIRE(isfinite(p[3]) && p[3] >= 0 && p[3] <= 1.0f, "alpha %g at %lld", (double)p[3],
		        (long long)i);
	}
}

static void every_n(const char *alg, int32_t lo, int32_t hi, int32_t step, int64_t w, int64_t h,
                    bool windows)
{
	for (int32_t n = lo; n <= hi; n += step) {
		struct cs_err err;
		if (cs_algorithm_supports(alg, n, &err) != CS_OK)
			continue;
		cs_schedule *s = plan_ok(alg, n, w, h);
		cs_layers *l = scene("full", s, 1.0);
		struct cs_sim_options o = cs_sim_options_default();
		cs_sim_result *a = sim(s, l, &o);
		check_bound(s, a);
		/* every pixel is active: the traffic is the schedule's worst case */
		int64_t moved = 0;
		for (int32_t i = 1; i <= cs_schedule_stages(s); i++) {
			const struct cs_sim_stage *st = cs_sim_stage_stats(a, i);
			REQUIRE_I(st->sent_pixels, ==, st->worst_pixels);
			REQUIRE_I(st->blend_pixels, ==, st->worst_blend_pixels);
			moved += st->sent_pixels;
		}
		cs_cost *c;
		ck_assert_int_eq(cs_cost_create(s, &c, &err), CS_OK);
		REQUIRE_I(moved, ==, cs_cost_totals(c)->pixels_moved);
		cs_cost_free(c);
		/* windows of an odd size give the same bits */
		if (windows) {
			o.window = 97;
			cs_sim_result *b = sim(s, l, &o);
			REQUIRE(memcmp(cs_sim_image(a), cs_sim_image(b), image_bytes(s)) == 0,
			        "%s N=%d: window 97 changes the image", alg, (int)n);
			cs_sim_result_free(b);
		}
		cs_sim_result_free(a);
		cs_layers_free(l);
		cs_schedule_free(s);
	}
}

/* N = 1..64 at an image whose size divides by nothing, a sample up to 1024
 * at a larger one, and every N in 1..1024 at 16x16 (argv: algorithm,
 * "small", "large" or "every"); the last one, 256 pixels, has ranks with
 * empty pieces from N = 257 on. */
static const char *arg_alg, *arg_size;

START_TEST(matches_reference_every_n)
{
	if (strcmp(arg_size, "small") == 0)
		every_n(arg_alg, 1, 64, 1, 37, 23, true);
	else if (strcmp(arg_size, "every") == 0)
		every_n(arg_alg, 1, 1024, sweep_stride(), 16, 16, false);
	else
		every_n(arg_alg, 65, 1024, 59 * sweep_stride(), 40, 30, true); /* 65, 124, ..., 1009 */
}
END_TEST

START_TEST(matches_reference_at_powers_and_edges)
{
	static const int32_t ns[] = {127, 128, 129, 255, 256, 257, 511, 512, 513, 1000, 1023, 1024};
	for (size_t i = 0; i < sizeof ns / sizeof ns[0]; i++)
		every_n(arg_alg, ns[i], ns[i], 1, 40, 30, true);
}
END_TEST

START_TEST(runs_are_bit_identical)
{
	cs_schedule *s = plan_ok("2-3-swap", 13, 64, 40);
	cs_layers *l = scene("full", s, 1.0);
	cs_sim_result *a = sim(s, l, NULL), *b = sim(s, l, NULL);
	ck_assert_mem_eq(cs_sim_image(a), cs_sim_image(b), image_bytes(s));
	cs_sim_result_free(a);
	cs_sim_result_free(b);
	cs_layers_free(l);
	cs_schedule_free(s);
}
END_TEST

/* Schedules with the same association order give the same bits: 2-3 swap,
 * padded and reduced binary swap are binary swap at powers of two. */
START_TEST(shared_association_order_gives_shared_bits)
{
	static const char *algs[] = {"2-3-swap", "padded-binary-swap", "reduced-binary-swap"};
	for (int32_t n = 1; n <= 64; n *= 2) {
		cs_schedule *ref = plan_ok("binary-swap", n, 50, 30);
		cs_layers *l = scene("mixed", ref, 1.0);
		cs_sim_result *a = sim(ref, l, NULL);
		for (size_t i = 0; i < 3; i++) {
			cs_schedule *s = plan_ok(algs[i], n, 50, 30);
			cs_sim_result *b = sim(s, l, NULL);
			REQUIRE(memcmp(cs_sim_image(a), cs_sim_image(b), image_bytes(s)) == 0,
			        "%s N=%d differs from binary swap", algs[i], (int)n);
			cs_sim_result_free(b);
			cs_schedule_free(s);
		}
		cs_sim_result_free(a);
		cs_layers_free(l);
		cs_schedule_free(ref);
	}
}
END_TEST

/* The tree of kernel.h over layers[i0 .. i0 + k) at one pixel: the first p
 * (the largest power of two below k) over the rest, blank layers absent. */
static bool tree_pixel(const float *const *layers, int32_t i0, int32_t k, int64_t x, float out[4])
{
	if (k == 1) {
		const float *p = layers[i0] + 4 * x;
		if (p[3] == 0 && p[0] == 0 && p[1] == 0 && p[2] == 0)
			return false;
		memcpy(out, p, 4 * sizeof *out);
		return true;
	}
	int32_t h = 1;
	while (2 * h < k)
		h *= 2;
	float f[4], b[4];
	const bool hf = tree_pixel(layers, i0, h, x, f), hb = tree_pixel(layers, i0 + h, k - h, x, b);
	if (hf && hb) {
		const float t = 1.0f - f[3];
		for (int c = 0; c < 4; c++)
			out[c] = f[c] + t * b[c];
	} else if (hf || hb) {
		memcpy(out, hf ? f : b, 4 * sizeof *out);
	}
	return hf || hb;
}

/* Direct send folds every layer of a piece in one record, as a balanced
 * tree in visibility order, which the test builds itself, pixel by pixel. */
START_TEST(direct_send_is_the_pairwise_tree)
{
	for (int32_t n = 1; n <= 40; n += 3) {
		/* i -> 7i mod n is a permutation when 7 does not divide n */
		int32_t *order = malloc((size_t)n * sizeof *order);
		for (int32_t i = 0; i < n; i++)
			order[i] = n % 7 ? (i * 7) % n : n - 1 - i;
		cs_schedule *s = plan_order("direct-send", n, 33, 17, order);
		cs_layers *l = scene("mixed", s, 1.0);
		cs_sim_result *r = sim(s, l, NULL);
		int64_t P = cs_schedule_pixels(s);
		float *want = calloc((size_t)P * 4, sizeof *want);
		float **layers = malloc((size_t)n * sizeof *layers);
		struct cs_err err;
		for (int32_t i = 0; i < n; i++) {
			layers[i] = malloc((size_t)P * 16);
			ck_assert_int_eq(cs_layers_read(l, order[i], 0, P, layers[i], &err), CS_OK);
		}
		for (int64_t x = 0; x < P; x++)
			tree_pixel((const float *const *)layers, 0, n, x, want + 4 * x);
		REQUIRE(memcmp(want, cs_sim_image(r), (size_t)P * 16) == 0, "N=%d differs", (int)n);
		for (int32_t i = 0; i < n; i++)
			free(layers[i]);
		free(layers);
		free(want);
		free(order);
		cs_sim_result_free(r);
		cs_layers_free(l);
		cs_schedule_free(s);
	}
}
END_TEST

/* At N = 2^m direct send's tree is binary swap's (pairs of neighbours in
 * visibility order, then pairs of pairs): the same bits in float32. */
START_TEST(direct_send_is_binary_swap_at_powers_of_two)
{
	for (int32_t n = 2; n <= 128; n *= 2) {
		cs_schedule *d = plan_ok("direct-send", n, 40, 24), *b = plan_ok("binary-swap", n, 40, 24);
		cs_layers *l = scene("mixed", d, 1.0);
		cs_sim_result *rd = sim(d, l, NULL), *rb = sim(b, l, NULL);
		REQUIRE(memcmp(cs_sim_image(rd), cs_sim_image(rb), image_bytes(d)) == 0, "N=%d differs", (int)n);
		cs_sim_result_free(rd);
		cs_sim_result_free(rb);
		cs_layers_free(l);
		cs_schedule_free(d);
		cs_schedule_free(b);
	}
}
END_TEST

/* Blank pixels skipped or sent change no bit; sparse traffic is exactly
 * the active pixels. */
START_TEST(sparse_equals_dense)
{
	static const char *scenes[] = {"bricks", "full", "mixed"};
	static const char *algs[] = {"2-3-swap", "direct-send", "reduced-binary-swap"};
	for (size_t i = 0; i < 3; i++)
		for (size_t j = 0; j < 3; j++) {
			struct cs_err err;
			int32_t n = 12;
			struct cs_scene_params sp = {scenes[i], n, 96, 64, 7, 0.3, NULL};
			int32_t order[12];
			ck_assert_int_eq(cs_scene_order(&sp, order, &err), CS_OK);
			cs_schedule *s = plan_order(algs[j], n, 96, 64, order);
			cs_layers *l = scene(scenes[i], s, 0.3);
			struct cs_sim_options o = cs_sim_options_default();
			cs_sim_result *a = sim(s, l, &o);
			o.dense = true;
			cs_sim_result *b = sim(s, l, &o);
			REQUIRE(memcmp(cs_sim_image(a), cs_sim_image(b), image_bytes(s)) == 0,
			        "%s %s: sparse differs from dense", scenes[i], algs[j]);
			int64_t sparse = 0, dense = 0;
			for (int32_t k = 1; k <= cs_schedule_stages(s); k++) {
				sparse += cs_sim_stage_stats(a, k)->sent_pixels;
				dense += cs_sim_stage_stats(b, k)->sent_pixels;
				REQUIRE_I(cs_sim_stage_stats(b, k)->sent_pixels, ==,
				          cs_sim_stage_stats(b, k)->worst_pixels);
			}
			REQUIRE(sparse < dense, "%s %s: sparse sent %lld of %lld", scenes[i], algs[j],
			        (long long)sparse, (long long)dense);
			check_bound(s, a);
			cs_sim_result_free(a);
			cs_sim_result_free(b);
			cs_layers_free(l);
			cs_schedule_free(s);
		}
}
END_TEST

/* Bricks composited in view order are the rendering of the whole volume
 * (one rank, one brick): the visibility order is right. */
START_TEST(bricks_composite_to_the_whole_volume)
{
	cs_schedule *one = plan_ok("2-3-swap", 1, 120, 90);
	cs_layers *l1 = scene("bricks", one, 1.0);
	cs_sim_result *whole = sim(one, l1, NULL);
	for (int32_t n = 2; n <= 30; n += 7) {
		struct cs_err err;
		int32_t *order = malloc((size_t)n * sizeof *order);
		struct cs_scene_params sp = {"bricks", n, 120, 90, 7, 1.0, NULL};
		ck_assert_int_eq(cs_scene_order(&sp, order, &err), CS_OK);
		cs_schedule *s = plan_order("2-3-swap", n, 120, 90, order);
		cs_layers *l = scene("bricks", s, 1.0);
		cs_sim_result *r = sim(s, l, NULL);
		double worst = 0;
		for (int64_t i = 0; i < 4 * cs_schedule_pixels(s); i++)
			worst = fmax(worst, fabs((double)cs_sim_image(r)[i] - (double)cs_sim_image(whole)[i]));
		/* float32 accumulations regrouped: a few ulps of 1 */
		REQUIRE(worst < 1e-5, "N=%d: %g from the whole-volume image", (int)n, worst);
		/* a schedule in the opposite order, on bricks placed for the view,
		 * composites a visibly wrong image: the order is what matters */
		for (int32_t i = 0; i < n / 2; i++) {
			int32_t t = order[i];
			order[i] = order[n - 1 - i];
			order[n - 1 - i] = t;
		}
		cs_schedule *rev = plan_order("2-3-swap", n, 120, 90, order);
		cs_sim_result *rr = sim(rev, l, NULL);
		double off = 0;
		for (int64_t i = 0; i < 4 * cs_schedule_pixels(s); i++)
			off = fmax(off, fabs((double)cs_sim_image(rr)[i] - (double)cs_sim_image(whole)[i]));
		REQUIRE(off > 0.01, "N=%d: the reversed order is only %g off", (int)n, off);
		cs_sim_result_free(rr);
		cs_schedule_free(rev);
		free(order);
		cs_sim_result_free(r);
		cs_layers_free(l);
		cs_schedule_free(s);
	}
	cs_sim_result_free(whole);
	cs_layers_free(l1);
	cs_schedule_free(one);
}
END_TEST

START_TEST(formats_stay_within_their_bound)
{
	static const enum cs_format fmts[] = {CS_RGBA16F, CS_RGBA8};
	static const char *algs[] = {"2-3-swap", "binary-swap", "direct-send", "reduced-binary-swap",
	                             "padded-binary-swap"};
	for (size_t f = 0; f < 2; f++)
		for (size_t a = 0; a < 5; a++)
			for (int32_t n = 1; n <= 32; n += 5) {
				struct cs_err err;
				if (cs_algorithm_supports(algs[a], n, &err) != CS_OK)
					continue;
				cs_schedule *s = plan_ok(algs[a], n, 31, 19);
				cs_layers *l = scene("full", s, 1.0);
				struct cs_sim_options o = cs_sim_options_default();
				o.format = fmts[f];
				cs_sim_result *r = sim(s, l, &o);
				check_bound(s, r);
				/* bytes on the wire shrink with the format */
				for (int32_t k = 1; k <= cs_schedule_stages(s); k++)
					REQUIRE_I(cs_sim_stage_stats(r, k)->worst_bytes, ==,
					          cs_sim_stage_stats(r, k)->worst_pixels *
					              (int64_t)cs_format_bytes(fmts[f]));
				cs_sim_result_free(r);
				cs_layers_free(l);
				cs_schedule_free(s);
			}
}
END_TEST

/* 1024 layers of the stress scenes, the deepest records: within the bound
 * (D = 10 for 2-3 swap and direct send: its record of 1024 sources is a
 * tree of depth 10), and the errors of direct send and radix-k, whose
 * records fold many sources, at most 1.5 times 2-3 swap's (issue 29's
 * goal; a front-to-back chain, as direct send folded before, was 12 times
 * 2-3 swap's on thin). */
START_TEST(stress_scenes_at_1024)
{
	static const char *scenes[] = {"thin", "opaque", "denormal", "mixed"};
	static const char *algs[] = {"2-3-swap", "direct-send", "radix-k", "234-swap", "tree"};
	for (size_t i = 0; i < 4; i++) {
		double err[5] = {0};
		for (size_t a = 0; a < 5; a++) {
			cs_schedule *s = plan_ok(algs[a], 1024, 16, 8);
			if (a < 2)
				ck_assert_int_eq(cs_schedule_over_depth(s), 10);
			cs_layers *l = scene(scenes[i], s, 1.0);
			struct cs_sim_options o = cs_sim_options_default();
			o.sequential = true;
			cs_sim_result *r = sim(s, l, &o);
			check_bound(s, r);
			ck_assert_ptr_nonnull(cs_sim_error_of(r, CS_SIM_SEQUENTIAL_F2B));
			err[a] = cs_sim_error_of(r, CS_SIM_SCHEDULE)->max_abs;
			cs_sim_result_free(r);
			cs_layers_free(l);
			cs_schedule_free(s);
		}
		for (size_t a = 1; a < 3; a++) /* the records of many sources */
			REQUIRE(err[a] <= 1.5 * err[0], "%s: %s's error %g, 2-3 swap's %g", scenes[i], algs[a],
			        err[a], err[0]);
	}
}
END_TEST

START_TEST(thresholds_trade_bounded_error_for_traffic)
{
	cs_schedule *s = plan_ok("2-3-swap", 24, 48, 32);
	cs_layers *l = scene("full", s, 1.0);
	cs_sim_result *exact = sim(s, l, NULL);
	struct cs_sim_options o = cs_sim_options_default();
	o.blank_alpha = 0.3;
	cs_sim_result *blank = sim(s, l, &o);
	int64_t se = 0, sb = 0;
	for (int32_t k = 1; k <= cs_schedule_stages(s); k++) {
		se += cs_sim_stage_stats(exact, k)->sent_pixels;
		sb += cs_sim_stage_stats(blank, k)->sent_pixels;
	}
	ck_assert_int_lt(sb, se);
	/* each dropped layer pixel had alpha < 0.3 and colour <= alpha: it moved
	 * a channel by less than 0.3 times its transmittance, at most 24 x 0.3 */
	double e = cs_sim_error_of(blank, CS_SIM_SCHEDULE)->max_abs;
	ck_assert_double_gt(e, 1e-3);
	ck_assert_double_le(e, 24 * 0.3);
	o.blank_alpha = 0;
	o.opaque_alpha = 0.2;
	cs_sim_result *cut = sim(s, l, &o);
	int64_t oe = 0, oc = 0;
	for (int32_t k = 1; k <= cs_schedule_stages(s); k++) {
		oe += cs_sim_stage_stats(exact, k)->over_ops;
		oc += cs_sim_stage_stats(cut, k)->over_ops;
	}
	ck_assert_int_le(oc, oe);
	/* what a cut drops sits behind alpha >= 0.8: at most 0.2 per channel */
	e = cs_sim_error_of(cut, CS_SIM_SCHEDULE)->max_abs;
	ck_assert_double_gt(e, 0);
	ck_assert_double_le(e, 0.2 + cs_sim_bound(exact));
	cs_sim_result_free(exact);
	cs_sim_result_free(blank);
	cs_sim_result_free(cut);
	cs_layers_free(l);
	cs_schedule_free(s);
	/* direct send folds all N layers in one record: the cut skips most
	 * (where a subtree of the record's tree saturates a chunk, the sources
	 * after it are not read: 16 of 64 here, the chain it replaced read 13) */
	s = plan_ok("direct-send", 64, 64, 64);
	l = scene("full", s, 1.0);
	exact = sim(s, l, NULL);
	o.opaque_alpha = 1e-3;
	cut = sim(s, l, &o);
	oe = cs_sim_stage_stats(exact, 1)->over_ops;
	oc = cs_sim_stage_stats(cut, 1)->over_ops;
	ck_assert_msg(oc * 3 < oe, "direct send: %lld over ops with the cut, %lld without",
	              (long long)oc, (long long)oe);
	ck_assert_double_le(cs_sim_error_of(cut, CS_SIM_SCHEDULE)->max_abs, 1e-3 + cs_sim_bound(exact));
	cs_sim_result_free(exact);
	cs_sim_result_free(cut);
	cs_layers_free(l);
	cs_schedule_free(s);
}
END_TEST

/* The automatic window keeps N x window x bytes within the budget. */
START_TEST(windows_respect_the_memory_budget)
{
	cs_schedule *s = plan_ok("2-3-swap", 64, 256, 256);
	cs_layers *l = scene("full", s, 1.0);
	struct cs_sim_options o = cs_sim_options_default();
	o.memory_budget = 16 << 20;
	cs_sim_result *r = sim(s, l, &o);
	ck_assert_int_le(2 * 64 * 16 * cs_sim_window(r), o.memory_budget);
	ck_assert_int_eq(cs_sim_windows(r), (65536 + cs_sim_window(r) - 1) / cs_sim_window(r));
	check_bound(s, r);
	cs_sim_result_free(r);
	cs_layers_free(l);
	cs_schedule_free(s);
}
END_TEST

START_TEST(mismatched_layers_are_refused)
{
	cs_schedule *s = plan_ok("2-3-swap", 5, 10, 10);
	struct cs_scene_params p = {"full", 6, 10, 10, 1, 1.0, NULL};
	cs_layers *l;
	struct cs_err err;
	ck_assert_int_eq(cs_layers_scene(&p, &l, &err), CS_OK);
	cs_sim_result *r = NULL;
	ck_assert_int_eq(cs_simulate(s, l, NULL, &r, &err), CS_EINVAL);
	ck_assert_ptr_null(r);
	ck_assert_ptr_nonnull(strstr(err.msg, "6 x 10x10"));
	cs_layers_free(l);
	p.name = "nebula";
	ck_assert_int_eq(cs_layers_scene(&p, &l, &err), CS_EINVAL);
	ck_assert_ptr_nonnull(strstr(err.msg, "unknown scene 'nebula'"));
	p.name = "full";
	p.coverage = 0;
	ck_assert_int_eq(cs_layers_scene(&p, &l, &err), CS_EINVAL);
	cs_schedule_free(s);
}
END_TEST

int main(int argc, char **argv)
{
	Suite *s = suite_create("simulate");
	TCase *tc = tcase_create("simulate");
	tcase_set_timeout(tc, 1200);
	if (argc == 3) {
		arg_alg = argv[1];
		arg_size = argv[2];
		if (strcmp(arg_size, "edges") == 0)
			tcase_add_test(tc, matches_reference_at_powers_and_edges);
		else
			tcase_add_test(tc, matches_reference_every_n);
	} else {
		tcase_add_test(tc, runs_are_bit_identical);
		tcase_add_test(tc, shared_association_order_gives_shared_bits);
		tcase_add_test(tc, direct_send_is_the_pairwise_tree);
	tcase_add_test(tc, direct_send_is_binary_swap_at_powers_of_two);
		tcase_add_test(tc, sparse_equals_dense);
		tcase_add_test(tc, bricks_composite_to_the_whole_volume);
		tcase_add_test(tc, formats_stay_within_their_bound);
		tcase_add_test(tc, stress_scenes_at_1024);
		tcase_add_test(tc, thresholds_trade_bounded_error_for_traffic);
		tcase_add_test(tc, windows_respect_the_memory_budget);
		tcase_add_test(tc, mismatched_layers_are_refused);
	}
	suite_add_tcase(s, tc);
	return run_suite(s);
}
