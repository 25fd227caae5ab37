/* Per-rank setup of an executor (issue "Rank programs"): finding one rank's
 * sends, receives and blend records of every stage, for every rank of a
 * schedule, as compsched-mpi does once per rank before compositing.
 *   bench-program ALGO N PIXELS
 * "scan" is what compsched-mpi did before the rank programs (kept here as
 * the reference): every rank walks all of a stage's messages and blends and
 * sorts what it found by (peer, begin).  "program" reads cs_schedule_rank()
 * and copies the rank's lists out, as compsched-mpi now does.  Prints the
 * total over ranks and the mean per rank of each, and the building of the
 * programs themselves (inside planning, timed as plan minus plan with them
 * already built is not separable, so the planning time is shown whole). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <compsched/compsched.h>

static double now(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

struct range {
	int32_t peer;
	int64_t begin, end;
};

static int by_peer(const void *a, const void *b)
{
	const struct range *x = a, *y = b;
	if (x->peer != y->peer)
		return x->peer < y->peer ? -1 : 1;
	return (x->begin > y->begin) - (x->begin < y->begin);
}

int main(int argc, char **argv)
{
	if (argc != 4) {
		fprintf(stderr, "usage: bench-program ALGO N PIXELS\n");
		return 2;
	}
	const int32_t n = atoi(argv[2]);
	const int64_t px = atoll(argv[3]);
	struct cs_plan_params p = {.algorithm = argv[1], .ranks = n, .width = px, .height = 1};
	struct cs_err err;
	cs_schedule *s = NULL;
	double t0 = now();
	if (cs_plan(&p, &s, &err) != CS_OK) {
		fprintf(stderr, "bench-program: %s\n", err.msg);
		return 2;
	}
	const double t_plan = now() - t0;
	size_t most = 0;
	for (int32_t st = 1; st <= cs_schedule_stages(s); st++) {
		size_t nm, nb;
		cs_schedule_messages(s, st, &nm);
		cs_schedule_blends(s, st, &nb);
		most = nm > most ? nm : most;
		most = nb > most ? nb : most;
	}
	struct range *out = malloc((most ? most : 1) * sizeof *out),
	             *in = malloc((most ? most : 1) * sizeof *in);
	const struct cs_blend **bl = malloc((most ? most : 1) * sizeof *bl);
	if (!out || !in || !bl)
		return 1;
	size_t check_scan = 0, check_prog = 0;
	t0 = now();
	for (int32_t r = 0; r < n; r++)
		for (int32_t st = 1; st <= cs_schedule_stages(s); st++) {
			size_t nm, nb, no = 0, ni = 0, nbl = 0;
			const struct cs_message *m = cs_schedule_messages(s, st, &nm);
			const struct cs_blend *b = cs_schedule_blends(s, st, &nb);
			for (size_t i = 0; i < nm; i++) {
				if (m[i].src == r)
					out[no++] = (struct range){m[i].dst, m[i].begin, m[i].end};
				if (m[i].dst == r)
					in[ni++] = (struct range){m[i].src, m[i].begin, m[i].end};
			}
			for (size_t i = 0; i < nb; i++)
				if (b[i].rank == r)
					bl[nbl++] = &b[i];
			qsort(out, no, sizeof *out, by_peer);
			qsort(in, ni, sizeof *in, by_peer);
			check_scan += no + ni + nbl;
		}
	const double t_scan = now() - t0;
	t0 = now();
	for (int32_t r = 0; r < n; r++)
		for (int32_t st = 1; st <= cs_schedule_stages(s); st++) {
			size_t nm, nb;
			const struct cs_message *m = cs_schedule_messages(s, st, &nm);
			const struct cs_blend *b = cs_schedule_blends(s, st, &nb);
			const struct cs_rank_stage q = cs_schedule_rank(s, st, r);
			for (size_t i = 0; i < q.nsends; i++)
				out[i] = (struct range){m[q.sends[i]].dst, m[q.sends[i]].begin, m[q.sends[i]].end};
			for (size_t i = 0; i < q.nrecvs; i++)
				in[i] = (struct range){m[q.recvs[i]].src, m[q.recvs[i]].begin, m[q.recvs[i]].end};
			for (size_t i = 0; i < q.nblends; i++)
				bl[i] = &b[q.blends[i]];
			check_prog += q.nsends + q.nrecvs + q.nblends;
		}
	const double t_prog = now() - t0;
	printf("%s N=%d P=%lld: plan (programs included) %.3f s; every rank's setup: scan %.3f s "
	       "(%.3g s a rank), program %.6f s (%.3g s a rank); records %zu%s\n",
	       argv[1], (int)n, (long long)px, t_plan, t_scan, t_scan / n, t_prog, t_prog / n,
	       check_prog, check_scan == check_prog ? "" : " (MISMATCH)");
	free(out);
	free(in);
	free(bl);
	cs_schedule_free(s);
	return check_scan == check_prog ? 0 : 1;
}
