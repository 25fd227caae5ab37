/* compsched-mpi: run a schedule on real MPI ranks (libcompsched-mpi,
 * mpi/compositor.c, does the work).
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
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <stdarg.h>

#include <compsched/compsched.h>
#include <compsched/mpi.h>

#include "cli.h"
#include "output.h"

static int me, nranks;

static enum cs_status say(struct cs_err *err, enum cs_status st, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));
static enum cs_status say(struct cs_err *err, enum cs_status st, const char *fmt, ...)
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
	"  --repeat R          execute R times and report the fastest (1)\n"
	"  --calibrate         measure l_sendrecv, B_sendrecv, B_blend first and predict\n"
	"                      with them (else the MODEL options or their defaults)\n"
	"  --latency S, --bandwidth B, --blend-rate B   the model's machine\n"
	"calibrate: ping-pong between ranks 0 and 1 (the others wait), a blend\n"
	"micro-benchmark, and with 2 ranks or more every pair of ranks 2i, 2i+1\n"
	"exchanging 4 MiB (with -p, half the image) at once: B_exchange, the\n"
	"aggregate rate a platform's loopback_by_ranks takes (docs/network.md); then\n"
	"every rank sending the same bytes split among all others at once, as direct\n"
	"send does: B_alltoall (not taken by a platform; the model uses the pairs').\n"
	"bench: each algorithm of LIST (default 2-3-swap,binary-swap,radix-k,direct-send)\n"
	"and MPI_Reduce_scatter with a non-commutative over operator, same images, with\n"
	"the calibrated model's prediction beside each.\n";

struct args {
	const char *mode; /* NULL: run */
	const char *file, *algorithm, *pixels, *k, *k_rule, *scene, *images, *format, *output,
		*report, *stages, *algs;
	uint64_t seed;
	double coverage, blank, opaque;
	bool clamp, dense, calibrate, help;
	int repeat;
	struct cs_net net;
	/* parsed: -p (when given), --k, --k-rule */
	int64_t w, h;
	int32_t k_given[CS_RADIX_K_MAX_FACTORS];
	size_t nk;
	enum cs_k_rule rule;
};

/* All ranks agree on a status; rank 0 prints the first failing rank's
 * message (msg NULL: the rank printed it already, as cli.h's helpers do).
 * Returns the exit code (0 when every rank is fine). */
static int agree(int rc, const char *msg)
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

static _Noreturn void die(const struct cs_err *err)
{
	fprintf(stderr, "compsched-mpi: %s\n", err->msg);
	MPI_Abort(MPI_COMM_WORLD, 2);
	exit(2);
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
		case 'Q':
			a->k_rule = optarg;
			if (opt_k_rule(optarg, &a->rule, e))
				return 2;
			break;
		case 'Z': a->calibrate = true; break;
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
			if (!parse_i64(optarg, 1, 1000000, &v))
				return snprintf(msg, cap, "--repeat: '%s' is not an integer in 1..1000000", optarg), 2;
			a->repeat = (int)v;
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
	if (a->pixels && opt_pixels(a->pixels, &a->w, &a->h, e))
		return 2;
	if (!a->mode && a->algorithm && opt_k_given(a->algorithm, a->k, false, a->k_rule, e))
		return 2;
	return 0;
}

/* The schedule for this job (rank 0): loaded, or planned for the job's N
 * in the scene's visibility order as `compsched simulate -a` plans it,
 * -a auto by equation 10 with the model's rates (calibrated ones with
 * --calibrate).  The helpers print their own failures: returns 2 then
 * with an empty message. */
static int make_schedule(const struct args *a, const char *alg, const struct cs_net *net,
                         cs_schedule **s, struct cs_err *err)
{
	if (a->file)
		return load_checked(a->file, s) ? 2 : 0;
	const int64_t w = a->w, h = a->h;
	int32_t *order = malloc((size_t)nranks * sizeof *order);
	if (!order)
		return say(err, CS_ENOMEM, "out of memory"), 2;
	enum cs_status st = CS_OK;
	if (a->images) {
		for (int i = 0; i < nranks; i++)
			order[i] = i;
	} else {
		struct cs_scene_params sp = {a->scene ? a->scene : "full", nranks, w, h, a->seed,
		                             a->coverage, NULL};
		st = cs_scene_order(&sp, order, err);
	}
	int rc = st != CS_OK ? 2 : 0;
	if (!rc) {
		struct cs_plan_params p = {.algorithm = alg, .ranks = nranks, .width = w, .height = h,
			.order = order, .k = a->nk ? a->k_given : NULL, .nk = a->nk, .k_rule = a->rule};
		rc = plan_with(&p, net, NULL, stderr, false, s);
		err->msg[0] = '\0';
	}
	free(order);
	return rc;
}

