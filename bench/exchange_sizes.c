/* A round of the job's ranks exchanging messages of one size, against the
 * size (BENCHMARKS.md, the here platform on sparse images): in pairs
 * (ranks 2i and 2i + 1, an odd last rank idle) and all to all (every rank
 * to every other, destinations staggered), as compsched-mpi calibrate's
 * exchanges are, but at sizes from 8 bytes to 256 KiB and over enough
 * rounds to time one.  Sizes on either side of the transport's eager limit
 * (Open MPI's vader: 4 KiB) show what a rendezvous costs: the same bytes,
 * another protocol.  Prints per pattern and size the best of two runs of
 * ROUNDS rounds (the slowest rank's time over the rounds) and the bytes
 * all ranks received a second.
 * Usage: mpirun -np R bench-exchange-sizes [ROUNDS]   (default 300) */
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int me, nranks;

/* One run of `rounds` rounds after 5 to warm up: the slowest rank's time a
 * round, -1 when out of memory on any rank. */
static double round_time(int each, int all_to_all, int rounds)
{
	const int peers = all_to_all ? nranks - 1 : (me ^ 1) < nranks;
	const size_t room = (size_t)(peers > 0 ? peers : 1) * (size_t)each;
	char *s = malloc(room), *r = malloc(room);
	MPI_Request *q = malloc((size_t)(2 * peers + 1) * sizeof *q);
	int ok = s && r && q, all = 0;
	MPI_Allreduce(&ok, &all, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
	double t = 0;
	if (all) {
		memset(s, 1, room);
		for (int i = 0; i < rounds + 5; i++) {
			if (i == 5) {
				MPI_Barrier(MPI_COMM_WORLD);
				t = MPI_Wtime();
			}
			for (int k = 1; k <= peers; k++) {
				const int from = all_to_all ? (me - k + nranks) % nranks : me ^ 1;
				MPI_Irecv(r + (size_t)(k - 1) * (size_t)each, each, MPI_BYTE, from, 1, MPI_COMM_WORLD,
				          &q[k - 1]);
			}
			for (int k = 1; k <= peers; k++) {
				const int to = all_to_all ? (me + k) % nranks : me ^ 1;
				MPI_Isend(s + (size_t)(k - 1) * (size_t)each, each, MPI_BYTE, to, 1, MPI_COMM_WORLD,
				          &q[peers + k - 1]);
			}
			MPI_Waitall(2 * peers, q, MPI_STATUSES_IGNORE);
		}
	}
	const double mine = all ? MPI_Wtime() - t : 0;
	double worst;
	MPI_Allreduce(&mine, &worst, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
	free(s);
	free(r);
	free(q);
	return all ? worst / rounds : -1;
}

int main(int argc, char **argv)
{
	MPI_Init(&argc, &argv);
	MPI_Comm_rank(MPI_COMM_WORLD, &me);
	MPI_Comm_size(MPI_COMM_WORLD, &nranks);
	const int rounds = argc > 1 ? atoi(argv[1]) : 300;
	if (rounds <= 0 || nranks < 2) {
		if (me == 0)
			fprintf(stderr, "bench-exchange-sizes: needs 2 ranks or more and ROUNDS at least 1\n");
		MPI_Finalize();
		return 2;
	}
	static const int sizes[] = {8, 1024, 4000, 4096, 4200, 8192, 16384, 32768, 65536, 131072, 262144};
	if (me == 0)
		printf("ranks\tpattern\tbytes\tround_us\treceived_B_per_s\n");
	for (int a2a = 0; a2a < 2; a2a++)
		for (size_t j = 0; j < sizeof sizes / sizeof *sizes; j++) {
			const int n = sizes[j] > 60000 ? (rounds + 2) / 3 : rounds;
			const double t1 = round_time(sizes[j], a2a, n), t2 = round_time(sizes[j], a2a, n);
			const double t = t1 < t2 ? t1 : t2;
			if (t < 0) {
				if (me == 0)
					fprintf(stderr, "bench-exchange-sizes: out of memory at %d bytes\n", sizes[j]);
				MPI_Finalize();
				return 1;
			}
			const double msgs = a2a ? (double)nranks * (nranks - 1) : (double)(nranks / 2 * 2);
			if (me == 0)
				printf("%d\t%s\t%d\t%.2f\t%.3g\n", nranks, a2a ? "all-to-all" : "pairs", sizes[j], t * 1e6,
				       msgs * sizes[j] / t);
		}
	MPI_Finalize();
	return 0;
}
