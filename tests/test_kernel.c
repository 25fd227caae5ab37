/* The compositing kernel (kernel/kernel.c): format conversions, the over
 * operator, packing, and blend records against a per-pixel fold. */
#include <math.h>

#include "common.h"
#include "kernel.h"

START_TEST(half_round_trips_every_finite_half)
{
	for (uint32_t h = 0; h < 0x10000u; h++) {
		if ((h & 0x7c00u) == 0x7c00u)
			continue; /* Inf and NaN */
		float f = cs__half_to_float((uint16_t)h);
		REQUIRE(cs__float_to_half(f) == h, "half 0x%04x -> %a -> 0x%04x", h, (double)f,
		        cs__float_to_half(f));
	}
}
END_TEST

START_TEST(half_rounds_to_nearest_even)
{
	/* 1 + 2^-11 lies halfway between 1 and 1 + 2^-10: ties go to even (1) */
	ck_assert_uint_eq(cs__float_to_half(1.0f + 0x1p-11f), 0x3c00u);
	/* 1 + 3 2^-11 is halfway between 1 + 2^-10 and 1 + 2^-9: even is 1 + 2^-9 */
	ck_assert_uint_eq(cs__float_to_half(1.0f + 3 * 0x1p-11f), 0x3c02u);
	ck_assert_uint_eq(cs__float_to_half(1.0f + 0x1p-11f + 0x1p-20f), 0x3c01u);
	/* subnormal halves: 2^-24 is the smallest; half of it ties to 0 */
	ck_assert_uint_eq(cs__float_to_half(0x1p-24f), 0x0001u);
	ck_assert_uint_eq(cs__float_to_half(0x1p-25f), 0x0000u);
	ck_assert_uint_eq(cs__float_to_half(3 * 0x1p-25f), 0x0002u);
	ck_assert_uint_eq(cs__float_to_half(65504.0f), 0x7bffu);
	ck_assert_uint_eq(cs__float_to_half(65520.0f), 0x7c00u);
	ck_assert_uint_eq(cs__float_to_half(-2.0f), 0xc000u);
	/* every float in [0, 1] on a fine grid rounds to a nearest half */
	for (uint32_t i = 0; i <= 1u << 20; i++) {
		float x = (float)i * 0x1p-20f;
		float y = cs__half_to_float(cs__float_to_half(x));
		uint16_t h = cs__float_to_half(x);
		float up = cs__half_to_float((uint16_t)(h + 1)), dn = h ? cs__half_to_float((uint16_t)(h - 1)) : -1;
		REQUIRE(fabsf(x - y) <= fabsf(x - up) && fabsf(x - y) <= fabsf(x - dn), "%a -> %a", (double)x,
		        (double)y);
	}
}
END_TEST

/* The format path (hardware F16C where present) agrees with the scalar
 * conversion bit for bit: every finite half, and floats at and around the
 * ties between halves, subnormal ones included. */
START_TEST(half_format_path_matches_scalar)
{
	enum { N = 1 << 16 };
	uint16_t *h = malloc(N * 2), *h2 = malloc(N * 2);
	float *f = malloc(N * 4), *g = malloc(N * 4);
	size_t n = 0;
	for (uint32_t i = 0; i < N; i++)
		if ((i & 0x7c00u) != 0x7c00u)
			h[n++] = (uint16_t)i;
	n -= n % 4;
	cs__decode(CS_RGBA16F, f, (const uint8_t *)h, n / 4);
	for (size_t i = 0; i < n; i++)
		REQUIRE(f[i] == cs__half_to_float(h[i]) || (f[i] == 0 && cs__half_to_float(h[i]) == 0),
		        "decode 0x%04x", h[i]);
	/* midpoints between neighbouring halves, and a hair either side */
	for (size_t i = 0; i + 1 < n / 3; i++) {
		float a = cs__half_to_float((uint16_t)i), b = cs__half_to_float((uint16_t)(i + 1));
		float mid = a + (b - a) / 2;
		g[3 * i] = mid;
		g[3 * i + 1] = nextafterf(mid, 0);
		g[3 * i + 2] = nextafterf(mid, 1);
	}
	size_t m = (n / 3 - 1) * 3;
	m -= m % 4;
	cs__encode(CS_RGBA16F, (uint8_t *)h2, g, m / 4);
	for (size_t i = 0; i < m; i++)
		REQUIRE(h2[i] == cs__float_to_half(g[i]), "encode %a: 0x%04x vs 0x%04x", (double)g[i],
		        h2[i], cs__float_to_half(g[i]));
	free(h);
	free(h2);
	free(f);
	free(g);
}
END_TEST

