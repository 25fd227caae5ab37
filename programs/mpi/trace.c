/* compsched-mpi's --trace and --gantt: the measured timeline of a run, in
 * the form the model's `compsched time --trace` writes (cs_trace_write).
 *  - Clocks: before the repetitions rank 0 exchanges CLOCK_ROUNDS
 *    ping-pongs with every other rank in turn and keeps, per rank, the one
 *    of the shortest round trip: the rank's MPI_Wtime at the turn minus
 *    the round's midpoint on rank 0's clock is its offset, half the round
 *    trip bounds its error (Cristian's method).  Every time is moved to
 *    rank 0's clock and to the start of the earliest rank; the offsets and
 *    their bounds are written in the trace, with each rank's
 *    CLOCK_REALTIME minus its MPI_Wtime (Open MPI counts MPI_Wtime from
 *    each process's start, so ranks of one host differ by milliseconds;
 *    their shared CLOCK_REALTIME checks the estimate).
 *  - Each rank's timeline (cs_mpi_timeline) and its messages
 *    (cs_mpi_messages: when each send was posted, when each receive was in
 *    hand) are gathered to rank 0 after the repetition kept; a message's
 *    start and end are not seen by MPI, so the trace gives its posting as
 *    start and its being in hand as end.
 *  - The gather's pieces travel in one Waitall: its interval is in the
 *    trace, its messages are not. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <compsched/compsched.h>
#include <compsched/mpi.h>

#include "cli.h"
#include "output.h"
#include "compsched_mpi.h"

#define CLOCK_ROUNDS 8

void trace_clocks(struct trace_run *tr)
{
	tr->offset = me == 0 ? calloc((size_t)nranks, sizeof(double)) : NULL;
	tr->error = me == 0 ? calloc((size_t)nranks, sizeof(double)) : NULL;
	tr->reference = me == 0 ? calloc((size_t)nranks, sizeof(double)) : NULL;
	if (me == 0 && (!tr->offset || !tr->error || !tr->reference))
		MPI_Abort(MPI_COMM_WORLD, 1);
	/* CLOCK_REALTIME from rank 0's second, so that a double keeps its
	 * nanoseconds; MPI_Wtime read between two readings of it, the closest
	 * pair of a few kept (a rank preempted between them would skew it) */
	struct timespec now;
	clock_gettime(CLOCK_REALTIME, &now);
	long long base = (long long)now.tv_sec;
	MPI_Bcast(&base, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
	double ref = 0, spread = INFINITY;
	for (int k = 0; k < CLOCK_ROUNDS; k++) {
		struct timespec a, b;
		clock_gettime(CLOCK_REALTIME, &a);
		const double w = MPI_Wtime();
		clock_gettime(CLOCK_REALTIME, &b);
		const double ta = (double)(a.tv_sec - base) + 1e-9 * (double)a.tv_nsec;
		const double tb = (double)(b.tv_sec - base) + 1e-9 * (double)b.tv_nsec;
		if (tb - ta < spread) {
			spread = tb - ta;
			ref = 0.5 * (ta + tb) - w;
		}
	}
	MPI_Gather(&ref, 1, MPI_DOUBLE, tr->reference, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
	for (int r = 1; r < nranks; r++) {
		double best = INFINITY;
		for (int k = 0; k < CLOCK_ROUNDS; k++) {
			if (me == 0) {
				double there, t0 = MPI_Wtime();
				MPI_Send(&t0, 1, MPI_DOUBLE, r, 0, MPI_COMM_WORLD);
				MPI_Recv(&there, 1, MPI_DOUBLE, r, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
				const double t1 = MPI_Wtime();
				if (t1 - t0 < best) {
					best = t1 - t0;
					tr->offset[r] = there - 0.5 * (t0 + t1);
					tr->error[r] = 0.5 * (t1 - t0);
				}
			} else if (me == r) {
				double t;
				MPI_Recv(&t, 1, MPI_DOUBLE, 0, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
				t = MPI_Wtime();
				MPI_Send(&t, 1, MPI_DOUBLE, 0, 0, MPI_COMM_WORLD);
			}
		}
	}
}

/* A message as gathered: 4 doubles (stage, peer, bytes, time). */
enum { MSG_DOUBLES = 4 };

static double *pack_messages(const cs_mpi *c, int32_t stages, bool sends, int *count)
{
	size_t n = 0;
	for (int32_t st = 1; st <= stages; st++)
		n += cs_mpi_messages(c, st, sends, NULL, 0);
	double *v = malloc((n ? n : 1) * MSG_DOUBLES * sizeof *v);
	struct cs_mpi_message *m = malloc((n ? n : 1) * sizeof *m);
	if (!v || !m)
		MPI_Abort(MPI_COMM_WORLD, 1);
	size_t k = 0;
	for (int32_t st = 1; st <= stages; st++) {
		const size_t got = cs_mpi_messages(c, st, sends, m, n - k);
		for (size_t i = 0; i < got; i++, k++) {
			v[MSG_DOUBLES * k] = st;
			v[MSG_DOUBLES * k + 1] = m[i].peer;
			v[MSG_DOUBLES * k + 2] = (double)m[i].bytes;
			v[MSG_DOUBLES * k + 3] = m[i].at;
		}
	}
	free(m);
	*count = (int)(k * MSG_DOUBLES);
	return v;
}

/* Every rank's `count` doubles gathered on rank 0 (NULL elsewhere), with
 * each rank's count in *counts and offset in *displs (rank 0). */
static double *gather_doubles(const double *mine, int count, int **counts, int **displs,
                              int *total)
{
	*counts = me == 0 ? malloc((size_t)nranks * sizeof **counts) : NULL;
	*displs = me == 0 ? malloc((size_t)nranks * sizeof **displs) : NULL;
	if (me == 0 && (!*counts || !*displs))
		MPI_Abort(MPI_COMM_WORLD, 1);
	MPI_Gather(&count, 1, MPI_INT, *counts, 1, MPI_INT, 0, MPI_COMM_WORLD);
	double *all = NULL;
	*total = 0;
	if (me == 0) {
		for (int r = 0; r < nranks; r++) {
			(*displs)[r] = *total;
			*total += (*counts)[r];
		}
		all = malloc((size_t)(*total ? *total : 1) * sizeof *all);
		if (!all)
			MPI_Abort(MPI_COMM_WORLD, 1);
	}
	MPI_Gatherv(mine, count, MPI_DOUBLE, all, *counts, *displs, MPI_DOUBLE, 0, MPI_COMM_WORLD);
	return all;
}

static int by_link(const void *a, const void *b)
{
	const struct cs_message_time *x = a, *y = b;
	if (x->stage != y->stage)
		return x->stage < y->stage ? -1 : 1;
	if (x->src != y->src)
		return x->src < y->src ? -1 : 1;
	return (x->dst > y->dst) - (x->dst < y->dst);
}

void trace_keep(struct trace_run *tr, const cs_mpi *c)
{
	int32_t entries;
	const struct cs_rank_time *tl = cs_mpi_timeline(c, &entries);
	tr->stages = entries;
	free(tr->times);
	free(tr->messages);
	tr->times = NULL;
	tr->messages = NULL;
	tr->nmessages = 0;
	struct cs_rank_time *all = me == 0 ? malloc((size_t)nranks * (size_t)entries * sizeof *all)
	                                   : NULL;
	if (me == 0 && !all)
		MPI_Abort(MPI_COMM_WORLD, 1);
	_Static_assert(sizeof(struct cs_rank_time) == 7 * sizeof(double),
	               "a timeline record travels as seven doubles");
	MPI_Gather(tl, entries * 7, MPI_DOUBLE, all, entries * 7, MPI_DOUBLE, 0, MPI_COMM_WORLD);
	int ns, nr, *cs, *ds, *cr, *dr, ts, trr;
	double *s = pack_messages(c, entries - 1, true, &ns);
	double *r = pack_messages(c, entries - 1, false, &nr);
	double *as = gather_doubles(s, ns, &cs, &ds, &ts);
	double *ar = gather_doubles(r, nr, &cr, &dr, &trr);
	free(s);
	free(r);
	if (me == 0) {
		/* rank-major as gathered; the trace wants stage-major, on rank 0's
		 * clock from the earliest start */
		tr->times = malloc((size_t)nranks * (size_t)entries * sizeof *tr->times);
		const size_t nm = (size_t)ts / MSG_DOUBLES, nrcv = (size_t)trr / MSG_DOUBLES;
		tr->messages = malloc((nm ? nm : 1) * sizeof *tr->messages);
		struct cs_message_time *rcv = malloc((nrcv ? nrcv : 1) * sizeof *rcv);
		if (!tr->times || !tr->messages || !rcv)
			MPI_Abort(MPI_COMM_WORLD, 1);
		double t0 = INFINITY;
		for (int q = 0; q < nranks; q++)
			t0 = fmin(t0, all[(size_t)q * (size_t)entries].start - tr->offset[q]);
		tr->makespan = 0;
		for (int q = 0; q < nranks; q++)
			for (int32_t e = 0; e < entries; e++) {
				struct cs_rank_time x = all[(size_t)q * (size_t)entries + (size_t)e];
				const double d = tr->offset[q] + t0;
				x.start -= d;
				x.send_end -= d;
				x.recv_end -= d;
				x.blend_start -= d;
				x.blend_end -= d;
				x.end -= d;
				tr->times[(size_t)e * (size_t)nranks + (size_t)q] = x;
				tr->makespan = fmax(tr->makespan, x.end);
			}
		/* a send (src = its rank) meets its receive (dst = its rank) on
		 * (stage, src, dst): one message a link a stage */
		for (int q = 0; q < nranks; q++) {
			for (int i = ds[q]; i < ds[q] + cs[q]; i += MSG_DOUBLES) {
				struct cs_message_time *m = &tr->messages[i / MSG_DOUBLES];
				*m = (struct cs_message_time){.stage = (int32_t)as[i], .src = q,
				                              .dst = (int32_t)as[i + 1], .bytes = as[i + 2]};
				m->posted = m->start = as[i + 3] - tr->offset[q] - t0;
			}
			for (int i = dr[q]; i < dr[q] + cr[q]; i += MSG_DOUBLES)
				rcv[i / MSG_DOUBLES] = (struct cs_message_time){
					.stage = (int32_t)ar[i], .src = (int32_t)ar[i + 1], .dst = q,
					.usable = ar[i + 3] - tr->offset[q] - t0};
		}
		qsort(tr->messages, nm, sizeof *tr->messages, by_link);
		qsort(rcv, nrcv, sizeof *rcv, by_link);
		size_t k = 0;
		for (size_t i = 0; i < nm; i++) {
			while (k < nrcv && by_link(&rcv[k], &tr->messages[i]) < 0)
				k++;
			/* every send of a stage is some rank's receive (the schedule's
			 * links are both ranks'); a missing one would be a bug */
			if (k == nrcv || by_link(&rcv[k], &tr->messages[i]) != 0)
				MPI_Abort(MPI_COMM_WORLD, 1);
			tr->messages[i].end = tr->messages[i].usable = rcv[k].usable;
		}
		tr->nmessages = (int64_t)nm;
		free(rcv);
	}
	free(all);
	free(as);
	free(ar);
	free(cs);
	free(ds);
	free(cr);
	free(dr);
}

int trace_write(const struct trace_run *tr, const char *title, const char *trace,
                const char *gantt)
{
	int rc = 0;
	if (trace) {
		const struct cs_trace t = {.title = title,
		                           .source = "compsched-mpi: measured with MPI_Wtime, every "
		                                     "rank's clock moved to rank 0's by ping-pong",
		                           .ranks = nranks,
		                           .stages = tr->stages,
		                           .gather = true,
		                           .times = tr->times,
		                           .messages = tr->messages,
		                           .nmessages = tr->nmessages,
		                           .clock_offset = tr->offset,
		                           .clock_error = tr->error,
		                           .clock_reference = tr->reference,
		                           .makespan = tr->makespan};
		rc = write_trace(trace, &t, NULL);
	}
	if (gantt && write_gantt(gantt, title, nranks, tr->stages, tr->times))
		rc = 2;
	return rc;
}

void trace_free(struct trace_run *tr)
{
	free(tr->offset);
	free(tr->error);
	free(tr->reference);
	free(tr->times);
	free(tr->messages);
}
