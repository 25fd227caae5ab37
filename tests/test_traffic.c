/* A schedule's traffic for a scene (compsched/traffic.h): the dense
 * traffic is the schedule's bytes plus the stated headers, windows do not
 * change it, blank images send headers only and blend nothing, the file
 * reads back to the same timing to the bit, and a file for another
 * schedule is refused with its line; messages under unshared_bytes go
 * unshared.  (Against compsched-mpi's own byte
 * counters: tests/test_mpi.c, traffic_is_what_mpi_sends.) */
#include <math.h>
#include <unistd.h>

#include "common.h"

static cs_layers *scene(const cs_schedule *s, const char *name, double coverage)
{
	struct cs_err err;
	cs_layers *l = NULL;
	struct cs_scene_params p = {name, cs_schedule_ranks(s), cs_schedule_width(s),
	                            cs_schedule_height(s), 3, coverage, cs_schedule_order(s)};
	REQUIRE(cs_layers_scene(&p, &l, &err) == CS_OK, "%s: %s", name, err.msg);
	return l;
}

static cs_traffic *traffic(const cs_schedule *s, cs_layers *l, const struct cs_sim_options *o)
{
	struct cs_err err;
	cs_traffic *t = NULL;
	REQUIRE(cs_traffic_compute(s, l, o, &t, &err) == CS_OK, "%s N=%d: %s",
	        cs_schedule_algorithm(s), (int)cs_schedule_ranks(s), err.msg);
	return t;
}

/* Every pixel active: each link is its messages' pixels, one run a message
 * (a range clips the sender's one run), 8 bytes of count; each record
 * blends its length times its sources, in a run from its own held range
 * and one from each message of another source that meets it. */
static void check_dense(const cs_schedule *s, const cs_traffic *t, size_t bpp)
{
	const char *alg = cs_schedule_algorithm(s);
	const int32_t n = cs_schedule_ranks(s);
	size_t nl, nb, k = 0;
	const struct cs_link_traffic *L = cs_traffic_links(t, &nl);
	const struct cs_blend_traffic *B = cs_traffic_blends(t, &nb);
	const int64_t *R = cs_traffic_blend_runs(t, &nb);
	int64_t links = 0, recs = 0, dense = 0, headers = 0;
	bool *seen = malloc((size_t)n * (size_t)n * sizeof *seen);
	ck_assert_ptr_nonnull(seen);
	for (int32_t st = 1; st <= cs_schedule_stages(s); st++) {
		size_t nm, nr;
		const struct cs_message *m = cs_schedule_messages(s, st, &nm);
		const struct cs_blend *b = cs_schedule_blends(s, st, &nr);
		links += schedule_links(s, st, seen);
		for (size_t i = 0; i < nm; i++)
			dense += (m[i].end - m[i].begin) * (int64_t)bpp;
		for (size_t i = 0; i < nr; i++, k++) {
			REQUIRE(B[k].stage == st && B[k].rank == b[i].rank && B[k].begin == b[i].begin &&
			            B[k].end == b[i].end,
			        "%s N=%d: record %zu out of place", alg, (int)n, k);
			REQUIRE(B[k].pixels == (b[i].end - b[i].begin) * (int64_t)b[i].nsources,
			        "%s N=%d stage %d: record of rank %d blends %lld pixels, dense %lld", alg,
			        (int)n, (int)st, (int)b[i].rank, (long long)B[k].pixels,
			        (long long)((b[i].end - b[i].begin) * (int64_t)b[i].nsources));
			int64_t runs = 0;
			for (uint32_t j = 0; j < b[i].nsources; j++) {
				const int32_t q = b[i].sources[j];
				if (q == b[i].rank) {
					runs++;
					continue;
				}
				for (size_t x = 0; x < nm; x++)
					runs += m[x].src == q && m[x].dst == b[i].rank && m[x].begin < b[i].end &&
					        m[x].end > b[i].begin;
			}
			REQUIRE(R[k] == runs, "%s N=%d stage %d: record of rank %d at [%lld, %lld): %lld runs, "
			        "dense %lld", alg, (int)n, (int)st, (int)b[i].rank, (long long)b[i].begin,
			        (long long)b[i].end, (long long)R[k], (long long)runs);
		}
		recs += (int64_t)nr;
	}
	free(seen);
	REQUIRE_I((int64_t)nl, ==, links);
	REQUIRE_I((int64_t)nb, ==, recs);
	for (size_t i = 0; i < nl; i++) {
		/* the link's messages: those of its stage from src to dst */
		size_t nm, msgs = 0;
		int64_t px = 0;
		const struct cs_message *m = cs_schedule_messages(s, L[i].stage, &nm);
		for (size_t j = 0; j < nm; j++)
			if (m[j].src == L[i].src && m[j].dst == L[i].dst) {
				msgs++;
				px += m[j].end - m[j].begin;
			}
		REQUIRE(L[i].pixels == px && L[i].runs == (int64_t)msgs &&
		            L[i].bytes == 8 + 8 * (int64_t)msgs + px * (int64_t)bpp,
		        "%s N=%d link %zu (stage %d, %d to %d): %lld runs, %lld pixels, %lld bytes; "
		        "dense %zu, %lld, %lld",
		        alg, (int)n, i, (int)L[i].stage, (int)L[i].src, (int)L[i].dst,
		        (long long)L[i].runs, (long long)L[i].pixels, (long long)L[i].bytes, msgs,
		        (long long)px, (long long)(8 + 8 * (int64_t)msgs + px * (int64_t)bpp));
		headers += 8 + 8 * (int64_t)msgs;
	}
	REQUIRE_I(cs_traffic_dense_bytes(t), ==, dense);
	REQUIRE_I(cs_traffic_total_bytes(t), ==, dense + headers);
}

