/* The arguments of the commands that make one schedule (plan, validate,
 * cost) and the helpers they share (cli/plan.c).  The tool's own: not part
 * of the helper library compsched-mpi links. */
#ifndef COMPSCHED_CLI_PLAN_H
#define COMPSCHED_CLI_PLAN_H

#include <stdbool.h>
#include <stdio.h>

#include <compsched/compsched.h>

#include "cli.h"
#include "scene.h"

struct plan_args {
	const char *algorithm, *pixels, *order, *output, *ranks, *k, *k_target, *k_rule, *rank;
	struct cs_net net;
	bool model, explain; /* a MODEL option or --explain was given */
	struct platform_args pa; /* -a auto --platform: choose by simulated time */
	struct scene_args sc;    /* and on these images (pa.scene points here when given) */
};

/* The options of plan, validate and cost (help is the command's text):
 * 0, -1 after --help, or 2 after printing what is wrong; with file_ok a
 * FILE argument may follow, into *file. */
int get_plan_opts(int argc, char **argv, struct plan_args *a, const char *help, bool file_ok,
                  const char **file);
/* The schedule -a/-n/-p/--order/--k... describe; say: where -a auto's
 * reason goes (NULL: nowhere).  0 or the exit status. */
int make_schedule(const struct plan_args *a, FILE *say, cs_schedule **s);
/* --rank R: replace *s by rank R's slice (on failure *s is freed). */
int slice_arg(const char *rank, cs_schedule **s);
/* A schedule FILE ("-": standard input), required. */
int load_arg(const char *file, cs_schedule **s);

#endif