static enum cs_status make_layers(const struct args *a, const cs_schedule *s,
                                  const int32_t *order, cs_layers **l, struct cs_err *err)
{
	if (a->images)
		return cs_layers_npy(a->images, cs_schedule_ranks(s), cs_schedule_width(s),
		                     cs_schedule_height(s), a->clamp, l, err);
	struct cs_scene_params sp = {a->scene ? a->scene : "full", cs_schedule_ranks(s),
	                             cs_schedule_width(s), cs_schedule_height(s), a->seed, a->coverage,
	                             order};
	return cs_layers_scene(&sp, l, err);
}

/* The schedule of a run, as every rank holds it: rank 0 makes and checks
 * the whole schedule (plans or loads it), cuts each rank's slice and
 * scatters them, one MPI_Scatterv of their JSON, which each rank loads (and
 * so validates as a slice); the visibility order, which the scenes need,
 * is broadcast.  No other rank holds the whole schedule. */
struct job {
	cs_schedule *whole; /* rank 0 only */
	cs_schedule *mine;  /* this rank's slice */
	int32_t *order;     /* the visibility order, N ranks */
};

static void job_free(struct job *j)
{
	cs_schedule_free(j->whole);
	cs_schedule_free(j->mine);
	free(j->order);
	*j = (struct job){0};
}

/* Rank 0: every slice's JSON, one after another in *buf, sizes in len. */
static enum cs_status pack_slices(const cs_schedule *s, char **buf, int *len, struct cs_err *err)
{
	size_t total = 0, cap = 0;
	enum cs_status st = CS_OK;
	*buf = NULL;
	for (int r = 0; r < nranks && st == CS_OK; r++) {
		cs_schedule *t;
		char *text = NULL;
		size_t n = 0;
		if ((st = cs_schedule_slice(s, r, &t, err)) != CS_OK)
			break;
		st = cs_schedule_to_json(t, &text, &n, err);
		cs_schedule_free(t);
		if (st == CS_OK && n > (size_t)INT_MAX - total)
			st = say(err, CS_ELIMIT, "the ranks' slices take more than 2 GiB, beyond one MPI_Scatterv");
		if (st == CS_OK && total + n > cap) {
			size_t c = cap ? cap : (size_t)1 << 16;
			while (c < total + n)
				c *= 2;
			char *q = realloc(*buf, c);
			if (q) {
				*buf = q;
				cap = c;
			} else {
				st = say(err, CS_ENOMEM, "out of memory packing the slices");
			}
		}
		if (st == CS_OK) {
			memcpy(*buf + total, text, n);
			len[r] = (int)n;
			total += n;
		}
		free(text);
	}
	if (st != CS_OK) {
		free(*buf);
		*buf = NULL;
	}
	return st;
}