START_TEST(dense_is_the_schedules_bytes_plus_headers)
{
	/* an odd image, and windows of 97 pixels: runs cut at every window's
	 * boundary must join again */
	const int64_t w = 37, h = 23;
	for (size_t a = 0; a < cs_algorithm_count(); a++) {
		const char *alg = cs_algorithm_name(a);
		for (int32_t n = 1; n <= 64; n = sweep_next(n, 64)) {
			if (cs_algorithm_supports(alg, n, NULL) != CS_OK)
				continue;
			cs_schedule *s = plan_ok(alg, n, w, h);
			cs_layers *l = scene(s, "full", 1.0);
			struct cs_sim_options o = cs_sim_options_default();
			for (int pass = 0; pass < 3; pass++) {
				o.window = pass == 1 ? 97 : 0;
				o.dense = pass == 2;
				o.format = pass == 2 ? CS_RGBA8 : CS_RGBA32F;
				cs_traffic *t = traffic(s, l, &o);
				REQUIRE_I((int64_t)cs_traffic_bytes_per_pixel(t), ==, pass == 2 ? 4 : 16);
				check_dense(s, t, pass == 2 ? 4 : 16);
				cs_traffic_free(t);
			}
			cs_layers_free(l);
			cs_schedule_free(s);
		}
	}
}
END_TEST

static void same_traffic(const cs_traffic *a, const cs_traffic *b, const char *what)
{
	size_t na, nb, ma, mb;
	const struct cs_link_traffic *la = cs_traffic_links(a, &na), *lb = cs_traffic_links(b, &nb);
	const struct cs_blend_traffic *ba = cs_traffic_blends(a, &ma), *bb = cs_traffic_blends(b, &mb);
	const int64_t *ra = cs_traffic_blend_runs(a, &ma), *rb = cs_traffic_blend_runs(b, &mb);
	REQUIRE(na == nb && ma == mb, "%s: counts differ", what);
	for (size_t i = 0; i < na; i++)
		REQUIRE(la[i].stage == lb[i].stage && la[i].src == lb[i].src && la[i].dst == lb[i].dst &&
		            la[i].begin == lb[i].begin && la[i].end == lb[i].end &&
		            la[i].runs == lb[i].runs && la[i].pixels == lb[i].pixels &&
		            la[i].bytes == lb[i].bytes,
		        "%s: link %zu: %lld runs %lld pixels against %lld, %lld", what, i,
		        (long long)la[i].runs, (long long)la[i].pixels, (long long)lb[i].runs,
		        (long long)lb[i].pixels);
	for (size_t i = 0; i < ma; i++)
		REQUIRE(ba[i].stage == bb[i].stage && ba[i].rank == bb[i].rank &&
		            ba[i].begin == bb[i].begin && ba[i].end == bb[i].end &&
		            ba[i].pixels == bb[i].pixels && ra[i] == rb[i],
		        "%s: record %zu differs (%lld pixels in %lld runs against %lld in %lld)", what, i,
		        (long long)ba[i].pixels, (long long)ra[i], (long long)bb[i].pixels,
		        (long long)rb[i]);
}

/* The windows are the simulator's business: any size gives the traffic of
 * whole images (a run cut by a window's edge is one run on the wire). */
START_TEST(windows_do_not_change_it)
{
	static const char *algs[] = {"2-3-swap", "radix-k", "direct-send", "binary-swap", "tree"};
	static const char *scenes[] = {"bricks", "thin", "mixed"};
	/* sampled runs (valgrind, the sanitizers): N = 8 alone */
	const int32_t n0 = sweep_stride() > 1 ? 8 : 4, n1 = sweep_stride() > 1 ? 8 : 16;
	for (size_t a = 0; a < sizeof algs / sizeof *algs; a++)
		for (int32_t n = n0; n <= n1; n *= 2) {
			cs_schedule *s = plan_ok(algs[a], n, 96, 80);
			for (size_t c = 0; c < 3; c++) {
				cs_layers *l = scene(s, scenes[c], 0.4);
				struct cs_sim_options o = cs_sim_options_default();
				cs_traffic *whole = traffic(s, l, &o);
				const int64_t windows[] = {1, 61, 500, 4096};
				for (size_t k = 0; k < 4; k++) {
					o.window = windows[k];
					cs_traffic *t = traffic(s, l, &o);
					char what[128];
					snprintf(what, sizeof what, "%s N=%d %s window %lld", algs[a], (int)n,
					         scenes[c], (long long)windows[k]);
					same_traffic(whole, t, what);
					cs_traffic_free(t);
				}
				/* the sparse scene sends less than dense, headers and all */
				REQUIRE(cs_traffic_total_bytes(whole) < cs_traffic_dense_bytes(whole),
				        "%s N=%d %s: %lld bytes, dense %lld", algs[a], (int)n, scenes[c],
				        (long long)cs_traffic_total_bytes(whole),
				        (long long)cs_traffic_dense_bytes(whole));
				cs_traffic_free(whole);
				cs_layers_free(l);
			}
			cs_schedule_free(s);
		}
}
END_TEST

/* A record's runs on a sparse scene, counted from the images themselves:
 * direct send's one stage blends every rank's own image with the others'
 * messages of its range, so a record's runs are each layer's runs of
 * active pixels in the range, whatever the window. */