START_TEST(unorm8_round_trips_and_rounds)
{
	uint8_t in[4 * 64], out[4 * 64];
	float f[4 * 64];
	for (int i = 0; i < 256; i++)
		in[i] = (uint8_t)i;
	cs__decode(CS_RGBA8, f, in, 64);
	cs__encode(CS_RGBA8, out, f, 64);
	ck_assert_mem_eq(in, out, sizeof in);
	/* nearest: 0.5/255 above k/255 rounds up, just below it rounds down */
	float v[4] = {0.5f / 255.0f + 1e-6f, 0.5f / 255.0f - 1e-6f, 1.0f, 0.0f};
	uint8_t q[4];
	cs__encode(CS_RGBA8, q, v, 1);
	ck_assert_uint_eq(q[0], 1);
	ck_assert_uint_eq(q[1], 0);
	ck_assert_uint_eq(q[2], 255);
	ck_assert_uint_eq(q[3], 0);
}
END_TEST

START_TEST(over_is_the_premultiplied_operator)
{
	float f[8] = {0.1f, 0.2f, 0.3f, 0.5f, 0, 0, 0, 0};
	float b[8] = {0.4f, 0.4f, 0.4f, 0.8f, 0.25f, 0.5f, 0.125f, 0.75f};
	float o[8];
	cs__over(o, f, b, 2);
	ck_assert_float_eq(o[0], 0.1f + 0.5f * 0.4f);
	ck_assert_float_eq(o[3], 0.5f + 0.5f * 0.8f);
	/* a blank front is the identity, bit for bit */
	ck_assert_mem_eq(o + 4, b + 4, 16);
	cs__over(o, b, f + 4, 1);
	ck_assert_mem_eq(o, b, 16);
	/* the cut keeps an opaque-enough front */
	cs__over_cut(o, b, f, 1, 0.75f);
	ck_assert_mem_eq(o, b, 16);
	/* the public cs_over is this kernel, in place over its back too (as an
	 * MPI_Op uses it) */
	float p[8], q[8];
	cs__over(p, f, b, 2);
	memcpy(q, b, sizeof q);
	cs_over(q, f, q, 2);
	ck_assert_mem_eq(q, p, sizeof p);
}
END_TEST

START_TEST(pack_clips_runs_and_copies_pixels)
{
	struct cs_run runs[3] = {{2, 5}, {8, 9}, {12, 20}};
	float dense[4 * 20];
	for (int i = 0; i < 80; i++)
		dense[i] = (float)i;
	struct cs_runs out = {0};
	struct cs_bytes data = {0};
	int64_t n = cs__pack(16, runs, 3, (const uint8_t *)dense, 4, 14, &out, &data);
	ck_assert_int_eq(n, 1 + 1 + 2);
	ck_assert_uint_eq(out.n, 3);
	ck_assert_uint_eq(out.v[0].b, 4);
	ck_assert_uint_eq(out.v[0].e, 5);
	ck_assert_uint_eq(out.v[2].b, 12);
	ck_assert_uint_eq(out.v[2].e, 14);
	ck_assert_uint_eq(data.n, 4 * 16);
	ck_assert_mem_eq(data.v, dense + 16, 16);
	ck_assert_mem_eq(data.v + 16, dense + 32, 16);
	ck_assert_mem_eq(data.v + 32, dense + 48, 32);
	cs__runs_free(&out);
	cs__bytes_free(&data);
}
END_TEST

