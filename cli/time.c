/* compsched time: a schedule on a modeled network (network.h), beside
 * equations 8 and 10 under the platform's own rates. */
#include <getopt.h>
#include <inttypes.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "output.h"
#include "scene.h"

static const char *time_help =
	"usage: compsched time SCHEDULE|-a ALGO -n N -p PIXELS [--order ORDER]\n"
	"                      --platform NAME|FILE [OPTIONS]\n"
	"The schedule's messages routed over a modeled machine and timed by the flow\n"
	"engine (or SimGrid, --engine): max-min fair sharing of every link and NIC,\n"
	"NIC queues worked in posting order with K messages in flight, eager and\n"
	"rendezvous protocols, blends as their sources land (docs/network.md).\n"
	"Prints per stage the exchange and blend time, the busiest link and NIC,\n"
	"and equation 8's time; then the free-running and the lockstep makespan\n"
	"beside equations 8 and 10.\n"
	PLATFORM_HELP
	"  --lockstep          every rank starts stage i when all have finished i-1\n"
	"                      (the per-stage table is then of that run)\n"
	"  --single            time only the run the table is of (free running, or\n"
	"                      --lockstep's); without it the other is timed too, for\n"
	"                      the makespan line (on sparse images at thousands of\n"
	"                      ranks lockstep can take ten times the free run)\n"
	"  --gather            add the gather of the final pieces to rank 0\n"
	"  --bpp N             bytes per pixel (16: RGBA float32)\n"
	"  --report FILE       per stage and rank: start, send and receive end, blend\n"
	"                      start, end and busy time, end, in seconds (TSV)\n"
	"  --trace FILE        the same run as a timeline for Perfetto (ui.perfetto.dev)\n"
	"                      or chrome://tracing: trace-event JSON, a process per\n"
	"                      rank, every message an arrow, the busiest link and NIC\n"
	"                      per stage as counters; FILE.otf2: an OTF2 archive for\n"
	"                      Vampir (builds with -Dotf2)\n"
	"  --gantt FILE        the same run drawn by gnuplot (.png or .svg): ranks down,\n"
	"                      time across, each stage's sends, receive wait and blends\n"
	;
static const char *time_help_images =
	"Sparse images (every pixel active, no header, without them):\n"
	"  --scene NAME, --images DIR and the options below: each message timed at\n"
	"                      the bytes compsched-mpi sends for those images (runs of\n"
	"                      active pixels; `compsched traffic`), each blend at the\n"
	"                      pixels entering it; -a plans in the scene's view order\n"
	SCENE_HELP_IMAGES
	SCENE_HELP_RUN
	"  --traffic FILE      the same from a file `compsched traffic` wrote (for this\n"
	"                      schedule: -a plans in the order the file records)\n"
	"  --force             time a schedule of more than 10000000 messages one flow\n"
	"                      at a time (without it, such a schedule gets its lower\n"
	"                      bound and the engine's estimated time, one line), and\n"
	"                      past the engine's budget of 2^30 flow visits (without\n"
	"                      it, a timing that reaches it stops and gets its bound)\n"
	"  --max-visits V      the flow engine's budget, in flow visits (default\n"
	"                      1073741824, 2^30; 0: none)\n"
	"Every timing prints its lower bound too: the busiest NIC, link, loopback,\n"
	"cores or cut of the topology at its capacity, or the slowest rank's stages\n"
	"(docs/network.md, \"The lower bound\").\n";

/* Above this many messages a timing waits for --force: the flow engine
 * took 3 to 11 us a message on this machine at 65536 ranks (BENCHMARKS.md,
 * "The flow engine at scale"), so 1e7 is one to two minutes for each of
 * the two runs `time` makes. */
#define TIME_MAX_MESSAGES 10000000
#define ENGINE_SECONDS_PER_MESSAGE 1e-5

static void print_bound(const char *what, const struct cs_time_bound *b, double makespan)
{
	if (makespan > 0)
		printf("lower bound %s: %.6f s (%.2f of the makespan), %s\n", what, b->makespan,
		       b->makespan / makespan, b->binding);
	else
		printf("lower bound %s: %.6f s, %s\n", what, b->makespan, b->binding);
}

/* A schedule of `messages` messages too many to time: the line that says
 * why, and the bounds, from the schedule when there is one (s), else from
 * the planner's records streamed (pp).  With images (sparse) their traffic
 * is not counted either, and a dense bound would not bound their time:
 * the bounds are then those of no byte moved (latencies and overheads),
 * which hold for any images. */
