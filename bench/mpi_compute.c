/* Which ranks' computing holds up a message through shared memory (a
 * platform's loopback_progress, docs/network.md): rank 0 sends BYTES to
 * rank 1, and WHO computes SPIN_US (a loop that calls no MPI, as
 * compsched-mpi blends) from the moment the transfer is posted:
 * `sender` (rank 0 after its MPI_Isend), `receiver` (rank 1 after its
 * MPI_Irecv), `others` (ranks 2 .. K + 1, on a node of more ranks than
 * cores: do they take the cores the copies need?) or `none`.  Every rank
 * not computing waits inside MPI, as a rank with nothing left to do in a
 * stage does.  Each round starts at a barrier; the time is the slower of
 * the two ranks', from the barrier to its request's completion.  Moved
 * while its ends compute, the message takes about max(SPIN, alone);
 * moved only inside their MPI calls, SPIN + alone.
 * Prints the median, the quartiles and the best of ROUNDS rounds (after 4
 * to warm up): on an oversubscribed node one round moves by more than the
 * effect, so the quartiles are the figures to compare.
 * Usage: mpirun -np R bench-mpi-compute BYTES WHO SPIN_US ROUNDS [K] */
#include <mpi.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int by_value(const void *a, const void *b)
{
	const double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
	MPI_Init(&argc, &argv);
	int me, n;
	MPI_Comm_rank(MPI_COMM_WORLD, &me);
	MPI_Comm_size(MPI_COMM_WORLD, &n);
	const long bytes = argc > 4 ? atol(argv[1]) : 0;
	const char *who = argc > 4 ? argv[2] : "";
	const double spin = argc > 4 ? atof(argv[3]) * 1e-6 : -1;
	const int rounds = argc > 4 ? atoi(argv[4]) : 0;
	const int k = argc > 5 ? atoi(argv[5]) : 0;
	const bool others = strcmp(who, "others") == 0;
	if (bytes < 1 || bytes > 1L << 30 || spin < 0 || rounds < 1 || n < 2 ||
	    (strcmp(who, "sender") != 0 && strcmp(who, "receiver") != 0 && !others &&
	     strcmp(who, "none") != 0) ||
	    k < 0 || k > n - 2 || (others && k < 1)) {
		if (me == 0)
			fprintf(stderr, "usage: mpirun -np R bench-mpi-compute BYTES sender|receiver|others|none "
			                "SPIN_US ROUNDS [K] (1 <= BYTES <= 2^30; others: 1 <= K <= R - 2)\n");
		MPI_Finalize();
		return 2;
	}
	const bool computes = (me == 0 && strcmp(who, "sender") == 0) ||
	                      (me == 1 && strcmp(who, "receiver") == 0) || (others && me >= 2 && me < 2 + k);
	char *buf = me < 2 ? malloc((size_t)bytes) : NULL;
	double *t = me == 0 ? malloc((size_t)rounds * sizeof *t) : NULL;
	int ok = (me >= 2 || buf) && (me != 0 || t), all;
	MPI_Allreduce(&ok, &all, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
	if (!all) {
		if (me == 0)
			fprintf(stderr, "bench-mpi-compute: out of memory\n");
		MPI_Finalize();
		return 1;
	}
	if (buf)
		memset(buf, me, (size_t)bytes);
	for (int i = 0; i < rounds + 4; i++) {
		MPI_Barrier(MPI_COMM_WORLD);
		const double t0 = MPI_Wtime();
		MPI_Request q = MPI_REQUEST_NULL;
		if (me == 0)
			MPI_Isend(buf, (int)bytes, MPI_BYTE, 1, 1, MPI_COMM_WORLD, &q);
		else if (me == 1)
			MPI_Irecv(buf, (int)bytes, MPI_BYTE, 0, 1, MPI_COMM_WORLD, &q);
		if (computes)
			for (const double t1 = MPI_Wtime(); MPI_Wtime() - t1 < spin;)
				; /* MPI_Wtime reads a clock: no progress */
		MPI_Wait(&q, MPI_STATUS_IGNORE);
		double mine = me < 2 ? MPI_Wtime() - t0 : 0, worst;
		/* the others wait in here, inside MPI, until the pair is done */
		MPI_Reduce(&mine, &worst, 1, MPI_DOUBLE, MPI_MAX, 0, MPI_COMM_WORLD);
		if (me == 0 && i >= 4)
			t[i - 4] = worst;
	}
	if (me == 0) {
		qsort(t, (size_t)rounds, sizeof *t, by_value);
		printf("%d ranks, %ld bytes, %s (%d) computing %.0f us: median %.1f us (quartiles %.1f "
		       "%.1f), best %.1f us, %d rounds\n",
		       n, bytes, who, others ? k : strcmp(who, "none") ? 1 : 0, spin * 1e6,
		       t[rounds / 2] * 1e6, t[rounds / 4] * 1e6, t[(3 * rounds) / 4] * 1e6, t[0] * 1e6,
		       rounds);
	}
	free(buf);
	free(t);
	MPI_Finalize();
	return 0;
}
