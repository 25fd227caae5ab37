/* compsched: image files.
 *
 * .npy (NumPy's format, versions 1.0 to 3.0) holds RGBA images of shape
 * (H, W, 4), little endian: written as float32 in C order (the simulator's
 * result), read also as float64 and in Fortran order, as numpy writes them
 * by default (the simulator's partial images).  PNG output, for looking at
 * results, is libcompsched-diagram's (diagram.h).
 *
 * Ownership: the caller owns the FILE and the pixel buffers; these functions
 * neither close the FILE nor keep any pointer. */
#ifndef COMPSCHED_IMAGE_H
#define COMPSCHED_IMAGE_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include <compsched/status.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Write width x height float32 RGBA pixels as a version 1.0 .npy file. */
CS_API enum cs_status cs_npy_write(FILE *f, const float *rgba, int64_t width, int64_t height,
                                   struct cs_err *err);

/* What an .npy header says of an (H, W, 4) array of little-endian float32
 * or float64 ('<f4', '<f8'), in C or Fortran order: what numpy writes by
 * default for float32 or float64 images, transposed ones included. */
struct cs_npy_info {
	int64_t width, height;
	int64_t data_offset;  /* where the elements start */
	int element_bytes;    /* 4 or 8 */
	bool fortran_order;
};
CS_API enum cs_status cs_npy_info(FILE *f, const char *name, struct cs_npy_info *info,
                                  struct cs_err *err);

/* Parse the header of an .npy file that must hold float32 (H, W, 4) in C
 * order (a file whose pixels are read in place); on success *data_offset
 * is where the pixels start.  name labels the messages. */
CS_API enum cs_status cs_npy_header(FILE *f, const char *name, int64_t *width, int64_t *height,
                                    int64_t *data_offset, struct cs_err *err);

/* Read a whole RGBA .npy image from f (from its current position, a header
 * first) into a new float32 C-order buffer the caller frees with free():
 * float64 is rounded to float32 and Fortran order transposed, once.  A
 * shape the file's remaining bytes cannot fill is refused before
 * allocating.  name labels the messages.  The FILE stays the caller's. */
CS_API enum cs_status cs_npy_read(FILE *f, const char *name, float **rgba, int64_t *width,
                                  int64_t *height, struct cs_err *err);

/* cs_npy_read() of the file at path. */
CS_API enum cs_status cs_npy_load(const char *path, float **rgba, int64_t *width,
                                  int64_t *height, struct cs_err *err);

#ifdef __cplusplus
}
#endif
#endif
