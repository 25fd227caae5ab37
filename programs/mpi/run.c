/* compsched-mpi's run: one schedule composited on the job's ranks,
 * repeated, timed per stage and rank, gathered and reported beside the cost
 * model's prediction. */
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

/* Each rank's partial image, dense float32 as a renderer hands it over,
 * with the rectangle its active pixels lie in (a renderer knows its
 * footprint on the screen; here it is measured, outside the timing). */
float *render(cs_layers *l, struct cs_mpi_image *out)
{
	struct cs_err err;
	const int64_t w = cs_layers_width(l), h = cs_layers_height(l), p = w * h;
	float *im = malloc((size_t)p * 16);
	if (!im)
		MPI_Abort(MPI_COMM_WORLD, 1);
	if (cs_layers_read(l, me, 0, p, im, &err) != CS_OK)
		die(&err);
	int64_t x0 = w, y0 = h, x1 = 0, y1 = 0;
	for (int64_t i = 0; i < p; i++)
		if (im[4 * i + 3] != 0 || im[4 * i] != 0 || im[4 * i + 1] != 0 || im[4 * i + 2] != 0) {
			const int64_t x = i % w, y = i / w;
			x0 = x < x0 ? x : x0;
			x1 = x + 1 > x1 ? x + 1 : x1;
			y0 = y < y0 ? y : y0;
			y1 = y + 1 > y1 ? y + 1 : y1;
		}
	if (x1 == 0)
		x0 = y0 = 0;
	*out = (struct cs_mpi_image){.format = CS_RGBA32F, .pixels = im, .rectangle = true,
	                             .x0 = x0, .y0 = y0, .x1 = x1, .y1 = y1};
	return im;
}

/* Composite R times, each gathered on rank 0 (every repetition gives the
 * same image); keep the fastest repetition's figures (rank 0). */
