/* The simulator's error bound (bound.c, docs/error-bound.md).  Not
 * installed. */
#ifndef COMPSCHED_SIM_BOUND_H
#define COMPSCHED_SIM_BOUND_H

#include <stdint.h>

#include <compsched/simulate.h>

/* A pixel channel may differ from the float64 reference by at most
 * depth_term + level_rel + level_abs x Wsum (Wsum: the sum of the layers'
 * weights at that pixel), for a schedule of over depth `depth` stored in
 * `fmt` through `levels` rounding levels (the input and each stage). */
void cs__error_bound(int64_t depth, int32_t levels, enum cs_format fmt, double *depth_term,
                     double *level_rel, double *level_abs);

#endif
