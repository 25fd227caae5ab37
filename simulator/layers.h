/* Simulator-internal view of partial images: sparse reads of a window.
 * Not installed. */
#ifndef COMPSCHED_SIM_LAYERS_H
#define COMPSCHED_SIM_LAYERS_H

#include <compsched/simulate.h>

#include "bricks.h"
#include "kernel.h"

enum scene_id { SC_FULL, SC_BRICKS, SC_THIN, SC_OPAQUE, SC_DENORMAL, SC_MIXED, SC_NPY, SC_MEMORY };

struct cs_layers {
	enum scene_id kind;
	int32_t n;
	int64_t w, h;
	uint64_t seed;
	struct cs__rect *rect; /* per rank: active rectangle (hash scenes, bricks footprint) */
	struct cs__bricks bricks; /* the bricks scene's own state */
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
	/* bricks: ranks' rendered pixels kept as first read (cs_layers_keep),
	 * NULL when not kept */
	struct cs__kept *kept;
	int64_t keep_budget, kept_bytes;
};

/* One rank's rendered image, kept: its active runs [b, e) as pixel
 * indices of the whole image, in order, and their pixels one run after
 * another (float32 RGBA). */
struct cs__kept {
	bool done;
	int64_t nruns;
	int64_t *run;  /* 2 x nruns: begin, end */
	int64_t *at;   /* per run: where its pixels start in px, in pixels */
	float *px;
};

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
