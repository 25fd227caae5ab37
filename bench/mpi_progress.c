/* An unequal exchange in pairs, and what a rank's computing does to it
 * (BENCHMARKS.md, the here platform's quarter-covered images): ranks 2i and
 * 2i + 1 exchange A and B bytes (2i sends A), every pair at once; with
 * SPIN_US, each rank computes that long (a loop that calls no MPI) between
 * its receive's completion and its send's, as compsched-mpi blends what it
 * received while its own send may still be in flight; with TOUCH_BYTES,
 * every rank walks a buffer of that size between rounds, so that the
 * caches are as cold as a composite leaves them.  Prints the best of
 * ROUNDS rounds (the slowest rank's time, after 2 to warm up).
 * Usage: mpirun -np R bench-mpi-progress A B ROUNDS [TOUCH_BYTES [SPIN_US]] */
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char **argv)
{
	MPI_Init(&argc, &argv);
	int me, n;
	MPI_Comm_rank(MPI_COMM_WORLD, &me);
	MPI_Comm_size(MPI_COMM_WORLD, &n);
	const int a = argc > 3 ? atoi(argv[1]) : 0, b = argc > 3 ? atoi(argv[2]) : 0;
	const int rounds = argc > 3 ? atoi(argv[3]) : 0;
	const long touch = argc > 4 ? atol(argv[4]) : 0;
	const double spin_us = argc > 5 ? atof(argv[5]) : 0;
	if (a < 0 || b < 0 || rounds < 1 || touch < 0 || spin_us < 0 || n % 2) {
		if (me == 0)
			fprintf(stderr, "usage: mpirun -np R (even) bench-mpi-progress A B ROUNDS "
			                "[TOUCH_BYTES [SPIN_US]]\n");
		MPI_Finalize();
		return 2;
	}
	const int out = me % 2 == 0 ? a : b, in = me % 2 == 0 ? b : a;
	char *s = malloc((size_t)out + 1), *r = malloc((size_t)in + 1);
	char *junk = touch ? malloc((size_t)touch) : NULL;
	int ok = s && r && (!touch || junk), all;
	MPI_Allreduce(&ok, &all, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
	if (!all) {
		if (me == 0)
			fprintf(stderr, "bench-mpi-progress: out of memory\n");
		MPI_Finalize();
		return 1;
	}
	memset(s, 1, (size_t)out + 1);
	memset(r, 0, (size_t)in + 1);
	if (junk)
		memset(junk, 2, (size_t)touch);
	double best = 1e30;
	for (int k = 0; k < rounds + 2; k++) {
		for (long i = 0; i < touch; i += 64)
			junk[i]++;
		MPI_Barrier(MPI_COMM_WORLD);
		const double t0 = MPI_Wtime();
		MPI_Request q[2];
		MPI_Irecv(r, in, MPI_BYTE, me ^ 1, 1, MPI_COMM_WORLD, &q[0]);
		MPI_Isend(s, out, MPI_BYTE, me ^ 1, 1, MPI_COMM_WORLD, &q[1]);
		if (spin_us > 0) {
			MPI_Wait(&q[0], MPI_STATUS_IGNORE);
			const double t1 = MPI_Wtime();
			while (MPI_Wtime() - t1 < spin_us * 1e-6)
				;
			MPI_Wait(&q[1], MPI_STATUS_IGNORE);
		} else {
			MPI_Waitall(2, q, MPI_STATUSES_IGNORE);
		}
		const double t = MPI_Wtime() - t0;
		double w;
		MPI_Allreduce(&t, &w, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
		if (k >= 2 && w < best)
			best = w;
	}
	if (me == 0)
		printf("%d ranks, %d bytes against %d, %ld touched, %g us computed after the "
		       "receive: best round %.1f us\n", n, a, b, touch, spin_us, best * 1e6);
	free(s);
	free(r);
	free(junk);
	MPI_Finalize();
	return 0;
}