/* `stopped`: the engine's message when a timing stopped at its budget
 * (else the schedule was too large to start); `free_run`, when the
 * stopped one was the lockstep run shown (--lockstep) and the free one
 * ended: its makespan is printed, not hidden behind the bounds. */
static int bound_only(const cs_schedule *s, const struct cs_plan_params *pp, int64_t messages,
                      const cs_platform *p, const struct cs_time_options *to, bool outputs,
                      bool sparse, const char *stopped, const cs_timing *free_run)
{
	struct cs_err err;
	struct cs_time_bound bf, bl;
	struct cs_time_options fo = *to, lo = *to;
	fo.lockstep = false;
	lo.lockstep = true;
	if (sparse)
		fo.bytes_per_pixel = lo.bytes_per_pixel = 1e-300;
	if (s ? cs_time_bound(s, p, &fo, &bf, &err) != CS_OK || cs_time_bound(s, p, &lo, &bl, &err) != CS_OK
	      : cs_time_bound_plan(pp, p, &fo, &bf, &err) != CS_OK ||
	            cs_time_bound_plan(pp, p, &lo, &bl, &err) != CS_OK)
		return fail_err(&err);
	char desc[256];
	cs_platform_describe(p, desc, sizeof desc);
	const double est = (double)messages * ENGINE_SECONDS_PER_MESSAGE;
	const int64_t w = s ? cs_schedule_width(s) : pp->width, h = s ? cs_schedule_height(s) : pp->height;
	printf("%s, %d ranks, %" PRId64 " pixels (%" PRId64 "x%" PRId64 ") on %s\n",
	       s ? cs_schedule_algorithm(s) : pp->algorithm, (int)(s ? cs_schedule_ranks(s) : pp->ranks),
	       w * h, w, h, desc);
	if (stopped && free_run)
		printf("lockstep not timed: %s (--force times it whole)\nmakespan: free running %.6f s\n",
		       stopped, cs_timing_makespan(free_run));
	else if (stopped)
		printf("not timed: %s (--force times it whole)\n", stopped);
	else
		printf("not timed: %" PRId64 " messages, about %.3g %s of the flow engine at %g s a "
		       "message (--force times it one flow at a time)\n", messages,
		       est >= 3600 ? est / 3600 : est >= 60 ? est / 60 : est,
		       est >= 3600 ? "h" : est >= 60 ? "min" : "s", ENGINE_SECONDS_PER_MESSAGE);
	/* where every message is shared, the small ones are most of the
	 * engine's visits on sparse images (docs/network.md) */
	char unshared[32];
	if (stopped && cs_platform_get(p, "unshared_bytes", unshared, sizeof unshared, &err) == CS_OK &&
	    strcmp(unshared, "0") == 0)
		printf("every message is shared here: --set unshared_bytes=B times those of at most B "
		       "bytes without sharing, an approximation (docs/network.md, \"Messages too small "
		       "to share\")\n");
	if (sparse)
		printf("the images' traffic is not counted either: the bounds below are of no byte "
		       "moved, true of any images\n");
	print_bound("(free running)", &bf, free_run ? cs_timing_makespan(free_run) : 0);
	print_bound("(lockstep)", &bl, 0);
	if (outputs)
		printf("--report, --trace and --gantt are of a timing: none written\n");
	return fflush(stdout) == 0 ? 0 : write_failed(NULL);
}

static int write_report(const char *path, const cs_timing *t, int32_t n)
{
	struct output o;
	if (!output_open(&o, path))
		return write_failed(path);
	fprintf(o.f, "stage\trank\tstart\tsend_end\trecv_end\tblend_start\tblend_end\tblend_busy\tend\n");
	for (int32_t st = 1; st <= cs_timing_stages(t); st++) {
		const struct cs_rank_time *r = cs_timing_ranks(t, st);
		for (int32_t i = 0; i < n; i++)
			fprintf(o.f, "%d\t%d\t%.9g\t%.9g\t%.9g\t%.9g\t%.9g\t%.9g\t%.9g\n", (int)st, (int)i,
			        r[i].start, r[i].send_end, r[i].recv_end, r[i].blend_start, r[i].blend_end,
			        r[i].blend_busy, r[i].end);
	}
	if (!output_commit(&o)) {
		output_abort(&o);
		return write_failed(path);
	}
	return 0;
}