void execute(const struct job *j, const struct cs_mpi_image *im, const struct cs_mpi_options *o,
             int repeat, struct timing *best, float **image, struct trace_run *trace)
{
	const cs_schedule *s = j->mine;
	const int32_t ns = cs_schedule_stages(s);
	const size_t n = ns ? (size_t)ns : 1;
	best->total = INFINITY;
	best->ex = calloc(n, sizeof(double));
	best->bl = calloc(n, sizeof(double));
	best->bytes = calloc(n, sizeof(int64_t));
	best->messages = calloc(n, sizeof(int64_t));
	best->rank = me == 0 ? calloc(4 * (size_t)nranks, sizeof(double)) : NULL;
	double *loc = malloc(2 * n * sizeof(double)), *red = malloc(2 * n * sizeof(double));
	double *ranks = me == 0 ? malloc(4 * (size_t)nranks * sizeof(double)) : NULL;
	int64_t *lb = malloc(2 * n * sizeof(int64_t)), *rb = malloc(2 * n * sizeof(int64_t));
	if (!best->ex || !best->bl || !best->bytes || !best->messages || !loc || !red || !lb || !rb ||
	    (me == 0 && (!best->rank || !ranks)))
		MPI_Abort(MPI_COMM_WORLD, 1);
	const int64_t p = cs_schedule_pixels(s);
	*image = me == 0 ? calloc((size_t)p * 4, sizeof **image) : NULL;
	if (me == 0 && !*image)
		MPI_Abort(MPI_COMM_WORLD, 1);
	cs_mpi *c;
	struct cs_err err;
	/* create is collective and every rank returns its outcome (the first
	 * failing rank's message): the job ends as for bad input, rank 0
	 * speaking, with no MPI_Abort (several ranks aborting at once can
	 * crash Open MPI 4.1's mpirun in its PMIx log path) */
	if (cs_mpi_create(MPI_COMM_WORLD, s, o, &c, &err) != CS_OK)
		leave(&err);
	if (trace)
		trace_clocks(trace);
	for (int rep = 0; rep < repeat; rep++) {
		const struct cs_mpi_piece *pieces;
		size_t npieces;
		MPI_Barrier(MPI_COMM_WORLD); /* start together; none between stages */
		if (cs_mpi_composite(c, im, &pieces, &npieces, &err) != CS_OK ||
		    cs_mpi_gather(c, 0, *image, &err) != CS_OK)
			die(&err);
		int32_t count;
		const struct cs_mpi_stage_time *st = cs_mpi_stage_times(c, &count);
		double mine[4] = {0, 0, cs_mpi_gather_time(c), cs_mpi_load_time(c)};
		for (size_t i = 0; i < (size_t)ns; i++) {
			loc[i] = st[i].exchange;
			loc[n + i] = st[i].blend;
			lb[i] = st[i].bytes_sent;
			lb[n + i] = st[i].messages_sent;
			mine[0] += st[i].exchange;
			mine[1] += st[i].blend;
		}
		const double t = mine[0] + mine[1];
		double total;
		MPI_Reduce(loc, red, (int)(2 * n), MPI_DOUBLE, MPI_MAX, 0, MPI_COMM_WORLD);
		MPI_Reduce(lb, rb, (int)(2 * n), MPI_INT64_T, MPI_SUM, 0, MPI_COMM_WORLD);
		MPI_Gather(mine, 4, MPI_DOUBLE, ranks, 4, MPI_DOUBLE, 0, MPI_COMM_WORLD);
		MPI_Allreduce(&t, &total, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
		if (total < best->total) {
			best->total = total;
			for (size_t i = 0; i < (size_t)ns; i++) {
				best->ex[i] = red[i];
				best->bl[i] = red[n + i];
				best->bytes[i] = rb[i];
				best->messages[i] = rb[n + i];
			}
			if (me == 0)
				memcpy(best->rank, ranks, 4 * (size_t)nranks * sizeof *ranks);
			if (trace)
				trace_keep(trace, c);
		}
	}
	cs_mpi_free(c);
	free(loc);
	free(red);
	free(ranks);
	free(lb);
	free(rb);
}

void timing_free(struct timing *t)
{
	free(t->ex);
	free(t->bl);
	free(t->bytes);
	free(t->messages);
	free(t->rank);
}

/* Equation 10 per stage with the schedule's own per-stage maxima. */
void predict_stage(const cs_cost *c, int32_t i, const struct cs_net *net, size_t bpp,
                          double *ex, double *bl)
{
	const struct cs_stage_cost *sc = cs_cost_stage(c, i);
	*ex = net->latency * sc->max_partners + (double)sc->max_psendrecv * (double)bpp / net->bandwidth;
	*bl = (double)sc->max_pblend * (double)bpp / net->blend_rate;
}

/* --report: per rank, the fastest repetition's exchange, blend and gather
 * times (the paper's Figures 8 and 9) and the time taken to take in the
 * image; T = exchange + blend + gather. */
static void rank_report(FILE *f, const struct timing *t)
{
	fputs("rank\texchange_s\tblend_s\tgather_s\tload_s\ttotal_s\n", f);
	for (int r = 0; r < nranks; r++) {
		const double *v = t->rank + 4 * r;
		fprintf(f, "%d\t%.9g\t%.9g\t%.9g\t%.9g\t%.9g\n", r, v[0], v[1], v[2], v[3],
		        v[0] + v[1] + v[2]);
	}
}

/* (max T - min T) / max T over ranks, T = exchange + blend + gather: the
 * paper's difference ratio (section 5, Figures 8 and 9). */
static double difference_ratio(const struct timing *t)
{
	double lo = INFINITY, hi = 0;
	for (int r = 0; r < nranks; r++) {
		const double *v = t->rank + 4 * r;
		const double T = v[0] + v[1] + v[2];
		lo = T < lo ? T : lo;
		hi = T > hi ? T : hi;
	}
	return hi > 0 ? (hi - lo) / hi : 0;
}

int run_mode(const struct args *a, struct cs_mpi_options *o)
{
	struct cs_err err = {0};
	cs_layers *l = NULL;
	cs_cost *cost = NULL;
	struct job j;
	struct cs_net net = a->net;
	net.bytes_per_pixel = (double)cs_format_bytes(o->format);
	bool measured = false;
	/* first, so that -a auto chooses with the measured rates */
	if (a->calibrate)
		calibrate(o->format, &net, &measured);
	int rc = get_job(a, a->algorithm, &net, &j, &err);
	if (rc)
		return rc;
	const cs_schedule *s = j.mine; /* the header and stage count are the whole's */
	rc = make_layers(a, s, j.order, &l, &err) != CS_OK ||
	     (me == 0 && cs_cost_create(j.whole, &cost, &err) != CS_OK);
	/* the outputs are checked now, before the exchange, and written when
	 * their contents are ready: a job killed in between leaves no file */
	struct output img = {.f = NULL}, rep = {.f = NULL}, stg = {.f = NULL};
	const char *outs[5] = {a->output, a->report, a->stages, a->trace, a->gantt};
	for (int k = 0; k < 5; k++)
		if (!rc && me == 0 && outs[k] && !output_probe(outs[k]))
			rc = snprintf(err.msg, sizeof err.msg, "cannot write %s: %s", outs[k], strerror(errno)) > 0;
	if ((rc = agree(rc ? 2 : 0, err.msg))) {
		cs_cost_free(cost);
		cs_layers_free(l);
		job_free(&j);
		return rc;
	}
	struct cs_mpi_image im;
	float *layer = render(l, &im);
	struct timing t;
	float *image;
	struct trace_run tr = {0};
	execute(&j, &im, o, a->repeat, &t, &image, a->trace || a->gantt ? &tr : NULL);
	free(layer);
	if (me == 0) {
		const int32_t ns = cs_schedule_stages(s);
		const size_t bpp = cs_format_bytes(o->format);
		if (a->output && (!output_open(&img, a->output) ||
		                  cs_npy_write(img.f, image, cs_schedule_width(s), cs_schedule_height(s),
		                               &err) != CS_OK ||
		                  !output_commit(&img))) {
			output_abort(&img);
			fprintf(stderr, "compsched-mpi: cannot write %s\n", a->output);
			rc = 2;
		}
		printf("%s, %d ranks, %" PRId64 "x%" PRId64 ", %s, %s; best of %d\n",
		       cs_schedule_algorithm(s), nranks, cs_schedule_width(s), cs_schedule_height(s),
		       cs_format_name(o->format), a->images ? "images" : a->scene ? a->scene : "full",
		       a->repeat);
		printf("model: l_sendrecv %.3g s, B_sendrecv %.3g B/s, B_blend %.3g B/s (%s)\n",
		       net.latency, net.bandwidth, net.blend_rate,
		       a->calibrate ? (measured ? "calibrated" : "blend calibrated; one rank: no network")
		                    : "given or default");
		/* opened now that the figures are known; on failure, printed only */
		if (a->stages && !output_open(&stg, a->stages)) {
			fprintf(stderr, "compsched-mpi: cannot write %s: %s\n", a->stages, strerror(errno));
			rc = 2;
		}
		FILE *f = a->stages ? stg.f : NULL;
		const char *hdr = "stage\texchange_s\tblend_s\tsent_bytes\tmessages\tpredicted_exchange_s"
		                  "\tpredicted_blend_s\n";
		printf("%5s %12s %12s %14s %9s %14s %14s\n", "stage", "exchange s", "blend s", "sent bytes",
		       "messages", "model exch. s", "model blend s");
		if (f)
			fputs(hdr, f);
		double pe_sum = 0, pb_sum = 0;
		for (int32_t i = 1; i <= ns; i++) {
			double pe, pb;
			predict_stage(cost, i, &net, bpp, &pe, &pb);
			pe_sum += pe;
			pb_sum += pb;
			printf("%5d %12.6f %12.6f %14" PRId64 " %9" PRId64 " %14.6f %14.6f\n", (int)i,
			       t.ex[i - 1], t.bl[i - 1], t.bytes[i - 1], t.messages[i - 1], pe, pb);
			if (f)
				fprintf(f, "%d\t%.9g\t%.9g\t%" PRId64 "\t%" PRId64 "\t%.9g\t%.9g\n", (int)i,
				        t.ex[i - 1], t.bl[i - 1], t.bytes[i - 1], t.messages[i - 1], pe, pb);
		}
		printf("compositing %.6f s (slowest rank); model %.6f s (equation 10 per stage, worst case "
		       "of dense images)\n",
		       t.total, pe_sum + pb_sum);
		double lo = INFINITY, hi = 0;
		for (int r = 0; r < nranks; r++) {
			lo = fmin(lo, t.rank[4 * r + 3]);
			hi = fmax(hi, t.rank[4 * r + 3]);
		}
		printf("per rank (exchange + blend + gather): difference ratio %.1f%% (max T - min T) / "
		       "max T; taking in the image %.6f to %.6f s (not in the compositing time)\n",
		       100 * difference_ratio(&t), lo, hi);
		if (a->report) {
			if (output_open(&rep, a->report))
				rank_report(rep.f, &t);
			if (!rep.f || !output_commit(&rep)) {
				output_abort(&rep);
				fprintf(stderr, "compsched-mpi: cannot write %s\n", a->report);
				rc = 2;
			}
		}
		if (a->trace || a->gantt) {
			char title[256];
			snprintf(title, sizeof title, "%s, %d ranks, %" PRId64 "x%" PRId64 ", %s, measured "
			         "(compsched-mpi, the fastest of %d)", cs_schedule_algorithm(s), nranks,
			         cs_schedule_width(s), cs_schedule_height(s),
			         a->images ? "images" : a->scene ? a->scene : "full", a->repeat);
			if (trace_write(&tr, title, a->trace, a->gantt))
				rc = 2;
		}
		if (f && !output_commit(&stg)) {
			output_abort(&stg);
			fprintf(stderr, "compsched-mpi: cannot write %s\n", a->stages);
			rc = 2;
		}
		free(image);
		fflush(stdout);
	}
	timing_free(&t);
	trace_free(&tr);
	cs_cost_free(cost);
	cs_layers_free(l);
	job_free(&j);
	MPI_Bcast(&rc, 1, MPI_INT, 0, MPI_COMM_WORLD);
	return rc;
}
