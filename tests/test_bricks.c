/* The bricks scene's renderer (simulator/bricks.c): the pixels a row's rays
 * may sample in a brick (cs__bricks_row_hits) hold every pixel the ray
 * caster fills, and no more than a pixel's slack beyond them, for cubes,
 * slabs (a prime N) and needles (N = 3 x 683).  The volume is set dense
 * everywhere, so that a ray takes a sample exactly where its pixel is
 * active: a hit set that missed a sample would miss an active pixel here,
 * where the scene's own volume could hide it under the transfer function's
 * floor. */
#include <math.h>

#include "bricks.h"
#include "common.h"

struct scene {
	struct cs__bricks b;
	int32_t d[3];
};

static void scene_make(struct scene *s, int32_t n, int64_t w, int64_t h)
{
	memset(s, 0, sizeof *s);
	s->b.n = n;
	s->b.w = w;
	s->b.h = h;
	s->b.seed = 1;
	cs__bricks_camera(&s->b);
	cs__bricks_factor3(n, s->d);
	const size_t g = (size_t)CS__BRICKS_GRID * CS__BRICKS_GRID * CS__BRICKS_GRID;
	s->b.grid = malloc(g * sizeof *s->b.grid);
	ck_assert_ptr_nonnull(s->b.grid);
	for (size_t i = 0; i < g; i++)
		s->b.grid[i] = 1.0f;
}

struct tally {
	int64_t span, hits, active;
};

/* Every row of brick r's footprint: the hits are sorted, disjoint, apart,
 * inside the row's span, at most CS__BRICKS_HITS_MAX; every pixel of the
 * span the caster fills is inside one. */
static void check_brick(const struct scene *s, const struct cs__brick *br, struct tally *t)
{
	const struct cs__rect rc = cs__bricks_footprint(&s->b, br);
	int64_t iv[2 * CS__BRICKS_HITS_MAX];
	float px[4];
	for (int64_t y = rc.y0; y < rc.y1; y++) {
		int64_t xa, xb;
		cs__bricks_row_span(&s->b, br, y, &xa, &xb);
		xa = xa > rc.x0 ? xa : rc.x0;
		xb = xb < rc.x1 ? xb : rc.x1;
		const int64_t n = cs__bricks_row_hits(&s->b, br, y, xa, xb, iv);
		REQUIRE_I(n, >=, 0);
		REQUIRE_I(n, <=, CS__BRICKS_HITS_MAX);
		int64_t i = 0;
		for (int64_t j = 0; j < n; j++) {
			REQUIRE_I(iv[2 * j], <, iv[2 * j + 1]);
			REQUIRE_I(iv[2 * j], >=, xa);
			REQUIRE_I(iv[2 * j + 1], <=, xb);
			if (j > 0)
				REQUIRE_I(iv[2 * j - 1], <, iv[2 * j]); /* merged when they touch */
			t->hits += iv[2 * j + 1] - iv[2 * j];
		}
		for (int64_t x = xa; x < xb; x++) {
			t->span++;
			while (i < n && iv[2 * i + 1] <= x)
				i++;
			const bool in = i < n && iv[2 * i] <= x;
			if (cs__bricks_cast(&s->b, br, x, y, px)) {
				t->active++;
				REQUIRE(in, "N = %d, %lldx%lld: brick [%g %g %g]-[%g %g %g] pixel (%lld, %lld) "
				            "filled outside the row's hits",
				        (int)s->b.n, (long long)s->b.w, (long long)s->b.h, br->lo[0], br->lo[1],
				        br->lo[2], br->hi[0], br->hi[1], br->hi[2], (long long)x, (long long)y);
			}
		}
	}
}

/* N and image; every stride-th brick */
static const struct {
	int32_t n;
	int64_t w, h;
	int32_t stride;
	bool thin; /* a prime or a poor factoring: bricks much thinner than the step */
} cases[] = {
	{1, 64, 64, 1, false},       {2, 64, 48, 1, false},      {3, 97, 53, 1, false},
	{5, 64, 64, 1, false},       {7, 53, 97, 1, false},      {8, 64, 64, 1, false},
	{12, 96, 80, 1, false},      {13, 64, 64, 1, false},     {27, 100, 100, 1, false},
	{64, 128, 128, 1, false},    {127, 128, 128, 1, false},  {251, 200, 150, 1, false},
	{509, 256, 256, 2, false},   {1000, 256, 256, 3, false}, {1021, 256, 256, 3, true},
	{2049, 256, 256, 5, true},   {4093, 320, 240, 11, true},
};

START_TEST(row_hits_hold_every_filled_pixel)
{
	const size_t c = (size_t)_i;
	struct scene s;
	scene_make(&s, cases[c].n, cases[c].w, cases[c].h);
	struct tally t = {0};
	for (int32_t r = 0; r < s.b.n; r += cases[c].stride) {
		const struct cs__brick br = cs__bricks_grid_brick(s.d, r);
		check_brick(&s, &br, &t);
	}
	/* tight: with every sample dense, a hit pixel is one whose ray takes a
	 * sample unless it lies within the slack of a sample's boundary, so
	 * the hits are the filled pixels but for a few a row */
	REQUIRE(t.active > 0, "N = %d: nothing filled", (int)s.b.n);
	REQUIRE(t.hits <= t.active + t.active / 50 + 16, "N = %d: %lld hit pixels for %lld filled",
	        (int)s.b.n, (long long)t.hits, (long long)t.active);
	/* and where the bricks are thinner than the step, far fewer than the
	 * rows' spans, the work the hits save */
	if (cases[c].thin)
		REQUIRE(t.hits * 4 < t.span, "N = %d: %lld hit pixels of %lld in the spans", (int)s.b.n,
		        (long long)t.hits, (long long)t.span);
	cs__bricks_free(&s.b);
}
END_TEST

/* A box beyond the unit cube meets more samples a ray than the hits can
 * list: the whole span is returned, still a superset; an empty span gives
 * no hit. */
START_TEST(row_hits_fall_back_to_the_span)
{
	struct scene s;
	scene_make(&s, 8, 64, 64);
	const struct cs__brick big = {{-2, -2, -2}, {3, 3, 3}};
	int64_t iv[2 * CS__BRICKS_HITS_MAX];
	ck_assert_int_eq(cs__bricks_row_hits(&s.b, &big, 30, 3, 61, iv), 1);
	ck_assert_int_eq(iv[0], 3);
	ck_assert_int_eq(iv[1], 61);
	const struct cs__brick unit = {{0, 0, 0}, {1, 1, 1}};
	ck_assert_int_eq(cs__bricks_row_hits(&s.b, &unit, 30, 10, 10, iv), 0);
	ck_assert_int_eq(cs__bricks_row_hits(&s.b, &unit, 30, 12, 10, iv), 0);
	cs__bricks_free(&s.b);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("bricks");
	TCase *tc = tcase_create("bricks");
	tcase_set_timeout(tc, 300);
	tcase_add_loop_test(tc, row_hits_hold_every_filled_pixel, 0, (int)(sizeof cases / sizeof *cases));
	tcase_add_test(tc, row_hits_fall_back_to_the_span);
	suite_add_tcase(s, tc);
	return run_suite(s);
}
