/* A program outside the tree, built against an installed compsched with
 * `pkg-config --cflags --libs compsched` (.ci/run does this): plan, validate
 * through a JSON round trip, print Figure 2's partner count, and simulate
 * the schedule on the full scene within the error bound. */
#include <stdio.h>
#include <stdlib.h>

#include <compsched/compsched.h>

int main(void)
{
	struct cs_err err;
	cs_schedule *s, *back;
	struct cs_plan_params p = {.algorithm = "2-3-swap", .ranks = 7, .width = 1024,
		.height = 1024};
	char *text;
	size_t len;
	cs_cost *cost;
	if (cs_plan(&p, &s, &err) != CS_OK || cs_schedule_to_json(s, &text, &len, &err) != CS_OK ||
	    cs_schedule_from_json(text, len, &back, &err) != CS_OK ||
	    cs_cost_create(back, &cost, &err) != CS_OK) {
		fprintf(stderr, "consumer: %s (%s)\n", err.msg, cs_status_str(err.status));
		return 1;
	}
	int most = 0;
	for (int32_t i = 1; i <= cs_cost_totals(cost)->stages; i++)
		if (cs_cost_stage(cost, i)->max_partners > most)
			most = cs_cost_stage(cost, i)->max_partners;
	printf("2-3-swap N=7: %d stages, at most %d partners a stage\n", (int)cs_schedule_stages(back),
	       most);
	struct cs_scene_params sp = {"full", 7, 1024, 1024, 1, 1.0, cs_schedule_order(back)};
	cs_layers *layers;
	cs_sim_result *r;
	if (cs_layers_scene(&sp, &layers, &err) != CS_OK ||
	    cs_simulate(back, layers, NULL, &r, &err) != CS_OK) {
		fprintf(stderr, "consumer: %s\n", err.msg);
		return 1;
	}
	double ratio = cs_sim_bound_ratio(r);
	printf("simulated: max error %.3g, %.3g of the bound\n",
	       cs_sim_error_of(r, CS_SIM_SCHEDULE)->max_abs, ratio);
	cs_sim_result_free(r);
	cs_layers_free(layers);
	cs_cost_free(cost);
	cs_schedule_free(back);
	cs_schedule_free(s);
	free(text);
	return most == 4 && ratio <= 1 ? 0 : 1;
}
