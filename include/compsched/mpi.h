/* compsched: composite a renderer's images over MPI (libcompsched-mpi).
 *
 * The compositor runs one rank's part of a schedule on a communicator, as
 * IceT's icetCompositeImage() runs its strategies: every rank hands over
 * its premultiplied RGBA partial image and gets back the pieces of the
 * composite the schedule leaves on it; cs_mpi_gather() then collects the
 * whole image on one rank if wanted.  The result is bit for bit the
 * simulator's (cs_simulate) for the same schedule, images and options.
 *
 *   cs_schedule *s;                        (cs_plan, cs_plan_auto, or loaded)
 *   cs_mpi *c;
 *   cs_mpi_create(MPI_COMM_WORLD, s, NULL, &c, &err);
 *   cs_schedule_free(s);                   (the compositor keeps a copy)
 *   for each frame:
 *       render into rgba (height rows of width pixels);
 *       struct cs_mpi_image im = {.pixels = rgba};
 *       cs_mpi_composite(c, &im, &pieces, &npieces, &err);
 *       cs_mpi_gather(c, 0, rank == 0 ? image : NULL, &err);
 *   cs_mpi_free(c);
 *
 * Transport: one message per (sender, receiver) pair and stage, holding
 * the active runs of every range the schedule sends between them; receives
 * are posted before sends, a blend record runs as soon as its last source
 * has arrived, and there is no barrier between stages.  The compositor
 * duplicates the communicator, so its messages never meet the caller's.
 *
 * Collective calls and errors: cs_mpi_create, cs_mpi_composite and
 * cs_mpi_gather are collective over the communicator.  Whatever they find
 * wrong before the exchange starts (a communicator whose size is not the
 * schedule's, a bad image or option, memory) is agreed on by all ranks:
 * every rank returns the same status, and err holds the message of the
 * lowest failing rank ("rank R: ...").  The exchange itself allocates
 * nothing (create reserves every buffer), so the only failure left there
 * is an MPI error.  Under the communicator's default error handler
 * (MPI_ERRORS_ARE_FATAL) MPI aborts the job; under MPI_ERRORS_RETURN the
 * call returns CS_EIO on the ranks that saw the error while their partners
 * may wait forever in a receive, so the caller must MPI_Abort.
 *
 * Ownership: the caller owns the schedule, the image and err; the
 * compositor copies what it needs of the schedule in cs_mpi_create and
 * keeps no pointer to it.  The cs_mpi object belongs to the caller, who
 * frees it with cs_mpi_free() (NULL accepted; not collective, but call it
 * before MPI_Finalize).  The pieces returned by cs_mpi_composite and the
 * timings of cs_mpi_stage_times point into the compositor and stay valid
 * until the next cs_mpi_composite or cs_mpi_free.  No global state: any
 * number of compositors may coexist, on any communicators. */
#ifndef COMPSCHED_MPI_H
#define COMPSCHED_MPI_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <mpi.h>

#include <compsched/cost.h>
#include <compsched/network.h>
#include <compsched/schedule.h>
#include <compsched/simulate.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(CS_BUILDING_MPI_LIBRARY)
#define CS_MPI_API __attribute__((visibility("default")))
#else
#define CS_MPI_API
#endif

typedef struct cs_mpi cs_mpi;

/* How the compositor stores, sends and blends pixels: the simulator's
 * options of the same names (struct cs_sim_options), with the same
 * meaning and defaults (rgba32f, exact). */
struct cs_mpi_options {
	enum cs_format format;
	double blank_alpha;
	double opaque_alpha;
	bool dense;
};

CS_MPI_API struct cs_mpi_options cs_mpi_options_default(void);

/* Make rank r's compositor (collective).  s is the whole schedule, the same
 * on every rank, or this rank's slice of it (cs_schedule_slice), which is
 * all a rank needs; options NULL means the defaults.  The schedule must
 * have as many ranks as comm.  On failure *out is NULL on every rank. */
CS_MPI_API enum cs_status cs_mpi_create(MPI_Comm comm, const cs_schedule *s,
                                        const struct cs_mpi_options *options, cs_mpi **out,
                                        struct cs_err *err);
CS_MPI_API void cs_mpi_free(cs_mpi *c);

/* A rank's partial image: the schedule's width x height pixels of 4
 * premultiplied channels, row 0 first (pixel index y * width + x, as the
 * schedule's ranges count them).
 *  - format: how the pixels are stored: CS_RGBA32F (float), CS_RGBA16F
 *    (uint16_t binary16) or CS_RGBA8 (uint8_t unorm); it need not be the
 *    compositor's format (converted as the simulator converts float32);
 *  - stride: pixels from one row's start to the next (0 = width);
 *  - rectangle true: only [x0, x1) x [y0, y1) holds pixels the renderer
 *    wrote, as IceT's valid-pixels viewport (it may be empty); pixels
 *    outside it are blank and never read.  false (the default): the whole
 *    image.
 * Inside the rectangle a pixel is blank when its alpha is 0 (or below the
 * blank_alpha option); blank pixels are neither sent nor blended.  The
 * compositor reads the image during cs_mpi_composite only (in place when
 * it is in the storage format with rows back to back, so no copy is made),
 * never writes it, and keeps no pointer to it once the call returns.  Float
 * alphas must lie in [0, 1]: a NaN or an alpha outside it is refused with
 * the rank and pixel (colour channels are not checked). */
