/* compsched: the command-line tool.  Thin: it parses arguments, calls the
 * library through its public headers, and prints.  Bad input exits with
 * status 2 and one line on stderr; nothing partial lands under an output
 * name.  This file is main() and the command table; each command has its
 * own file (cli.h lists them). */
#if defined(__GLIBC__) || defined(__linux__)
#include <malloc.h>
#endif
#include <stdio.h>
#include <string.h>

#include <compsched/compsched.h>

#include "cli.h"

static int cmd_algorithms(int argc, char **argv)
{
	if (argc == 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
		fputs("usage: compsched algorithms\n"
		      "List the algorithms, a line each: the name -a takes and what it is.\n",
		      stdout);
		return 0;
	}
	if (argc > 1)
		return fail("algorithms takes no arguments");
	for (size_t i = 0; i < cs_algorithm_count(); i++)
		printf("%-24s %s\n", cs_algorithm_name(i), cs_algorithm_summary(i));
	printf("%-24s %s\n", "auto",
	       "plan/cost/simulate/dot/matrix: the one above with the lowest predicted T_comp");
	return 0;
}

/* Every command, in the order the main help lists them. */
static const struct {
	const char *name, *summary;
	int (*run)(int, char **);
} commands[] = {
	{"reproduce", "the paper's Figure 7 and Table 1 statistics, plots and a summary",
	 cmd_reproduce},
	{"plan", "print the schedule of an algorithm as JSON", cmd_plan},
	{"validate", "check a schedule file against every rule of the format", cmd_validate},
	{"cost", "per-stage costs and the paper's predicted time for a schedule", cmd_cost},
	{"sweep", "cost figures for algorithms over a range of rank counts", cmd_sweep},
	{"compare", "every algorithm side by side under the model, and a plot", cmd_compare},
	{"simulate", "run a schedule on images in memory: the composite and its error",
	 cmd_simulate},
	{"time", "a schedule timed on a modeled network (link and NIC contention)", cmd_time},
	{"traffic", "what a schedule sends for a scene: bytes per message, pixels per blend", cmd_traffic},
	{"dot", "a schedule's compositing tree as Graphviz (DOT, SVG, PNG)", cmd_dot},
	{"matrix", "a schedule's communication matrix, per stage or summed", cmd_matrix},
	{"platform", "list the network presets, or print one in the platform text form",
	 cmd_platform},
	{"algorithms", "list the algorithms", cmd_algorithms},
};

int main(int argc, char **argv)
{
#ifdef M_TRIM_THRESHOLD
	/* A sweep plans and frees thousands of schedules of megabytes each; with
	 * glibc's defaults every one comes from fresh mmap'd or trimmed pages and
	 * page faults cost more than the planning (seen with perf: most of the
	 * time went to faults in the kernel). */
	mallopt(M_MMAP_THRESHOLD, 32 << 20); /* glibc's maximum on 64-bit */
	mallopt(M_TRIM_THRESHOLD, 1 << 30);
	mallopt(M_TOP_PAD, 64 << 20);
#endif
	if (argc < 2)
		return fail("a command is required; see --help");
	const char *c = argv[1];
	if (strcmp(c, "--help") == 0 || strcmp(c, "-h") == 0 || strcmp(c, "help") == 0) {
		/* from the table main() dispatches on, so a command cannot go unlisted */
		fputs("usage: compsched COMMAND [OPTIONS]\n"
		      "Image compositing schedules for sort-last parallel rendering, as data.\n"
		      "Commands:\n",
		      stdout);
		for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
			printf("  %-11s %s\n", commands[i].name, commands[i].summary);
		fputs("`compsched COMMAND --help` describes each command.\n", stdout);
		return 0;
	}
	if (strcmp(c, "--version") == 0) {
		printf("compsched %s\n", COMPSCHED_VERSION);
		return 0;
	}
	for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
		if (strcmp(c, commands[i].name) == 0) {
			static char name[64];
			snprintf(name, sizeof name, "compsched %s", c);
			cmd = name;
			return commands[i].run(argc - 1, argv + 1);
		}
	return fail("unknown command '%s'; see --help", c);
}