START_TEST(record_runs_are_the_images_runs)
{
	static const char *scenes[] = {"bricks", "thin", "mixed"};
	struct cs_err err;
	for (size_t c = 0; c < 3; c++)
		for (int32_t n = 3; n <= 9; n += 3) {
			cs_schedule *s = plan_ok("direct-send", n, 96, 80);
			cs_layers *l = scene(s, scenes[c], 0.4);
			float *px = malloc(96 * 80 * 4 * sizeof *px);
			ck_assert_ptr_nonnull(px);
			size_t nb;
			const struct cs_blend *b = cs_schedule_blends(s, 1, &nb);
			int64_t want[16] = {0}, total = 0;
			for (size_t i = 0; i < nb; i++) {
				for (uint32_t j = 0; j < b[i].nsources; j++) {
					ck_assert_int_eq(cs_layers_read(l, b[i].sources[j], b[i].begin, b[i].end, px,
					                                &err), CS_OK);
					for (int64_t x = 0; x < b[i].end - b[i].begin; x++)
						want[i] += px[4 * x + 3] > 0 && (x == 0 || !(px[4 * x - 1] > 0));
				}
				total += want[i];
			}
			REQUIRE(total > 0, "%s N=%d: no run to count", scenes[c], (int)n);
			const int64_t windows[] = {0, 1, 61, 500};
			for (size_t k = 0; k < 4; k++) {
				struct cs_sim_options o = cs_sim_options_default();
				o.window = windows[k];
				cs_traffic *t = traffic(s, l, &o);
				size_t nr;
				const int64_t *R = cs_traffic_blend_runs(t, &nr);
				const struct cs_blend_traffic *B = cs_traffic_blends(t, &nr);
				ck_assert_uint_eq(nr, nb);
				for (size_t i = 0; i < nb; i++)
					REQUIRE(B[i].rank == b[i].rank && R[i] == want[i],
					        "%s N=%d window %lld: rank %d's record, %lld runs; the images have %lld",
					        scenes[c], (int)n, (long long)windows[k], (int)b[i].rank,
					        (long long)R[i], (long long)want[i]);
				cs_traffic_free(t);
			}
			free(px);
			cs_layers_free(l);
			cs_schedule_free(s);
		}
}
END_TEST

/* Bricks kept once rendered (cs_layers_keep, as compare and auto read
 * them) send what rendered bricks send, read from what is kept. */
START_TEST(kept_bricks_send_the_same)
{
	struct cs_err err;
	cs_schedule *s = plan_ok("radix-k", 12, 96, 80);
	cs_layers *plain = scene(s, "bricks", 1.0), *kept = scene(s, "bricks", 1.0);
	ck_assert_int_eq(cs_layers_keep(kept, (int64_t)1 << 30, &err), CS_OK);
	struct cs_sim_options o = cs_sim_options_default();
	o.window = 61;
	cs_traffic *want = traffic(s, plain, &o), *first = traffic(s, kept, &o);
	const int64_t held = cs_layers_kept(kept);
	ck_assert_int_gt(held, 0);
	cs_traffic *again = traffic(s, kept, &o);
	ck_assert_int_eq(cs_layers_kept(kept), held);
	same_traffic(want, first, "kept, first pass");
	same_traffic(want, again, "kept, second pass");
	cs_traffic_free(want);
	cs_traffic_free(first);
	cs_traffic_free(again);
	cs_layers_free(plain);
	cs_layers_free(kept);
	cs_schedule_free(s);
}
END_TEST

/* The pass counts runs alone (cs__blend_runs: no pixels pooled, packed or
 * blended) unless --opaque-alpha makes the counts depend on alpha: either
 * way its pixels per stage, per sender and per blending rank are the ones
 * cs_simulate moves and blends with every pixel's value. */
START_TEST(pixels_are_what_simulate_moves)
{
	static const char *algs[] = {"2-3-swap", "radix-k", "direct-send", "telescoping-binary-swap",
	                             "234-swap", "tree", "reduced-binary-swap"};
	static const char *scenes[] = {"bricks", "thin", "mixed"};
	static const int32_t ns[] = {7, 16, 33};
	/* sampled runs (valgrind, the sanitizers): N = 7, without the windowed
	 * half-float pass */
	const bool sampled = sweep_stride() > 1;
	const size_t nn = sampled ? 1 : 3;
	struct cs_err err;
	for (size_t a = 0; a < sizeof algs / sizeof *algs; a++)
		for (size_t ni = 0; ni < nn; ni++) {
			cs_schedule *s = plan_ok(algs[a], ns[ni], 96, 80);
			const int32_t n = cs_schedule_ranks(s);
			for (size_t c = 0; c < 3; c++) {
				cs_layers *l = scene(s, scenes[c], 0.4);
				for (int pass = 0; pass < 3; pass += sampled ? 2 : 1) {
					struct cs_sim_options o = cs_sim_options_default();
					o.window = pass == 1 ? 61 : 0;
					o.format = pass == 1 ? CS_RGBA16F : CS_RGBA32F;
					o.opaque_alpha = pass == 2 ? 0.2 : 0;
					cs_traffic *t = traffic(s, l, &o);
					cs_sim_result *r = NULL;
					REQUIRE(cs_simulate(s, l, &o, &r, &err) == CS_OK, "%s", err.msg);
					size_t nl, nb;
					const struct cs_link_traffic *L = cs_traffic_links(t, &nl);
					const struct cs_blend_traffic *B = cs_traffic_blends(t, &nb);
					int64_t *sent = calloc((size_t)n, sizeof *sent);
					int64_t *blent = calloc((size_t)n, sizeof *blent);
					size_t li = 0, bi = 0;
					for (int32_t st = 1; st <= cs_schedule_stages(s); st++) {
						memset(sent, 0, (size_t)n * sizeof *sent);
						memset(blent, 0, (size_t)n * sizeof *blent);
						int64_t px = 0, bp = 0;
						for (; li < nl && L[li].stage == st; li++) {
							px += L[li].pixels;
							sent[L[li].src] += L[li].pixels;
						}
						for (; bi < nb && B[bi].stage == st; bi++) {
							bp += B[bi].pixels;
							blent[B[bi].rank] += B[bi].pixels;
						}
						const struct cs_sim_stage *ss = cs_sim_stage_stats(r, st);
						REQUIRE(px == ss->sent_pixels && bp == ss->blend_pixels,
						        "%s N=%d %s pass %d stage %d: traffic %lld sent, %lld blended; "
						        "simulate %lld, %lld",
						        algs[a], (int)n, scenes[c], pass, (int)st, (long long)px,
						        (long long)bp, (long long)ss->sent_pixels,
						        (long long)ss->blend_pixels);
						const struct cs_sim_rank *rk = cs_sim_rank_stats(r, st);
						for (int32_t q = 0; q < n; q++)
							REQUIRE(sent[q] == rk[q].sent_pixels && blent[q] == rk[q].blend_pixels,
							        "%s N=%d %s pass %d stage %d rank %d: %lld sent, %lld "
							        "blended; simulate %lld, %lld",
							        algs[a], (int)n, scenes[c], pass, (int)st, (int)q,
							        (long long)sent[q], (long long)blent[q],
							        (long long)rk[q].sent_pixels, (long long)rk[q].blend_pixels);
					}
					REQUIRE_I((int64_t)li, ==, (int64_t)nl);
					REQUIRE_I((int64_t)bi, ==, (int64_t)nb);
					free(sent);
					free(blent);
					cs_sim_result_free(r);
					cs_traffic_free(t);
				}
				cs_layers_free(l);
			}
			cs_schedule_free(s);
		}
}
END_TEST

