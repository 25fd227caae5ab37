/* compsched-mpi's own header: what its files share (main.c parses and
 * dispatches; job.c makes the schedule and scatters its slices; calibrate.c
 * measures the machine; run.c runs one schedule; bench.c races them against
 * MPI_Reduce_scatter).  The program's, not installed. */
#ifndef COMPSCHED_MPI_PROGRAM_H
#define COMPSCHED_MPI_PROGRAM_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include <compsched/compsched.h>
#include <compsched/mpi.h>

/* This rank and the job's rank count (MPI_COMM_WORLD), set by main(). */
extern int me, nranks;

/* calibrate --sizes takes at most this many sizes */
#define CS_MPI_MAX_SIZES 64

struct args {
	const char *mode; /* NULL: run */
	const char *file, *algorithm, *pixels, *k, *k_rule, *scene, *images, *format, *output,
		*report, *stages, *algs, *trace, *gantt;
	uint64_t seed;
	double coverage, blank, opaque;
	bool clamp, dense, calibrate, help;
	int repeat;
	/* calibrate --sizes: message sizes in bytes, and --rounds */
	int sizes[CS_MPI_MAX_SIZES];
	int nsizes, rounds;
	struct cs_net net;
	/* parsed: -p (when given), --k, --k-rule */
	int64_t w, h;
	int32_t k_given[CS_RADIX_K_MAX_FACTORS];
	size_t nk;
	enum cs_k_rule rule;
};

/* The schedule of a run, as every rank holds it: rank 0 makes and checks
 * the whole schedule (plans or loads it), cuts each rank's slice and
 * scatters them, one MPI_Scatterv of their JSON, which each rank loads (and
 * so validates as a slice); the visibility order, which the scenes need,
 * is broadcast.  No other rank holds the whole schedule. */
struct job {
	cs_schedule *whole; /* rank 0 only */
	cs_schedule *mine;  /* this rank's slice */
	int32_t *order;     /* the visibility order, N ranks */
};

struct timing {
	double total;                 /* max over ranks of the rank's compositing time */
	double *ex, *bl;              /* per stage, max over ranks */
	int64_t *bytes, *messages;    /* per stage, summed over ranks */
	/* rank 0: per rank, of the fastest repetition: exchange, blend, gather,
	 * taking in the image (4 per rank) */
	double *rank;
};

/* --trace, --gantt (trace.c): the clocks' offsets against rank 0's and
 * the repetition kept, every rank's timeline and messages on rank 0's
 * clock from the earliest start (rank 0 holds them). */
struct trace_run {
	double *offset, *error;        /* per rank (rank 0) */
	double *reference;             /* per rank: CLOCK_REALTIME - MPI_Wtime (rank 0) */
	struct cs_rank_time *times;    /* stages x ranks, stage-major */
	int32_t stages;                /* the schedule's and the gather */
	struct cs_message_time *messages;
	int64_t nmessages;
	double makespan;
};
/* Collective: the ping-pongs that measure the offsets. */
void trace_clocks(struct trace_run *tr);
/* Collective: gather c's last composite and gather to rank 0. */
void trace_keep(struct trace_run *tr, const cs_mpi *c);
/* Rank 0: write what was kept; 0, or 2 after saying why on stderr. */
int trace_write(const struct trace_run *tr, const char *title, const char *trace,
                const char *gantt);
void trace_free(struct trace_run *tr);

/* Fill err with status st and the message; returns st (main.c). */
enum cs_status say(struct cs_err *err, enum cs_status st, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));
/* All ranks agree on a status; rank 0 prints the first failing rank's
 * message once (msg NULL: the rank printed it already).  The exit code, 0
 * when every rank is fine (main.c). */
int agree(int rc, const char *msg);
/* A failure during the exchange: print and abort the job (main.c). */
_Noreturn void die(const struct cs_err *err);
/* A failure every rank has agreed on (a collective call's): rank 0 prints
 * it, every rank ends with status 2 without aborting (main.c). */
_Noreturn void leave(const struct cs_err *err);

/* job.c */
enum cs_status make_layers(const struct args *a, const cs_schedule *s, const int32_t *order,
                           cs_layers **l, struct cs_err *err);
void job_free(struct job *j);
int get_job(const struct args *a, const char *alg, const struct cs_net *net, struct job *j,
            struct cs_err *err);

/* calibrate.c */
void calibrate(enum cs_format fmt, struct cs_net *net, bool *measured_net);
int alltoall_share(int bytes);
/* calibrate's exchange patterns (calibrate.c, exchange_rate) */
enum xpattern { X_PAIRS, X_ONE_WAY, X_ALL_TO_ALL };
double exchange_rate(int bytes, enum xpattern pattern, int rounds);
int exchange_sizes(const int *sizes, int nsizes, int rounds);
bool progress_overlap(int bytes, int rounds, double *alone, double *computing, double *overlap);
double copy_rate(size_t bpp);
double blend_rate_of(enum cs_format fmt, uint32_t sources);
double blend_rate_all(enum cs_format fmt);

/* run.c */
float *render(cs_layers *l, struct cs_mpi_image *out);
/* Composite `repeat` times, each gathered on rank 0; the fastest
 * repetition's figures into *best (rank 0), the image into *image. */
void execute(const struct job *j, const struct cs_mpi_image *im, const struct cs_mpi_options *o,
             int repeat, struct timing *best, float **image, struct trace_run *trace);
void timing_free(struct timing *t);
void predict_stage(const cs_cost *c, int32_t i, const struct cs_net *net, size_t bpp, double *ex,
                   double *bl);
int run_mode(const struct args *a, struct cs_mpi_options *o);

/* bench.c */
int bench_mode(const struct args *a, struct cs_mpi_options *o);

#endif
