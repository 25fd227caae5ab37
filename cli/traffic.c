/* compsched traffic: what a schedule sends for one scene, as TSV that
 * `compsched time --traffic` reads back. */
#include <getopt.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"
#include "output.h"
#include "scene.h"

static const char *traffic_help =
	"usage: compsched traffic SCHEDULE.json|- [OPTIONS] -o FILE\n"
	"       compsched traffic -a ALGO -n N -p WxH [--order ORDER] [OPTIONS] -o FILE\n"
	"What the schedule sends for one scene, found by the simulator's pass over\n"
	"its images (windows of bounded memory; no composite, no reference): per link\n"
	"(a stage's messages from one rank to another, one message on the wire) its\n"
	"runs, active pixels and bytes as compsched-mpi sends them (8 bytes of run\n"
	"count, 8 a run, the active pixels in the storage format), and per blend\n"
	"record the pixels entering it, as TSV (docs/network.md, \"Traffic\").\n"
	"`compsched time ... --traffic FILE` times each message at its bytes.\n"
	"Images (the full scene when none is named):\n"
	SCENE_HELP_IMAGES
	"Execution:\n"
	SCENE_HELP_RUN
	"Output:\n"
	"  -o, --output FILE     the TSV (- for standard output), whole or not at all\n"
	"Prints the links, their bytes against the dense ones and the blank links,\n"
	"and the time of the pass (the images read and the schedule run) and of the\n"
	"writing.\n"
	"With -a, the bricks scene plans in its view order unless --order is given\n"
	"(the file records the order; time --traffic plans in it).\n";

static double now(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int cmd_traffic(int argc, char **argv)
{
	enum { O_ORDER = 256 };
	static const struct option opts[] = {
		{"algorithm", required_argument, NULL, 'a'}, {"ranks", required_argument, NULL, 'n'},
		{"pixels", required_argument, NULL, 'p'},    {"order", required_argument, NULL, O_ORDER},
		SCENE_OPTIONS,
		{"output", required_argument, NULL, 'o'},    {"help", no_argument, NULL, 'h'},
		{NULL, 0, NULL, 0}};
	const char *algorithm = NULL, *ranks = NULL, *pixels = NULL, *order = NULL, *output = NULL;
	struct scene_args sc = scene_args_default();
	int c, rc;
	opterr = 0;
	optind = 1;
	while ((c = getopt_long(argc, argv, ":a:n:p:o:h", opts, NULL)) != -1) {
		switch (c) {
		case 'a': algorithm = optarg; break;
		case 'n': ranks = optarg; break;
		case 'p': pixels = optarg; break;
		case O_ORDER: order = optarg; break;
		case 'o': output = optarg; break;
		SCENE_CASES:
			if ((rc = scene_opt(c, optarg, &sc)))
				return rc;
			break;
		case 'h': fputs(traffic_help, stdout); return 0;
		case ':': return fail("option %s needs a value; see --help", argv[optind - 1]);
		default: return fail("unknown option %s; see --help", argv[optind - 1]);
		}
	}
	const char *file = optind < argc ? argv[optind++] : NULL;
	if (optind < argc)
		return fail("unexpected argument '%s'; see --help", argv[optind]);
	if (file && (algorithm || ranks || pixels || order))
		return fail("give a SCHEDULE file or -a/-n/-p, not both");
	if (!file && !algorithm)
		return fail("a SCHEDULE file or -a ALGO -n N -p WxH is required; see --help");
	if (!output)
		return fail("-o FILE is required (- for standard output)");
	if ((rc = scene_check(&sc)))
		return rc;
	if (strcmp(output, "-") != 0 && !output_probe(output))
		return write_failed(output);
	cs_schedule *s = NULL;
	if ((rc = scene_plan(&sc, file, algorithm, ranks, pixels, order, &s)))
		return rc;
	cs_traffic *t = NULL;
	const double t0 = now();
	rc = traffic_of(&sc, s, &t);
	const double t1 = now();
	if (!rc) {
		char src[512], desc[400];
		scene_describe(&sc, desc, sizeof desc);
		snprintf(src, sizeof src, "%s, %d ranks, %" PRId64 "x%" PRId64 ", %s",
		         cs_schedule_algorithm(s), (int)cs_schedule_ranks(s), cs_schedule_width(s),
		         cs_schedule_height(s), desc);
		struct output o;
		if (!output_open(&o, output))
			rc = write_failed(output);
		else if (!cs_traffic_write(t, src, o.f)) {
			output_abort(&o);
			rc = write_failed(output);
		} else if (!output_commit(&o))
			rc = write_failed(output);
		if (!rc) {
			FILE *say = strcmp(output, "-") == 0 ? stderr : stdout;
			print_traffic_summary(say, t);
			fprintf(say, "time: the pass over the images %.3f s (reading them included), "
			             "writing %.3f s\n", t1 - t0, now() - t1);
		}
	}
	cs_traffic_free(t);
	cs_schedule_free(s);
	return rc;
}
