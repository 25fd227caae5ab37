/* The bricks scene (bricks.c): a procedural volume on a grid of
 * CS__BRICKS_GRID^3 samples, cut into N bricks, one a rank, seen by one
 * orthographic camera; each brick's screen footprint and its ray caster.
 * The scene's own state is struct cs__bricks, which layers.c holds in its
 * cs_layers and passes in; nothing here knows cs_layers.  Not installed. */
#ifndef COMPSCHED_SIM_BRICKS_H
#define COMPSCHED_SIM_BRICKS_H

#include <stdbool.h>
#include <stdint.h>

#define CS__BRICKS_GRID 64
/* Samples across the unit cube's diagonal: the rays' step is sqrt(3) / this
 * (cs__bricks_camera). */
#define CS__BRICKS_STEPS 128
/* The most pixel intervals cs__bricks_row_hits() returns: one a sample
 * along the view (the unit cube is at most sqrt(3) deep along any ray, so
 * a brick in it meets at most CS__BRICKS_STEPS + 1 of them), with slack. */
#define CS__BRICKS_HITS_MAX (CS__BRICKS_STEPS + 6)

/* [x0, x1) x [y0, y1) */
struct cs__rect {
	int64_t x0, y0, x1, y1;
};

struct cs__brick {
	double lo[3], hi[3];
};

struct cs__bricks {
	int32_t n;             /* ranks: bricks */
	int64_t w, h;          /* the image */
	uint64_t seed;
	struct cs__brick *brick; /* per rank: the brick it renders */
	float *grid;           /* CS__BRICKS_GRID^3 densities */
	double dir[3], u[3], v[3], origin[3], scale, dt; /* the camera (cs__bricks_camera) */
};

/* The brick and grid arrays freed (the struct itself is the caller's). */
void cs__bricks_free(struct cs__bricks *l);
void cs__bricks_factor3(int32_t n, int32_t d[3]);
void cs__bricks_camera(struct cs__bricks *l);
int32_t *cs__bricks_view_sorted(const struct cs__bricks *l, const int32_t d[3]);
bool cs__bricks_volume(struct cs__bricks *l);
struct cs__brick cs__bricks_grid_brick(const int32_t d[3], int32_t r);
struct cs__rect cs__bricks_footprint(const struct cs__bricks *l, const struct cs__brick *b);
/* No sample in the brick reaches the transfer function's floor: its image
 * is blank. */
bool cs__bricks_empty(const struct cs__bricks *l, const struct cs__brick *b);
bool cs__bricks_cast(const struct cs__bricks *l, const struct cs__brick *b, int64_t x, int64_t y, float out[4]);
/* The pixels of row y whose rays may meet the brick: [*xa, *xb), with
 * slack; outside it cs__bricks_cast() finds nothing. */
void cs__bricks_row_span(const struct cs__bricks *l, const struct cs__brick *b, int64_t y, int64_t *xa,
                         int64_t *xb);
/* The pixels of row y within [xa, xb) where a ray may take a sample inside
 * the brick: n disjoint intervals [iv[2i], iv[2i + 1]) in increasing order,
 * n returned (at most CS__BRICKS_HITS_MAX; iv holds twice that).  A
 * superset: outside them cs__bricks_cast() takes no sample and leaves the
 * pixel blank.  A brick thinner than the rays' step (the slabs a prime N
 * cuts) meets a few pixels a row of a footprint that spans the image. */
int64_t cs__bricks_row_hits(const struct cs__bricks *l, const struct cs__brick *b, int64_t y, int64_t xa,
                            int64_t xb, int64_t *iv);

#endif
