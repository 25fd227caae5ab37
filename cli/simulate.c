/* compsched simulate: run a schedule on in-memory images and report what
 * moved, how long each stage took and how far the image is from the float64
 * serial reference. */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>

#include <compsched/diagram.h>

#include "cli.h"
#include "output.h"

static const char *simulate_help =
	"usage: compsched simulate SCHEDULE.json|- [OPTIONS]\n"
	"       compsched simulate -a ALGO -n N -p WxH [--order ORDER] [OPTIONS]\n"
	"Execute the schedule as its N ranks would, window by window in one process,\n"
	"on a built-in scene or on N partial images, and compare the result with a\n"
	"float64 serial composite computed in the same run.\n"
	"Images:\n"
	"      --scene NAME      full (default), bricks, thin, opaque, denormal, mixed\n"
	"      --seed S          scene seed (1)\n"
	"      --coverage F      active fraction of each rank's image, (0, 1] (1)\n"
	"      --images DIR      DIR/0.npy .. DIR/N-1.npy, RGBA (H, W, 4) float32 or\n"
	"                        float64, C or Fortran order (as numpy saves them),\n"
	"                        premultiplied; bad pixels are refused unless --clamp\n"
	"      --clamp           clamp images into 0 <= colour <= alpha <= 1\n"
	"Execution:\n"
	"      --format F        rgba32f (default), rgba16f, rgba8\n"
	"      --blank-alpha E   treat input alpha < E as blank (0: exact)\n"
	"      --opaque-alpha E  stop blending behind alpha >= 1 - E (0: exact)\n"
	"      --dense           send and blend blank pixels too (the dense baseline)\n"
	"      --sequential      also report float32 front-to-back and back-to-front\n"
	"      --window PIXELS   pixels per window (default: what --memory allows)\n"
	"      --memory MIB      window buffers' budget in MiB (64)\n"
	"Output:\n"
	"  -o, --output OUT.npy  the composited image, float32 RGBA\n"
	"      --png OUT.png     the composited image, 8-bit straight alpha\n"
	"      --report FILE     per-stage, per-rank traffic as TSV\n"
	"With -a, the bricks scene plans in its view order unless --order is given.\n";

struct sim_args {
	const char *algorithm, *ranks, *pixels, *order, *scene, *images, *format, *output, *png,
		*report, *file;
	uint64_t seed;
	double coverage, blank, opaque;
	bool clamp, dense, sequential;
	int64_t window, memory_mib;
};

enum {
	O_ORDER = 256, O_SCENE, O_SEED, O_COVERAGE, O_IMAGES, O_CLAMP, O_FORMAT, O_BLANK, O_OPAQUE,
	O_DENSE, O_SEQ, O_WINDOW, O_MEMORY, O_PNG, O_REPORT,
};

