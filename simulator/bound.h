/* The simulator's yardstick (bound.c): the float64 reference composite of
 * a window, the error of an image against it, and the bound of
 * docs/error-bound.md.  Not installed. */
#ifndef COMPSCHED_SIM_BOUND_H
#define COMPSCHED_SIM_BOUND_H

#include <stdbool.h>
#include <stdint.h>

#include <compsched/simulate.h>

#include "kernel.h"

/* A window's reference and the errors measured against it so far. */
struct cs__meter {
	double *ref;  /* W x 4: the layers folded front to back in float64 */
	double *wsum; /* W: the sum of the transmittances the layers met */
	/* a pixel channel may differ from ref by at most depth_term +
	 * level_rel + level_abs x wsum (cs__error_bound()) */
	double depth_term, level_rel, level_abs;
	/* per image kind (enum cs_sim_image_kind): squared errors, the largest
	 * and where; the largest error over its bound, and the largest bound */
	double sq[3], maxe[3];
	int64_t maxp[3];
	double bound_ratio, bound_max;
};

/* Room for windows of w pixels; false when out of memory (free it anyway). */
bool cs__meter_init(struct cs__meter *m, int64_t w);
void cs__meter_free(struct cs__meter *m);
/* A new window of len pixels: the reference empty. */
void cs__meter_clear(struct cs__meter *m, uint32_t len);
/* The next layer, behind those folded so far: its active runs (offsets
 * into the window) of float32 RGBA, premultiplied. */
void cs__meter_under(struct cs__meter *m, const float *layer, const struct cs_runs *runs);
/* Image `kind`'s pixels [w0, w1) (img indexed from w0) against the
 * reference; with `bound`, against the bound too. */
void cs__meter_measure(struct cs__meter *m, int kind, const float *img, int64_t w0, int64_t w1,
                       bool bound);

/* The bound for a schedule of over depth `depth` stored in `fmt` through
 * `levels` rounding levels (the input and each stage), into m. */
void cs__error_bound(int64_t depth, int32_t levels, enum cs_format fmt, struct cs__meter *m);

#endif
