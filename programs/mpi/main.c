/* compsched-mpi: run a schedule on real MPI ranks (libcompsched-mpi,
 * mpi/compositor.c, does the work).  This file: the arguments, the
 * agreement on failures, and main().
 *
 *   mpirun -np N compsched-mpi SCHEDULE.json|-a ALGO -p WxH [options]
 *   mpirun -np N compsched-mpi calibrate
 *   mpirun -np N compsched-mpi bench -p WxH [-a LIST] [--repeat R]
 *
 * Every rank parses the same arguments and builds (or loads) the same
 * schedule and its own partial image with the simulator's scene generators.
 * Anything that is wrong before the exchange starts is agreed on by all
 * ranks (an allreduce of the status) and reported once, by rank 0, with the
 * failing rank's message, then every rank exits 2: nobody is left waiting.
 * A failure during the exchange aborts the job (MPI_Abort), since partners
 * may be blocked in receives. */
#include <getopt.h>
#include <stdarg.h>
#include <errno.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <compsched/compsched.h>
#include <compsched/mpi.h>

#include "cli.h"
#include "output.h"
#include "compsched_mpi.h"

int me, nranks;

enum cs_status say(struct cs_err *err, enum cs_status st, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(err->msg, sizeof err->msg, fmt, ap);
	va_end(ap);
	return err->status = st;
}

static const char *help =
	"usage: mpirun -np N compsched-mpi SCHEDULE.json|-a ALGO -p WxH [options]\n"
	"       mpirun -np N compsched-mpi calibrate [--format F] [-p WxH]\n"
	"       mpirun -np N compsched-mpi calibrate --sizes LIST [--rounds R]\n"
	"       mpirun -np N compsched-mpi bench -p WxH [-a LIST] [--repeat R] [options]\n"
	"Execute a schedule on the N ranks of the job (N must be the schedule's rank\n"
	"count), gather the image on rank 0, and report per stage the exchange and\n"
	"blend times (maximum over ranks), the bytes sent, and the cost model's\n"
	"prediction.  The image is the simulator's bit for bit (compsched simulate with\n"
	"the same schedule, scene, seed and format).\n"
	"  -a ALGO             plan ALGO for N ranks (in the scene's visibility order);\n"
	"                      auto: the fastest by equation 10 with the model's rates\n"
	"                      (the calibrated ones with --calibrate)\n"
	"  -p WxH              image size with -a\n"
	"  --k LIST            radix-k factors with -a radix-k\n"
	"  --k-rule R          radix-k's factoring rule: minigraphics (default) or icet\n"
	"  --scene NAME        full (default), bricks, thin, opaque, denormal, mixed\n"
	"  --seed S            scene seed (1); --coverage F active fraction (1)\n"
	"  --images DIR        the ranks' partial images, DIR/0.npy .. DIR/N-1.npy, RGBA\n"
	"                      (H, W, 4) float32 or float64, C or Fortran order, as numpy\n"
	"                      writes them (replaces --scene)\n"
	"  --clamp             clamp --images into premultiplied range\n"
	"  --format F          rgba32f (default), rgba16f, rgba8\n"
	"  --blank-alpha E, --opaque-alpha E, --dense   the simulator's skip options\n"
	"  -o OUT.npy          write the image (rank 0), whole or not at all\n"
	"  --report FILE       per rank: exchange, blend and gather time (the paper's\n"
	"                      Figures 8 and 9) and the time to take in the image, TSV\n"
	"  --stages FILE       the per-stage table as TSV\n"
	"  --trace FILE        the kept repetition's timeline as trace-event JSON\n"
	"                      (Perfetto, chrome://tracing), as `compsched time --trace`\n"
	"                      writes the model's: each rank's stages, sends, receive\n"
	"                      waits and blends, every message an arrow, on rank 0's\n"
	"                      clock (the offsets measured by ping-pong, in the trace);\n"
	"                      FILE.otf2: an OTF2 archive for Vampir (-Dotf2)\n"
	"  --gantt FILE        the same drawn by gnuplot (.png or .svg)\n"
	"  --repeat R          execute R times and report the fastest (1)\n"
	"  --calibrate         measure l_sendrecv, B_sendrecv, B_blend first and predict\n"
	"                      with them (else the MODEL options or their defaults)\n"
	"  --latency S, --bandwidth B, --blend-rate B   the model's machine\n";