struct cs_mpi_image {
	enum cs_format format;
	const void *pixels;
	int64_t stride;
	bool rectangle;
	int64_t x0, y0, x1, y1;
};

/* One piece of the composite a rank holds: pixels [begin, end) of the
 * image (row-major), as 4 (end - begin) floats, blank pixels zero. */
struct cs_mpi_piece {
	int64_t begin, end;
	const float *rgba;
};

/* Composite this frame (collective).  On success *pieces and *count are
 * this rank's final pieces in begin order (count 0 on a rank that ends
 * with none, as all but one rank of the tree algorithm).  Every call,
 * the first included, works in the buffers cs_mpi_create reserved and
 * allocates nothing (cs_mpi_allocations counts, for the tests). */
CS_MPI_API enum cs_status cs_mpi_composite(cs_mpi *c, const struct cs_mpi_image *image,
                                           const struct cs_mpi_piece **pieces, size_t *count,
                                           struct cs_err *err);

/* Collect the last composite on root (collective): image, on root only,
 * holds width x height x 4 floats (row-major, no stride) and receives every
 * piece; other ranks pass NULL.  Pixels no piece covers are left as they
 * were. */
CS_MPI_API enum cs_status cs_mpi_gather(cs_mpi *c, int root, float *image, struct cs_err *err);

/* What this rank did in one stage of the last composite. */
struct cs_mpi_stage_time {
	double exchange;  /* seconds: posting, packing and waiting for messages */
	double blend;     /* seconds in blend records */
	int64_t bytes_sent, pixels_sent, bytes_received, messages_sent;
};

/* This rank's figures of the last composite: per stage (*stages entries,
 * the schedule's stage count), the time the call spent taking in the
 * image (copy, scan for active pixels, conversion) and that of the last
 * gather.  Timed with MPI_Wtime. */
CS_MPI_API const struct cs_mpi_stage_time *cs_mpi_stage_times(const cs_mpi *c, int32_t *stages);
CS_MPI_API double cs_mpi_load_time(const cs_mpi *c);
/* This rank's timeline of the last cs_mpi_composite and cs_mpi_gather, in
 * MPI_Wtime seconds of this rank's own clock: *entries = stages + 1
 * records, the stages then the gather, with the fields of the network
 * model's records (network.h): entered, sends done (MPI's Waitall on them
 * returned: it tells when all are done, not each), last receive in hand,
 * first blend record started and last done, seconds blending, left.  A
 * stage without sends, receives or blends has those times at its start.
 * Points into c; valid until the next composite. */
CS_MPI_API const struct cs_rank_time *cs_mpi_timeline(const cs_mpi *c, int32_t *entries);
/* One message of the last composite as this rank saw it: the peer, the
 * bytes on the wire, and when it was posted (a send) or in hand (a
 * receive), MPI_Wtime seconds. */
struct cs_mpi_message {
	int32_t peer;
	int64_t bytes;
	double at;
};
/* This rank's sends (or receives) of one stage (1..stages) of the last
 * composite, one a peer, in the compositor's order: their count, and the
 * first cap of them copied to out. */
CS_MPI_API size_t cs_mpi_messages(const cs_mpi *c, int32_t stage, bool sends,
                                  struct cs_mpi_message *out, size_t cap);
CS_MPI_API double cs_mpi_gather_time(const cs_mpi *c);

/* Buffer (re)allocations made by the last cs_mpi_composite or
 * cs_mpi_gather call on this rank (of the blend scratch and run lists the
 * calls could grow): 0 unless the reservation missed a case, a bug. */
CS_MPI_API int64_t cs_mpi_allocations(const cs_mpi *c);

/* Measure this machine's cost-model rates (collective): latency and
 * bandwidth by a ping-pong between ranks 0 and 1 (8 bytes and 4 MiB), the
 * blend rate by two-source blend records in the format on rank 0; every
 * rank gets the figures.  With one rank, latency and bandwidth are left
 * as *net holds them (*measured_net false). */
CS_MPI_API enum cs_status cs_mpi_calibrate(MPI_Comm comm, enum cs_format format,
                                           struct cs_net *net, bool *measured_net,
                                           struct cs_err *err);

/* Bytes of input per second this rank's core blends in records of
 * `sources` dense sources of 2^20 pixels in the format (the compositor's
 * kernel, best of 7; cs_mpi_calibrate's B_blend is sources = 2).  Local,
 * not collective.  The kernel folds k sources in k - 1 two-source joins,
 * so the rate per input byte falls with k, and a platform's blend_cost =
 * joins charges 2 (k - 1) / k times the two-source cost (docs/network.md).
 * 0 when out of memory, for sources outside 2..CS_MPI_BLEND_RATE_MAX_SOURCES
 * or an unknown format. */
#define CS_MPI_BLEND_RATE_MAX_SOURCES 16
CS_MPI_API double cs_mpi_blend_rate(enum cs_format format, uint32_t sources);

#ifdef __cplusplus
}
#endif

#endif