/* One blank w x h image that all n of img[] point at (the caller frees it). */
static float *blank(int64_t w, int64_t h, const float **img, int n)
{
	float *zero = calloc((size_t)(w * h * 4), sizeof *zero);
	ck_assert_ptr_nonnull(zero);
	for (int i = 0; i < n; i++)
		img[i] = zero;
	return zero;
}

/* Blank images: every link its 8-byte count, every record free; timed,
 * each message is its header and latency, no rank blends. */
START_TEST(blank_images_send_headers_and_blend_nothing)
{
	const int64_t w = 64, h = 48;
	const float *img[16];
	float *zero = blank(w, h, img, 16);
	cs_platform *p = preset_ok("xt4");
	static const char *algs[] = {"2-3-swap", "binary-swap", "radix-k", "direct-send"};
	for (size_t a = 0; a < 4; a++) {
		cs_schedule *s = plan_ok(algs[a], 16, w, h);
		struct cs_err err;
		cs_layers *l = NULL;
		ck_assert_int_eq(cs_layers_memory(16, w, h, img, false, &l, &err), CS_OK);
		cs_traffic *t = traffic(s, l, NULL);
		size_t nl, nb;
		const struct cs_link_traffic *L = cs_traffic_links(t, &nl);
		const struct cs_blend_traffic *B = cs_traffic_blends(t, &nb);
		for (size_t i = 0; i < nl; i++)
			REQUIRE(L[i].runs == 0 && L[i].pixels == 0 && L[i].bytes == 8, "%s link %zu", algs[a], i);
		const int64_t *R = cs_traffic_blend_runs(t, &nb);
		for (size_t i = 0; i < nb; i++) {
			REQUIRE_I(B[i].pixels, ==, 0);
			REQUIRE_I(R[i], ==, 0);
		}
		struct cs_time_options o = {.traffic = t, .messages = true};
		cs_timing *tm = NULL;
		set_ok(p, "blend_run_cost", "1e-6"); /* no run: still free */
		ck_assert_msg(cs_time_schedule(s, p, &o, &tm, &err) == CS_OK, "%s", err.msg);
		int64_t nm;
		const struct cs_message_time *mt = cs_timing_messages(tm, &nm);
		REQUIRE_I(nm, ==, (int64_t)nl);
		for (int64_t i = 0; i < nm; i++)
			REQUIRE(mt[i].bytes == 8, "%s message %lld: %g bytes", algs[a], (long long)i, mt[i].bytes);
		for (int32_t st = 1; st <= cs_timing_stages(tm); st++) {
			const struct cs_rank_time *r = cs_timing_ranks(tm, st);
			for (int32_t q = 0; q < 16; q++)
				REQUIRE(r[q].blend_busy == 0, "%s stage %d rank %d blends %g s", algs[a],
				        (int)st, (int)q, r[q].blend_busy);
		}
		/* and the dense timing of the same schedule is longer */
		cs_timing *dense = NULL;
		ck_assert_int_eq(cs_time_schedule(s, p, NULL, &dense, &err), CS_OK);
		REQUIRE(cs_timing_makespan(tm) < cs_timing_makespan(dense), "%s: %g against dense %g",
		        algs[a], cs_timing_makespan(tm), cs_timing_makespan(dense));
		cs_timing_free(dense);
		cs_timing_free(tm);
		cs_traffic_free(t);
		cs_layers_free(l);
		cs_schedule_free(s);
	}
	cs_platform_free(p);
	free(zero);
}
END_TEST

/* copy_rate: a message of more than 16 runs (kernel.h) is packed on
 * its sender's core before it is posted, its bytes / copy_rate; one of a
 * few runs goes in place and is posted at once.  Binary swap of two ranks
 * on here (a core each, so the copy is not shared): rank 0's image has
 * every other pixel active (its sent half 256 runs), rank 1's every pixel
 * (one run); then a message in place behind a packed one waits for it. */