static int get_job(const struct args *a, const char *alg, const struct cs_net *net, struct job *j,
                   struct cs_err *err)
{
	*j = (struct job){0};
	int rc = 0;
	err->msg[0] = '\0';
	if (me == 0) {
		rc = make_schedule(a, alg, net, &j->whole, err);
		if (!rc && cs_schedule_ranks(j->whole) != nranks)
			rc = snprintf(err->msg, sizeof err->msg,
			              "the schedule is for %d ranks but the job has %d (mpirun -np %d)",
			              (int)cs_schedule_ranks(j->whole), nranks,
			              (int)cs_schedule_ranks(j->whole)) > 0;
	}
	char *buf = NULL, *text = NULL;
	int *len = me == 0 ? malloc((size_t)nranks * sizeof *len) : NULL,
	    *at = me == 0 ? malloc((size_t)nranks * sizeof *at) : NULL, mine = 0;
	j->order = malloc((size_t)nranks * sizeof *j->order);
	if (!j->order || (me == 0 && (!len || !at)))
		rc = snprintf(err->msg, sizeof err->msg, "rank %d: out of memory", me) > 0;
	if (!rc && me == 0)
		rc = pack_slices(j->whole, &buf, len, err) != CS_OK;
	if ((rc = agree(rc ? 2 : 0, rc && !err->msg[0] ? NULL : err->msg)))
		goto out;
	if (me == 0) {
		memcpy(j->order, cs_schedule_order(j->whole), (size_t)nranks * sizeof *j->order);
		for (int r = 0, sum = 0; r < nranks; r++) {
			at[r] = sum;
			sum += len[r];
		}
	}
	MPI_Bcast(j->order, nranks, MPI_INT32_T, 0, MPI_COMM_WORLD);
	MPI_Scatter(len, 1, MPI_INT, &mine, 1, MPI_INT, 0, MPI_COMM_WORLD);
	text = malloc(mine ? (size_t)mine : 1);
	if (!text)
		MPI_Abort(MPI_COMM_WORLD, 1); /* the scatter below needs every rank */
	MPI_Scatterv(buf, len, at, MPI_CHAR, text, mine, MPI_CHAR, 0, MPI_COMM_WORLD);
	rc = cs_schedule_from_json(text, (size_t)mine, &j->mine, err) != CS_OK;
	rc = agree(rc ? 2 : 0, err->msg);
out:
	free(buf);
	free(text);
	free(len);
	free(at);
	if (rc)
		job_free(j);
	return rc;
}

/* ---- calibration --------------------------------------------------------- */

static void calibrate(enum cs_format fmt, struct cs_net *net, bool *measured_net)
{
	struct cs_err err;
	if (cs_mpi_calibrate(MPI_COMM_WORLD, fmt, net, measured_net, &err) != CS_OK)
		die(&err);
}

/* The bytes a rank sends each other rank in calibrate's all-to-all: its
 * `bytes` split among the others, at least one. */
static int alltoall_share(int bytes)
{
	return bytes / (nranks - 1) > 0 ? bytes / (nranks - 1) : 1;
}

/* The node's aggregate shared-memory rate when all the job's ranks move
 * data at once (the `here` platform's loopback_by_ranks, docs/network.md),
 * in one of two patterns: in pairs, ranks 2i and 2i+1 exchange `bytes`
 * each way, every pair at the same time (an odd last rank waits, as a rank
 * without a partner in a stage does); all to all, every rank sends
 * bytes / (N - 1) to each other rank at once, destinations staggered
 * (rank + k), as a one-round direct send does.  20 rounds after 2 to warm
 * up; bytes received by all ranks per second of the slowest rank.  With
 * -p, `bytes` is half the image, so that a rank's two buffers are an
 * image's size, as its data is in the composite (the rate depends on how
 * much memory the copies touch, through the caches).  0 with one rank; -1
 * when out of memory or on an MPI error (every rank knows). */