static int get_opts(int argc, char **argv, struct sim_args *a)
{
	static const struct option opts[] = {
		{"algorithm", required_argument, NULL, 'a'},  {"ranks", required_argument, NULL, 'n'},
		{"pixels", required_argument, NULL, 'p'},     {"order", required_argument, NULL, O_ORDER},
		{"scene", required_argument, NULL, O_SCENE},  {"seed", required_argument, NULL, O_SEED},
		{"coverage", required_argument, NULL, O_COVERAGE},
		{"images", required_argument, NULL, O_IMAGES}, {"clamp", no_argument, NULL, O_CLAMP},
		{"format", required_argument, NULL, O_FORMAT},
		{"blank-alpha", required_argument, NULL, O_BLANK},
		{"opaque-alpha", required_argument, NULL, O_OPAQUE},
		{"dense", no_argument, NULL, O_DENSE},        {"sequential", no_argument, NULL, O_SEQ},
		{"window", required_argument, NULL, O_WINDOW},
		{"memory", required_argument, NULL, O_MEMORY},
		{"output", required_argument, NULL, 'o'},     {"png", required_argument, NULL, O_PNG},
		{"report", required_argument, NULL, O_REPORT}, {"help", no_argument, NULL, 'h'},
		{NULL, 0, NULL, 0}};
	int c;
	struct cs_err e;
	opterr = 0;
	optind = 1;
	while ((c = getopt_long(argc, argv, ":a:n:p:o:h", opts, NULL)) != -1) {
		switch (c) {
		case 'a': a->algorithm = optarg; break;
		case 'n': a->ranks = optarg; break;
		case 'p': a->pixels = optarg; break;
		case O_ORDER: a->order = optarg; break;
		case O_SCENE: a->scene = optarg; break;
		case O_SEED:
			if (opt_seed(optarg, &a->seed, &e))
				return fail_err(&e);
			break;
		case O_COVERAGE:
			if (opt_coverage(optarg, &a->coverage, &e))
				return fail_err(&e);
			break;
		case O_IMAGES: a->images = optarg; break;
		case O_CLAMP: a->clamp = true; break;
		case O_FORMAT: a->format = optarg; break;
		case O_BLANK:
			if (opt_alpha("blank-alpha", optarg, &a->blank, &e))
				return fail_err(&e);
			break;
		case O_OPAQUE:
			if (opt_alpha("opaque-alpha", optarg, &a->opaque, &e))
				return fail_err(&e);
			break;
		case O_DENSE: a->dense = true; break;
		case O_SEQ: a->sequential = true; break;
		case O_WINDOW:
			if (!parse_i64(optarg, 1, (int64_t)1 << 30, &a->window))
				return fail("--window: '%s' is not a pixel count in 1..2^30", optarg);
			break;
		case O_MEMORY:
			if (!parse_i64(optarg, 1, (int64_t)1 << 30, &a->memory_mib))
				return fail("--memory: '%s' is not a size in MiB (1..2^30)", optarg);
			break;
		case 'o': a->output = optarg; break;
		case O_PNG: a->png = optarg; break;
		case O_REPORT: a->report = optarg; break;
		case 'h': fputs(simulate_help, stdout); return -1;
		case ':': return fail("option %s needs a value; see --help", argv[optind - 1]);
		default: return fail("unknown option %s; see --help", argv[optind - 1]);
		}
	}
	if (optind < argc)
		a->file = argv[optind++];
	if (optind < argc)
		return fail("unexpected argument '%s'; see --help", argv[optind]);
	if (a->file && (a->algorithm || a->ranks || a->pixels || a->order))
		return fail("give a SCHEDULE file or -a/-n/-p, not both");
	if (!a->file && !a->algorithm)
		return fail("a SCHEDULE file or -a ALGO -n N -p WxH is required; see --help");
	if (a->images && (a->scene || a->coverage != 1 || a->seed != 1))
		return fail("--images replaces --scene, --seed and --coverage");
	if (a->clamp && !a->images)
		return fail("--clamp applies to --images only");
	return 0;
}

static int make(const struct sim_args *a, cs_schedule **s)
{
	/* A file, an explicit order or user images: plan as every command does. */
	if (a->file || a->order || a->images)
		return load_or_plan(a->file, a->algorithm, a->ranks, a->pixels, a->order, s);
	/* Otherwise plan in the scene's own visibility order (bricks: the view's). */
	int32_t n;
	int64_t w, h;
	int32_t *order;
	int rc = parse_plan(a->ranks, a->pixels, NULL, &n, &w, &h, &order);
	if (rc)
		return rc;
	struct cs_err err;
	struct cs_scene_params sp = {a->scene ? a->scene : "full", n, w, h, a->seed, 1.0, NULL};
	if (!(order = malloc((size_t)n * sizeof *order)))
		return fail("out of memory");
	if (cs_scene_order(&sp, order, &err) != CS_OK) {
		free(order);
		return fail_err(&err);
	}
	struct cs_plan_params p = {.algorithm = a->algorithm, .ranks = n, .width = w, .height = h,
		.order = order};
	const struct cs_net net = cs_net_default();
	rc = plan_with(&p, &net, NULL, stderr, false, s);
	free(order);
	return rc;
}

static double mib(int64_t bytes) { return (double)bytes / (1024.0 * 1024.0); }