START_TEST(packed_messages_cost_their_copy)
{
	const int64_t w = 64, h = 16, np = w * h;
	float *a = calloc((size_t)np * 4, sizeof *a), *b = malloc((size_t)np * 4 * sizeof *b);
	ck_assert(a && b);
	for (int64_t i = 0; i < np; i++)
		for (int c = 0; c < 4; c++) {
			a[4 * i + c] = i % 2 == 0 ? 0.25f : 0.0f;
			b[4 * i + c] = 0.5f;
		}
	const float *img[2] = {a, b};
	cs_schedule *s = plan_ok("binary-swap", 2, w, h);
	struct cs_err err;
	cs_layers *l = NULL;
	ck_assert_int_eq(cs_layers_memory(2, w, h, img, false, &l, &err), CS_OK);
	cs_traffic *t = traffic(s, l, NULL);
	size_t nl;
	const struct cs_link_traffic *L = cs_traffic_links(t, &nl);
	REQUIRE_I((int64_t)nl, ==, 2);
	for (size_t i = 0; i < nl; i++)
		REQUIRE_I(L[i].runs, ==, L[i].src == 0 ? 256 : 1);
	cs_platform *p = preset_ok("here");
	set_ok(p, "copy_rate", "0");
	struct cs_time_options o = {.traffic = t, .messages = true};
	cs_timing *free_copy = NULL, *tm = NULL;
	ck_assert_int_eq(cs_time_schedule(s, p, &o, &free_copy, &err), CS_OK);
	const double rate = 1e9;
	set_ok(p, "copy_rate", "1e9");
	ck_assert_int_eq(cs_time_schedule(s, p, &o, &tm, &err), CS_OK);
	int64_t nm, nm0;
	const struct cs_message_time *m = cs_timing_messages(tm, &nm);
	const struct cs_message_time *m0 = cs_timing_messages(free_copy, &nm0);
	REQUIRE_I(nm, ==, nm0);
	for (int64_t i = 0; i < nm; i++) {
		REQUIRE(m0[i].posted == 0, "message %lld posted at %g without the copy", (long long)i,
		        m0[i].posted);
		if (m[i].stage > 1)
			continue; /* the gather sends its pieces where they lie */
		const struct cs_link_traffic *x = L[0].src == m[i].src ? &L[0] : &L[1];
		const double want = x->runs > 16 ? (double)x->bytes / rate : 0; /* kernel.h: CS_IN_PLACE_RUNS */
		REQUIRE(m[i].posted == want, "message %d -> %d posted at %.17g, want %.17g",
		        (int)m[i].src, (int)m[i].dst, m[i].posted, want);
	}
	REQUIRE(cs_timing_makespan(tm) > cs_timing_makespan(free_copy), "%g against %g",
	        cs_timing_makespan(tm), cs_timing_makespan(free_copy));
	cs_timing_free(tm);
	cs_timing_free(free_copy);
	cs_traffic_free(t);
	cs_layers_free(l);
	cs_schedule_free(s);
	/* A rank posts its sends one after another: direct send of three
	 * ranks, rank 0's first message (to rank 1) packed, its second (to
	 * rank 2) in place, posted once the first is, at the end of its copy
	 * (four cores: the copy has one to itself) */
	const int64_t third = np / 3;
	for (int64_t i = 0; i < np; i++)
		for (int c = 0; c < 4; c++)
			a[4 * i + c] = i < third || i >= 2 * third || i % 2 == 0 ? 0.25f : 0.0f;
	const float *img3[3] = {a, b, b};
	s = plan_ok("direct-send", 3, w, h);
	ck_assert_int_eq(cs_layers_memory(3, w, h, img3, false, &l, &err), CS_OK);
	t = traffic(s, l, NULL);
	L = cs_traffic_links(t, &nl);
	REQUIRE(L[0].src == 0 && L[0].dst == 1 && L[0].runs > 16 && L[1].src == 0 && L[1].dst == 2 &&
	            L[1].runs == 1,
	        "links 0 and 1: %d -> %d, %lld runs; %d -> %d, %lld runs", (int)L[0].src, (int)L[0].dst,
	        (long long)L[0].runs, (int)L[1].src, (int)L[1].dst, (long long)L[1].runs);
	set_ok(p, "cores_per_node", "4");
	o.traffic = t;
	ck_assert_int_eq(cs_time_schedule(s, p, &o, &tm, &err), CS_OK);
	m = cs_timing_messages(tm, &nm);
	for (int64_t i = 0; i < nm; i++)
		if (m[i].stage == 1 && m[i].src == 0)
			REQUIRE(m[i].posted == (double)L[0].bytes / rate,
			        "message 0 -> %d posted at %.17g, the copy ends at %.17g", (int)m[i].dst,
			        m[i].posted, (double)L[0].bytes / rate);
	cs_timing_free(tm);
	cs_platform_free(p);
	cs_traffic_free(t);
	cs_layers_free(l);
	cs_schedule_free(s);
	free(a);
	free(b);
}
END_TEST

/* unshared_bytes: a message of at most that many bytes is no flow.  On
 * blank images every message is its 8-byte header: each lands its bytes at
 * its route's capacity after its latency (no flow anywhere: the whole
 * capacity is its equal share) and starts no flow.  On the bricks the flows
 * fall by exactly the messages at or under the limit, and the makespan
 * stays within 1e-3 of the exact engine's for the log-depth schedules
 * (BENCHMARKS.md measures it to N = 16384; what the approximation leaves
 * out is those bytes' share of the links and how their own share changes
 * while they move), and at or above the lower bound, free running and in
 * lockstep, on frontier and bgp.  Direct send, whose receivers take N - 1
 * messages at once, differs by 4.9% on bgp at this size, and xt4, whose
 * one-slot NIC queues make the order of ends decide what follows, by up
 * to 6% (radix-k at N = 256, 1024^2): their error is measured
 * (BENCHMARKS.md, "Messages too small to share"), not bounded here. */