static uint64_t rng = 88172645463325252u;
static uint32_t next(void)
{
	rng ^= rng << 13;
	rng ^= rng >> 7;
	rng ^= rng << 17;
	return (uint32_t)rng;
}

/* Random run list inside [0, len) (one run over all of it when full) and
 * random premultiplied pixels on it. */
static void random_source(uint32_t len, struct cs_runs *r, float *dense, bool full)
{
	r->n = 0;
	cs__runs_reserve(r, len + 1);
	uint32_t x = full ? 0 : next() % 4;
	while (x < len) {
		uint32_t e = full ? len : x + 1 + next() % 9;
		if (e > len)
			e = len;
		cs__runs_append(r, x, e);
		for (uint32_t p = x; p < e; p++) {
			/* full sources are at least half opaque, so two of them pass
			 * the cut at 0.3 everywhere */
			float a = (float)(next() % 1000) / (full ? 2000.0f : 1000.0f) + (full ? 0.5f : 0.0f);
			dense[4 * p + 3] = a;
			for (uint32_t c = 0; c < 3; c++)
				dense[4 * p + c] = a * (float)(next() % 1000) / 1000.0f;
		}
		x = e + next() % 5;
	}
}

static bool in_runs(const struct cs_runs *r, uint32_t x)
{
	for (size_t i = 0; i < r->n; i++)
		if (x >= r->v[i].b && x < r->v[i].e)
			return true;
	return false;
}

/* The fold of a record's sources j0..j0+k-1 at pixel x, as kernel.h defines
 * it: the first p (the largest power of two below k) as a tree, over the
 * rest as a tree; a source blank at x is absent (false), and every join is
 * over_cut. */
static bool tree_at(const uint8_t *const *stored, const struct cs_runs *runs, enum cs_format fmt,
                    size_t j0, size_t k, uint32_t x, float opaque, float out[4])
{
	if (k == 1) {
		if (!in_runs(&runs[j0], x))
			return false;
		cs__decode(fmt, out, stored[j0] + x * cs_format_bytes(fmt), 1);
		return true;
	}
	size_t p = 1;
	while (2 * p < k)
		p *= 2;
	float f[4], b[4];
	const bool hf = tree_at(stored, runs, fmt, j0, p, x, opaque, f);
	const bool hb = tree_at(stored, runs, fmt, j0 + p, k - p, x, opaque, b);
	if (hf && hb)
		cs__over_cut(out, f, b, 1, opaque);
	else if (hf || hb)
		memcpy(out, hf ? f : b, 4 * sizeof(float));
	return hf || hb;
}

/* A blend record of k sources, some packed, one dense living in the output,
 * against the per-pixel tree of the active sources; LEN spans two tiles. */
