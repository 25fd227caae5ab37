/* Simulator-internal view of partial images: sparse reads of a window.
 * Not installed. */
#ifndef COMPSCHED_SIM_LAYERS_H
#define COMPSCHED_SIM_LAYERS_H

#include <compsched/simulate.h>

#include "kernel.h"

enum scene_id { SC_FULL, SC_BRICKS, SC_THIN, SC_OPAQUE, SC_DENORMAL, SC_MIXED, SC_NPY, SC_MEMORY };

#define GRID 64

struct rect {
	int64_t x0, y0, x1, y1; /* [x0, x1) x [y0, y1) */
};

struct brick {
	double lo[3], hi[3];
};

struct cs_layers {
	enum scene_id kind;
	int32_t n;
	int64_t w, h;
	uint64_t seed;
	struct rect *rect;     /* per rank: active rectangle (hash scenes, bricks footprint) */
	/* bricks */
	struct brick *brick;   /* per rank: the brick it renders */
	float *grid;           /* GRID^3 densities */
	double dir[3], u[3], v[3], origin[3], scale, dt;
	/* npy */
	char *dir_path;
	int64_t *offset;       /* per rank: where the pixels start */
	bool clamp;
	/* ranks whose file is float64 or Fortran-ordered: converted once to
	 * float32 C order into one unlinked scratch file, at offset[rank] */
	bool *converted;
	int32_t nconverted;
	FILE *scratch;
	/* memory: the caller's images, one pointer per rank (cs_layers_memory) */
	const float **mem;
};

/* Seeded hashing: the same bits for a (seed, a, b) whatever the order in
 * which pixels are asked for. */
static inline uint64_t mix64(uint64_t x)
{
	/* splitmix64's finaliser: every input bit reaches every output bit. */
	x ^= x >> 30;
	x *= 0xbf58476d1ce4e5b9u;
	x ^= x >> 27;
	x *= 0x94d049bb133111ebu;
	x ^= x >> 31;
	return x;
}

static inline uint64_t hash3(uint64_t seed, uint64_t a, uint64_t b)
{
	return mix64(mix64(seed ^ 0x9e3779b97f4a7c15u) + a * 0xd1b54a32d192ed03u +
	             b * 0x8cb92ba72f3d8dd7u);
}

/* A uniform float in [0, 1) from 16 bits: exact in float32. */
static inline float u16f(uint64_t h, int k)
{
	return (float)((h >> (16 * k)) & 0xffffu) * (1.0f / 65536.0f);
}

/* The bricks scene (bricks.c). */
void cs__bricks_factor3(int32_t n, int32_t d[3]);
void cs__bricks_camera(cs_layers *l);
int32_t *cs__bricks_view_sorted(const cs_layers *l, const int32_t d[3]);
bool cs__bricks_volume(cs_layers *l);
struct brick cs__bricks_grid_brick(const int32_t d[3], int32_t r);
struct rect cs__bricks_footprint(const cs_layers *l, const struct brick *b);
/* No sample in the brick reaches the transfer function's floor: its image
 * is blank. */
bool cs__bricks_empty(const cs_layers *l, const struct brick *b);
bool cs__bricks_cast(const cs_layers *l, const struct brick *b, int64_t x, int64_t y, float out[4]);
/* The pixels of row y whose rays may meet the brick: [*xa, *xb), with
 * slack; outside it cs__bricks_cast() finds nothing. */
void cs__bricks_row_span(const cs_layers *l, const struct brick *b, int64_t y, int64_t *xa,
                         int64_t *xb);

/* Rank r's footprint: the rectangle [x0, x1) x [y0, y1) outside which all
 * its pixels are blank; false when the layers do not know it (images from
 * files or memory). */
bool cs__layers_footprint(const cs_layers *l, int32_t rank, int64_t *x0, int64_t *y0, int64_t *x1,
                          int64_t *y1);

/* Rank r's pixels [begin, end): active pixels written as float32 RGBA to
 * rgba + 4 (x - begin), their runs (offsets from begin) appended to *runs;
 * blank pixels are not written.  Cost grows with the active pixels for the
 * scenes (they know their footprints); an .npy file is read whole-range and
 * scanned. */
enum cs_status cs__layers_read_sparse(cs_layers *l, int32_t rank, int64_t begin, int64_t end,
                                      float *rgba, struct cs_runs *runs, struct cs_err *err);

#endif
