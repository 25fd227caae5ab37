/* cs_sweep_row(): one (algorithm, N, P) measured as every sweep prints it,
 * so that `compsched sweep`, `compsched compare` and Python's sweep() read
 * the same numbers from one place.  Planning is skipped past
 * CS_CHOOSE_MESSAGE_LIMIT (the planner's estimate stands in) and timing past
 * CS_CHOOSE_TIME_LIMIT, the limits -a auto uses (choose.h); the bound of a
 * planned schedule comes from its records, of an unplanned one from the
 * records streamed (cs_time_bound_plan), which leaves out the per-message
 * terms and is the looser of the two. */
#include <string.h>

#include "net.h"

enum cs_status cs_sweep_row(const struct cs_plan_params *params, const struct cs_net *net,
                            const cs_platform *p, const struct cs_time_options *o, bool time,
                            struct cs_sweep_row *row, cs_cost **cost, struct cs_err *err)
{
	*row = (struct cs_sweep_row){.t_sim = -1};
	if (cost)
		*cost = NULL;
	const struct cs_time_options none = {0};
	if (!o)
		o = &none;
	struct cs_plan_size z;
	enum cs_status st = cs_plan_size(params, &z, err);
	if (st != CS_OK)
		return st;
	if (z.messages > CS_CHOOSE_MESSAGE_LIMIT) {
		row->messages = z.messages;
		/* a scene's traffic needs the schedule: no bound then */
		row->bounded = p && !o->layers;
		return row->bounded ? cs_time_bound_plan(params, p, o, &row->bound, err) : CS_OK;
	}
	cs_schedule *s;
	if ((st = cs_plan(params, &s, err)) != CS_OK)
		return st;
	cs_cost *c = NULL;
	cs_traffic *own = NULL;
	if ((st = cs_cost_create(s, &c, err)) != CS_OK ||
	    (st = cs_cost_predict(c, net, &row->predicted, err)) != CS_OK)
		goto out;
	row->planned = true;
	row->totals = *cs_cost_totals(c);
	row->messages = (int64_t)row->totals.messages;
	if (row->totals.stages > CS_SWEEP_MAX_STAGES) {
		st = cs__fail(err, CS_EINTERNAL, "%s N=%d: %d stages, more than a sweep row holds (%d)",
		              params->algorithm, (int)params->ranks, (int)row->totals.stages,
		              CS_SWEEP_MAX_STAGES);
		goto out;
	}
	for (int32_t i = 1; i <= row->totals.stages; i++)
		row->max_partners[i - 1] = cs_cost_stage(c, i)->max_partners;
	/* a scene's traffic, once for the bound and the timing */
	struct cs_time_options with;
	if (p && (st = cs__net_traffic(s, o, &with, &own, &o, err)) != CS_OK)
		goto out;
	if (p && (st = cs_time_bound(s, p, o, &row->bound, err)) != CS_OK)
		goto out;
	row->bounded = p != NULL;
	if (p && time && row->messages <= CS_CHOOSE_TIME_LIMIT) {
		cs_timing *t;
		st = cs_time_schedule(s, p, o, &t, err);
		if (st == CS_ESTOPPED) {
			/* the engine's budget: the bound answers for it */
			row->stopped = true;
			st = CS_OK;
			goto out;
		}
		if (st != CS_OK)
			goto out;
		row->t_sim = cs_timing_makespan(t);
		row->timed = true;
		cs_timing_free(t);
	}
out:
	if (st == CS_OK && cost) {
		*cost = c;
		c = NULL;
	}
	cs_cost_free(c);
	cs_traffic_free(own);
	cs_schedule_free(s);
	if (st != CS_OK)
		row->planned = row->timed = row->bounded = false;
	return st;
}
