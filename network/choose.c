/* cs_plan_auto_on(): the chooser of planner/choose.c with the simulated
 * makespan as its yardstick.  Equation 10 has no contention term, so it
 * ranks direct send first at almost every N (REPRODUCTION.md); the flow
 * engine charges what the network shares, which is what the seed paper's
 * Figure 6 measured. */
#include "net.h"

struct scorer {
	const cs_platform *p;
	struct cs_time_options o;
};

static enum cs_status bound(void *ctx, const struct cs_plan_params *p, double *out,
                            struct cs_err *err)
{
	const struct scorer *k = ctx;
	struct cs_time_bound b = {0};
	enum cs_status st;
	struct cs_plan_size z = {0};
	if (k->o.layers && (st = cs_plan_size(p, &z, err)) != CS_OK)
		return st;
	if (k->o.layers && z.messages > CS_CHOOSE_TIME_LIMIT) {
		/* too many messages to time: no traffic counted for it either (at
		 * N = 4096 direct send's 16.8 million links took minutes), but a
		 * bound that holds for any images: every message its latency and
		 * overheads, no byte moved, no blend */
		struct cs_time_options none = k->o;
		none.layers = NULL;
		none.sim = NULL;
		none.bytes_per_pixel = 1e-300;
		st = cs_time_bound_plan(p, k->p, &none, &b, err);
	} else if (k->o.layers) {
		/* a scene's traffic needs the schedule: planned for its bound (a
		 * streamed plan's dense bytes do not bound a sparse time) */
		cs_schedule *s = NULL;
		st = cs_plan(p, &s, err);
		if (st == CS_OK)
			st = cs_time_bound(s, k->p, &k->o, &b, err);
		cs_schedule_free(s);
	} else {
		st = cs_time_bound_plan(p, k->p, &k->o, &b, err);
	}
	*out = b.makespan;
	return st;
}

static enum cs_status score(void *ctx, const cs_schedule *s, struct cs_candidate *c,
                            struct cs_err *err)
{
	const struct scorer *k = ctx;
	cs_timing *t;
	enum cs_status st = cs_time_schedule(s, k->p, &k->o, &t, err);
	if (st == CS_ESTOPPED) {
		/* past the engine's budget: its bound stands, as for a schedule
		 * of too many messages to time */
		c->untimed = true;
		return CS_OK;
	}
	if (st != CS_OK)
		return st;
	c->simulated = cs_timing_makespan(t);
	cs_timing_free(t);
	return CS_OK;
}

enum cs_status cs__plan_auto_on(const struct cs_plan_params *params, const struct cs_net *net,
                                const cs_platform *platform, const struct cs_time_options *o,
                                bool prune, struct cs_choice *why, cs_schedule **out,
                                struct cs_err *err)
{
	struct scorer k = {platform, o ? *o : (struct cs_time_options){0}};
	enum cs_status st =
		cs__plan_auto_scored(params, net, score, prune ? bound : NULL, &k, why, out, err);
	if (st == CS_OK) {
		struct cs_parameters *p = cs__schedule_parameters_edit(*out);
		snprintf(p->platform, sizeof p->platform, "%s", cs_platform_name(platform));
		snprintf(p->engine, sizeof p->engine, "%s",
		         k.o.engine == CS_ENGINE_SIMGRID ? "simgrid" : "flow");
	}
	return st;
}

enum cs_status cs_plan_auto_on(const struct cs_plan_params *params, const struct cs_net *net,
                               const cs_platform *platform, const struct cs_time_options *o,
                               struct cs_choice *why, cs_schedule **out, struct cs_err *err)
{
	return cs__plan_auto_on(params, net, platform, o, true, why, out, err);
}