int cmd_time(int argc, char **argv)
{
	enum { O_LOCKSTEP = 256, O_GATHER, O_BPP, O_REPORT, O_ORDER, O_FORCE, O_TRACE, O_GANTT,
	       O_TRAFFIC, O_SINGLE };
	static const struct option opts[] = {
		PLATFORM_OPTIONS,
		SCENE_OPTIONS,
		{"traffic", required_argument, NULL, O_TRAFFIC},
		{"lockstep", no_argument, NULL, O_LOCKSTEP},
		{"single", no_argument, NULL, O_SINGLE},
		{"gather", no_argument, NULL, O_GATHER},
		{"bpp", required_argument, NULL, O_BPP},
		{"report", required_argument, NULL, O_REPORT},
		{"trace", required_argument, NULL, O_TRACE},
		{"gantt", required_argument, NULL, O_GANTT},
		{"order", required_argument, NULL, O_ORDER},
		{"force", no_argument, NULL, O_FORCE},
		{"help", no_argument, NULL, 'h'},
		{NULL, 0, NULL, 0},
	};
	const char *algorithm = NULL, *ranks = NULL, *pixels = NULL, *order = NULL;
	const char *report = NULL, *trace = NULL, *gantt = NULL, *traffic = NULL;
	char *traffic_order = NULL;
	struct scene_args sc = scene_args_default();
	cs_traffic *tfc = NULL;
	struct cs_err err;
	struct platform_args pa = {0};
	struct cs_time_options to = {0};
	bool force = false, single = false;
	int c, rc = 0;
	optind = 1;
	opterr = 0;
	while ((c = getopt_long(argc, argv, ":a:n:p:h", opts, NULL)) != -1) {
		switch (c) {
		case 'a': algorithm = optarg; break;
		case 'n': ranks = optarg; break;
		case 'p': pixels = optarg; break;
		case O_ORDER: order = optarg; break;
		case O_LOCKSTEP: to.lockstep = true; break;
		case O_SINGLE: single = true; break;
		case O_GATHER: to.gather = true; break;
		case O_REPORT: report = optarg; break;
		case O_TRACE:
			if (opt_trace(optarg, &err)) {
				rc = fail_err(&err);
				goto out;
			}
			trace = optarg;
			break;
		case O_GANTT:
			if (opt_plot_file("--gantt", optarg, &err)) {
				rc = fail_err(&err);
				goto out;
			}
			gantt = optarg;
			break;
		case O_FORCE: force = true; break;
		case O_TRAFFIC: traffic = optarg; break;
		SCENE_CASES:
			if ((rc = scene_opt(c, optarg, &sc)))
				goto out;
			break;
		case O_BPP:
			if (!parse_double(optarg, &to.bytes_per_pixel) || !(to.bytes_per_pixel > 0) ||
			    to.bytes_per_pixel > 1024)
				return fail("--bpp: '%s' is not a size in 0..1024 bytes", optarg);
			break;
		PLATFORM_CASES:
			if ((rc = parse_platform_opt(c, optarg, &pa)))
				goto out;
			break;
		case 'h':
			fputs(time_help, stdout);
			fputs(time_help_images, stdout);
			rc = -1;
			goto out;
		case ':':
			rc = fail("option %s needs a value", argv[optind - 1]);
			goto out;
		default:
			rc = fail("unknown option '%s'; see --help", argv[optind - 1]);
			goto out;
		}
	}
	if (optind < argc - 1) {
		rc = fail("one SCHEDULE at most; see --help");
		goto out;
	}
	if (!pa.platform) {
		rc = fail("--platform NAME|FILE is required; see --help");
		goto out;
	}
	if (traffic && sc.any) {
		rc = fail("--traffic replaces --scene, --images and their options");
		goto out;
	}
	if ((rc = scene_check(&sc)))
		goto out;
	if (traffic && optind == argc && !order && (rc = traffic_file_order(traffic, &traffic_order)))
		goto out;
	if (traffic_order) {
		/* the file's order, when it is of -n ranks (else the reader says
		 * whose traffic the file is) */
		int64_t n = 0, k = 1;
		for (const char *q = traffic_order; *q; q++)
			k += *q == ',';
		if (ranks && parse_i64(ranks, 1, INT32_MAX, &n) && n == k)
			order = traffic_order;
	}
	to.engine = pa.engine;
	/* the outputs refused before the timing, which may be long */
	const char *outs[] = {report, trace, gantt};
	for (size_t i = 0; i < sizeof outs / sizeof *outs; i++)
		if (outs[i] && strcmp(outs[i], "-") != 0 && !output_probe(outs[i])) {
			rc = write_failed(outs[i]);
			goto out;
		}
	cs_platform *p = NULL;
	if ((rc = open_platform(&pa, &p)))
		goto out;
	cs_schedule *s = NULL;
	/* declared before the first goto done, which frees them */
	cs_timing *free_run = NULL, *lock = NULL;
	cs_cost *cost = NULL;
	if (!force && optind == argc && algorithm && strcmp(algorithm, "auto") != 0) {
		/* too many messages to time: said before planning what may not fit */
		int32_t n;
		int64_t w, h;
		int32_t *ord;
		if ((rc = parse_plan(ranks, pixels, order, &n, &w, &h, &ord)))
			goto done;
		const struct cs_plan_params pp = {.algorithm = algorithm, .ranks = n, .width = w,
		                                  .height = h, .order = ord};
		struct cs_plan_size z;
		if (cs_plan_size(&pp, &z, &err) != CS_OK)
			rc = fail_err(&err);
		else if (z.messages > TIME_MAX_MESSAGES)
			rc = bound_only(NULL, &pp, z.messages, p, &to, report || trace || gantt,
			                sc.any || traffic, NULL, NULL);
		free(ord);
		if (rc || z.messages > TIME_MAX_MESSAGES)
			goto done;
	}
	if (!rc)
		rc = scene_plan(&sc, optind < argc ? argv[optind] : NULL, algorithm, ranks, pixels, order,
		                &s);
	if (!rc && cs_schedule_validate(s, &err) != CS_OK)
		rc = fail_err(&err);
	if (!rc && traffic && cs_traffic_read(s, traffic, &tfc, &err) != CS_OK)
		rc = fail_err(&err);
	if (!rc && !force && cs_schedule_slice_rank(s) < 0) {
		/* a file, or a plan the size estimate let through */
		int64_t m = 0;
		for (int32_t st = 1; st <= cs_schedule_stages(s); st++) {
			size_t nm;
			cs_schedule_messages(s, st, &nm);
			m += (int64_t)nm;
		}
		if (m > TIME_MAX_MESSAGES) {
			rc = bound_only(s, NULL, m, p, &to, report || trace || gantt, sc.any || traffic, NULL,
			                NULL);
			goto done;
		}
	}
	/* the scene's traffic, after the size check: its pass is the
	 * simulator's over every window */
	if (!rc && sc.any)
		rc = traffic_of(&sc, s, &tfc);
	to.traffic = tfc;
	to.max_visits = platform_visits(&pa, force);
	struct cs_time_options fo = to, lo = to;
	fo.lockstep = false;
	lo.lockstep = true;
	/* the messages' times of the run the trace shows */
	(to.lockstep ? &lo : &fo)->messages = trace != NULL;
	enum cs_status ts = CS_OK;
	if (!rc && (!single || !to.lockstep))
		ts = cs_time_schedule(s, p, &fo, &free_run, &err);
	if (!rc && ts == CS_OK && (!single || to.lockstep))
		ts = cs_time_schedule(s, p, &lo, &lock, &err);
	/* the lockstep run past the budget, the free one shown: that one
	 * stands, the other said to have stopped */
	char lock_stopped[CS_ERR_MSG_SIZE] = "";
	if (!rc && ts == CS_ESTOPPED && free_run && !to.lockstep) {
		snprintf(lock_stopped, sizeof lock_stopped, "%s", err.msg);
		ts = CS_OK;
	}
	if (!rc && ts == CS_ESTOPPED) {
		rc = bound_only(s, NULL, 0, p, &to, report || trace || gantt, false, err.msg,
		                to.lockstep ? free_run : NULL);
		goto done;
	}
	if (!rc && ts != CS_OK)
		rc = fail_err(&err);
	if (!rc && cs_cost_create(s, &cost, &err) != CS_OK)
		rc = fail_err(&err);
	if (!rc && report)
		rc = write_report(report, to.lockstep ? lock : free_run, cs_schedule_ranks(s));
	char title[256] = "";
	if (!rc)
		snprintf(title, sizeof title, "%s, %d ranks, %lldx%lld on %s, %s",
		         cs_schedule_algorithm(s), (int)cs_schedule_ranks(s),
		         (long long)cs_schedule_width(s), (long long)cs_schedule_height(s),
		         cs_platform_name(p), to.lockstep ? "lockstep" : "free running");
	if (!rc && trace) {
		const cs_timing *t = to.lockstep ? lock : free_run;
		int64_t nm;
		const struct cs_message_time *m = cs_timing_messages(t, &nm);
		const struct cs_trace tr = {.title = title,
		                            .source = "compsched time: the network model's timing",
		                            .ranks = cs_schedule_ranks(s),
		                            .stages = cs_timing_stages(t),
		                            .gather = to.gather,
		                            .times = cs_timing_ranks(t, 1),
		                            .messages = m,
		                            .nmessages = nm,
		                            .makespan = cs_timing_makespan(t)};
		rc = write_trace(trace, &tr, t);
	}
	if (!rc && gantt) {
		const cs_timing *t = to.lockstep ? lock : free_run;
		rc = write_gantt(gantt, title, cs_schedule_ranks(s), cs_timing_stages(t),
		                 cs_timing_ranks(t, 1));
	}
	if (!rc) {
		const double bpp = to.bytes_per_pixel > 0 ? to.bytes_per_pixel : 16;
		const cs_timing *t = to.lockstep ? lock : free_run;
		const struct cs_net net = cs_platform_equation_net(p, bpp);
		struct cs_prediction pr;
		if (cs_cost_predict(cost, &net, &pr, &err) != CS_OK) {
			rc = fail_err(&err);
			goto done;
		}
		char desc[256];
		cs_platform_describe(p, desc, sizeof desc);
		printf("%s, %d ranks, %" PRId64 " pixels (%" PRId64 "x%" PRId64 ") on %s, %s\n",
		       cs_schedule_algorithm(s), (int)cs_schedule_ranks(s), cs_schedule_pixels(s),
		       cs_schedule_width(s), cs_schedule_height(s), desc,
		       to.lockstep ? "lockstep" : "free running");
		if (tfc) {
			char desc2[400];
			if (traffic)
				snprintf(desc2, sizeof desc2, "traffic %s", traffic);
			else
				scene_describe(&sc, desc2, sizeof desc2);
			printf("messages and blends at the images' sizes (%s):\n", desc2);
			print_traffic_summary(stdout, tfc);
		}
		printf("%5s %10s %10s %10s %10s %10s %10s  %-30s %9s %5s  %-12s %9s %5s\n", "stage",
		       "start ms", "end ms", "exchange", "blend", "slowest", "eq. 8", "busiest link",
		       "MiB", "util", "busiest NIC", "MiB", "util");
		for (int32_t i = 1; i <= cs_timing_stages(t); i++) {
			const struct cs_stage_time *x = cs_timing_stage(t, i);
			char ln[128], nn[64], e8[32];
			cs_timing_resource_name(t, x->link.id, ln, sizeof ln);
			cs_timing_resource_name(t, x->nic.id, nn, sizeof nn);
			if (i <= cs_schedule_stages(s))
				snprintf(e8, sizeof e8, "%10.4f", 1e3 * cs_cost_stage_time(cost, i, &net));
			else
				snprintf(e8, sizeof e8, "%10s", "gather");
			printf("%5d %10.4f %10.4f %10.4f %10.4f %10.4f %s  %-30s %9.3f %5.2f  %-12s %9.3f %5.2f\n",
			       (int)i, 1e3 * x->start, 1e3 * x->end, 1e3 * x->exchange, 1e3 * x->blend,
			       1e3 * x->slowest, e8, ln, x->link.bytes / 1048576.0, x->link.utilisation, nn,
			       x->nic.bytes / 1048576.0, x->nic.utilisation);
		}
		printf("times in ms; exchange, blend and slowest are the largest over ranks; util is the\n"
		       "resource's bytes over its capacity times the stage's span\n");
		if (!single && lock)
			printf("makespan: free running %.6f s, lockstep %.6f s\n",
			       cs_timing_makespan(free_run), cs_timing_makespan(lock));
		else if (!single)
			printf("makespan: free running %.6f s, lockstep not timed: %s (--force times it)\n",
			       cs_timing_makespan(free_run), lock_stopped);
		else
			printf("makespan: %s %.6f s (--single: the other run not timed)\n",
			       to.lockstep ? "lockstep" : "free running", cs_timing_makespan(t));
		struct cs_time_bound bf, bl;
		if (cs_time_bound(s, p, &fo, &bf, &err) != CS_OK ||
		    cs_time_bound(s, p, &lo, &bl, &err) != CS_OK) {
			rc = fail_err(&err);
			goto done;
		}
		print_bound("(free running)", &bf, free_run ? cs_timing_makespan(free_run) : 0);
		print_bound("(lockstep)", &bl, lock ? cs_timing_makespan(lock) : 0);
		printf("equation 8 (slowest rank, no contention) %.6f s; equation 10 %.6f s\n",
		       pr.t_comp_rank, pr.t_comp);
		printf("with l_sendrecv %g s, B_sendrecv %g B/s (the NIC), B_blend %g B/s, %g bytes/pixel\n",
		       net.latency, net.bandwidth, net.blend_rate, net.bytes_per_pixel);
		const cs_timing *e = free_run ? free_run : lock;
		const char *which = free_run ? "free run" : "lockstep run";
		if (to.engine == CS_ENGINE_SIMGRID)
			printf("engine: SimGrid (CM02, explicit routes), %" PRId64 " flows (%s)\n",
			       cs_timing_flows(e), which);
		else
			printf("engine: flow, %" PRId64 " flows, %" PRId64 " rate recomputations, %" PRId64
			       " flow visits (%s)\n",
			       cs_timing_flows(e), cs_timing_recomputes(e), cs_timing_visits(e), which);
		if (cs_timing_unshared(e) > 0)
			printf("%" PRId64 " messages of at most unshared_bytes bytes were no flow, each at "
			       "its route's least equal share (an approximation: docs/network.md)\n",
			       cs_timing_unshared(e));
		if (fflush(stdout) != 0)
			rc = write_failed(NULL);
	}
done:
	cs_traffic_free(tfc);
	cs_cost_free(cost);
	cs_timing_free(free_run);
	cs_timing_free(lock);
	cs_schedule_free(s);
	cs_platform_free(p);
out:
	free(traffic_order);
	return rc < 0 ? 0 : rc;
}