enum { MAXK = 24 };
static void check_blend(size_t k, enum cs_format fmt, float opaque)
{
	enum { LEN = 1300 }; /* several chunks of the opaque cut */
	size_t bpp = cs_format_bytes(fmt);
	struct cs_runs runs[MAXK] = {0};
	float *dense[MAXK];
	struct cs_source src[MAXK];
	struct cs_runs packed_runs[MAXK] = {0};
	struct cs_bytes packed[MAXK] = {0};
	uint8_t *stored[MAXK];
	size_t own = k / 2; /* this source lives in the output buffer */
	for (size_t j = 0; j < k; j++) {
		dense[j] = calloc(4 * LEN, sizeof(float));
		stored[j] = calloc(LEN, bpp);
		random_source(LEN, &runs[j], dense[j], j < 2); /* full ones saturate the cut */
		cs__encode(fmt, stored[j], dense[j], LEN);
		if (j == own) {
			src[j] = (struct cs_source){runs[j].v, runs[j].n, stored[j], false};
		} else {
			ck_assert_int_ge(cs__pack(bpp, runs[j].v, runs[j].n, stored[j], 10, LEN - 10,
			                          &packed_runs[j], &packed[j]), 0);
			src[j] = (struct cs_source){packed_runs[j].v, packed_runs[j].n, packed[j].v, true};
		}
	}
	/* expected: the tree of decoded stored values over the active sources */
	float expect[4 * LEN] = {0};
	bool active[LEN] = {0};
	for (uint32_t x = 10; x < LEN - 10; x++)
		active[x] = tree_at((const uint8_t *const *)stored, runs, fmt, 0, k, x, opaque, expect + 4 * x);
	struct cs_runs out = {0};
	struct cs_blend_scratch sc = {0};
	struct cs_blend_count cnt = {0, 0};
	uint8_t *outbuf = stored[own];
	uint8_t *saved = malloc(LEN * bpp);
	memcpy(saved, outbuf, LEN * bpp);
	ck_assert_int_eq(cs__blend(fmt, src, k, 10, LEN - 10, outbuf, &out, opaque, &sc, &cnt), CS_OK);
	for (uint32_t x = 10; x < LEN - 10; x++) {
		REQUIRE(in_runs(&out, x) == active[x], "k=%zu x=%u: active %d", k, x, active[x]);
		if (!active[x])
			continue;
		uint8_t want[16];
		cs__encode(fmt, want, expect + 4 * x, 1);
		REQUIRE(memcmp(outbuf + x * bpp, want, bpp) == 0, "k=%zu %s opaque %g x=%u differs", k,
		        cs_format_name(fmt), (double)opaque, x);
	}
	/* without the cut, every active source's pixel enters once and each
	 * pixel costs its active sources less one over operations, as a chain
	 * would */
	if (opaque > 1.0f) {
		int64_t in = 0, ops = 0;
		for (uint32_t x = 10; x < LEN - 10; x++) {
			int64_t here = 0;
			for (size_t j = 0; j < k; j++)
				here += in_runs(&runs[j], x);
			in += here;
			ops += here ? here - 1 : 0;
		}
		REQUIRE(cnt.in_pixels == in && cnt.over_ops == ops, "k=%zu: %lld in, %lld ops; want %lld, %lld",
		        k, (long long)cnt.in_pixels, (long long)cnt.over_ops, (long long)in, (long long)ops);
	}
	/* a record split anywhere (as the simulator's windows split it) gives
	 * the same bits: the tree's shape is k's alone, not the range's */
	{
		uint8_t *whole = malloc(LEN * bpp), *parts = malloc(LEN * bpp);
		memcpy(whole, outbuf, LEN * bpp);
		memcpy(outbuf, saved, LEN * bpp);
		struct cs_runs o3 = {0};
		struct cs_blend_count c3 = {0, 0};
		const uint32_t cut = 10 + (uint32_t)(next() % (LEN - 20));
		ck_assert_int_eq(cs__blend(fmt, src, k, 10, cut, outbuf, &o3, opaque, &sc, &c3), CS_OK);
		ck_assert_int_eq(cs__blend(fmt, src, k, cut, LEN - 10, outbuf, &o3, opaque, &sc, &c3), CS_OK);
		memcpy(parts, outbuf, LEN * bpp);
		for (uint32_t x = 10; x < LEN - 10; x++)
			REQUIRE(!active[x] || memcmp(whole + x * bpp, parts + x * bpp, bpp) == 0,
			        "k=%zu split at %u: pixel %u differs", k, cut, x);
		memcpy(outbuf, whole, LEN * bpp);
		free(whole);
		free(parts);
		cs__runs_free(&o3);
	}
	/* the cut saves work on records of three or more sources */
	if (k >= 3 && opaque < 0.75f) {
		struct cs_runs out2 = {0};
		struct cs_blend_count all = {0, 0};
		memcpy(outbuf, saved, LEN * bpp);
		ck_assert_int_eq(cs__blend(fmt, src, k, 10, LEN - 10, outbuf, &out2, 2.0f, &sc, &all), CS_OK);
		REQUIRE(cnt.over_ops < all.over_ops, "k=%zu opaque %g: %lld over ops, %lld without the cut",
		        k, (double)opaque, (long long)cnt.over_ops, (long long)all.over_ops);
		cs__runs_free(&out2);
	}
	free(saved);
	/* runs sorted, disjoint, merged */
	for (size_t i = 0; i < out.n; i++) {
		REQUIRE_I(out.v[i].b, <, out.v[i].e);
		if (i)
			REQUIRE_I(out.v[i - 1].e, <, out.v[i].b);
	}
	cs__runs_free(&out);
	cs__blend_scratch_free(&sc);
	for (size_t j = 0; j < k; j++) {
		free(dense[j]);
		free(stored[j]);
		cs__runs_free(&runs[j]);
		cs__runs_free(&packed_runs[j]);
		cs__bytes_free(&packed[j]);
	}
}

