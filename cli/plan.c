/* compsched plan: an algorithm's schedule as JSON; and the options and
 * helpers plan, validate and cost share (plan.h). */
#include <getopt.h>
#include <inttypes.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <compsched/compsched.h>

#include "cli.h"
#include "output.h"
#include "plan.h"

static const char *plan_help =
	"usage: compsched plan -a ALGO -n N -p PIXELS [--order ORDER] [-o FILE]\n"
	"Print the schedule of ALGO for N ranks and PIXELS (WxH or a count) as JSON.\n"
	"  -a, --algorithm ALGO  see `compsched algorithms`; auto picks the one with the\n"
	"                        lowest predicted T_comp under MODEL and says why on stderr\n"
	"  -n, --ranks N         1..1048576\n"
	"  -p, --pixels PIXELS   WxH (scanline order) or a pixel count\n"
	"      --order ORDER     visibility order front to back: front (default: rank 0\n"
	"                        in front), reverse, or a comma list of all N ranks\n"
	"  -o, --output FILE     write FILE (whole or not at all) instead of stdout\n"
	"      --k LIST          radix-k: the factors per round, e.g. 8,8,4 (product N)\n"
	"      --k-target K      radix-k: factor N near K (default 8)\n"
	"      --k-rule RULE     radix-k: how to factor N near K: minigraphics (default:\n"
	"                        the target, else the largest divisor below it, else the\n"
	"                        smallest above) or icet (IceT's: the divisor nearest K\n"
	"                        in [2, 2K), else one round of what remains)\n"
	"      --explain         with -a auto: every candidate and its predicted time\n"
	"      --rank R          print only rank R's slice (its messages, blends, groups\n"
	"                        and final pieces, with \"slice\": R; README, format)\n"
	"      --platform P      with -a auto: choose by the simulated time on platform P\n"
	"                        (`compsched time`), equation 10 shown beside it; also\n"
	"                        --engine, --ranks-per-node, --mapping, --send-order, --set\n"
	"      --max-visits V    with -a auto --platform: the flow engine's budget for each\n"
	"                        candidate (default 2^30 flow visits, 0: none); one past it\n"
	"                        keeps its lower bound, untimed (--explain says so)\n"
	"      --scene NAME, --images DIR (and --seed, --coverage, --format, --blank-alpha,\n"
	"                        --opaque-alpha, --dense, --window, --memory, --clamp): with\n"
	"                        -a auto --platform, time each candidate at what it sends\n"
	"                        for those images (`compsched traffic`), planned in the\n"
	"                        scene's view order; --explain shows the dense choice too\n"
	MODEL_HELP;



int get_plan_opts(int argc, char **argv, struct plan_args *a, const char *help,
                         bool file_ok, const char **file)
{
	static const struct option opts[] = {
		{"algorithm", required_argument, NULL, 'a'}, {"ranks", required_argument, NULL, 'n'},
		{"pixels", required_argument, NULL, 'p'},    {"order", required_argument, NULL, 'O'},
		{"output", required_argument, NULL, 'o'},    {"help", no_argument, NULL, 'h'},
		{"k", required_argument, NULL, 'K'},         {"k-target", required_argument, NULL, 'T'},
		{"k-rule", required_argument, NULL, 'U'},
		MODEL_OPTIONS,                               {"explain", no_argument, NULL, 'E'},
		{"rank", required_argument, NULL, 'W'},      PLATFORM_OPTIONS,
		SCENE_OPTIONS,                               {NULL, 0, NULL, 0}};
	int c, rc;
	a->net = cs_net_default();
	a->sc = scene_args_default();
	opterr = 0;
	optind = 1;
	while ((c = getopt_long(argc, argv, ":a:n:p:o:h", opts, NULL)) != -1) {
		switch (c) {
		case 'a': a->algorithm = optarg; break;
		case 'n': a->ranks = optarg; break;
		case 'p': a->pixels = optarg; break;
		case 'O': a->order = optarg; break;
		case 'o': a->output = optarg; break;
		case 'K': a->k = optarg; break;
		case 'T': a->k_target = optarg; break;
		case 'U': a->k_rule = optarg; break;
		case 'E': a->explain = true; break;
		case 'W': a->rank = optarg; break;
		case 'L':
		case 'B':
		case 'R':
		case 'b':
			a->model = true;
			if (parse_model_opt(c, optarg, &a->net))
				return 2;
			break;
		PLATFORM_CASES:
			if (parse_platform_opt(c, optarg, &a->pa))
				return 2;
			break;
		SCENE_CASES:
			if ((rc = scene_opt(c, optarg, &a->sc)))
				return rc;
			break;
		case 'h': fputs(help, stdout); return -1;
		case ':': return fail("option %s needs a value; see --help", argv[optind - 1]);
		default: return fail("unknown option %s; see --help", argv[optind - 1]);
		}
	}
	if ((a->pa.nsets || a->pa.engine) && !a->pa.platform)
		return fail("platform overrides need --platform; see --help");
	if (a->pa.visits_given && !a->pa.platform)
		return fail("--max-visits applies to -a auto --platform P (the engine's budget)");
	if (a->pa.platform && (!a->algorithm || strcmp(a->algorithm, "auto") != 0))
		return fail("--platform applies to -a auto only");
	if (a->sc.any && !a->pa.platform)
		return fail("--scene and --images apply to -a auto --platform P (they time on P)");
	if ((rc = scene_check(&a->sc)))
		return rc;
	if (file_ok && optind < argc)
		*file = argv[optind++];
	if (optind < argc)
		return fail("unexpected argument '%s'; see --help", argv[optind]);
	return 0;
}

