/* The compositing kernel, the per-rank step shared by every transport and
 * defined here only: pixel formats and their conversions, the over
 * operator, sparse (run-length) spans, packing a message from a rank's held
 * data, and executing one blend record.  The simulator supplies sources from
 * its in-memory copies of messages; an MPI executor supplies them from its
 * receive buffers.  Nothing here knows about windows, ranks or stages.
 * Not installed.  The simulator and the network model call it inside
 * libcompsched; libcompsched-mpi calls the functions marked CS_PRIVATE
 * (the private tier, core.h) in libcompsched.so. */
#ifndef COMPSCHED_KERNEL_H
#define COMPSCHED_KERNEL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <compsched/simulate.h>

#include "core.h"

/* The active-pixel rule, the one place a pixel is judged blank: it takes
 * part (is sent and blended) when its alpha is above zero, or, given a
 * threshold eps > 0 (--blank-alpha), at least eps.  Colour is premultiplied
 * and at most alpha (the readers refuse or clamp anything else), so alpha
 * alone decides. */
static inline bool cs__pixel_active(float alpha, float eps)
{
	return eps > 0 ? alpha >= eps : alpha > 0;
}

/* The over step's cut (--opaque-alpha): a front alpha at or above the value
 * returned keeps the front pixel as it is; 2, above every alpha, when no
 * cut is asked for. */
static inline float cs__opaque_cut(double opaque_alpha)
{
	return opaque_alpha > 0 ? (float)(1.0 - opaque_alpha) : 2.0f;
}

/* An active run [b, e) of pixel offsets inside a buffer (a window, or a
 * rank's whole image for a transport that does not window).  Run lists are
 * sorted, disjoint and never adjacent (adjacent runs are merged), as in
 * IceT's sparse images, where a run-length pair replaces a blank stretch. */
struct cs_run {
	uint32_t b, e;
};
_Static_assert(sizeof(struct cs_run) == 8, "a run is two 32-bit offsets on the wire");

/* Bytes of run-length header a sparse message carries per run: two 32-bit
 * offsets (IceT's run-length pairs, a blank and an active count, are the
 * same size). */
#define CS_RUN_HEADER_BYTES 8

/* A message on the wire, as compsched-mpi sends it, one a link (all that a
 * stage sends from one rank to another): a 64-bit run count, the runs, then
 * their active pixels in the storage format.  The one definition of a
 * message's size; cs__run_bytes is what a piece of one adds (its runs and
 * pixels, without the count). */
#define CS_WIRE_COUNT_BYTES 8
static inline int64_t cs__run_bytes(int64_t runs, int64_t pixels, size_t bpp)
{
	return runs * CS_RUN_HEADER_BYTES + pixels * (int64_t)bpp;
}
static inline int64_t cs__wire_bytes(int64_t runs, int64_t pixels, size_t bpp)
{
	return CS_WIRE_COUNT_BYTES + cs__run_bytes(runs, pixels, bpp);
}

/* A message whose pixels lie in at most this many runs of its sender's
 * held data, and which no record of its sender's stage writes into while
 * it is in flight, is sent from where its pixels are (a datatype of the
 * header and the spans); any other is packed first, one copy of all its
 * bytes on the sender's core: the first of the three copies a
 * shared-memory transport without a single-copy mechanism makes (pack,
 * into the shared segment, out of it).  Beyond this many runs a datatype
 * of many small blocks costs Open MPI's convertor more than the copy.
 * compsched-mpi decides so (mpi/compositor.c) and the network model
 * charges the copy where it does (network/run.c, the platform's
 * copy_rate). */
#define CS_IN_PLACE_RUNS 16
static inline bool cs__wire_packed(int64_t runs, bool in_place)
{
	return !in_place || runs > CS_IN_PLACE_RUNS;
}
/* Whether the ranges [b0, e0) and [b1, e1) share a pixel: a message that
 * meets one of its sender's records of the stage is not in place. */
static inline bool cs__ranges_meet(int64_t b0, int64_t e0, int64_t b1, int64_t e1)
{
	return b0 < e1 && b1 < e0;
}

struct cs_runs {
	struct cs_run *v;
	size_t n, cap;
};

struct cs_bytes {
	uint8_t *v;
	size_t n, cap;
};

CS_PRIVATE bool cs__runs_reserve(struct cs_runs *r, size_t cap);
CS_PRIVATE void cs__runs_free(struct cs_runs *r);
bool cs__bytes_reserve(struct cs_bytes *b, size_t cap);
void cs__bytes_free(struct cs_bytes *b);

/* Append [b, e) to a run list, merging with the last run when adjacent.
 * Capacity must have been reserved. */
static inline void cs__runs_append(struct cs_runs *r, uint32_t b, uint32_t e)
{
	if (r->n && r->v[r->n - 1].e == b)
		r->v[r->n - 1].e = e;
	else
		r->v[r->n++] = (struct cs_run){b, e};
}

/* A source of a blend: active runs and their pixels, in the storage format.
 * dense: the pixels of offset x are at data + x * bpp (a rank's own buffer);
 * packed: the pixels of the runs follow one another from data (a message). */
struct cs_source {
	const struct cs_run *runs;
	size_t nruns;
	const uint8_t *data;
	bool packed;
};

