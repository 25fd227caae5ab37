/* Simulator-internal view of partial images: sparse reads of a window.
 * Not installed. */
#ifndef COMPSCHED_SIM_LAYERS_H
#define COMPSCHED_SIM_LAYERS_H

#include <compsched/simulate.h>

#include "step.h"

/* Rank r's pixels [begin, end): active pixels written as float32 RGBA to
 * rgba + 4 (x - begin), their runs (offsets from begin) appended to *runs;
 * blank pixels are not written.  Cost grows with the active pixels for the
 * scenes (they know their footprints); an .npy file is read whole-range and
 * scanned. */
enum cs_status cs__layers_read_sparse(cs_layers *l, int32_t rank, int64_t begin, int64_t end,
                                      float *rgba, struct cs_runs *runs, struct cs_err *err);

#endif