/* radix-k's --k LIST (factors, each 2..N) and --k-target K */
static int parse_k(const struct plan_args *a, struct cs_plan_params *p, int32_t **k)
{
	*k = NULL;
	struct cs_err e;
	if (opt_k_given(a->algorithm, a->k, a->k_target, a->k_rule, &e))
		return fail_err(&e);
	if (a->k_rule && opt_k_rule(a->k_rule, &p->k_rule, &e))
		return fail_err(&e);
	if (a->k_target) {
		int64_t v;
		if (!parse_i64(a->k_target, 2, CS_MAX_RANKS, &v))
			return fail("--k-target: '%s' is not an integer in 2..%d", a->k_target,
			            (int)CS_MAX_RANKS);
		p->k_target = (int32_t)v;
	}
	if (!a->k)
		return 0;
	if (!(*k = malloc(CS_RADIX_K_MAX_FACTORS * sizeof **k)))
		return fail("out of memory");
	size_t nk;
	if (opt_factors(a->k, *k, &nk, &e)) {
		free(*k);
		*k = NULL;
		return fail_err(&e);
	}
	p->k = *k;
	p->nk = nk;
	return 0;
}

int make_schedule(const struct plan_args *a, FILE *say, cs_schedule **s)
{
	if (!a->algorithm)
		return fail("-a ALGO is required; see `compsched algorithms`");
	if (a->explain && strcmp(a->algorithm, "auto") != 0)
		return fail("--explain applies to -a auto only");
	int32_t n;
	int64_t w, h;
	int32_t *order, *k;
	int rc = parse_plan(a->ranks, a->pixels, a->order, &n, &w, &h, &order);
	/* on a scene, in its view order unless --order (as simulate plans) */
	if (!rc && a->sc.any && !a->order)
		rc = scene_order(&a->sc, n, w, h, &order);
	if (rc)
		return rc;
	struct cs_plan_params p = {.algorithm = a->algorithm, .ranks = n, .width = w, .height = h,
		.order = order};
	struct platform_args pa = a->pa;
	pa.scene = a->sc.any ? &a->sc : NULL;
	if ((rc = parse_k(a, &p, &k))) {
		free(order);
		return rc;
	}
	rc = plan_with(&p, &a->net, &pa, say, a->explain, s);
	free(order);
	free(k);
	return rc;
}

int slice_arg(const char *rank, cs_schedule **s)
{
	if (!rank)
		return 0;
	int64_t r;
	const int32_t n = cs_schedule_ranks(*s);
	if (!parse_i64(rank, 0, n - 1, &r)) {
		cs_schedule_free(*s);
		*s = NULL;
		return fail("--rank: '%s' is not a rank of 0..%d", rank, (int)n - 1);
	}
	struct cs_err err;
	cs_schedule *t;
	enum cs_status st = cs_schedule_slice(*s, (int32_t)r, &t, &err);
	cs_schedule_free(*s);
	*s = st == CS_OK ? t : NULL;
	return st == CS_OK ? 0 : fail_err(&err);
}

int cmd_plan(int argc, char **argv)
{
	struct plan_args a = {0};
	int rc = get_plan_opts(argc, argv, &a, plan_help, false, NULL);
	if (rc)
		return rc < 0 ? 0 : rc;
	if (a.model && (!a.algorithm || strcmp(a.algorithm, "auto") != 0))
		return fail("MODEL options apply to -a auto only");
	cs_schedule *s = NULL;
	if ((rc = make_schedule(&a, stderr, &s)) || (rc = slice_arg(a.rank, &s)))
		return rc;
	struct output o;
	if (!output_open(&o, a.output)) {
		cs_schedule_free(s);
		return write_failed(a.output);
	}
	struct cs_err err;
	enum cs_status st = cs_schedule_write_json(s, o.f, &err);
	cs_schedule_free(s);
	if (st != CS_OK) {
		output_abort(&o);
		return fail_err(&err);
	}
	return output_commit(&o) ? 0 : write_failed(a.output);
}

int load_arg(const char *file, cs_schedule **s)
{
	if (!file)
		return fail("a schedule FILE (or - for standard input) is required");
	return load_checked(file, s);
}