/* The modes' paragraphs: apart from the options, as no C compiler need take
 * a literal past 4095 characters. */
static const char *help_modes =
	"calibrate: ping-pong between ranks 0 and 1 (the others wait), a blend\n"
	"micro-benchmark, and with 2 ranks or more every pair of ranks 2i, 2i+1\n"
	"exchanging 4 MiB (with -p, half the image) at once: B_exchange, the\n"
	"aggregate rate a platform's loopback_by_ranks takes (docs/network.md); then\n"
	"every rank sending the same bytes split among all others at once, as direct\n"
	"send does: B_alltoall, a platform's loopback_alltoall_by_ranks;\n"
	"then the pairs' exchange of 8 bytes (a blank message's header), a round's\n"
	"time: l_exchange, the latency a platform's loopback_latency_by_ranks takes;\n"
	"then rank 0 blending records of four dense sources: joins when their time per\n"
	"input byte is nearer 1.5 times two sources' than 1, a platform's blend_cost;\n"
	"then every rank blending at once: B_blend_all, their rates summed (twice B_blend\n"
	"on 2 ranks if the 2 cores compute independently; no platform field takes it);\n"
	"and rank 0 copying 2^20 pixels: B_copy, a platform's copy_rate (the pack of a\n"
	"message not sent in place); then ranks 2i sending the exchange's bytes to\n"
	"2i+1, alone and with each sender computing as long right after its post:\n"
	"progress calls when the transfer hid less than half of the computing (the\n"
	"message moved only in its sender's MPI calls), async otherwise, a platform's\n"
	"loopback_progress.\n"
	"calibrate --sizes LIST: only those exchanges, in pairs (both ways, then one\n"
	"way: rank 2i to 2i+1 alone) and all to all, with messages of each size of\n"
	"LIST (bytes, comma separated, 1 to 2^30): a TSV of the round's time (the\n"
	"slowest rank's, best of two runs of R rounds, 300 by default, a third of that\n"
	"above 60000 bytes) and the bytes all ranks received a second; sizes on both\n"
	"sides of the transport's eager limit show what its rendezvous costs.\n"
	"bench: each algorithm of LIST (default 2-3-swap,binary-swap,radix-k,direct-send)\n"
	"and MPI_Reduce_scatter with a non-commutative over operator, same images, with\n"
	"the calibrated model's prediction beside each.\n";


/* All ranks agree on a status; rank 0 prints the first failing rank's
 * message (msg NULL: the rank printed it already, as cli.h's helpers do).
 * Returns the exit code (0 when every rank is fine). */
