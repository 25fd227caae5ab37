/* compsched-mpi calibrate: the cost model's rates (cs_mpi_calibrate) and
 * the node's aggregate exchange rates a platform file takes; with --sizes,
 * those exchanges against the message's size. */
#include <errno.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <compsched/compsched.h>
#include <compsched/mpi.h>

#include "cli.h"
#include "output.h"
#include "compsched_mpi.h"

void calibrate(enum cs_format fmt, struct cs_net *net, bool *measured_net)
{
	struct cs_err err;
	if (cs_mpi_calibrate(MPI_COMM_WORLD, fmt, net, measured_net, &err) != CS_OK)
		die(&err);
}

/* Bytes one core copies per second, as the compositor packs a message
 * that is not sent in place (kernel.h's cs__wire_packed): rank 0 copies
 * 2^20 pixels of the format (the blend micro-benchmark's size), best of
 * 7, while the others wait; every rank gets rank 0's figure, 0 when out of
 * memory.  A platform's copy_rate. */
double copy_rate(size_t bpp)
{
	const size_t n = ((size_t)1 << 20) * bpp;
	double rate = 0;
	if (me == 0) {
		char *a = malloc(n), *b = malloc(n);
		if (a && b) {
			memset(a, 1, n);
			memset(b, 0, n);
			double best = INFINITY;
			for (int rep = 0; rep < 7; rep++) {
				const double t0 = MPI_Wtime();
				memcpy(b, a, n);
				/* the copy must happen: its result is read */
				if (b[n - 1] != 1)
					break;
				const double t = MPI_Wtime() - t0;
				best = t < best ? t : best;
			}
			rate = isfinite(best) && best > 0 ? (double)n / best : 0;
		}
		free(a);
		free(b);
	}
	MPI_Bcast(&rate, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
	return rate;
}

/* Rank 0's cs_mpi_blend_rate of records of `sources` dense sources while
 * the others wait, as calibrate's B_blend is measured; every rank gets it
 * (0 when out of memory). */
double blend_rate_of(enum cs_format fmt, uint32_t sources)
{
	double rate = me == 0 ? cs_mpi_blend_rate(fmt, sources) : 0;
	MPI_Bcast(&rate, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
	return rate;
}

/* Every rank's cs_mpi_blend_rate of two-source records at once, summed:
 * the node's cores computing together.  Two cores that share nothing give
 * twice one rank's B_blend; cores that share a cache or the memory's
 * bandwidth may give less (BENCHMARKS.md, "Two kinds of round": on this
 * VM not in cache).  What it means needs the ranks not to outnumber
 * the cores (each rank's best of 7 is then one rank a core); 0 when a rank
 * is out of memory. */
double blend_rate_all(enum cs_format fmt)
{
	MPI_Barrier(MPI_COMM_WORLD);
	double mine = cs_mpi_blend_rate(fmt, 2), sum = 0, least = 0;
	MPI_Allreduce(&mine, &sum, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
	MPI_Allreduce(&mine, &least, 1, MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD);
	return least > 0 ? sum : 0;
}

/* The bytes a rank sends each other rank in calibrate's all-to-all: its
 * `bytes` split among the others, at least one. */
int alltoall_share(int bytes)
{
	return bytes / (nranks - 1) > 0 ? bytes / (nranks - 1) : 1;
}

/* The node's aggregate shared-memory rate when all the job's ranks move
 * data at once (the `here` platform's loopback_by_ranks, docs/network.md),
 * in one of two patterns: in pairs, ranks 2i and 2i+1 exchange `bytes`
 * each way, every pair at the same time (an odd last rank waits, as a rank
 * without a partner in a stage does); all to all, every rank sends
 * bytes / (N - 1) to each other rank at once, destinations staggered
 * (rank + k), as a one-round direct send does.  `rounds` rounds after 2
 * to warm up; bytes received by all ranks per second of the slowest rank.  With
 * -p, `bytes` is half the image, so that a rank's two buffers are an
 * image's size, as its data is in the composite (the rate depends on how
 * much memory the copies touch, through the caches).  0 with one rank; -1
 * when out of memory (every rank knows); an MPI error ends the job. */
static _Noreturn void exchange_failed(const char *what)
{
	fprintf(stderr, "compsched-mpi calibrate: rank %d: %s failed in the exchange\n", me, what);
	MPI_Abort(MPI_COMM_WORLD, 1);
	exit(1);
}

/* The bytes a round of `pattern` receives in all, `each` a message. */
static double round_bytes(enum xpattern pattern, int each)
{
	return pattern == X_ALL_TO_ALL ? (double)nranks * (nranks - 1) * each
	       : pattern == X_ONE_WAY  ? (double)(nranks / 2) * each
	                               : (double)(nranks / 2 * 2) * each;
}

/* X_ONE_WAY: the pairs' exchange in one direction only, rank 2i sending
 * `bytes` to 2i + 1 (every pair at once), the receivers doing nothing
 * else: an unequal exchange's large message, which the symmetric
 * patterns never isolate (BENCHMARKS.md, the quarter-covered images). */
double exchange_rate(int bytes, enum xpattern pattern, int rounds)
{
	const int warm = 2;
	if (nranks < 2)
		return 0;
	const bool all_to_all = pattern == X_ALL_TO_ALL;
	const bool sends = pattern != X_ONE_WAY || me % 2 == 0;
	const bool recvs = pattern != X_ONE_WAY || me % 2 == 1;
	/* the partners of a round and the bytes each way with each */
	const int peers = all_to_all ? nranks - 1 : (me ^ 1) < nranks;
	const int each = all_to_all ? alltoall_share(bytes) : bytes;
	const size_t size = all_to_all ? (size_t)peers * (size_t)each : (size_t)bytes;
	char *s = malloc(size), *r = malloc(size);
	MPI_Request *q = malloc((size_t)(2 * peers + 1) * sizeof *q);
	int ok = s && r && q, all = 0;
	if (s && r) {
		memset(s, 1, size);
		memset(r, 0, size);
	}
	MPI_Allreduce(&ok, &all, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
	double t = 0;
	for (int i = 0; all && i < warm + rounds; i++) {
		if (i == warm) {
			MPI_Barrier(MPI_COMM_WORLD);
			t = MPI_Wtime();
		}
		/* a post or a wait that fails leaves requests on the buffers and
		 * partners waiting for this rank: no way on but to end the job,
		 * as a failure during a composite does (die) */
		int nq = 0;
		for (int k = 1; recvs && k <= peers; k++) {
			const int from = all_to_all ? (me - k + nranks) % nranks : me ^ 1;
			if (MPI_Irecv(r + (size_t)(k - 1) * (size_t)each, each, MPI_BYTE, from, 11, MPI_COMM_WORLD,
			              &q[nq++]) != MPI_SUCCESS)
				exchange_failed("MPI_Irecv");
		}
		for (int k = 1; sends && k <= peers; k++) {
			const int to = all_to_all ? (me + k) % nranks : me ^ 1;
			if (MPI_Isend(s + (size_t)(k - 1) * (size_t)each, each, MPI_BYTE, to, 11, MPI_COMM_WORLD,
			              &q[nq++]) != MPI_SUCCESS)
				exchange_failed("MPI_Isend");
		}
		if (MPI_Waitall(nq, q, MPI_STATUSES_IGNORE) != MPI_SUCCESS)
			exchange_failed("MPI_Waitall");
	}
	/* the slowest rank's time, and whether any rank failed */
	const double mine[2] = {all ? MPI_Wtime() - t : 0, !all};
	free(s);
	free(r);
	free(q);
	double worst[2];
	MPI_Allreduce(mine, worst, 2, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
	if (worst[1] != 0 || !(worst[0] > 0))
		return -1;
	return round_bytes(pattern, each) * rounds / worst[0];
}

/* The best of `rounds` rounds (after 2) of X_ONE_WAY's pattern, the
 * slowest rank's time, each sender computing `spin` seconds (calling no
 * MPI) right after it posts its send. */
static double one_way_best(char *s, char *r, int bytes, double spin, int rounds)
{
	const bool sends = me % 2 == 0 && me + 1 < nranks, recvs = me % 2 == 1;
	double best = INFINITY;
	for (int i = 0; i < 2 + rounds; i++) {
		MPI_Barrier(MPI_COMM_WORLD);
		const double t0 = MPI_Wtime();
		MPI_Request q = MPI_REQUEST_NULL;
		if (sends && MPI_Isend(s, bytes, MPI_BYTE, me + 1, 12, MPI_COMM_WORLD, &q) != MPI_SUCCESS)
			exchange_failed("MPI_Isend");
		if (recvs && MPI_Irecv(r, bytes, MPI_BYTE, me - 1, 12, MPI_COMM_WORLD, &q) != MPI_SUCCESS)
			exchange_failed("MPI_Irecv");
		if (sends)
			for (const double t1 = MPI_Wtime(); MPI_Wtime() - t1 < spin;)
				; /* MPI_Wtime reads a clock: no progress */
		if (MPI_Wait(&q, MPI_STATUS_IGNORE) != MPI_SUCCESS)
			exchange_failed("MPI_Wait");
		const double mine = MPI_Wtime() - t0;
		double worst;
		MPI_Allreduce(&mine, &worst, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
		if (i >= 2 && worst < best)
			best = worst;
	}
	return best;
}

/* Whether the transport moves a message while its sender computes (a
 * platform's loopback_progress, docs/network.md): ranks 2i send `bytes`
 * to 2i + 1, every pair at once, alone (*alone, seconds a round) and with
 * each sender computing for as long as that right after it posts, as
 * compsched-mpi blends while its send is out (*computing).  Moved on its
 * own, the message takes about as long as the computing; moved only in
 * MPI calls, the two add up.  *overlap: the part of the computing the
 * transfer hid, 0 to 1.  At least 2 ranks; false when out of memory
 * (every rank knows). */
bool progress_overlap(int bytes, int rounds, double *alone, double *computing, double *overlap)
{
	char *s = malloc((size_t)bytes), *r = malloc((size_t)bytes);
	int ok = s && r, all = 0;
	MPI_Allreduce(&ok, &all, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
	if (all) {
		memset(s, 1, (size_t)bytes);
		memset(r, 0, (size_t)bytes);
		*alone = one_way_best(s, r, bytes, 0, rounds);
		*computing = one_way_best(s, r, bytes, *alone, rounds);
		const double hid = (*alone + *alone - *computing) / *alone;
		*overlap = hid < 0 ? 0 : hid > 1 ? 1 : hid;
	}
	free(s);
	free(r);
	return all;
}

/* calibrate --sizes: the exchanges above with messages of each size, in
 * pairs (both ways, then one way) and all to all (a rank's all-to-all
 * bytes are its share times the others), best of two runs of `rounds`
 * rounds (a third of them above 60000 bytes, where a round is long enough
 * to time).  Rank 0 prints a TSV row per pattern and size: the round's
 * time and the bytes all ranks received a second.  Sizes either side of the transport's eager limit
 * (Open MPI's vader: 4 KiB) show what a rendezvous costs: the same bytes,
 * another protocol.  0, or 1 when out of memory (every rank knows).  At
 * least 2 ranks (main.c checks). */
int exchange_sizes(const int *sizes, int nsizes, int rounds)
{
	if (me == 0)
		printf("ranks\tpattern\tbytes\tround_us\treceived_B_per_s\n");
	static const enum xpattern pats[] = {X_PAIRS, X_ONE_WAY, X_ALL_TO_ALL};
	static const char *const names[] = {"pairs", "one-way", "all-to-all"};
	for (int pi = 0; pi < 3; pi++)
		for (int j = 0; j < nsizes; j++) {
			const enum xpattern pat = pats[pi];
			const bool a2a = pat == X_ALL_TO_ALL;
			const int n = sizes[j] > 60000 ? (rounds + 2) / 3 : rounds;
			/* main.c's parse refused a total past INT_MAX */
			const int total = a2a ? sizes[j] * (nranks - 1) : sizes[j];
			const double r1 = exchange_rate(total, pat, n);
			const double r2 = r1 < 0 ? r1 : exchange_rate(total, pat, n);
			if (r1 < 0 || r2 < 0) {
				if (me == 0)
					fprintf(stderr, "compsched-mpi calibrate: out of memory at %d bytes\n", sizes[j]);
				return 1;
			}
			const double rate = r1 > r2 ? r1 : r2;
			const double moved = round_bytes(pat, sizes[j]);
			if (me == 0)
				printf("%d\t%s\t%d\t%.2f\t%.3g\n", nranks, names[pi], sizes[j],
				       moved / rate * 1e6, rate);
		}
	return fflush(stdout) == 0 ? 0 : 1;
}
