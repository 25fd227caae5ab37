/* compsched: what a schedule sends for one scene.
 *
 * The network model times a schedule's messages at their dense size unless
 * it is given a traffic: per link (all that one stage sends from one rank
 * to another, one message on the wire as libcompsched-mpi sends it) the
 * runs, active pixels and bytes on the wire (a 64-bit run count, 8 bytes a
 * run, the active pixels in the storage format: kernel.h's cs__wire_bytes,
 * the definition the MPI compositor sends by), and per blend record the
 * pixels that entered it.  cs_traffic_compute() finds them by the
 * simulator's pass over the images (in windows, as cs_simulate() does,
 * without the composite or the float64 reference, and carrying the active
 * pixels' runs alone where their values cannot change the counts: every
 * case but an opaque cut, opaque_alpha > 0), so the numbers are those
 * compsched-mpi's byte counters show for the same schedule, images, format
 * and thresholds.
 *
 * Links are in the network model's order: by stage, sender, then receiver
 * in the sender's program; blend records by stage and their place in
 * cs_schedule_blends().  A traffic belongs to one schedule: cs_traffic_read
 * checks a file's counts and every row's identity against the schedule it
 * is given.
 *
 * Ownership: cs_traffic_compute() and cs_traffic_read() hand the caller a
 * new traffic, released with cs_traffic_free() (NULL accepted).  Neither
 * keeps the schedule or the layers.  The arrays the accessors return point
 * into the traffic and live as long as it does. */
#ifndef COMPSCHED_TRAFFIC_H
#define COMPSCHED_TRAFFIC_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <compsched/schedule.h>
#include <compsched/simulate.h>
#include <compsched/status.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct cs_traffic cs_traffic;

/* One link: stage 1..stages, src sends dst the ranges [begin, end) of the
 * schedule (its messages', first begin to last end) as one message of
 * `bytes` bytes: `runs` runs holding `pixels` active pixels.  A link whose
 * pixels are all blank is its 8-byte run count alone. */
struct cs_link_traffic {
	int32_t stage, src, dst;
	int64_t begin, end;
	int64_t runs, pixels, bytes;
};

/* One blend record: `pixels` pixels entered it (each source's active
 * pixels in the record's range; the cost model's p_blend, dense
 * (end - begin) x sources). */
struct cs_blend_traffic {
	int32_t stage, rank;
	int64_t begin, end;
	int64_t pixels;
};

/* The traffic of schedule s on the layers (as cs_simulate() would run it:
 * format, thresholds, dense, window and budget of opt; sequential is
 * ignored).  opt NULL: cs_sim_options_default(). */
CS_API enum cs_status cs_traffic_compute(const cs_schedule *s, cs_layers *layers,
                                         const struct cs_sim_options *opt, cs_traffic **out,
                                         struct cs_err *err);
CS_API void cs_traffic_free(cs_traffic *t);

CS_API const struct cs_link_traffic *cs_traffic_links(const cs_traffic *t, size_t *count);
CS_API const struct cs_blend_traffic *cs_traffic_blends(const cs_traffic *t, size_t *count);
/* Beside cs_traffic_blends, record by record: the runs of active pixels
 * its sources bring into its range (each source's runs clipped to it;
 * what a platform's blend_run_cost charges), -1 where a traffic file
 * written before this count was read.  Owned by t; *count is the
 * records'. */
CS_API const int64_t *cs_traffic_blend_runs(const cs_traffic *t, size_t *count);
/* The storage format's bytes per pixel the traffic was counted in. */
CS_API size_t cs_traffic_bytes_per_pixel(const cs_traffic *t);
/* All links' bytes, and the schedule's dense bytes (every pixel of every
 * message at the format's size, no header), for the same links. */
CS_API int64_t cs_traffic_total_bytes(const cs_traffic *t);
CS_API int64_t cs_traffic_dense_bytes(const cs_traffic *t);

/* As TSV (docs/network.md, "Traffic"): comment lines naming the schedule
 * and the source (a caller's free text, may be NULL), a header, then a row
 * per link and per blend record.  False when the stream fails. */
CS_API bool cs_traffic_write(const cs_traffic *t, const char *source, FILE *f);
/* A file cs_traffic_write wrote, for schedule s: the counts and each row's
 * stage, ranks and range must be the schedule's.  Errors name the file and
 * line ("traffic.tsv:12: ..."). */
CS_API enum cs_status cs_traffic_read(const cs_schedule *s, const char *path, cs_traffic **out,
                                      struct cs_err *err);

#ifdef __cplusplus
}
#endif
#endif
