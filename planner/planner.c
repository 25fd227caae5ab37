/* The algorithm table and cs_plan(): argument checks shared by every
 * algorithm, then the algorithm's own plan function. */
#include <stdlib.h>
#include <string.h>

#include "algorithm.h"

static const struct cs_algorithm *const algorithms[] = {
	&cs_algo_two_three_swap,
	&cs_algo_binary_swap,
	&cs_algo_reduced_binary_swap,
	&cs_algo_padded_binary_swap,
	&cs_algo_direct_send,
	&cs_algo_radix_k,
	&cs_algo_tree,
	&cs_algo_telescoping,
	&cs_algo_234_swap,
};
#define NALGO (sizeof algorithms / sizeof algorithms[0])

size_t cs_algorithm_count(void) { return NALGO; }

const char *cs_algorithm_name(size_t i) { return i < NALGO ? algorithms[i]->name : NULL; }

const char *cs_algorithm_summary(size_t i) { return i < NALGO ? algorithms[i]->summary : NULL; }

static const struct cs_algorithm *find(const char *name)
{
	for (size_t i = 0; name && i < NALGO; i++)
		if (strcmp(algorithms[i]->name, name) == 0)
			return algorithms[i];
	return NULL;
}

enum cs_status cs_algorithm_supports(const char *name, int32_t ranks, struct cs_err *err)
{
	const struct cs_algorithm *a = find(name);
	if (!a) {
		char list[256] = "";
		for (size_t i = 0; i < NALGO; i++) {
			strncat(list, i ? ", " : "", sizeof list - strlen(list) - 1);
			strncat(list, algorithms[i]->name, sizeof list - strlen(list) - 1);
		}
		return cs__fail(err, CS_EINVAL, "unknown algorithm '%s' (known: %s)",
		                name ? name : "(null)", list);
	}
	if (ranks < 1 || ranks > CS_MAX_RANKS)
		return cs__fail(err, ranks < 1 ? CS_EINVAL : CS_ELIMIT,
		                "rank count %d is outside 1..%d", (int)ranks, (int)CS_MAX_RANKS);
	return a->supports ? a->supports(ranks, err) : CS_OK;
}

static enum cs_status plan_with(const struct cs_plan_params *p, const struct cs__plan_sink *sink,
                                cs_schedule **out, struct cs_err *err)
{
	*out = NULL;
	enum cs_status st = cs_algorithm_supports(p->algorithm, p->ranks, err);
	if (st != CS_OK)
		return st;
	if (p->width < 1 || p->height < 1 || p->width > CS_MAX_PIXELS ||
	    p->height > CS_MAX_PIXELS / p->width)
		return cs__fail(err, p->width < 1 || p->height < 1 ? CS_EINVAL : CS_ELIMIT,
		                "image %lldx%lld is outside 1..%lld pixels", (long long)p->width,
		                (long long)p->height, (long long)CS_MAX_PIXELS);
	if (p->order) {
		unsigned char *seen = calloc((size_t)p->ranks, 1);
		if (!seen)
			return cs__fail(err, CS_ENOMEM, "out of memory");
		for (int32_t i = 0; i < p->ranks; i++) {
			int32_t r = p->order[i];
			if (r < 0 || r >= p->ranks || seen[r]) {
				free(seen);
				return cs__fail(err, CS_EINVAL,
				                "order[%d]: %d is %s; the order must list each rank 0..%d once",
				                (int)i, (int)r, r < 0 || r >= p->ranks ? "out of range" : "repeated",
				                (int)p->ranks - 1);
			}
			seen[r] = 1;
		}
		free(seen);
	}
	const struct cs_algorithm *a = find(p->algorithm);
	cs_schedule *s = cs__schedule_new(a->name, p->ranks, p->width, p->height, p->order);
	if (!s)
		return cs__fail(err, CS_ENOMEM, "out of memory");
	s->sink = sink;
	st = a->plan(s, p, err);
	s->sink = NULL;
	if (st == CS_OK && !sink) {
		cs__canonicalize(s);
		st = cs__finish(s, err);
	} else if (st == CS_OK && (s->oom || s->bug)) {
		st = cs__fail(err, s->oom ? CS_ENOMEM : CS_EINVALID,
		              s->oom ? "out of memory planning %d ranks"
		                     : "planner bug: %d ranks: a record for a stage that is not there",
		              (int)p->ranks);
	}
	if (st != CS_OK) {
		cs_schedule_free(s);
		return st;
	}
	*out = s;
	return CS_OK;
}

enum cs_status cs_plan(const struct cs_plan_params *p, cs_schedule **out, struct cs_err *err)
{
	return plan_with(p, NULL, out, err);
}

enum cs_status cs__plan_stream(const struct cs_plan_params *p, const struct cs__plan_sink *sink,
                               cs_schedule **out, struct cs_err *err)
{
	return plan_with(p, sink, out, err);
}

enum cs_status cs_plan_size(const struct cs_plan_params *p, struct cs_plan_size *out,
                            struct cs_err *err)
{
	enum cs_status st = cs_algorithm_supports(p->algorithm, p->ranks, err);
	if (st != CS_OK)
		return st;
	const struct cs_algorithm *a = find(p->algorithm);
	const int64_t n = p->ranks;
	const int64_t stages = cs__log2_floor(n) + 2; /* ceil(log2 N) + 1 hand-over stage */
	int64_t m, src;
	if (a->bound) {
		a->bound(p->ranks, p, &m, &src);
	} else {
		/* log-depth schedules: per stage at most two messages per slot of
		 * the 2^ceil(log2 N) < 2N a stage can use (padded binary swap's
		 * stand-ins send for several slots), and at most three sources per
		 * message-fed blend plus the rank itself */
		m = 4 * n * stages;
		src = 3 * m + 2 * n * stages;
	}
	out->messages = m;
	out->blend_sources = src;
	/* the records, their canonical-order copies, the groups and tree */
	out->bytes = 2 * (m * (int64_t)sizeof(struct cs_message) +
	                  (m + n * stages) * (int64_t)sizeof(struct cs_blend) + src * 4) +
	             n * stages * (4 + 16 + 16) + n * 64 + 4096;
	return CS_OK;
}