/* Format conversions of n pixels (4 channels each). */
CS_PRIVATE void cs__decode(enum cs_format f, float *out, const uint8_t *in, size_t n);
CS_PRIVATE void cs__encode(enum cs_format f, uint8_t *out, const float *in, size_t n);
uint16_t cs__float_to_half(float x);
CS_PRIVATE float cs__half_to_float(uint16_t h);

/* front over back for n float32 pixels into out; out may be front or back
 * itself (element-wise).  With opaque < 1 (the threshold 1 - epsilon), a
 * pixel whose front alpha is >= opaque keeps the front value. */
void cs__over(float *out, const float *front, const float *back, size_t n);
void cs__over_cut(float *out, const float *front, const float *back, size_t n, float opaque);

/* Pack the active pixels of a dense buffer within [b, e) as a message:
 * the clipped runs are appended to *out_runs and their pixels to *out_data
 * (both grown as needed).  Returns the active pixel count, -1 when out of
 * memory. */
int64_t cs__pack(size_t bpp, const struct cs_run *runs, size_t nruns, const uint8_t *dense,
                 uint32_t b, uint32_t e, struct cs_runs *out_runs, struct cs_bytes *out_data);

/* Index of the first run of a sorted list that ends after x. */
CS_PRIVATE size_t cs__runs_seek(const struct cs_run *runs, size_t nruns, uint32_t x);

/* What a blend did: pixels entering it (each source's active pixels), and
 * over operations performed. */
struct cs_blend_count {
	int64_t in_pixels, over_ops;
};

/* Scratch a blend needs; reused across calls so the hot loop allocates
 * nothing once warm.  A record of three or more sources is folded one tile
 * of CS_TILE pixels at a time, as a balanced tree (cs__blend), so its
 * scratch grows with the tree's depth, not with the record's pixels. */
#define CS_TILE 1024
struct cs_walk;
struct cs_blend_scratch {
	float *buf;           /* nbuf tiles of CS_TILE float32 RGBA pixels */
	struct cs_run **runs; /* nbuf + 1 run lists of CS_TILE / 2 + 1 runs */
	size_t nbuf;
	float *tmp;             /* decode space for two chunks */
	struct cs_walk *walks;  /* one per source */
	uint32_t *live;         /* the sources holding pixels in a tile */
	size_t walk_cap;
};
CS_PRIVATE void cs__blend_scratch_free(struct cs_blend_scratch *s);
/* Room for records of up to `sources` sources, touched once; false when out
 * of memory. */
CS_PRIVATE bool cs__blend_scratch_reserve(struct cs_blend_scratch *s, size_t sources);
/* Grows whenever the scratch does: an executor's count of allocations. */
static inline size_t cs__blend_scratch_size(const struct cs_blend_scratch *s)
{
	return s->nbuf + s->walk_cap + (s->tmp != NULL);
}

/* Execute one blend record over [b, e): fold sources[0..k) (front to back)
 * as a balanced tree in visibility order, the first p sources (p the
 * largest power of two below k) as a tree over the rest as a tree: adjacent
 * pairs, then pairs of pairs ((s0 over s1) over (s2 over s3) for four,
 * ((s0 s1)(s2 s3)) s4 for five, ((s0 s1)(s2 s3)) ((s4 s5) s6) for seven),
 * skipping blank pixels of any source, in float32, and round once into the storage
 * format at out (a dense buffer indexed by offset, which may be the data of
 * a dense source: every source is read before the first write to out).
 * Two and three sources fold as a chain does.  The result per pixel does
 * not depend on [b, e), so any split of a record gives the same bits.  The
 * result's runs replace nothing: they are appended to *out_runs.  Returns
 * CS_ENOMEM or CS_OK. */
CS_PRIVATE enum cs_status cs__blend(enum cs_format f, const struct cs_source *sources, size_t k, uint32_t b,
                         uint32_t e, uint8_t *out, struct cs_runs *out_runs, float opaque,
                         struct cs_blend_scratch *scratch, struct cs_blend_count *count);
/* cs__blend into a buffer that starts at offset origin (<= b): offset x's
 * pixel at out + (x - origin) x bpp, so a record can be written where its
 * result will be kept (the simulator's pools) rather than copied there. */
enum cs_status cs__blend_at(enum cs_format f, const struct cs_source *sources, size_t k,
                            uint32_t b, uint32_t e, uint8_t *out, uint32_t origin,
                            struct cs_runs *out_runs, float opaque,
                            struct cs_blend_scratch *scratch, struct cs_blend_count *count);

/* What cs__blend appends to *out_runs and adds to *count, without the
 * pixels: with no opaque cut (opaque >= 1) its result's runs are the union
 * of the sources' runs within [b, e), merged where they touch, every source
 * pixel there enters it once, and each over joins two of them (the
 * overlaps).  With a cut the tree stops reading sources behind saturated
 * chunks, so the counts depend on the pixels: use cs__blend.  tmp is the
 * caller's scratch.  The traffic pass (cs_traffic_compute) needs only
 * these.  Returns CS_ENOMEM or CS_OK. */
enum cs_status cs__blend_runs(const struct cs_source *sources, size_t k, uint32_t b, uint32_t e,
                              struct cs_runs *out_runs, struct cs_runs *tmp,
                              struct cs_blend_count *count);

#endif /* COMPSCHED_KERNEL_H */
