/* compsched dot and compsched matrix: a schedule's compositing tree and its
 * communication matrices, through the library's Graphviz drawing. */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <compsched/diagram.h>

#include "cli.h"
#include "output.h"

static const char *dot_help =
	"usage: compsched dot SCHEDULE.json|- [-T dot|svg|png] [-o FILE]\n"
	"       compsched dot -a ALGO -n N -p PIXELS [--order ORDER] [-T ...] [-o FILE]\n"
	"Draw the compositing tree: leaves are the ranks in visibility order, each\n"
	"group shows its stage and its ranks in assignment order (Figures 1-3).\n"
	"  -T, --format F   dot (default: DOT text), svg or png\n"
	"  -o, --output F   write F (whole or not at all) instead of stdout\n";

static const char *matrix_help =
	"usage: compsched matrix SCHEDULE.json|- [--stage S] [-T dot|svg|png] [-o FILE]\n"
	"       compsched matrix -a ALGO -n N -p PIXELS [--order ORDER] [...]\n"
	"Draw who sends to whom at each stage: cell (row, column) is shaded by the\n"
	"pixels row sends to column, as a fraction of the image (at most 128 ranks).\n"
	"      --stage S    one stage (default: all, side by side)\n"
	"  -T, --format F   svg (default), png or dot\n"
	"  -o, --output F   write F (whole or not at all) instead of stdout\n";

static int draw(int argc, char **argv, bool matrix)
{
	enum { O_ORDER = 256, O_STAGE };
	static const struct option opts[] = {
		{"algorithm", required_argument, NULL, 'a'}, {"ranks", required_argument, NULL, 'n'},
		{"pixels", required_argument, NULL, 'p'},    {"order", required_argument, NULL, O_ORDER},
		{"format", required_argument, NULL, 'T'},    {"output", required_argument, NULL, 'o'},
		{"stage", required_argument, NULL, O_STAGE}, {"help", no_argument, NULL, 'h'},
		{NULL, 0, NULL, 0}};
	const char *alg = NULL, *ranks = NULL, *pixels = NULL, *order = NULL, *output = NULL,
	           *file = NULL;
	enum cs_diagram_format fmt = matrix ? CS_DIAGRAM_SVG : CS_DIAGRAM_DOT;
	int64_t stage = 0;
	struct cs_err err;
	int c;
	opterr = 0;
	optind = 1;
	while ((c = getopt_long(argc, argv, ":a:n:p:T:o:h", opts, NULL)) != -1) {
		switch (c) {
		case 'a': alg = optarg; break;
		case 'n': ranks = optarg; break;
		case 'p': pixels = optarg; break;
		case O_ORDER: order = optarg; break;
		case 'o': output = optarg; break;
		case 'T':
			if (cs_diagram_format_parse(optarg, &fmt, &err) != CS_OK)
				return fail_err(&err);
			break;
		case O_STAGE:
			if (!matrix)
				return fail("--stage applies to matrix only");
			if (!parse_i64(optarg, 1, INT32_MAX, &stage))
				return fail("--stage: '%s' is not a stage number (1, 2, ...)", optarg);
			break;
		case 'h': fputs(matrix ? matrix_help : dot_help, stdout); return 0;
		case ':': return fail("option %s needs a value; see --help", argv[optind - 1]);
		default: return fail("unknown option %s; see --help", argv[optind - 1]);
		}
	}
	if (optind < argc)
		file = argv[optind++];
	if (optind < argc)
		return fail("unexpected argument '%s'; see --help", argv[optind]);
	cs_schedule *s = NULL;
	int rc = load_or_plan(file, alg, ranks, pixels, order, &s);
	if (rc)
		return rc;
	if (!output && fmt == CS_DIAGRAM_PNG && isatty(fileno(stdout))) {
		cs_schedule_free(s);
		return fail("PNG is binary: give -o FILE or redirect standard output");
	}
	struct output o;
	if (!output_open(&o, output)) {
		cs_schedule_free(s);
		return write_failed(output);
	}
	enum cs_status st = matrix ? cs_draw_matrix(s, (int32_t)stage, fmt, o.f, &err)
	                           : cs_draw_tree(s, fmt, o.f, &err);
	cs_schedule_free(s);
	if (st != CS_OK) {
		output_abort(&o);
		return fail_err(&err);
	}
	return output_commit(&o) ? 0 : write_failed(output);
}

int cmd_dot(int argc, char **argv) { return draw(argc, argv, false); }
int cmd_matrix(int argc, char **argv) { return draw(argc, argv, true); }
