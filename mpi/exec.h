/* compsched-mpi's engine: one rank's part of a schedule on an MPI
 * communicator, with the simulator's per-rank step (simulator/step.h), so a
 * schedule executed here gives the simulator's image bit for bit.  Only the
 * transport differs: one message per (sender, receiver) pair and stage,
 * holding every range the schedule sends between them in begin order,
 * packed as a run count, the runs, and their pixels; receives are posted
 * before the sends, and each blend record runs as soon as all of its
 * sources have arrived.  There is no barrier between stages: tags keep the
 * stages apart.
 *
 * Ownership: the caller keeps the schedule and layers; struct exec_result
 * is the caller's, and its image (rank 0 only) must be freed with free(). */
#ifndef COMPSCHED_MPI_EXEC_H
#define COMPSCHED_MPI_EXEC_H

#include <mpi.h>

#include <compsched/compsched.h>

struct exec_options {
	enum cs_format format;
	double blank_alpha, opaque_alpha; /* the simulator's skip thresholds */
	bool dense;
};

/* This rank's figures for one stage. */
struct exec_stage {
	double t_exchange, t_blend; /* seconds: waiting and packing, blending */
	int64_t sent_bytes, sent_pixels, recv_bytes, messages;
};

struct exec_result {
	float *image;              /* rank 0: the P x 4 float32 result; else NULL */
	struct exec_stage *stages; /* cs_schedule_stages() entries */
	double t_gather;
};

/* Check up front what would stop the run on any rank (sizes beyond MPI's
 * int counts, 32-bit run offsets); CS_OK or CS_ELIMIT with err set. */
enum cs_status exec_check(const cs_schedule *s, enum cs_format f, struct cs_err *err);

/* This rank's executor: its buffers live as long as it does, so repeated
 * runs (timing) reuse them.  s is this rank's slice (cs_schedule_slice) or
 * the whole schedule; gather_from, on the rank that gathers (0), the whole
 * schedule, whose final pieces it collects (NULL elsewhere, or when s is
 * whole).  It keeps pointers to s, gather_from and layers, which must
 * outlive it.  exec_free() accepts NULL. */
struct exec;
enum cs_status exec_new(MPI_Comm comm, const cs_schedule *s, const cs_schedule *gather_from,
                        cs_layers *layers, const struct exec_options *o, struct exec **out,
                        struct cs_err *err);
void exec_free(struct exec *x);

/* Load this rank's partial image and execute its part.  A failure (out of
 * memory, an MPI call failing) fills err and returns non-zero; the other
 * ranks may then be blocked in a receive, so the caller aborts the
 * communicator. */
enum cs_status exec_run(struct exec *x, struct exec_result *out, struct cs_err *err);
void exec_result_free(struct exec_result *r);

#endif
