/* cs_layout() (compsched/layout.h): the public headers' sizes, offsets and
 * constants by name, for bindings that mirror them (python/compsched/_lib.py
 * checks every struct, field and constant it uses at import).  Types only:
 * it includes the public headers and calls nothing above the core.  A
 * struct a binding mirrors must be here with all its fields; a new field
 * is a new row. */
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include <compsched/compsched.h>
#include <compsched/layout.h>

#define STRUCT(t) {"struct " #t, (int64_t)sizeof(struct t)}
#define FIELD(t, f) {#t "." #f, (int64_t)offsetof(struct t, f)}
#define CONST(c) {#c, (int64_t)(c)}

static const struct {
	const char *name;
	int64_t value;
} layout[] = {
	STRUCT(cs_err),
	FIELD(cs_err, status),
	FIELD(cs_err, msg),
	STRUCT(cs_plan_params),
	FIELD(cs_plan_params, algorithm),
	FIELD(cs_plan_params, ranks),
	FIELD(cs_plan_params, width),
	FIELD(cs_plan_params, height),
	FIELD(cs_plan_params, order),
	FIELD(cs_plan_params, k),
	FIELD(cs_plan_params, nk),
	FIELD(cs_plan_params, k_target),
	FIELD(cs_plan_params, k_rule),
	STRUCT(cs_message),
	FIELD(cs_message, src),
	FIELD(cs_message, dst),
	FIELD(cs_message, begin),
	FIELD(cs_message, end),
	STRUCT(cs_blend),
	FIELD(cs_blend, rank),
	FIELD(cs_blend, nsources),
	FIELD(cs_blend, begin),
	FIELD(cs_blend, end),
	FIELD(cs_blend, sources),
	STRUCT(cs_piece),
	FIELD(cs_piece, rank),
	FIELD(cs_piece, begin),
	FIELD(cs_piece, end),
	STRUCT(cs_stage_cost),
	FIELD(cs_stage_cost, stage),
	FIELD(cs_stage_cost, messages),
	FIELD(cs_stage_cost, max_nsend),
	FIELD(cs_stage_cost, max_nrecv),
	FIELD(cs_stage_cost, max_partners),
	FIELD(cs_stage_cost, max_psend),
	FIELD(cs_stage_cost, max_precv),
	FIELD(cs_stage_cost, max_psendrecv),
	FIELD(cs_stage_cost, max_pblend),
	FIELD(cs_stage_cost, pixels_moved),
	STRUCT(cs_cost_totals),
	FIELD(cs_cost_totals, stages),
	FIELD(cs_cost_totals, nsendrecv),
	FIELD(cs_cost_totals, psendrecv),
	FIELD(cs_cost_totals, pblend),
	FIELD(cs_cost_totals, rank_nsendrecv),
	FIELD(cs_cost_totals, rank_psendrecv),
	FIELD(cs_cost_totals, rank_pblend),
	FIELD(cs_cost_totals, pixels_moved),
	FIELD(cs_cost_totals, messages),
	STRUCT(cs_net),
	FIELD(cs_net, latency),
	FIELD(cs_net, bandwidth),
	FIELD(cs_net, blend_rate),
	FIELD(cs_net, bytes_per_pixel),
	STRUCT(cs_prediction),
	FIELD(cs_prediction, t_latency),
	FIELD(cs_prediction, t_transfer),
	FIELD(cs_prediction, t_blend),
	FIELD(cs_prediction, t_comp),
	FIELD(cs_prediction, t_comp_rank),
	STRUCT(cs_sim_options),
	FIELD(cs_sim_options, format),
	FIELD(cs_sim_options, blank_alpha),
	FIELD(cs_sim_options, opaque_alpha),
	FIELD(cs_sim_options, dense),
	FIELD(cs_sim_options, sequential),
	FIELD(cs_sim_options, window),
	FIELD(cs_sim_options, memory_budget),
	STRUCT(cs_sim_error),
	FIELD(cs_sim_error, max_abs),
	FIELD(cs_sim_error, rmse),
	FIELD(cs_sim_error, psnr),
	FIELD(cs_sim_error, max_pixel),
	STRUCT(cs_time_options),
	FIELD(cs_time_options, bytes_per_pixel),
	FIELD(cs_time_options, lockstep),
	FIELD(cs_time_options, gather),
	FIELD(cs_time_options, order),
	FIELD(cs_time_options, engine),
	STRUCT(cs_resource_load),
	FIELD(cs_resource_load, id),
	FIELD(cs_resource_load, bytes),
	FIELD(cs_resource_load, utilisation),
	STRUCT(cs_stage_time),
	FIELD(cs_stage_time, stage),
	FIELD(cs_stage_time, start),
	FIELD(cs_stage_time, end),
	FIELD(cs_stage_time, exchange),
	FIELD(cs_stage_time, blend),
	FIELD(cs_stage_time, slowest),
	FIELD(cs_stage_time, link),
	FIELD(cs_stage_time, nic),
	STRUCT(cs_candidate),
	FIELD(cs_candidate, algorithm),
	FIELD(cs_candidate, k),
	FIELD(cs_candidate, nk),
	FIELD(cs_candidate, skipped),
	FIELD(cs_candidate, messages),
	FIELD(cs_candidate, stages),
	FIELD(cs_candidate, nsendrecv),
	FIELD(cs_candidate, psendrecv),
	FIELD(cs_candidate, pblend),
	FIELD(cs_candidate, pixels_moved),
	FIELD(cs_candidate, predicted),
	FIELD(cs_candidate, simulated),
	FIELD(cs_candidate, bound),
	FIELD(cs_candidate, pruned),
	FIELD(cs_candidate, untimed),
	STRUCT(cs_choice),
	FIELD(cs_choice, by_simulation),
	FIELD(cs_choice, count),
	FIELD(cs_choice, c),
	CONST(CS_OK),
	CONST(CS_EINVAL),
	CONST(CS_EUNSUPPORTED),
	CONST(CS_ENOMEM),
	CONST(CS_EIO),
	CONST(CS_EPARSE),
	CONST(CS_EFORMAT),
	CONST(CS_EINVALID),
	CONST(CS_ELIMIT),
	CONST(CS_EINTERNAL),
	CONST(CS_EDEPENDENCY),
	CONST(CS_ERR_MSG_SIZE),
	CONST(CS_MAX_RANKS),
	CONST(CS_RADIX_K_MAX_FACTORS),
	CONST(CS_K_RULE_MINIGRAPHICS),
	CONST(CS_K_RULE_ICET),
	CONST(CS_K_RULE_COUNT),
	CONST(CS_CHOOSE_MAX),
	CONST(CS_RGBA32F),
	CONST(CS_RGBA16F),
	CONST(CS_RGBA8),
	CONST(CS_SIM_SCHEDULE),
	CONST(CS_SIM_SEQUENTIAL_F2B),
	CONST(CS_SIM_SEQUENTIAL_B2F),
	CONST(CS_ORDER_PLATFORM),
	CONST(CS_ORDER_PLAIN),
	CONST(CS_ORDER_STAGGERED),
	CONST(CS_ENGINE_FLOW),
	CONST(CS_ENGINE_SIMGRID),
};

int64_t cs_layout(const char *name)
{
	if (!name)
		return -1;
	for (size_t i = 0; i < sizeof layout / sizeof layout[0]; i++)
		if (strcmp(layout[i].name, name) == 0)
			return layout[i].value;
	return -1;
}

void cs_free(void *p)
{
	free(p);
}