static void print_report(const struct sim_args *a, const cs_schedule *s, const cs_sim_result *r,
                         const cs_cost *cost, enum cs_format fmt, int32_t converted)
{
	printf("%s, %d ranks, %" PRId64 "x%" PRId64 ", %s, %s\n", cs_schedule_algorithm(s),
	       (int)cs_schedule_ranks(s), cs_schedule_width(s), cs_schedule_height(s),
	       a->images ? a->images : a->scene ? a->scene : "full", cs_format_name(fmt));
	if (converted)
		printf("images: %d of %d were float64 or Fortran-ordered, converted to float32 C order once\n",
		       (int)converted, (int)cs_schedule_ranks(s));
	printf("windows: %" PRId64 " of up to %" PRId64 " pixels%s\n", cs_sim_windows(r),
	       cs_sim_window(r), a->dense ? ", dense" : "");
	printf("%5s %12s %10s %10s %9s %12s %12s %12s %10s %10s %9s %9s\n", "stage", "sent_px",
	       "sent_MiB", "worst_MiB", "runs", "blend_px", "worst_blend", "over_ops", "max_snd_MiB",
	       "max_rcv_MiB", "xchg_ms", "blend_ms");
	double tx = 0, tb = 0;
	for (int32_t i = 1; i <= cs_sim_stages(r); i++) {
		const struct cs_sim_stage *st = cs_sim_stage_stats(r, i);
		printf("%5d %12" PRId64 " %10.3f %10.3f %9" PRId64 " %12" PRId64 " %12" PRId64
		       " %12" PRId64 " %10.3f %10.3f %9.2f %9.2f\n",
		       (int)i, st->sent_pixels, mib(st->sent_bytes), mib(st->worst_bytes), st->runs,
		       st->blend_pixels, st->worst_blend_pixels, st->over_ops, mib(st->max_rank_sent_bytes),
		       mib(st->max_rank_recv_bytes), 1e3 * st->time_exchange, 1e3 * st->time_blend);
		tx += st->time_exchange;
		tb += st->time_blend;
	}
	static const char *kinds[] = {"schedule", "sequential front-to-back", "sequential back-to-front"};
	int64_t w = cs_schedule_width(s);
	for (int k = 0; k < 3; k++) {
		const struct cs_sim_error *e = cs_sim_error_of(r, (enum cs_sim_image_kind)k);
		if (!e)
			continue;
		printf("error of %s vs float64: max %.3g", kinds[k], e->max_abs);
		if (e->max_pixel >= 0)
			printf(" at (%" PRId64 ", %" PRId64 ")", e->max_pixel % w, e->max_pixel / w);
		printf(", rmse %.3g, psnr %.1f dB\n", e->rmse, e->psnr);
	}
	if (a->blank == 0 && a->opaque == 0)
		printf("bound: D = %" PRId64 " over levels, %d rounding levels, largest bound %.3g, "
		       "max error/bound %.3g (%s)\n",
		       cs_sim_depth(r), (int)cs_sim_levels(r), cs_sim_bound(r), cs_sim_bound_ratio(r),
		       cs_sim_bound_ratio(r) <= 1 ? "within" : "EXCEEDED");
	else
		printf("bound: not applicable with skip thresholds (their error is above)\n");
	/* the format's bytes per pixel feed the paper's model */
	struct cs_net net = cs_net_default();
	net.bytes_per_pixel = (double)cs_format_bytes(fmt);
	struct cs_prediction pr;
	struct cs_err err;
	if (cs_cost_predict(cost, &net, &pr, &err) == CS_OK)
		printf("cost model (equation 10, %g bytes/pixel, every pixel active): T_comp %.6f s = "
		       "latency %.6f + transfer %.6f + blend %.6f\n",
		       net.bytes_per_pixel, pr.t_comp, pr.t_latency, pr.t_transfer, pr.t_blend);
	struct rusage ru;
	getrusage(RUSAGE_SELF, &ru);
	printf("time: compositing %.3f s (exchange %.3f, blend %.3f), reading + reference %.3f s; "
	       "peak RSS %.0f MiB\n",
	       cs_sim_time_total(r), tx, tb, cs_sim_time_reference(r), (double)ru.ru_maxrss / 1024.0);
}

/* Per stage and rank what moved, next to the schedule's worst case (the
 * cost model's pixel counts, every pixel active). */
static bool write_ranks(FILE *f, const cs_sim_result *r, const cs_cost *c, int32_t n)
{
	fprintf(f, "stage\trank\tsent_pixels\tsent_bytes\trecv_pixels\trecv_bytes\tblend_pixels"
	           "\tover_ops\tworst_send_pixels\tworst_recv_pixels\tworst_blend_pixels\n");
	for (int32_t i = 1; i <= cs_sim_stages(r); i++) {
		const struct cs_sim_rank *rk = cs_sim_rank_stats(r, i);
		const struct cs_rank_cost *w = cs_cost_stage_ranks(c, i);
		for (int32_t q = 0; q < n; q++)
			fprintf(f, "%d\t%d\t%" PRId64 "\t%" PRId64 "\t%" PRId64 "\t%" PRId64 "\t%" PRId64
			           "\t%" PRId64 "\t%" PRId64 "\t%" PRId64 "\t%" PRId64 "\n",
			        (int)i, (int)q, rk[q].sent_pixels, rk[q].sent_bytes, rk[q].recv_pixels,
			        rk[q].recv_bytes, rk[q].blend_pixels, rk[q].over_ops, w[q].psend, w[q].precv,
			        w[q].pblend);
	}
	return !ferror(f);
}

