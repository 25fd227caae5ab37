/* A program outside the tree, built against an installed compsched with
 * `pkg-config --cflags --libs compsched` (.ci/run does this): plan, validate
 * through a JSON round trip, and print Figure 2's partner count. */
#include <stdio.h>
#include <stdlib.h>

#include <compsched/compsched.h>

int main(void)
{
	struct cs_err err;
	cs_schedule *s, *back;
	struct cs_plan_params p = {"2-3-swap", 7, 1024, 1024, NULL};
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
	cs_cost_free(cost);
	cs_schedule_free(back);
	cs_schedule_free(s);
	free(text);
	return most == 4 ? 0 : 1;
}
