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
#include "scene.h"
#include "output.h"

static const char *simulate_help =
	"usage: compsched simulate SCHEDULE.json|- [OPTIONS]\n"
	"       compsched simulate -a ALGO -n N -p WxH [--order ORDER] [OPTIONS]\n"
	"Execute the schedule as its N ranks would, window by window in one process,\n"
	"on a built-in scene or on N partial images, and compare the result with a\n"
	"float64 serial composite computed in the same run.\n"
	"Images (the full scene when none is named):\n"
	SCENE_HELP_IMAGES
	"Execution:\n"
	SCENE_HELP_RUN
	"      --sequential      also report float32 front-to-back and back-to-front\n"
	"Output:\n"
	"  -o, --output OUT.npy  the composited image, float32 RGBA\n"
	"      --png OUT.png     the composited image, 8-bit straight alpha\n"
	"      --report FILE     per-stage, per-rank traffic as TSV\n"
	"With -a, the bricks scene plans in its view order unless --order is given.\n";

struct sim_args {
	const char *algorithm, *ranks, *pixels, *order, *output, *png, *report, *file;
	struct scene_args sc;
	bool sequential;
};

enum { O_ORDER = 256, O_SEQ, O_PNG, O_REPORT };

static int get_opts(int argc, char **argv, struct sim_args *a)
{
	static const struct option opts[] = {
		{"algorithm", required_argument, NULL, 'a'},  {"ranks", required_argument, NULL, 'n'},
		{"pixels", required_argument, NULL, 'p'},     {"order", required_argument, NULL, O_ORDER},
		SCENE_OPTIONS,                                {"sequential", no_argument, NULL, O_SEQ},
		{"output", required_argument, NULL, 'o'},     {"png", required_argument, NULL, O_PNG},
		{"report", required_argument, NULL, O_REPORT}, {"help", no_argument, NULL, 'h'},
		{NULL, 0, NULL, 0}};
	int c, rc;
	opterr = 0;
	optind = 1;
	while ((c = getopt_long(argc, argv, ":a:n:p:o:h", opts, NULL)) != -1) {
		switch (c) {
		case 'a': a->algorithm = optarg; break;
		case 'n': a->ranks = optarg; break;
		case 'p': a->pixels = optarg; break;
		case O_ORDER: a->order = optarg; break;
		SCENE_CASES:
			if ((rc = scene_opt(c, optarg, &a->sc)))
				return rc;
			break;
		case O_SEQ: a->sequential = true; break;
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
	return scene_check(&a->sc);
}

static double mib(int64_t bytes) { return (double)bytes / (1024.0 * 1024.0); }

static void print_report(const struct sim_args *a, const cs_schedule *s, const cs_sim_result *r,
                         const cs_cost *cost, enum cs_format fmt, int32_t converted)
{
	printf("%s, %d ranks, %" PRId64 "x%" PRId64 ", %s, %s\n", cs_schedule_algorithm(s),
	       (int)cs_schedule_ranks(s), cs_schedule_width(s), cs_schedule_height(s),
	       a->sc.images ? a->sc.images : a->sc.scene ? a->sc.scene : "full", cs_format_name(fmt));
	if (converted)
		printf("images: %d of %d were float64 or Fortran-ordered, converted to float32 C order once\n",
		       (int)converted, (int)cs_schedule_ranks(s));
	printf("windows: %" PRId64 " of up to %" PRId64 " pixels%s\n", cs_sim_windows(r),
	       cs_sim_window(r), a->sc.dense ? ", dense" : "");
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
	if (a->sc.blank == 0 && a->sc.opaque == 0)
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
	struct sim_args a = {.sc = scene_args_default()};
	int rc = get_opts(argc, argv, &a);
	if (rc)
		return rc < 0 ? 0 : rc;
	struct cs_err err;
	struct cs_sim_options opt;
	if ((rc = scene_sim_options(&a.sc, &opt)))
		return rc;
	opt.sequential = a.sequential;

	cs_schedule *s = NULL;
	if ((rc = scene_plan(&a.sc, a.file, a.algorithm, a.ranks, a.pixels, a.order, &s)))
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
	if ((rc = scene_layers(&a.sc, s, &layers))) {
		cs_schedule_free(s);
		return rc;
	}
	cs_sim_result *r = NULL;
	enum cs_status st = cs_simulate(s, layers, &opt, &r, &err);
	const int32_t converted = cs_layers_npy_converted(layers);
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