START_TEST(small_messages_go_unshared)
{
	struct cs_err err;
	/* blank images on an xt4 whose NICs (1e9 B/s) are its narrowest
	 * resource and whose loopback is 4e9 */
	{
		const int64_t w = 64, h = 48;
		const float *img[16];
		float *zero = blank(w, h, img, 16);
		cs_platform *p = preset_ok("xt4");
		set_ok(p, "injection_bandwidth", "1e9");
		set_ok(p, "ejection_bandwidth", "1e9");
		set_ok(p, "loopback_bandwidth", "4e9");
		set_ok(p, "unshared_bytes", "8");
		cs_schedule *s = plan_ok("radix-k", 16, w, h);
		cs_layers *l = NULL;
		ck_assert_int_eq(cs_layers_memory(16, w, h, img, false, &l, &err), CS_OK);
		cs_traffic *t = traffic(s, l, NULL);
		struct cs_time_options o = {.traffic = t, .messages = true};
		cs_timing *tm = NULL;
		ck_assert_msg(cs_time_schedule(s, p, &o, &tm, &err) == CS_OK, "%s", err.msg);
		int64_t nm;
		const struct cs_message_time *mt = cs_timing_messages(tm, &nm);
		ck_assert_int_gt(nm, 0);
		REQUIRE_I(cs_timing_unshared(tm), ==, nm);
		REQUIRE_I(cs_timing_flows(tm), ==, 0);
		for (int64_t i = 0; i < nm; i++) {
			const double rate = mt[i].src / 2 == mt[i].dst / 2 ? 4e9 : 1e9;
			const double want = 8 / rate, got = mt[i].end - mt[i].start;
			REQUIRE(fabs(got - want) <= 1e-12 * mt[i].end, "message %lld (%d to %d): %.17g s, not %.17g",
			        (long long)i, (int)mt[i].src, (int)mt[i].dst, got, want);
		}
		cs_timing_free(tm);
		cs_traffic_free(t);
		cs_layers_free(l);
		cs_schedule_free(s);
		cs_platform_free(p);
		free(zero);
	}
	static const char *algs[] = {"2-3-swap", "radix-k", "binary-swap", "234-swap"};
	static const char *plats[] = {"frontier", "bgp"};
	const size_t nalg = sweep_stride() > 1 ? 2 : 4;
	for (size_t a = 0; a < nalg; a++)
		for (size_t q = 0; q < 2; q++) {
			const int32_t n = 128;
			cs_schedule *s = plan_ok(algs[a], n, 256, 256);
			cs_layers *l = scene(s, "bricks", 1);
			cs_traffic *t = traffic(s, l, NULL);
			size_t nl;
			const struct cs_link_traffic *L = cs_traffic_links(t, &nl);
			int64_t small = 0;
			for (size_t i = 0; i < nl; i++)
				small += L[i].bytes <= 64;
			ck_assert_int_gt(small, 0);
			cs_platform *exact = preset_ok(plats[q]), *approx = preset_ok(plats[q]);
			set_ok(approx, "unshared_bytes", "64");
			for (int lock = 0; lock < 2; lock++) {
				struct cs_time_options o = {.traffic = t, .lockstep = lock};
				cs_timing *x = NULL, *y = NULL;
				ck_assert_int_eq(cs_time_schedule(s, exact, &o, &x, &err), CS_OK);
				ck_assert_int_eq(cs_time_schedule(s, approx, &o, &y, &err), CS_OK);
				REQUIRE_I(cs_timing_unshared(x), ==, 0);
				REQUIRE_I(cs_timing_unshared(y), ==, small);
				REQUIRE_I(cs_timing_flows(x) - cs_timing_flows(y), ==, small);
				const double ex = cs_timing_makespan(x), ap = cs_timing_makespan(y);
				REQUIRE(fabs(ap - ex) <= 1e-3 * ex, "%s on %s%s: %.9g s unshared, %.9g s exact",
				        algs[a], plats[q], lock ? " (lockstep)" : "", ap, ex);
				struct cs_time_bound b;
				ck_assert_int_eq(cs_time_bound(s, approx, &o, &b, &err), CS_OK);
				REQUIRE(b.makespan <= ap * (1 + 1e-9), "%s on %s: bound %.9g s above %.9g s",
				        algs[a], plats[q], b.makespan, ap);
				cs_timing_free(x);
				cs_timing_free(y);
			}
			cs_platform_free(exact);
			cs_platform_free(approx);
			cs_traffic_free(t);
			cs_layers_free(l);
			cs_schedule_free(s);
		}
}
END_TEST

static char *write_tmp(const cs_traffic *t, const char *source)
{
	char *path = strdup("/tmp/cs-traffic-XXXXXX");
	int fd = mkstemp(path);
	ck_assert_int_ge(fd, 0);
	FILE *f = fdopen(fd, "w");
	ck_assert_ptr_nonnull(f);
	ck_assert(cs_traffic_write(t, source, f));
	ck_assert_int_eq(fclose(f), 0);
	return path;
}

static bool same_timing(const cs_timing *a, const cs_timing *b, int32_t n)
{
	if (cs_timing_makespan(a) != cs_timing_makespan(b) || cs_timing_stages(a) != cs_timing_stages(b))
		return false;
	for (int32_t st = 1; st <= cs_timing_stages(a); st++)
		if (memcmp(cs_timing_ranks(a, st), cs_timing_ranks(b, st),
		           (size_t)n * sizeof(struct cs_rank_time)) != 0)
			return false;
	return true;
}

/* Written and read back, a traffic times as the scene it came from, to the
 * bit, free running and in lockstep, on two machines. */