START_TEST(blend_matches_the_per_pixel_fold)
{
	static const enum cs_format fmts[] = {CS_RGBA32F, CS_RGBA16F, CS_RGBA8};
	/* the opaque cut skips whole saturated chunks: the same bits as the
	 * per-pixel cut */
	static const float opaque[] = {2.0f, 0.9f, 0.3f};
	static const size_t ks[] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 12, 13, 16, 17, 23, 24};
	for (int rep = 0; rep < 10; rep++)
		for (size_t i = 0; i < sizeof ks / sizeof *ks; i++)
			for (int f = 0; f < 3; f++)
				for (int o = 0; o < 3; o++)
					check_blend(ks[i], fmts[f], opaque[o]);
}
END_TEST

/* The traffic pass's blend of runs alone (cs__blend_runs) against the
 * blend without the cut: the same runs and counts, for a record whole and
 * split in two (the second half merging into the first's last run where
 * they touch, as the blend's do).  No source covers the range, so the
 * sources' runs interleave. */
static void check_blend_runs(size_t k)
{
	enum { LEN = 1300 };
	struct cs_runs runs[MAXK] = {0}, packed_runs[MAXK] = {0};
	struct cs_bytes packed[MAXK] = {0};
	float *dense[MAXK];
	struct cs_source src[MAXK];
	const size_t own = k / 2;
	for (size_t j = 0; j < k; j++) {
		dense[j] = calloc(4 * LEN, sizeof(float));
		random_source(LEN, &runs[j], dense[j], false);
		if (j == own) {
			src[j] = (struct cs_source){runs[j].v, runs[j].n, (const uint8_t *)dense[j], false};
		} else {
			ck_assert_int_ge(cs__pack(16, runs[j].v, runs[j].n, (const uint8_t *)dense[j], 10,
			                          LEN - 10, &packed_runs[j], &packed[j]), 0);
			src[j] = (struct cs_source){packed_runs[j].v, packed_runs[j].n, packed[j].v, true};
		}
	}
	uint8_t *outbuf = calloc(LEN, 16);
	struct cs_runs out = {0}, ro = {0}, tmp = {0};
	struct cs_blend_scratch sc = {0};
	struct cs_blend_count cnt = {0, 0}, rc = {0, 0};
	ck_assert_int_eq(cs__blend(CS_RGBA32F, src, k, 10, LEN - 10, outbuf, &out, 2.0f, &sc, &cnt),
	                 CS_OK);
	ck_assert_int_eq(cs__blend_runs(src, k, 10, LEN - 10, &ro, &tmp, &rc), CS_OK);
	REQUIRE(ro.n == out.n && (out.n == 0 || memcmp(ro.v, out.v, out.n * sizeof *out.v) == 0),
	        "k=%zu: %zu runs alone, %zu blended", k, ro.n, out.n);
	REQUIRE(rc.in_pixels == cnt.in_pixels && rc.over_ops == cnt.over_ops,
	        "k=%zu: runs alone %lld in, %lld ops; blended %lld, %lld", k, (long long)rc.in_pixels,
	        (long long)rc.over_ops, (long long)cnt.in_pixels, (long long)cnt.over_ops);
	/* and written from an origin (where the simulator keeps it): the same
	 * runs and pixels */
	{
		uint8_t *at = calloc(LEN - 10, 16);
		struct cs_runs ao = {0};
		struct cs_blend_count ac = {0, 0};
		ck_assert_int_eq(cs__blend_at(CS_RGBA32F, src, k, 10, LEN - 10, at, 10, &ao, 2.0f, &sc,
		                              &ac), CS_OK);
		REQUIRE(ao.n == out.n && (out.n == 0 || memcmp(ao.v, out.v, out.n * sizeof *out.v) == 0) &&
		            ac.in_pixels == cnt.in_pixels && ac.over_ops == cnt.over_ops,
		        "k=%zu: from an origin, %zu runs, %zu without", k, ao.n, out.n);
		for (size_t i = 0; i < out.n; i++)
			REQUIRE(memcmp(at + (size_t)(out.v[i].b - 10) * 16, outbuf + (size_t)out.v[i].b * 16,
			               (size_t)(out.v[i].e - out.v[i].b) * 16) == 0,
			        "k=%zu: run %zu's pixels differ from an origin", k, i);
		cs__runs_free(&ao);
		free(at);
	}
	ro.n = 0;
	rc = (struct cs_blend_count){0, 0};
	const uint32_t cut = 10 + (uint32_t)(next() % (LEN - 20));
	ck_assert_int_eq(cs__blend_runs(src, k, 10, cut, &ro, &tmp, &rc), CS_OK);
	ck_assert_int_eq(cs__blend_runs(src, k, cut, LEN - 10, &ro, &tmp, &rc), CS_OK);
	REQUIRE(ro.n == out.n && (out.n == 0 || memcmp(ro.v, out.v, out.n * sizeof *out.v) == 0),
	        "k=%zu split at %u: %zu runs alone, %zu blended", k, cut, ro.n, out.n);
	REQUIRE_I(rc.in_pixels, ==, cnt.in_pixels);
	REQUIRE_I(rc.over_ops, ==, cnt.over_ops);
	cs__runs_free(&out);
	cs__runs_free(&ro);
	cs__runs_free(&tmp);
	cs__blend_scratch_free(&sc);
	free(outbuf);
	for (size_t j = 0; j < k; j++) {
		free(dense[j]);
		cs__runs_free(&runs[j]);
		cs__runs_free(&packed_runs[j]);
		cs__bytes_free(&packed[j]);
	}
}

START_TEST(blend_runs_match_the_blend)
{
	for (int rep = 0; rep < 20; rep++)
		for (size_t k = 1; k <= MAXK; k++)
			check_blend_runs(k);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("step");
	TCase *tc = tcase_create("step");
	tcase_set_timeout(tc, 120);
	tcase_add_test(tc, half_round_trips_every_finite_half);
	tcase_add_test(tc, half_rounds_to_nearest_even);
	tcase_add_test(tc, half_format_path_matches_scalar);
	tcase_add_test(tc, unorm8_round_trips_and_rounds);
	tcase_add_test(tc, over_is_the_premultiplied_operator);
	tcase_add_test(tc, pack_clips_runs_and_copies_pixels);
	tcase_add_test(tc, blend_matches_the_per_pixel_fold);
	tcase_add_test(tc, blend_runs_match_the_blend);
	suite_add_tcase(s, tc);
	return run_suite(s);
}
