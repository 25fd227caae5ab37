/* compsched-mpi's job: the schedule (planned or loaded on rank 0), each
 * rank's slice scattered to it, and the ranks' partial images. */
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

/* The schedule for this job (rank 0): loaded, or planned for the job's N
 * in the scene's visibility order as `compsched simulate -a` plans it,
 * -a auto by equation 10 with the model's rates (calibrated ones with
 * --calibrate).  The helpers print their own failures: returns 2 then
 * with an empty message. */
static int make_schedule(const struct args *a, const char *alg, const struct cs_net *net,
                         cs_schedule **s, struct cs_err *err)
{
	if (a->file)
		return load_checked(a->file, s) ? 2 : 0;
	const int64_t w = a->w, h = a->h;
	int32_t *order = malloc((size_t)nranks * sizeof *order);
	if (!order)
		return say(err, CS_ENOMEM, "out of memory"), 2;
	enum cs_status st = CS_OK;
	if (a->images) {
		for (int i = 0; i < nranks; i++)
			order[i] = i;
	} else {
		struct cs_scene_params sp = {a->scene ? a->scene : "full", nranks, w, h, a->seed,
		                             a->coverage, NULL};
		st = cs_scene_order(&sp, order, err);
	}
	int rc = st != CS_OK ? 2 : 0;
	if (!rc) {
		struct cs_plan_params p = {.algorithm = alg, .ranks = nranks, .width = w, .height = h,
			.order = order, .k = a->nk ? a->k_given : NULL, .nk = a->nk, .k_rule = a->rule};
		rc = plan_with(&p, net, NULL, stderr, false, s);
		err->msg[0] = '\0';
	}
	free(order);
	return rc;
}

enum cs_status make_layers(const struct args *a, const cs_schedule *s,
                                  const int32_t *order, cs_layers **l, struct cs_err *err)
{
	if (a->images)
		return cs_layers_npy(a->images, cs_schedule_ranks(s), cs_schedule_width(s),
		                     cs_schedule_height(s), a->clamp, l, err);
	struct cs_scene_params sp = {a->scene ? a->scene : "full", cs_schedule_ranks(s),
	                             cs_schedule_width(s), cs_schedule_height(s), a->seed, a->coverage,
	                             order};
	return cs_layers_scene(&sp, l, err);
}


void job_free(struct job *j)
{
	cs_schedule_free(j->whole);
	cs_schedule_free(j->mine);
	free(j->order);
	*j = (struct job){0};
}

/* Rank 0: every slice's JSON, one after another in *buf, sizes in len. */
static enum cs_status pack_slices(const cs_schedule *s, char **buf, int *len, struct cs_err *err)
{
	size_t total = 0, cap = 0;
	enum cs_status st = CS_OK;
	*buf = NULL;
	for (int r = 0; r < nranks && st == CS_OK; r++) {
		cs_schedule *t;
		char *text = NULL;
		size_t n = 0;
		if ((st = cs_schedule_slice(s, r, &t, err)) != CS_OK)
			break;
		st = cs_schedule_to_json(t, &text, &n, err);
		cs_schedule_free(t);
		if (st == CS_OK && n > (size_t)INT_MAX - total)
			st = say(err, CS_ELIMIT, "the ranks' slices take more than 2 GiB, beyond one MPI_Scatterv");
		if (st == CS_OK && total + n > cap) {
			size_t c = cap ? cap : (size_t)1 << 16;
			while (c < total + n)
				c *= 2;
			char *q = realloc(*buf, c);
			if (q) {
				*buf = q;
				cap = c;
			} else {
				st = say(err, CS_ENOMEM, "out of memory packing the slices");
			}
		}
		if (st == CS_OK) {
			memcpy(*buf + total, text, n);
			len[r] = (int)n;
			total += n;
		}
		free(text);
	}
	if (st != CS_OK) {
		free(*buf);
		*buf = NULL;
	}
	return st;
}

int get_job(const struct args *a, const char *alg, const struct cs_net *net, struct job *j,
                   struct cs_err *err)
{
	*j = (struct job){0};
	int rc = 0;
	err->msg[0] = '\0';
	if (me == 0) {
		rc = make_schedule(a, alg, net, &j->whole, err);
		if (!rc && cs_schedule_ranks(j->whole) != nranks)
			rc = snprintf(err->msg, sizeof err->msg,
			              "the schedule is for %d ranks but the job has %d (mpirun -np %d)",
			              (int)cs_schedule_ranks(j->whole), nranks,
			              (int)cs_schedule_ranks(j->whole)) > 0;
	}
	char *buf = NULL, *text = NULL;
	int *len = me == 0 ? malloc((size_t)nranks * sizeof *len) : NULL,
	    *at = me == 0 ? malloc((size_t)nranks * sizeof *at) : NULL, mine = 0;
	j->order = malloc((size_t)nranks * sizeof *j->order);
	if (!j->order || (me == 0 && (!len || !at)))
		rc = snprintf(err->msg, sizeof err->msg, "rank %d: out of memory", me) > 0;
	if (!rc && me == 0)
		rc = pack_slices(j->whole, &buf, len, err) != CS_OK;
	if ((rc = agree(rc ? 2 : 0, rc && !err->msg[0] ? NULL : err->msg)))
		goto out;
	if (me == 0) {
		memcpy(j->order, cs_schedule_order(j->whole), (size_t)nranks * sizeof *j->order);
		for (int r = 0, sum = 0; r < nranks; r++) {
			at[r] = sum;
			sum += len[r];
		}
	}
	MPI_Bcast(j->order, nranks, MPI_INT32_T, 0, MPI_COMM_WORLD);
	MPI_Scatter(len, 1, MPI_INT, &mine, 1, MPI_INT, 0, MPI_COMM_WORLD);
	text = malloc(mine ? (size_t)mine : 1);
	if (!text)
		MPI_Abort(MPI_COMM_WORLD, 1); /* the scatter below needs every rank */
	MPI_Scatterv(buf, len, at, MPI_CHAR, text, mine, MPI_CHAR, 0, MPI_COMM_WORLD);
	rc = cs_schedule_from_json(text, (size_t)mine, &j->mine, err) != CS_OK;
	rc = agree(rc ? 2 : 0, err->msg);
out:
	free(buf);
	free(text);
	free(len);
	free(at);
	if (rc)
		job_free(j);
	return rc;
}