START_TEST(file_times_as_the_scene)
{
	static const char *algs[] = {"2-3-swap", "radix-k", "binary-swap", "234-swap"};
	static const char *plats[] = {"xt4", "frontier"};
	/* sampled runs (valgrind, the sanitizers): two algorithms */
	const size_t nalg = sweep_stride() > 1 ? 2 : 4;
	for (size_t a = 0; a < nalg; a++)
		for (int32_t n = 6; n <= 32; n += 13) {
			if (cs_algorithm_supports(algs[a], n, NULL) != CS_OK)
				continue;
			int32_t order[32];
			struct cs_scene_params sp = {"bricks", n, 128, 96, 5, 1.0, NULL};
			struct cs_err err;
			ck_assert_int_eq(cs_scene_order(&sp, order, &err), CS_OK);
			cs_schedule *s = plan_order(algs[a], n, 128, 96, order);
			cs_layers *l = scene(s, "bricks", 1.0);
			cs_traffic *t = traffic(s, l, NULL);
			char *path = write_tmp(t, "bricks, seed 3");
			cs_traffic *back = NULL;
			ck_assert_msg(cs_traffic_read(s, path, &back, &err) == CS_OK, "%s", err.msg);
			same_traffic(t, back, "read back");
			for (size_t q = 0; q < 2; q++) {
				cs_platform *p = preset_ok(plats[q]);
				for (int lock = 0; lock < 2; lock++) {
					struct cs_time_options o1 = {.traffic = t, .lockstep = lock};
					struct cs_time_options o2 = {.traffic = back, .lockstep = lock};
					cs_timing *x = NULL, *y = NULL;
					ck_assert_int_eq(cs_time_schedule(s, p, &o1, &x, &err), CS_OK);
					ck_assert_int_eq(cs_time_schedule(s, p, &o2, &y, &err), CS_OK);
					REQUIRE(same_timing(x, y, n), "%s N=%d %s", algs[a], (int)n, plats[q]);
					/* and the bound stays below the timing */
					struct cs_time_bound bd;
					ck_assert_int_eq(cs_time_bound(s, p, &o1, &bd, &err), CS_OK);
					REQUIRE(bd.makespan <= cs_timing_makespan(x) * (1 + 1e-12),
					        "%s N=%d %s: bound %g above %g", algs[a], (int)n, plats[q],
					        bd.makespan, cs_timing_makespan(x));
					cs_timing_free(x);
					cs_timing_free(y);
				}
				cs_platform_free(p);
			}
			unlink(path);
			free(path);
			cs_traffic_free(back);
			cs_traffic_free(t);
			cs_layers_free(l);
			cs_schedule_free(s);
		}
}
END_TEST

/* A file with one line changed: refused, naming the file and the line
 * (the changed one when line is 0). */
static void refused(const cs_schedule *s, const char *text, const char *from, const char *to,
                    int line, const char *needle)
{
	char *changed = NULL;
	const char *at = strstr(text, from);
	ck_assert_msg(at != NULL, "'%s' is not in the file", from);
	size_t len = strlen(text) - strlen(from) + strlen(to) + 1;
	changed = malloc(len);
	snprintf(changed, len, "%.*s%s%s", (int)(at - text), text, to, at + strlen(from));
	if (line == 0) {
		line = 1;
		for (const char *c = text; c < at; c++)
			line += *c == '\n';
	}
	char path[] = "/tmp/cs-traffic-bad-XXXXXX";
	int fd = mkstemp(path);
	ck_assert(write(fd, changed, strlen(changed)) == (ssize_t)strlen(changed));
	close(fd);
	struct cs_err err;
	cs_traffic *t = (cs_traffic *)&err; /* must come back NULL */
	ck_assert_int_eq(cs_traffic_read(s, path, &t, &err), CS_EINVAL);
	ck_assert_ptr_null(t);
	char want[128];
	snprintf(want, sizeof want, "%s:%d: ", path, line);
	REQUIRE(strstr(err.msg, want) == err.msg && strstr(err.msg, needle) != NULL,
	        "'%s' lacks '%s' or '%s'", err.msg, want, needle);
	unlink(path);
	free(changed);
}

