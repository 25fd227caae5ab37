/* compsched-mpi bench: the schedules against MPI_Reduce_scatter with a
 * non-commutative over operator, on the same images. */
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

static void over_op(void *in, void *inout, int *len, MPI_Datatype *dt)
{
	(void)dt;
	/* non-commutative: in comes from the lower ranks, which are in front */
	cs_over((float *)inout, (const float *)in, (const float *)inout, (size_t)*len);
}

/* The start of part i of p pixels cut in n equal parts. */
static int64_t cut(int64_t i, int64_t n, int64_t p) { return p * i / n; }

static double reduce_scatter(const cs_schedule *s, const float *layer, int repeat, float **image)
{
	const int64_t p = cs_schedule_pixels(s);
	const int depth = cs_schedule_depth(s, me);
	/* ranks in visibility order: the operator's order is the rank order */
	MPI_Comm ordered;
	MPI_Comm_split(MPI_COMM_WORLD, 0, depth, &ordered);
	MPI_Datatype px;
	MPI_Type_contiguous(4, MPI_FLOAT, &px);
	MPI_Type_commit(&px);
	MPI_Op op;
	MPI_Op_create(over_op, 0, &op);
	int *counts = malloc((size_t)nranks * sizeof *counts);
	float *piece = malloc((size_t)(p / nranks + 1) * 16);
	if (!counts || !piece)
		MPI_Abort(MPI_COMM_WORLD, 1);
	for (int i = 0; i < nranks; i++)
		counts[i] = (int)(cut(i + 1, nranks, p) - cut(i, nranks, p));
	double best = INFINITY;
	for (int rep = 0; rep < repeat; rep++) {
		MPI_Barrier(MPI_COMM_WORLD);
		double t0 = MPI_Wtime();
		MPI_Reduce_scatter(layer, piece, counts, px, op, ordered);
		double t = MPI_Wtime() - t0, worst;
		MPI_Allreduce(&t, &worst, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
		best = worst < best ? worst : best;
	}
	/* gather the pieces in depth order for the sanity comparison */
	int *displs = malloc((size_t)nranks * sizeof *displs);
	if (!displs)
		MPI_Abort(MPI_COMM_WORLD, 1);
	for (int i = 0; i < nranks; i++)
		displs[i] = (int)cut(i, nranks, p);
	int rk;
	MPI_Comm_rank(ordered, &rk);
	/* the front rank gathers; the comparison is printed when that is rank 0 */
	*image = rk == 0 ? malloc((size_t)p * 16) : NULL;
	MPI_Gatherv(piece, counts[rk], px, *image, counts, displs, px, 0, ordered);
	if (me != 0) {
		free(*image);
		*image = NULL;
	}
	free(displs);
	free(counts);
	free(piece);
	MPI_Op_free(&op);
	MPI_Type_free(&px);
	MPI_Comm_free(&ordered);
	return best;
}

int bench_mode(const struct args *a, struct cs_mpi_options *o)
{
	const char *list = a->algs ? a->algs : "2-3-swap,binary-swap,radix-k,direct-send";
	char *copy = strdup(list);
	struct cs_net net = a->net;
	bool measured;
	if (!copy)
		MPI_Abort(MPI_COMM_WORLD, 1);
	calibrate(o->format, &net, &measured);
	const size_t bpp = cs_format_bytes(o->format);
	net.bytes_per_pixel = (double)bpp;
	if (me == 0) {
		printf("bench: %d ranks, %s, %s, %s; best of %d each\n", nranks, a->pixels,
		       cs_format_name(o->format), a->scene ? a->scene : "full", a->repeat);
		printf("calibrated: l_sendrecv %.3g s, B_sendrecv %.3g B/s, B_blend %.3g B/s\n",
		       net.latency, net.bandwidth, net.blend_rate);
	}
	/* MPI's own algorithm first, so every row can give its ratio */
	struct cs_err err = {0};
	struct job j0;
	cs_layers *l0 = NULL;
	int rc = get_job(a, "direct-send", &net, &j0, &err);
	if (rc) {
		free(copy);
		return rc;
	}
	if ((rc = agree(make_layers(a, j0.mine, j0.order, &l0, &err) != CS_OK ? 2 : 0, err.msg))) {
		free(copy);
		job_free(&j0);
		return rc;
	}
	struct cs_mpi_image im;
	float *ref = NULL, *layer = render(l0, &im);
	const double t_rs = reduce_scatter(j0.mine, layer, a->repeat, &ref);
	if (me == 0) {
		printf("%-22s %12s %12s %10s %14s\n", "algorithm", "measured s", "model s", "model/meas",
		       "vs reduce_scat");
		printf("%-22s %12.6f %12s %10s %14s\n", "MPI_Reduce_scatter", t_rs, "-", "-", "1.00");
	}
	for (char *save = NULL, *alg = strtok_r(copy, ",", &save); alg; alg = strtok_r(NULL, ",", &save)) {
		if (cs_algorithm_supports(alg, nranks, NULL) != CS_OK) {
			if (me == 0)
				printf("%-22s %12s (N = %d not supported)\n", alg, "-", nranks);
			continue;
		}
		struct job j;
		cs_cost *c = NULL;
		if ((rc = get_job(a, alg, &net, &j, &err)))
			break;
		const cs_schedule *s = j.mine;
		if ((rc = agree(me == 0 && cs_cost_create(j.whole, &c, &err) != CS_OK ? 2 : 0, err.msg))) {
			job_free(&j);
			break;
		}
		struct timing t;
		float *image;
		execute(&j, &im, o, a->repeat, &t, &image, NULL);
		if (me == 0) {
			double model = 0;
			for (int32_t i = 1; i <= cs_schedule_stages(s); i++) {
				double pe, pb;
				predict_stage(c, i, &net, bpp, &pe, &pb);
				model += pe + pb;
			}
			/* the same composite by another association: within rounding */
			double d = 0;
			for (int64_t i = 0; ref && i < 4 * cs_schedule_pixels(s); i++)
				d = fmax(d, fabs((double)image[i] - (double)ref[i]));
			printf("%-22s %12.6f %12.6f %10.2f %14.2f", alg, t.total, model, model / t.total,
			       t.total / t_rs);
			if (ref)
				printf("   (max |diff| from reduce_scatter %.2g)", d);
			printf("\n");
			free(image);
		}
		timing_free(&t);
		cs_cost_free(c);
		job_free(&j);
	}
	free(ref);
	free(layer);
	free(copy);
	cs_layers_free(l0);
	job_free(&j0);
	fflush(stdout);
	return rc;
}