int cmd_simulate(int argc, char **argv)
{
	struct sim_args a = {.seed = 1, .coverage = 1.0};
	int rc = get_opts(argc, argv, &a);
	if (rc)
		return rc < 0 ? 0 : rc;
	struct cs_err err;
	struct cs_sim_options opt = cs_sim_options_default();
	if (a.format && cs_format_parse(a.format, &opt.format, &err) != CS_OK)
		return fail_err(&err);
	opt.blank_alpha = a.blank;
	opt.opaque_alpha = a.opaque;
	opt.dense = a.dense;
	opt.sequential = a.sequential;
	opt.window = a.window;
	opt.memory_budget = a.memory_mib << 20;

	cs_schedule *s = NULL;
	if ((rc = make(&a, &s)))
		return rc;
	/* the result image stays whole in memory (and the PNG's rows), beside
	 * the window buffers' budget */
	const int64_t p = cs_schedule_pixels(s), budget = opt.memory_budget ? opt.memory_budget : 64 << 20;
	if (p > (INT64_MAX - budget) / 32 ||
	    (rc = check_memory("simulating this image", p * 16 + (a.png ? p * 4 : 0) + budget,
	                       " (the whole result image and the window buffers)"))) {
		cs_schedule_free(s);
		return rc ? rc : check_memory("simulating this image", INT64_MAX, NULL);
	}
	cs_layers *layers = NULL;
	enum cs_status st;
	if (a.images) {
		st = cs_layers_npy(a.images, cs_schedule_ranks(s), cs_schedule_width(s),
		                   cs_schedule_height(s), a.clamp, &layers, &err);
	} else {
		struct cs_scene_params sp = {a.scene ? a.scene : "full", cs_schedule_ranks(s),
		                             cs_schedule_width(s), cs_schedule_height(s), a.seed,
		                             a.coverage, cs_schedule_order(s)};
		st = cs_layers_scene(&sp, &layers, &err);
	}
	cs_sim_result *r = NULL;
	if (st == CS_OK)
		st = cs_simulate(s, layers, &opt, &r, &err);
	const int32_t converted = layers ? cs_layers_npy_converted(layers) : 0;
	cs_layers_free(layers);
	if (st != CS_OK) {
		cs_schedule_free(s);
		return fail_err(&err);
	}

	cs_cost *cost = NULL;
	if (cs_cost_create(s, &cost, &err) != CS_OK) {
		cs_sim_result_free(r);
		cs_schedule_free(s);
		return fail_err(&err);
	}

	/* All outputs appear together or not at all. */
	struct output outs[3];
	const char *names[3] = {a.output, a.png, a.report};
	int nopen = 0;
	rc = 0;
	for (int i = 0; i < 3 && !rc; i++) {
		if (!names[i])
			continue;
		if (!output_open(&outs[i], names[i])) {
			rc = write_failed(names[i]);
			break;
		}
		nopen = i + 1;
		bool ok = true;
		if (i == 0)
			ok = cs_npy_write(outs[i].f, cs_sim_image(r), cs_sim_width(r), cs_sim_height(r),
			                  &err) == CS_OK;
		else if (i == 1)
			ok = cs_png_write(outs[i].f, cs_sim_image(r), cs_sim_width(r), cs_sim_height(r),
			                  &err) == CS_OK;
		else
			ok = write_ranks(outs[i].f, r, cost, cs_schedule_ranks(s));
		if (!ok)
			rc = i == 2 ? write_failed(names[i]) : fail("cannot write %s: %s", names[i], err.msg);
	}
	for (int i = 0; i < nopen; i++) {
		if (!names[i])
			continue;
		if (rc)
			output_abort(&outs[i]);
		else if (!output_commit(&outs[i]))
			rc = write_failed(names[i]);
	}
	if (!rc)
		print_report(&a, s, r, cost, opt.format, converted);
	cs_cost_free(cost);
	cs_sim_result_free(r);
	cs_schedule_free(s);
	return rc;
}
