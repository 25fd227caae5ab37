/* compsched validate: a schedule file against every rule of the format. */
#include <getopt.h>
#include <inttypes.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <compsched/compsched.h>

#include "cli.h"
#include "plan.h"

static const char *validate_help =
	"usage: compsched validate FILE|-\n"
	"Load a schedule and check every rule of the format; print a one-line\n"
	"summary and exit 0, or name the first offending field and exit 2.\n";

int cmd_validate(int argc, char **argv)
{
	struct plan_args a = {0};
	const char *file = NULL;
	int rc = get_plan_opts(argc, argv, &a, validate_help, true, &file);
	if (rc)
		return rc < 0 ? 0 : rc;
	if (a.algorithm || a.ranks || a.pixels || a.order || a.output || a.k || a.k_target ||
	    a.k_rule || a.model || a.explain || a.pa.platform || a.rank || a.sc.any)
		return fail("validate takes only a FILE; see --help");
	cs_schedule *s;
	if ((rc = load_arg(file, &s)))
		return rc;
	size_t nm = 0;
	for (int32_t i = 1; i <= cs_schedule_stages(s); i++) {
		size_t c;
		cs_schedule_messages(s, i, &c);
		nm += c;
	}
	printf("%s: valid %s schedule, %d ranks, %" PRId64 " pixels, %d stages, %zu messages\n",
	       strcmp(file, "-") ? file : "stdin", cs_schedule_algorithm(s), (int)cs_schedule_ranks(s),
	       cs_schedule_pixels(s), (int)cs_schedule_stages(s), nm);
	cs_schedule_free(s);
	return 0;
}