static double exchange_rate(int bytes, bool all_to_all)
{
	const int warm = 2, rounds = 20;
	if (nranks < 2)
		return 0;
	/* the partners of a round and the bytes each way with each */
	const int peers = all_to_all ? nranks - 1 : (me ^ 1) < nranks;
	const int each = all_to_all ? alltoall_share(bytes) : bytes;
	const size_t size = all_to_all ? (size_t)peers * (size_t)each : (size_t)bytes;
	char *s = malloc(size), *r = malloc(size);
	MPI_Request *q = malloc((size_t)(2 * peers + 1) * sizeof *q);
	int ok = s && r && q, all = 0;
	if (s && r) {
		memset(s, 1, size);
		memset(r, 0, size);
	}
	MPI_Allreduce(&ok, &all, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
	double t = 0;
	for (int i = 0; all && i < warm + rounds; i++) {
		if (i == warm) {
			MPI_Barrier(MPI_COMM_WORLD);
			t = MPI_Wtime();
		}
		for (int k = 1; k <= peers && all; k++) {
			const int from = all_to_all ? (me - k + nranks) % nranks : me ^ 1;
			if (MPI_Irecv(r + (size_t)(k - 1) * (size_t)each, each, MPI_BYTE, from, 11, MPI_COMM_WORLD,
			              &q[k - 1]) != MPI_SUCCESS)
				all = 0;
		}
		for (int k = 1; k <= peers && all; k++) {
			const int to = all_to_all ? (me + k) % nranks : me ^ 1;
			if (MPI_Isend(s + (size_t)(k - 1) * (size_t)each, each, MPI_BYTE, to, 11, MPI_COMM_WORLD,
			              &q[peers + k - 1]) != MPI_SUCCESS)
				all = 0;
		}
		if (all && MPI_Waitall(2 * peers, q, MPI_STATUSES_IGNORE) != MPI_SUCCESS)
			all = 0;
	}
	/* the slowest rank's time, and whether any rank failed */
	const double mine[2] = {all ? MPI_Wtime() - t : 0, !all};
	free(s);
	free(r);
	free(q);
	double worst[2];
	MPI_Allreduce(mine, worst, 2, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
	if (worst[1] != 0 || !(worst[0] > 0))
		return -1;
	const double moved = all_to_all ? (double)nranks * (nranks - 1) * each : (double)(nranks / 2 * 2) * bytes;
	return moved * rounds / worst[0];
}

/* ---- one run ------------------------------------------------------------- */

struct timing {
	double total;                 /* max over ranks of the rank's compositing time */
	double *ex, *bl;              /* per stage, max over ranks */
	int64_t *bytes, *messages;    /* per stage, summed over ranks */
	/* rank 0: per rank, of the fastest repetition: exchange, blend, gather,
	 * taking in the image (4 per rank) */
	double *rank;
};

/* Each rank's partial image, dense float32 as a renderer hands it over,
 * with the rectangle its active pixels lie in (a renderer knows its
 * footprint on the screen; here it is measured, outside the timing). */
static float *render(cs_layers *l, struct cs_mpi_image *out)
{
	struct cs_err err;
	const int64_t w = cs_layers_width(l), h = cs_layers_height(l), p = w * h;
	float *im = malloc((size_t)p * 16);
	if (!im)
		MPI_Abort(MPI_COMM_WORLD, 1);
	if (cs_layers_read(l, me, 0, p, im, &err) != CS_OK)
		die(&err);
	int64_t x0 = w, y0 = h, x1 = 0, y1 = 0;
	for (int64_t i = 0; i < p; i++)
		if (im[4 * i + 3] != 0 || im[4 * i] != 0 || im[4 * i + 1] != 0 || im[4 * i + 2] != 0) {
			const int64_t x = i % w, y = i / w;
			x0 = x < x0 ? x : x0;
			x1 = x + 1 > x1 ? x + 1 : x1;
			y0 = y < y0 ? y : y0;
			y1 = y + 1 > y1 ? y + 1 : y1;
		}
	if (x1 == 0)
		x0 = y0 = 0;
	*out = (struct cs_mpi_image){.format = CS_RGBA32F, .pixels = im, .rectangle = true,
	                             .x0 = x0, .y0 = y0, .x1 = x1, .y1 = y1};
	return im;
}

/* Composite R times, each gathered on rank 0 (every repetition gives the
 * same image); keep the fastest repetition's figures (rank 0). */
static void execute(const struct job *j, const struct cs_mpi_image *im,
                    const struct cs_mpi_options *o, int repeat, struct timing *best, float **image)
{
	const cs_schedule *s = j->mine;
	const int32_t ns = cs_schedule_stages(s);
	const size_t n = ns ? (size_t)ns : 1;
	best->total = INFINITY;
	best->ex = calloc(n, sizeof(double));
	best->bl = calloc(n, sizeof(double));
	best->bytes = calloc(n, sizeof(int64_t));
	best->messages = calloc(n, sizeof(int64_t));
	best->rank = me == 0 ? calloc(4 * (size_t)nranks, sizeof(double)) : NULL;
	double *loc = malloc(2 * n * sizeof(double)), *red = malloc(2 * n * sizeof(double));
	double *ranks = me == 0 ? malloc(4 * (size_t)nranks * sizeof(double)) : NULL;
	int64_t *lb = malloc(2 * n * sizeof(int64_t)), *rb = malloc(2 * n * sizeof(int64_t));
	if (!best->ex || !best->bl || !best->bytes || !best->messages || !loc || !red || !lb || !rb ||
	    (me == 0 && (!best->rank || !ranks)))
		MPI_Abort(MPI_COMM_WORLD, 1);
	const int64_t p = cs_schedule_pixels(s);
	*image = me == 0 ? calloc((size_t)p * 4, sizeof **image) : NULL;
	if (me == 0 && !*image)
		MPI_Abort(MPI_COMM_WORLD, 1);
	cs_mpi *c;
	struct cs_err err;
	if (cs_mpi_create(MPI_COMM_WORLD, s, o, &c, &err) != CS_OK)
		die(&err);
	for (int rep = 0; rep < repeat; rep++) {
		const struct cs_mpi_piece *pieces;
		size_t npieces;
		MPI_Barrier(MPI_COMM_WORLD); /* start together; none between stages */
		if (cs_mpi_composite(c, im, &pieces, &npieces, &err) != CS_OK ||
		    cs_mpi_gather(c, 0, *image, &err) != CS_OK)
			die(&err);
		int32_t count;
		const struct cs_mpi_stage_time *st = cs_mpi_stage_times(c, &count);
		double mine[4] = {0, 0, cs_mpi_gather_time(c), cs_mpi_load_time(c)};
		for (size_t i = 0; i < (size_t)ns; i++) {
			loc[i] = st[i].exchange;
			loc[n + i] = st[i].blend;
			lb[i] = st[i].bytes_sent;
			lb[n + i] = st[i].messages_sent;
			mine[0] += st[i].exchange;
			mine[1] += st[i].blend;
		}
		const double t = mine[0] + mine[1];
		double total;
		MPI_Reduce(loc, red, (int)(2 * n), MPI_DOUBLE, MPI_MAX, 0, MPI_COMM_WORLD);
		MPI_Reduce(lb, rb, (int)(2 * n), MPI_INT64_T, MPI_SUM, 0, MPI_COMM_WORLD);
		MPI_Gather(mine, 4, MPI_DOUBLE, ranks, 4, MPI_DOUBLE, 0, MPI_COMM_WORLD);
		MPI_Allreduce(&t, &total, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
		if (total < best->total) {
			best->total = total;
			for (size_t i = 0; i < (size_t)ns; i++) {
				best->ex[i] = red[i];
				best->bl[i] = red[n + i];
				best->bytes[i] = rb[i];
				best->messages[i] = rb[n + i];
			}
			if (me == 0)
				memcpy(best->rank, ranks, 4 * (size_t)nranks * sizeof *ranks);
		}
	}
	cs_mpi_free(c);
	free(loc);
	free(red);
	free(ranks);
	free(lb);
	free(rb);
}

static void timing_free(struct timing *t)
{
	free(t->ex);
	free(t->bl);
	free(t->bytes);
	free(t->messages);
	free(t->rank);
}

/* Equation 10 per stage with the schedule's own per-stage maxima. */
static void predict_stage(const cs_cost *c, int32_t i, const struct cs_net *net, size_t bpp,
                          double *ex, double *bl)
{
	const struct cs_stage_cost *sc = cs_cost_stage(c, i);
	*ex = net->latency * sc->max_partners + (double)sc->max_psendrecv * (double)bpp / net->bandwidth;
	*bl = (double)sc->max_pblend * (double)bpp / net->blend_rate;
}

/* --report: per rank, the fastest repetition's exchange, blend and gather
 * times (the paper's Figures 8 and 9) and the time taken to take in the
 * image; T = exchange + blend + gather. */
static void rank_report(FILE *f, const struct timing *t)
{
	fputs("rank\texchange_s\tblend_s\tgather_s\tload_s\ttotal_s\n", f);
	for (int r = 0; r < nranks; r++) {
		const double *v = t->rank + 4 * r;
		fprintf(f, "%d\t%.9g\t%.9g\t%.9g\t%.9g\t%.9g\n", r, v[0], v[1], v[2], v[3],
		        v[0] + v[1] + v[2]);
	}
}

/* (max T - min T) / max T over ranks, T = exchange + blend + gather: the
 * paper's difference ratio (section 5, Figures 8 and 9). */
static double difference_ratio(const struct timing *t)
{
	double lo = INFINITY, hi = 0;
	for (int r = 0; r < nranks; r++) {
		const double *v = t->rank + 4 * r;
		const double T = v[0] + v[1] + v[2];
		lo = T < lo ? T : lo;
		hi = T > hi ? T : hi;
	}
	return hi > 0 ? (hi - lo) / hi : 0;
}

static int run_mode(const struct args *a, struct cs_mpi_options *o)
{
	struct cs_err err = {0};
	cs_layers *l = NULL;
	cs_cost *cost = NULL;
	struct job j;
	struct cs_net net = a->net;
	net.bytes_per_pixel = (double)cs_format_bytes(o->format);
	bool measured = false;
	/* first, so that -a auto chooses with the measured rates */
	if (a->calibrate)
		calibrate(o->format, &net, &measured);
	int rc = get_job(a, a->algorithm, &net, &j, &err);
	if (rc)
		return rc;
	const cs_schedule *s = j.mine; /* the header and stage count are the whole's */
	rc = make_layers(a, s, j.order, &l, &err) != CS_OK ||
	     (me == 0 && cs_cost_create(j.whole, &cost, &err) != CS_OK);
	struct output img = {.f = NULL}, rep = {.f = NULL}, stg = {.f = NULL};
	const char *outs[3] = {a->output, a->report, a->stages};
	struct output *opened[3] = {&img, &rep, &stg};
	for (int k = 0; k < 3; k++)
		if (!rc && me == 0 && outs[k] && !output_open(opened[k], outs[k]))
			rc = snprintf(err.msg, sizeof err.msg, "cannot write %s: %s", outs[k], strerror(errno)) > 0;
	if ((rc = agree(rc ? 2 : 0, err.msg))) {
		for (int k = 0; k < 3; k++)
			output_abort(opened[k]);
		cs_cost_free(cost);
		cs_layers_free(l);
		job_free(&j);
		return rc;
	}
	struct cs_mpi_image im;
	float *layer = render(l, &im);
	struct timing t;
	float *image;
	execute(&j, &im, o, a->repeat, &t, &image);
	free(layer);
	if (me == 0) {
		const int32_t ns = cs_schedule_stages(s);
		const size_t bpp = cs_format_bytes(o->format);
		if (a->output && (cs_npy_write(img.f, image, cs_schedule_width(s), cs_schedule_height(s),
		                               &err) != CS_OK ||
		                  !output_commit(&img))) {
			output_abort(&img);
			fprintf(stderr, "compsched-mpi: cannot write %s\n", a->output);
			rc = 2;
		}
		printf("%s, %d ranks, %" PRId64 "x%" PRId64 ", %s, %s; best of %d\n",
		       cs_schedule_algorithm(s), nranks, cs_schedule_width(s), cs_schedule_height(s),
		       cs_format_name(o->format), a->images ? "images" : a->scene ? a->scene : "full",
		       a->repeat);
		printf("model: l_sendrecv %.3g s, B_sendrecv %.3g B/s, B_blend %.3g B/s (%s)\n",
		       net.latency, net.bandwidth, net.blend_rate,
		       a->calibrate ? (measured ? "calibrated" : "blend calibrated; one rank: no network")
		                    : "given or default");
		FILE *f = a->stages ? stg.f : NULL;
		const char *hdr = "stage\texchange_s\tblend_s\tsent_bytes\tmessages\tpredicted_exchange_s"
		                  "\tpredicted_blend_s\n";
		printf("%5s %12s %12s %14s %9s %14s %14s\n", "stage", "exchange s", "blend s", "sent bytes",
		       "messages", "model exch. s", "model blend s");
		if (f)
			fputs(hdr, f);
		double pe_sum = 0, pb_sum = 0;
		for (int32_t i = 1; i <= ns; i++) {
			double pe, pb;
			predict_stage(cost, i, &net, bpp, &pe, &pb);
			pe_sum += pe;
			pb_sum += pb;
			printf("%5d %12.6f %12.6f %14" PRId64 " %9" PRId64 " %14.6f %14.6f\n", (int)i,
			       t.ex[i - 1], t.bl[i - 1], t.bytes[i - 1], t.messages[i - 1], pe, pb);
			if (f)
				fprintf(f, "%d\t%.9g\t%.9g\t%" PRId64 "\t%" PRId64 "\t%.9g\t%.9g\n", (int)i,
				        t.ex[i - 1], t.bl[i - 1], t.bytes[i - 1], t.messages[i - 1], pe, pb);
		}
		printf("compositing %.6f s (slowest rank); model %.6f s (equation 10 per stage, worst case "
		       "of dense images)\n",
		       t.total, pe_sum + pb_sum);
		double lo = INFINITY, hi = 0;
		for (int r = 0; r < nranks; r++) {
			lo = fmin(lo, t.rank[4 * r + 3]);
			hi = fmax(hi, t.rank[4 * r + 3]);
		}
		printf("per rank (exchange + blend + gather): difference ratio %.1f%% (max T - min T) / "
		       "max T; taking in the image %.6f to %.6f s (not in the compositing time)\n",
		       100 * difference_ratio(&t), lo, hi);
		if (a->report) {
			rank_report(rep.f, &t);
			if (!output_commit(&rep)) {
				output_abort(&rep);
				fprintf(stderr, "compsched-mpi: cannot write %s\n", a->report);
				rc = 2;
			}
		}
		if (f && !output_commit(&stg)) {
			output_abort(&stg);
			fprintf(stderr, "compsched-mpi: cannot write %s\n", a->stages);
			rc = 2;
		}
		free(image);
		fflush(stdout);
	}
	timing_free(&t);
	cs_cost_free(cost);
	cs_layers_free(l);
	job_free(&j);
	MPI_Bcast(&rc, 1, MPI_INT, 0, MPI_COMM_WORLD);
	return rc;
}

/* ---- bench: the schedules against MPI_Reduce_scatter ---------------------- */

static void over_op(void *in, void *inout, int *len, MPI_Datatype *dt)
{
	(void)dt;
	/* non-commutative: in comes from the lower ranks, which are in front */
	cs_over((float *)inout, (const float *)in, (const float *)inout, (size_t)*len);
}

/* The start of part i of p pixels cut in n equal parts. */
static int64_t cut(int64_t i, int64_t n, int64_t p) { return p * i / n; }

static double reduce_scatter(const cs_schedule *s, const float *layer, int repeat, float **image)
{
	const int64_t p = cs_schedule_pixels(s);
	const int depth = cs_schedule_depth(s, me);
	/* ranks in visibility order: the operator's order is the rank order */
	MPI_Comm ordered;
	MPI_Comm_split(MPI_COMM_WORLD, 0, depth, &ordered);
	MPI_Datatype px;
	MPI_Type_contiguous(4, MPI_FLOAT, &px);
	MPI_Type_commit(&px);
	MPI_Op op;
	MPI_Op_create(over_op, 0, &op);
	int *counts = malloc((size_t)nranks * sizeof *counts);
	float *piece = malloc((size_t)(p / nranks + 1) * 16);
	if (!counts || !piece)
		MPI_Abort(MPI_COMM_WORLD, 1);
	for (int i = 0; i < nranks; i++)
		counts[i] = (int)(cut(i + 1, nranks, p) - cut(i, nranks, p));
	double best = INFINITY;
	for (int rep = 0; rep < repeat; rep++) {
		MPI_Barrier(MPI_COMM_WORLD);
		double t0 = MPI_Wtime();
		MPI_Reduce_scatter(layer, piece, counts, px, op, ordered);
		double t = MPI_Wtime() - t0, worst;
		MPI_Allreduce(&t, &worst, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
		best = worst < best ? worst : best;
	}
	/* gather the pieces in depth order for the sanity comparison */
	int *displs = malloc((size_t)nranks * sizeof *displs);
	if (!displs)
		MPI_Abort(MPI_COMM_WORLD, 1);
	for (int i = 0; i < nranks; i++)
		displs[i] = (int)cut(i, nranks, p);
	int rk;
	MPI_Comm_rank(ordered, &rk);
	/* the front rank gathers; the comparison is printed when that is rank 0 */
	*image = rk == 0 ? malloc((size_t)p * 16) : NULL;
	MPI_Gatherv(piece, counts[rk], px, *image, counts, displs, px, 0, ordered);
	if (me != 0) {
		free(*image);
		*image = NULL;
	}
	free(displs);
	free(counts);
	free(piece);
	MPI_Op_free(&op);
	MPI_Type_free(&px);
	MPI_Comm_free(&ordered);
	return best;
}

static int bench_mode(const struct args *a, struct cs_mpi_options *o)
{
	const char *list = a->algs ? a->algs : "2-3-swap,binary-swap,radix-k,direct-send";
	char *copy = strdup(list);
	struct cs_net net = a->net;
	bool measured;
	if (!copy)
		MPI_Abort(MPI_COMM_WORLD, 1);
	calibrate(o->format, &net, &measured);
	const size_t bpp = cs_format_bytes(o->format);
	net.bytes_per_pixel = (double)bpp;
	if (me == 0) {
		printf("bench: %d ranks, %s, %s, %s; best of %d each\n", nranks, a->pixels,
		       cs_format_name(o->format), a->scene ? a->scene : "full", a->repeat);
		printf("calibrated: l_sendrecv %.3g s, B_sendrecv %.3g B/s, B_blend %.3g B/s\n",
		       net.latency, net.bandwidth, net.blend_rate);
	}
	/* MPI's own algorithm first, so every row can give its ratio */
	struct cs_err err = {0};
	struct job j0;
	cs_layers *l0 = NULL;
	int rc = get_job(a, "direct-send", &net, &j0, &err);
	if (rc) {
		free(copy);
		return rc;
	}
	if ((rc = agree(make_layers(a, j0.mine, j0.order, &l0, &err) != CS_OK ? 2 : 0, err.msg))) {
		free(copy);
		job_free(&j0);
		return rc;
	}
	struct cs_mpi_image im;
	float *ref = NULL, *layer = render(l0, &im);
	const double t_rs = reduce_scatter(j0.mine, layer, a->repeat, &ref);
	if (me == 0) {
		printf("%-22s %12s %12s %10s %14s\n", "algorithm", "measured s", "model s", "model/meas",
		       "vs reduce_scat");
		printf("%-22s %12.6f %12s %10s %14s\n", "MPI_Reduce_scatter", t_rs, "-", "-", "1.00");
	}
	for (char *save = NULL, *alg = strtok_r(copy, ",", &save); alg; alg = strtok_r(NULL, ",", &save)) {
		if (cs_algorithm_supports(alg, nranks, NULL) != CS_OK) {
			if (me == 0)
				printf("%-22s %12s (N = %d not supported)\n", alg, "-", nranks);
			continue;
		}
		struct job j;
		cs_cost *c = NULL;
		if ((rc = get_job(a, alg, &net, &j, &err)))
			break;
		const cs_schedule *s = j.mine;
		if ((rc = agree(me == 0 && cs_cost_create(j.whole, &c, &err) != CS_OK ? 2 : 0, err.msg))) {
			job_free(&j);
			break;
		}
		struct timing t;
		float *image;
		execute(&j, &im, o, a->repeat, &t, &image);
		if (me == 0) {
			double model = 0;
			for (int32_t i = 1; i <= cs_schedule_stages(s); i++) {
				double pe, pb;
				predict_stage(c, i, &net, bpp, &pe, &pb);
				model += pe + pb;
			}
			/* the same composite by another association: within rounding */
			double d = 0;
			for (int64_t i = 0; ref && i < 4 * cs_schedule_pixels(s); i++)
				d = fmax(d, fabs((double)image[i] - (double)ref[i]));
			printf("%-22s %12.6f %12.6f %10.2f %14.2f", alg, t.total, model, model / t.total,
			       t.total / t_rs);
			if (ref)
				printf("   (max |diff| from reduce_scatter %.2g)", d);
			printf("\n");
			free(image);
		}
		timing_free(&t);
		cs_cost_free(c);
		job_free(&j);
	}
	free(ref);
	free(layer);
	free(copy);
	cs_layers_free(l0);
	job_free(&j0);
	fflush(stdout);
	return rc;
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
			if (me == 0)
				fputs(help, stdout);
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
			const double x = exchange_rate(xbytes, false), y = x < 0 ? x : exchange_rate(xbytes, true);
			if (x < 0 || y < 0) {
				rc = 1;
				if (me == 0)
					fprintf(stderr, "compsched-mpi calibrate: the exchange failed\n");
			} else if (me == 0 && x > 0) {
				printf("B_exchange %.3g B/s (%d ranks in pairs, %d bytes each way at once, "
				       "aggregate: a platform's loopback_by_ranks entry %d:%.3g)\n",
				       x, nranks, xbytes, nranks, x);
				printf("B_alltoall %.3g B/s (%d ranks, %d bytes to each of the %d others at once, "
				       "aggregate)\n",
				       y, nranks, alltoall_share(xbytes), nranks - 1);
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