int agree(int rc, const char *msg)
{
	int worst = 0;
	MPI_Allreduce(&rc, &worst, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
	if (worst == 0)
		return 0;
	char mine[CS_ERR_MSG_SIZE] = "";
	if (rc && msg)
		snprintf(mine, sizeof mine, "%s", *msg ? msg : "failed");
	char *all = me == 0 ? calloc((size_t)nranks, sizeof mine) : NULL;
	MPI_Gather(mine, (int)sizeof mine, MPI_CHAR, all, (int)sizeof mine, MPI_CHAR, 0,
	           MPI_COMM_WORLD);
	if (me == 0) {
		for (int r = 0; r < nranks; r++) {
			const char *m = all ? all + (size_t)r * sizeof mine : mine;
			if (*m) {
				/* the same message from every rank needs no rank number */
				bool same = true;
				for (int q = 0; all && q < nranks && same; q++)
					same = strcmp(all + (size_t)q * sizeof mine, m) == 0;
				if (same || nranks == 1)
					fprintf(stderr, "compsched-mpi: %s\n", m);
				else
					fprintf(stderr, "compsched-mpi: rank %d: %s\n", r, m);
				break;
			}
		}
		free(all);
	}
	return worst;
}

_Noreturn void leave(const struct cs_err *err)
{
	if (me == 0)
		fprintf(stderr, "compsched-mpi: %s\n", err->msg);
	MPI_Finalize();
	exit(2);
}

_Noreturn void die(const struct cs_err *err)
{
	fprintf(stderr, "compsched-mpi: %s\n", err->msg);
	MPI_Abort(MPI_COMM_WORLD, 2);
	exit(2);
}

/* --sizes LIST: 1 to CS_MPI_MAX_SIZES message sizes in bytes. */
static int parse_sizes(const char *list, struct args *a, struct cs_err *e)
{
	a->nsizes = 0;
	for (const char *p = list;;) {
		const char *comma = strchr(p, ',');
		const size_t len = comma ? (size_t)(comma - p) : strlen(p);
		char item[32];
		int64_t v;
		if (a->nsizes == CS_MPI_MAX_SIZES || len == 0 || len >= sizeof item)
			return snprintf(e->msg, sizeof e->msg,
			                "--sizes: '%s' is not a list of 1 to %d sizes in bytes", list,
			                CS_MPI_MAX_SIZES), 2;
		memcpy(item, p, len);
		item[len] = '\0';
		if (!parse_i64(item, 1, (int64_t)1 << 30, &v))
			return snprintf(e->msg, sizeof e->msg, "--sizes: '%s' is not a size in 1..%d bytes",
			                item, 1 << 30), 2;
		a->sizes[a->nsizes++] = (int)v;
		if (!comma)
			return 0;
		p = comma + 1;
	}
}

/* The arguments, with the helpers compsched uses (cli.h's opt_*, which
 * print nothing): 0, or 2 with the message in e. */
static int parse(int argc, char **argv, struct args *a, struct cs_err *e)
{
	char *msg = e->msg;
	const size_t cap = sizeof e->msg;
	static const struct option opts[] = {
		{"algorithm", required_argument, NULL, 'a'}, {"pixels", required_argument, NULL, 'p'},
		{"k", required_argument, NULL, 'K'},         {"scene", required_argument, NULL, 'S'},
		{"seed", required_argument, NULL, 'e'},      {"coverage", required_argument, NULL, 'c'},
		{"images", required_argument, NULL, 'I'},    {"clamp", no_argument, NULL, 'C'},
		{"format", required_argument, NULL, 'f'},    {"blank-alpha", required_argument, NULL, 'x'},
		{"opaque-alpha", required_argument, NULL, 'y'}, {"dense", no_argument, NULL, 'd'},
		{"output", required_argument, NULL, 'o'},    {"report", required_argument, NULL, 'r'},
		{"stages", required_argument, NULL, 's'},    {"k-rule", required_argument, NULL, 'Q'},
		{"repeat", required_argument, NULL, 'R'},    {"calibrate", no_argument, NULL, 'Z'},
		{"latency", required_argument, NULL, 'L'},   {"bandwidth", required_argument, NULL, 'B'},
		{"blend-rate", required_argument, NULL, 'b'}, {"help", no_argument, NULL, 'h'},
		{"trace", required_argument, NULL, 'T'},     {"gantt", required_argument, NULL, 'G'},
		{"sizes", required_argument, NULL, 'z'},     {"rounds", required_argument, NULL, 'N'},
		{NULL, 0, NULL, 0}};
	*a = (struct args){.seed = 1, .coverage = 1, .repeat = 1, .net = cs_net_default(),
	                   .rule = CS_K_RULE_MINIGRAPHICS};
	int first = 1;
	if (argc > 1 && (strcmp(argv[1], "calibrate") == 0 || strcmp(argv[1], "bench") == 0)) {
		a->mode = argv[1];
		first = 2;
	}
	opterr = 0;
	optind = first;
	int c;
	int64_t v;
	while ((c = getopt_long(argc, argv, ":a:p:o:h", opts, NULL)) != -1) {
		switch (c) {
		case 'a':
			if (a->mode && strcmp(a->mode, "bench") == 0)
				a->algs = optarg;
			else
				a->algorithm = optarg;
			break;
		case 'p': a->pixels = optarg; break;
		case 'K':
			a->k = optarg;
			if (opt_factors(optarg, a->k_given, &a->nk, e))
				return 2;
			break;
		case 'S': a->scene = optarg; break;
		case 'I': a->images = optarg; break;
		case 'C': a->clamp = true; break;
		case 'f': a->format = optarg; break;
		case 'd': a->dense = true; break;
		case 'o': a->output = optarg; break;
		case 'r': a->report = optarg; break;
		case 's': a->stages = optarg; break;
		case 'T':
			a->trace = optarg;
			if (opt_trace(optarg, e))
				return 2;
			break;
		case 'G':
			a->gantt = optarg;
			if (opt_plot_file("--gantt", optarg, e))
				return 2;
			break;
		case 'Q':
			a->k_rule = optarg;
			if (opt_k_rule(optarg, &a->rule, e))
				return 2;
			break;
		case 'Z': a->calibrate = true; break;
		case 'z':
			if (parse_sizes(optarg, a, e))
				return 2;
			break;
		case 'h': a->help = true; return 0;
		case 'e':
			if (opt_seed(optarg, &a->seed, e))
				return 2;
			break;
		case 'c':
			if (opt_coverage(optarg, &a->coverage, e))
				return 2;
			break;
		case 'x':
			if (opt_alpha("blank-alpha", optarg, &a->blank, e))
				return 2;
			break;
		case 'y':
			if (opt_alpha("opaque-alpha", optarg, &a->opaque, e))
				return 2;
			break;
		case 'R':
		case 'N':
			if (!parse_i64(optarg, 1, 1000000, &v))
				return snprintf(msg, cap, "--%s: '%s' is not an integer in 1..1000000",
				                c == 'R' ? "repeat" : "rounds", optarg), 2;
			*(c == 'R' ? &a->repeat : &a->rounds) = (int)v;
			break;
		case 'L':
		case 'B':
		case 'b':
			/* MODEL's options, --blend-rate being 'R' there */
			if (opt_model(c == 'b' ? 'R' : c, optarg, &a->net, e))
				return 2;
			break;
		case ':': return snprintf(msg, cap, "option %s needs a value; see --help", argv[optind - 1]), 2;
		default: return snprintf(msg, cap, "unknown option %s; see --help", argv[optind - 1]), 2;
		}
	}
	if (!a->mode && optind < argc)
		a->file = argv[optind++];
	if (optind < argc)
		return snprintf(msg, cap, "unexpected argument '%s'; see --help", argv[optind]), 2;
	if (!a->mode && !a->file == !a->algorithm)
		return snprintf(msg, cap, "give a SCHEDULE file or -a ALGO -p WxH (not both); see --help"), 2;
	if ((a->algorithm || (a->mode && strcmp(a->mode, "bench") == 0)) && !a->pixels)
		return snprintf(msg, cap, "-p WxH is required"), 2;
	if (a->file && (a->pixels || a->k || a->k_rule))
		return snprintf(msg, cap, "-p, --k and --k-rule go with -a, not with a schedule file"), 2;
	if (a->images && (a->scene || a->coverage != 1 || a->seed != 1))
		return snprintf(msg, cap, "--images replaces --scene, --seed and --coverage"), 2;
	const bool calib = a->mode && strcmp(a->mode, "calibrate") == 0;
	if ((a->nsizes || a->rounds) && !calib)
		return snprintf(msg, cap, "--sizes and --rounds go with calibrate"), 2;
	if (a->rounds && !a->nsizes)
		return snprintf(msg, cap, "--rounds goes with --sizes"), 2;
	if (a->nsizes && a->pixels)
		return snprintf(msg, cap, "--sizes sets the messages' sizes: not with -p"), 2;
	/* the sizes are bytes and no pixel is blended: a format would change
	 * nothing, and the user should not think it did */
	if (a->nsizes && a->format)
		return snprintf(msg, cap, "--sizes sets the messages' sizes in bytes: not with --format"), 2;
	if (a->nsizes && nranks < 2)
		return snprintf(msg, cap, "calibrate --sizes needs 2 ranks or more"), 2;
	for (int i = 0; i < a->nsizes; i++)
		if ((int64_t)a->sizes[i] * (nranks - 1) > INT_MAX)
			return snprintf(msg, cap,
			                "--sizes: %d bytes to each of the %d other ranks is more than one "
			                "buffer of %d bytes", a->sizes[i], nranks - 1, INT_MAX), 2;
	if (a->pixels && opt_pixels(a->pixels, &a->w, &a->h, e))
		return 2;
	if (!a->mode && a->algorithm && opt_k_given(a->algorithm, a->k, false, a->k_rule, e))
		return 2;
	return 0;
}

int main(int argc, char **argv)
{
	cmd = "compsched-mpi"; /* the helpers' messages */
	MPI_Init(&argc, &argv);
	MPI_Comm_rank(MPI_COMM_WORLD, &me);
	MPI_Comm_size(MPI_COMM_WORLD, &nranks);
	/* errors come back as codes, so a failing call is reported, not fatal
	 * with a stack of Open MPI's own */
	MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
	struct args a;
	struct cs_err perr = {CS_OK, ""};
	char *msg = perr.msg;
	int rc = parse(argc, argv, &a, &perr);
	struct cs_mpi_options o = {CS_RGBA32F, a.blank, a.opaque, a.dense};
	struct cs_err err;
	if (!rc && a.format && cs_format_parse(a.format, &o.format, &err) != CS_OK) {
		snprintf(msg, sizeof perr.msg, "%s", err.msg);
		rc = 2;
	}
	/* calibrate's exchange: half the image of -p, else 4 MiB */
	int xbytes = 4 << 20;
	if (!rc && a.mode && strcmp(a.mode, "calibrate") == 0 && a.pixels) {
		const int64_t half = a.w * a.h * (int64_t)cs_format_bytes(o.format) / 2;
		if (half < 1 || half > INT_MAX) {
			snprintf(msg, sizeof perr.msg, "-p %s: half the image must be 1 to %d bytes", a.pixels,
			         INT_MAX);
			rc = 2;
		} else {
			xbytes = (int)half;
		}
	}
	if ((rc = agree(rc, msg)) == 0) {
		if (a.help) {
			if (me == 0) {
				fputs(help, stdout);
				fputs(help_modes, stdout);
			}
		} else if (a.mode && strcmp(a.mode, "calibrate") == 0 && a.nsizes) {
			rc = exchange_sizes(a.sizes, a.nsizes, a.rounds ? a.rounds : 300);
		} else if (a.mode && strcmp(a.mode, "calibrate") == 0) {
			struct cs_net net = a.net;
			bool measured;
			calibrate(o.format, &net, &measured);
			if (me == 0) {
				if (measured)
					printf("l_sendrecv %.3g s\nB_sendrecv %.3g B/s\n", net.latency, net.bandwidth);
				else
					printf("l_sendrecv, B_sendrecv: need at least 2 ranks\n");
				printf("B_blend %.3g B/s (%s)\n", net.blend_rate, cs_format_name(o.format));
				printf("as options: --latency %.3g --bandwidth %.3g --blend-rate %.3g\n",
				       net.latency, net.bandwidth, net.blend_rate);
			}
			/* four dense sources against calibrate's two: the kernel's three
			 * joins for four inputs cost 2 (k - 1) / k = 1.5 times the two
			 * sources' time per input byte, which blend_cost = joins charges
			 * (judged halfway between it and input's 1) */
			const double b4 = blend_rate_of(o.format, 4);
			if (b4 == 0) {
				rc = 1; /* every rank has rank 0's figure */
				if (me == 0)
					fprintf(stderr, "compsched-mpi calibrate: out of memory blending four sources\n");
			} else if (me == 0 && net.blend_rate > 0) {
				const double ratio = net.blend_rate / b4;
				const char *verdict = ratio > 1.25 ? "joins" : "input";
				printf("blend_cost %s (4 dense sources: %.3g B/s of input, %.2f times two sources' "
				       "time per input byte; a platform's blend_cost = joins charges 1.5, input 1)\n",
				       verdict, b4, ratio);
			}
			/* no platform field takes it yet: the evidence for one
			 * (docs/network.md, "What the model leaves out") */
			const double all = blend_rate_all(o.format);
			if (all == 0) {
				rc = 1;
				if (me == 0)
					fprintf(stderr, "compsched-mpi calibrate: out of memory blending on every rank\n");
			} else if (me == 0 && net.blend_rate > 0) {
				printf("B_blend_all %.3g B/s (every rank blending two dense sources at once, summed: "
				       "%.2f times B_blend; 2 on two independent cores, while the %d ranks do not "
				       "outnumber the cores)\n",
				       all, all / net.blend_rate, nranks);
			}
			const double cp = copy_rate(cs_format_bytes(o.format));
			if (me == 0)
				printf("B_copy %.3g B/s (one core copying 2^20 pixels: a platform's copy_rate)\n", cp);
			const double x = exchange_rate(xbytes, X_PAIRS, 20),
			             y = x < 0 ? x : exchange_rate(xbytes, X_ALL_TO_ALL, 20);
			/* a round of the pairs' exchange of a header alone (8 bytes,
			 * a blank message): the latency of a message when every rank
			 * of the node is in the exchange, which grows as the ranks
			 * outnumber the cores (each waits its turn on one) */
			const double z = y < 0 ? y : exchange_rate(8, X_PAIRS, 500);
			if (x < 0 || y < 0 || z < 0) {
				rc = 1;
				if (me == 0)
					fprintf(stderr, "compsched-mpi calibrate: the exchange failed\n");
			} else if (me == 0 && x > 0) {
				printf("B_exchange %.3g B/s (%d ranks in pairs, %d bytes each way at once, "
				       "aggregate: a platform's loopback_by_ranks entry %d:%.3g)\n",
				       x, nranks, xbytes, nranks, x);
				printf("B_alltoall %.3g B/s (%d ranks, %d bytes to each of the %d others at once, "
				       "aggregate: a platform's loopback_alltoall_by_ranks entry %d:%.3g)\n",
				       y, nranks, alltoall_share(xbytes), nranks - 1, nranks, y);
				const double round = (double)(nranks / 2 * 2) * 8 / z;
				printf("l_exchange %.3g s (%d ranks in pairs, 8 bytes each way at once, a round: a "
				       "platform's loopback_latency_by_ranks entry %d:%.3g)\n",
				       round, nranks, nranks, round);
			}
			double alone = 0, computing = 0, overlap = 0;
			if (rc == 0 && x > 0 && !progress_overlap(xbytes, 20, &alone, &computing, &overlap)) {
				rc = 1;
				if (me == 0)
					fprintf(stderr, "compsched-mpi calibrate: out of memory measuring progress\n");
			} else if (rc == 0 && x > 0 && me == 0) {
				/* the transfer hid less than half the computing: it waited
				 * for the sender's MPI calls (judged on the percentage shown) */
				const int hidden = (int)lround(overlap * 100);
				const char *verdict = hidden < 50 ? "calls" : "async";
				printf("progress %s (%d bytes one way in pairs, %.0f us a round; %.0f us with each "
				       "sender computing %.0f us after posting: %d%% of it hidden; a platform's "
				       "loopback_progress = %s)\n",
				       verdict, xbytes, alone * 1e6, computing * 1e6, alone * 1e6, hidden, verdict);
			}
		} else if (a.mode) {
			rc = bench_mode(&a, &o);
		} else {
			rc = run_mode(&a, &o);
		}
	}
	MPI_Finalize();
	return rc;
}