START_TEST(another_schedules_file_is_refused)
{
	cs_schedule *s = plan_ok("2-3-swap", 7, 64, 64);
	cs_layers *l = scene(s, "bricks", 1.0);
	cs_traffic *t = traffic(s, l, NULL);
	char *path = write_tmp(t, NULL);
	char *text = read_text(path);
	struct cs_err err;
	/* other schedules: another N, other stages, other messages */
	static const char *others[] = {"2-3-swap", "radix-k", "binary-swap"};
	static const int32_t on[] = {6, 7, 8};
	for (int i = 0; i < 3; i++) {
		cs_schedule *o = plan_ok(others[i], on[i], 64, 64);
		cs_traffic *x = NULL;
		ck_assert_int_eq(cs_traffic_read(o, path, &x, &err), CS_EINVAL);
		REQUIRE(strstr(err.msg, path) == err.msg && strstr(err.msg, ":2: ") != NULL,
		        "%s N=%d: '%s'", others[i], (int)on[i], err.msg);
		ck_assert_ptr_null(x);
		cs_schedule_free(o);
	}
	/* a timing refuses a traffic of another schedule too */
	cs_schedule *o = plan_ok("radix-k", 7, 64, 64);
	cs_platform *p = preset_ok("xt4");
	struct cs_time_options to = {.traffic = t};
	cs_timing *tm = NULL;
	ck_assert_int_eq(cs_time_schedule(o, p, &to, &tm, &err), CS_EINVAL);
	ck_assert_msg(strstr(err.msg, "not this schedule's") != NULL, "%s", err.msg);
	to.bytes_per_pixel = 8;
	ck_assert_int_eq(cs_time_schedule(s, p, &to, &tm, &err), CS_EINVAL);
	ck_assert_msg(strstr(err.msg, "bytes a pixel") != NULL, "%s", err.msg);
	cs_platform_free(p);
	cs_schedule_free(o);
	/* malformed lines, at their line numbers */
	size_t nl;
	const struct cs_link_traffic *L = cs_traffic_links(t, &nl);
	char row[160], neg[160], big[160], malformed[160];
	snprintf(row, sizeof row, "link\t1\t%d\t%d\t%lld\t%lld\t%lld\t%lld\t%lld\n", (int)L[0].src,
	         (int)L[0].dst, (long long)L[0].begin, (long long)L[0].end, (long long)L[0].runs,
	         (long long)L[0].pixels, (long long)L[0].bytes);
	snprintf(neg, sizeof neg, "link\t1\t%d\t%d\t%lld\t%lld\t%lld\t%lld\t-5\n", (int)L[0].src,
	         (int)L[0].dst, (long long)L[0].begin, (long long)L[0].end, (long long)L[0].runs,
	         (long long)L[0].pixels);
	snprintf(big, sizeof big, "link\t1\t%d\t%d\t%lld\t%lld\t%lld\t%lld\t%lld\n", (int)L[0].src,
	         (int)L[0].dst, (long long)L[0].begin, (long long)L[0].end, (long long)L[0].runs,
	         (long long)L[0].pixels, (long long)L[0].bytes + 1);
	snprintf(malformed, sizeof malformed, "link\t1\t%d\tx\n", (int)L[0].src);
	refused(s, text, row, neg, 0, "negative");
	refused(s, text, row, big, 0, "on the wire");
	refused(s, text, row, malformed, 0, "field 4 is not an integer");
	/* a record's runs: -1 (a file from before they were counted) reads,
	 * below that or above its pixels does not */
	size_t nb;
	const struct cs_blend_traffic *B = cs_traffic_blends(t, &nb);
	const int64_t *R = cs_traffic_blend_runs(t, &nb);
	size_t bi = 0;
	while (bi < nb && !(R[bi] > 0))
		bi++;
	ck_assert_uint_lt(bi, nb);
	char brow[160], bneg[160], bmany[160], bold[160];
#define BROW(buf, runs)                                                                       \
	snprintf(buf, sizeof buf, "blend\t%d\t%d\t-1\t%lld\t%lld\t%lld\t%lld\t%lld\n", (int)B[bi].stage, \
	         (int)B[bi].rank, (long long)B[bi].begin, (long long)B[bi].end, (long long)(runs),     \
	         (long long)B[bi].pixels, (long long)B[bi].pixels * 16)
	BROW(brow, R[bi]);
	BROW(bneg, -2);
	BROW(bmany, B[bi].pixels + 1);
	BROW(bold, -1);
#undef BROW
	refused(s, text, brow, bneg, 0, "negative runs");
	refused(s, text, brow, bmany, 0, "runs hold more than the record's");
	{
		char *old = malloc(strlen(text) + 1);
		const char *at = strstr(text, brow);
		ck_assert_ptr_nonnull(at);
		snprintf(old, strlen(text) + 1, "%.*s%s%s", (int)(at - text), text, bold, at + strlen(brow));
		char opath[] = "/tmp/cs-traffic-old-XXXXXX";
		const int fd = mkstemp(opath);
		ck_assert(write(fd, old, strlen(old)) == (ssize_t)strlen(old));
		close(fd);
		cs_traffic *o2 = NULL;
		ck_assert_msg(cs_traffic_read(s, opath, &o2, &err) == CS_OK, "%s", err.msg);
		size_t n2;
		ck_assert_int_eq(cs_traffic_blend_runs(o2, &n2)[bi], -1);
		cs_traffic_free(o2);
		unlink(opath);
		free(old);
	}
	refused(s, text, "kind\tstage", "kind\tstep", 0, "the header");
	refused(s, text, "# compsched traffic 1", "# something else", 1, "not a compsched traffic file");
	refused(s, text, "links 28", "links 29", 2, "links");
	/* a file cut short */
	char *cut = strdup(text);
	cut[strlen(cut) - 1] = '\0';
	*(strrchr(cut, '\n') + 1) = '\0';
	int lines = 0;
	for (const char *c = cut; *c; c++)
		lines += *c == '\n';
	refused(s, cut, "# compsched traffic 1", "# compsched traffic 1", lines + 1, "ends after");
	free(cut);
	unlink(path);
	free(path);
	free(text);
	cs_traffic_free(t);
	cs_layers_free(l);
	cs_schedule_free(s);
}
END_TEST

int main(void)
{
	Suite *suite = suite_create("traffic");
	TCase *tc = tcase_create("traffic");
	tcase_set_timeout(tc, 600);
	tcase_add_test(tc, dense_is_the_schedules_bytes_plus_headers);
	tcase_add_test(tc, windows_do_not_change_it);
	tcase_add_test(tc, kept_bricks_send_the_same);
	tcase_add_test(tc, record_runs_are_the_images_runs);
	tcase_add_test(tc, pixels_are_what_simulate_moves);
	tcase_add_test(tc, blank_images_send_headers_and_blend_nothing);
	tcase_add_test(tc, file_times_as_the_scene);
	tcase_add_test(tc, small_messages_go_unshared);
	tcase_add_test(tc, packed_messages_cost_their_copy);
	tcase_add_test(tc, another_schedules_file_is_refused);
	suite_add_tcase(suite, tc);
	return run_suite(suite);
}