static const char *platform_help =
	"usage: compsched platform [NAME|FILE]\n"
	"       compsched platform --fields\n"
	"Without an argument, list the presets; with one, print that platform (a preset\n"
	"or a file, checked) in the text form a --platform FILE takes, every field\n"
	"written (docs/network.md describes them).  The text form is lines\n"
	"\"key = value\", '#' starting a comment; a field given twice, an unknown one\n"
	"or a required one missing is refused with the file and line.\n"
	"  --fields   every field of the text form, a line each: its key, the values it\n"
	"             takes, its default (or \"required\") and what it means (TSV)\n";

int cmd_platform(int argc, char **argv)
{
	if (argc > 1 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
		fputs(platform_help, stdout);
		return 0;
	}
	if (argc == 2 && strcmp(argv[1], "--fields") == 0) {
		printf("field\tvalues\tdefault\tmeaning\n");
		struct cs_platform_field f;
		for (size_t i = 0; i < cs_platform_field_count(); i++) {
			if (!cs_platform_field(i, &f))
				return fail("out of memory");
			printf("%s\t%s\t%s\t%s\n", f.key, f.values, f.fallback, f.what);
		}
		return fflush(stdout) == 0 ? 0 : write_failed(NULL);
	}
	if (argc > 2)
		return fail("one platform at most; see --help");
	if (argc == 1) {
		for (size_t i = 0; i < cs_platform_preset_count(); i++)
			printf("%-10s %s\n", cs_platform_preset_name(i), cs_platform_preset_summary(i));
		return fflush(stdout) == 0 ? 0 : write_failed(NULL);
	}
	if (argv[1][0] == '-')
		return fail("unknown option '%s'; see --help", argv[1]);
	struct cs_err err;
	cs_platform *p;
	if (cs_platform_open(argv[1], &p, &err) != CS_OK)
		return fail_err(&err);
	enum cs_status st = cs_platform_write(p, stdout, &err);
	cs_platform_free(p);
	if (st != CS_OK || fflush(stdout) != 0)
		return write_failed(NULL);
	return 0;
}
