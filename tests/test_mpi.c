/* compsched-mpi (programs/mpi/), run under mpirun as a user would: for every
 * algorithm and N in {1, 2, 3, 4, 5, 7, 8, 9, 12, 16, 37, 64} (and 2-3 swap
 * at 128) the image is the simulator's bit for bit, in every pixel format and with sparse scenes;
 * bad input ends every rank with exit status 2 and rank 0's message.
 * argv: ALGO (the sweep for one algorithm) or "variants". */
#include <dirent.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "common.h"
#include "core.h" /* CS__PRIVATE_ABI_STRING: the revision this build has */

static const char *arg;

struct run {
	int status;
	char *err;
};

/* NAME=VALUE pairs (NULL-ended) mpirun sets for the ranks alone (-x), or
 * NULL */
static const char *const *rank_env;

/* `mpirun -np n PROGRAM args`, PROGRAM the environment variable prog
 * names; stdout to out (NULL: /dev/null). */
static struct run mpirun_of(const char *prog, int n, const char *const *args, const char *out)
{
	const char *mpi = getenv("MPIRUN"), *exe = getenv(prog);
	ck_assert_msg(mpi && exe, "MPIRUN and %s must be set", prog);
	char np[16];
	snprintf(np, sizeof np, "%d", n);
	const char *argv[48] = {mpi, "--oversubscribe", "-np", np};
	int k = 4;
	for (size_t i = 0; rank_env && rank_env[i]; i++) {
		argv[k++] = "-x";
		argv[k++] = rank_env[i];
	}
	argv[k++] = exe;
	for (size_t i = 0; args[i]; i++)
		argv[k++] = args[i];
	argv[k] = NULL;
	char terr[] = "/tmp/cs-mpi-err-XXXXXX";
	int err = mkstemp(terr);
	ck_assert(err >= 0);
	unlink(terr);
	pid_t pid = fork();
	ck_assert(pid >= 0);
	if (pid == 0) {
		int dn = out ? open(out, O_WRONLY | O_CREAT | O_TRUNC, 0644) : open("/dev/null", O_WRONLY);
		dup2(dn, 1);
		dup2(err, 2);
		execv(mpi, (char *const *)argv);
		_exit(127);
	}
	int st;
	ck_assert(waitpid(pid, &st, 0) == pid);
	lseek(err, 0, SEEK_SET);
	char *buf = calloc(1, 65536);
	ck_assert_ptr_nonnull(buf);
	ssize_t got = read(err, buf, 65535);
	(void)got;
	close(err);
	return (struct run){WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st), buf};
}

static struct run mpirun(int n, const char *const *args)
{
	return mpirun_of("COMPSCHED_MPI", n, args, NULL);
}

static char *npy_of(const cs_sim_result *r, size_t *len)
{
	char *buf = NULL;
	FILE *f = open_memstream(&buf, len);
	ck_assert_ptr_nonnull(f);
	ck_assert_int_eq(cs_npy_write(f, cs_sim_image(r), cs_sim_width(r), cs_sim_height(r), NULL), CS_OK);
	fclose(f);
	return buf;
}

/* The simulator's image of schedule s against compsched-mpi's, byte for
 * byte; extra are compsched-mpi's scene/format options, also applied to the
 * simulation through l and o. */
static void same_as_simulator(const cs_schedule *s, cs_layers *l, const struct cs_sim_options *o,
                              const char *const *extra)
{
	char dir[] = "/tmp/cs-mpi-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	char json[256], npy[256];
	snprintf(json, sizeof json, "%s/s.json", dir);
	snprintf(npy, sizeof npy, "%s/out.npy", dir);
	FILE *f = fopen(json, "w");
	ck_assert_ptr_nonnull(f);
	ck_assert_int_eq(cs_schedule_write_json(s, f, NULL), CS_OK);
	fclose(f);
	const char *args[40] = {json, "-o", npy};
	int k = 3;
	for (; extra && extra[k - 3]; k++)
		args[k] = extra[k - 3];
	args[k] = NULL;
	const int n = cs_schedule_ranks(s);
	struct run r = mpirun(n, args);
	ck_assert_msg(r.status == 0, "%s N=%d: compsched-mpi exited %d: %s", cs_schedule_algorithm(s),
	              n, r.status, r.err);
	cs_sim_result *sim = NULL;
	struct cs_err err;
	ck_assert_msg(cs_simulate(s, l, o, &sim, &err) == CS_OK, "%s", err.msg);
	size_t len;
	char *want = npy_of(sim, &len);
	char *got = read_text(npy);
	ck_assert_msg(memcmp(got, want, len) == 0, "%s N=%d: the MPI image differs from the simulator's",
	              cs_schedule_algorithm(s), n);
	free(want);
	free(got);
	free(r.err);
	cs_sim_result_free(sim);
	unlink(json);
	unlink(npy);
	rmdir(dir);
}

static cs_layers *scene_of(const char *name, const cs_schedule *s, double coverage)
{
	struct cs_scene_params sp = {name, cs_schedule_ranks(s), cs_schedule_width(s),
	                             cs_schedule_height(s), 1, coverage, cs_schedule_order(s)};
	cs_layers *l = NULL;
	struct cs_err err;
	ck_assert_msg(cs_layers_scene(&sp, &l, &err) == CS_OK, "%s", err.msg);
	return l;
}

/* Up to 16 ranks the full scene at 40x30; at 16, 37 and 64 ranks
 * (oversubscribed) 64x48 and a scene kind each, turning with the
 * algorithm so that every algorithm meets several and every kind is met. */
START_TEST(every_n_is_bit_identical)
{
	static const int32_t ns[] = {1, 2, 3, 4, 5, 7, 8, 9, 12, 16, 37, 64};
	static const char *const scenes[] = {"bricks", "thin", "opaque", "denormal", "mixed", "full"};
	size_t ai = 0;
	while (ai < cs_algorithm_count() && strcmp(cs_algorithm_name(ai), arg) != 0)
		ai++;
	for (size_t i = 0; i < sizeof ns / sizeof ns[0]; i++) {
		if (cs_algorithm_supports(arg, ns[i], NULL) != CS_OK)
			continue;
		const bool many = ns[i] >= 16;
		const char *scene = many ? scenes[(ai + i) % (sizeof scenes / sizeof *scenes)] : "full";
		cs_schedule *s = plan_ok(arg, ns[i], many ? 64 : 40, many ? 48 : 30);
		cs_layers *l = scene_of(scene, s, 1.0);
		struct cs_sim_options o = cs_sim_options_default();
		same_as_simulator(s, l, &o, (const char *const[]){"--scene", scene, NULL});
		cs_layers_free(l);
		cs_schedule_free(s);
	}
}
END_TEST

/* 128 ranks, each given its slice by rank 0's scatter, as every run is:
 * still the simulator's image (the bricks scene, 64x48). */
START_TEST(many_ranks_scattered)
{
	cs_schedule *s = plan_ok("2-3-swap", 128, 64, 48);
	cs_layers *l = scene_of("bricks", s, 1.0);
	struct cs_sim_options o = cs_sim_options_default();
	same_as_simulator(s, l, &o, (const char *const[]){"--scene", "bricks", NULL});
	cs_layers_free(l);
	cs_schedule_free(s);
}
END_TEST

START_TEST(formats_and_sparse_scenes)
{
	static const struct {
		const char *alg, *scene, *format;
		int32_t n;
		double coverage, blank, opaque;
		bool dense;
	} cases[] = {
		{"2-3-swap", "full", "rgba16f", 7, 1.0, 0, 0, false},
		{"radix-k", "full", "rgba8", 12, 1.0, 0, 0, false},
		{"2-3-swap", "thin", "rgba32f", 9, 1.0, 0.01, 0, false},
		{"direct-send", "full", "rgba32f", 5, 0.3, 0, 0, false},
		{"234-swap", "opaque", "rgba32f", 7, 1.0, 0, 1e-3, false},
		{"telescoping-binary-swap", "bricks", "rgba16f", 12, 1.0, 0, 0, false},
		{"binary-swap", "mixed", "rgba32f", 8, 1.0, 0, 0, true},
	};
	for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
		cs_schedule *s = plan_ok(cases[i].alg, cases[i].n, 48, 32);
		cs_layers *l = scene_of(cases[i].scene, s, cases[i].coverage);
		struct cs_sim_options o = cs_sim_options_default();
		ck_assert_int_eq(cs_format_parse(cases[i].format, &o.format, NULL), CS_OK);
		o.blank_alpha = cases[i].blank;
		o.opaque_alpha = cases[i].opaque;
		o.dense = cases[i].dense;
		char cov[32], blank[32], opaque[32];
		snprintf(cov, sizeof cov, "%g", cases[i].coverage);
		snprintf(blank, sizeof blank, "%g", cases[i].blank);
		snprintf(opaque, sizeof opaque, "%g", cases[i].opaque);
		const char *extra[] = {"--scene", cases[i].scene, "--format", cases[i].format,
		                       "--coverage", cov, "--blank-alpha", blank, "--opaque-alpha",
		                       opaque, cases[i].dense ? "--dense" : NULL, NULL};
		same_as_simulator(s, l, &o, extra);
		cs_layers_free(l);
		cs_schedule_free(s);
	}
}
END_TEST

/* status 2 and rank 0's one line naming the problem (Open MPI adds its own
 * banner about the exit status after it) */
static void bad(int n, const char *const *args, const char *needle)
{
	struct run r = mpirun(n, args);
	ck_assert_msg(r.status == 2, "status %d: %s", r.status, r.err);
	const char *line = strstr(r.err, "compsched-mpi: ");
	ck_assert_msg(line && strstr(line, needle) && strchr(line, '\n') > strstr(line, needle),
	              "stderr lacks '%s': %s", needle, r.err);
	/* once: rank 0 speaks for all */
	ck_assert_ptr_null(strstr(line + 1, "compsched-mpi: "));
	free(r.err);
}

#define ARGS(...) ((const char *const[]){__VA_ARGS__, NULL})

START_TEST(bad_input_ends_every_rank)
{
	char json[] = "/tmp/cs-mpi-s-XXXXXX";
	int fd = mkstemp(json);
	ck_assert(fd >= 0);
	FILE *f = fdopen(fd, "w");
	cs_schedule *s = plan_ok("2-3-swap", 5, 16, 16);
	ck_assert_int_eq(cs_schedule_write_json(s, f, NULL), CS_OK);
	fclose(f);
	cs_schedule_free(s);
	bad(4, ARGS(json), "the schedule is for 5 ranks but the job has 4");
	bad(3, ARGS("/nonexistent/s.json"), "cannot open /nonexistent/s.json");
	bad(3, ARGS("-a", "binary-swap", "-p", "64"), "power-of-two");
	bad(2, ARGS("-a", "2-3-swap", "-p", "64", "-o", "/nonexistent/x.npy"),
	    "cannot write /nonexistent/x.npy");
	bad(2, ARGS("-a", "2-3-swap", "-p", "64", "--scene", "nebula"), "nebula");
	bad(2, ARGS("-a", "2-3-swap", "-p", "64", "--images", "/nonexistent"), "/nonexistent");
	/* the file it names is the one the help says: DIR/R.npy */
	char dir[] = "/tmp/cs-mpi-images-XXXXXX", want[64];
	ck_assert_ptr_nonnull(mkdtemp(dir));
	snprintf(want, sizeof want, "%s/0.npy", dir);
	bad(2, ARGS("-a", "2-3-swap", "-p", "64", "--images", dir), want);
	rmdir(dir);
	bad(2, ARGS("--frobnicate"), "unknown option --frobnicate");
	/* the option parsers are compsched's (cli.h), so are their words */
	bad(2, ARGS("-a", "2-3-swap", "-p", "64", "--coverage", "2"),
	    "--coverage: '2' is not a fraction in (0, 1]");
	bad(2, ARGS("-a", "2-3-swap", "-p", "0"), "-p: '0' is not WxH or a pixel count in 1..2^53");
	bad(2, ARGS("-a", "radix-k", "-p", "64", "--k", "2,x"), "--k: 'x' is not a factor in 2..");
	bad(2, ARGS("-a", "radix-k", "-p", "64", "--k", "2", "--k-rule", "icet"),
	    "--k gives the factors; --k-target and --k-rule choose them: give one");
	bad(2, ARGS("-a", "tree", "-p", "64", "--k-rule", "icet"),
	    "--k, --k-target and --k-rule apply to radix-k only");
	bad(2, ARGS("-a", "2-3-swap", "-p", "64", "--blend-rate", "0"),
	    "--blend-rate: '0' is not a positive number");
	bad(2, ARGS("-a", "2-3-swap"), "-p WxH is required");
	unlink(json);
}
END_TEST

/* --help names the files --images reads (tested above by a missing one) */
START_TEST(help_names_the_image_files)
{
	char cmd[4096];
	snprintf(cmd, sizeof cmd, "%s --help", getenv("COMPSCHED_MPI"));
	FILE *p = popen(cmd, "r");
	ck_assert_ptr_nonnull(p);
	char *text = calloc(1, 65536);
	ck_assert_ptr_nonnull(text);
	size_t got = fread(text, 1, 65535, p);
	ck_assert_int_eq(pclose(p), 0);
	ck_assert_uint_gt(got, 0);
	ck_assert_msg(strstr(text, "--images DIR") && strstr(text, "DIR/0.npy .. DIR/N-1.npy"), "%s",
	              text);
	/* compsched-mpi(1), written from this help at build time, has every
	 * option of it */
	char *page = man_page("compsched-mpi.1");
	ck_assert_int_gt(options_in_page(text, page, "compsched-mpi"), 15);
	free(page);
	free(text);
}
END_TEST

START_TEST(calibrate_and_bench_run)
{
	struct run r = mpirun(2, ARGS("calibrate"));
	ck_assert_msg(r.status == 0, "%s", r.err);
	free(r.err);
	/* the exchange of all ranks in pairs, half the -p image each way: 64 x
	 * 48 x 16 B / 2; its rate, the loopback_by_ranks entry for 3 ranks */
	char out[] = "/tmp/cs-mpi-cal-XXXXXX";
	ck_assert(close(mkstemp(out)) == 0);
	r = mpirun_of("COMPSCHED_MPI", 3, ARGS("calibrate", "-p", "64x48"), out);
	ck_assert_msg(r.status == 0, "%s", r.err);
	free(r.err);
	char *text = read_text(out);
	const char *x = strstr(text, "B_exchange ");
	ck_assert_msg(x && strstr(x, "(3 ranks in pairs, 24576 bytes each way at once"), "%s", text);
	ck_assert_msg(strtod(x + 11, NULL) > 0, "%s", text);
	ck_assert_msg(strstr(x, "loopback_by_ranks entry 3:"), "%s", text);
	/* and all to all: the same bytes per rank, split among the 2 others */
	const char *y = strstr(text, "B_alltoall ");
	ck_assert_msg(y && strstr(y, "(3 ranks, 12288 bytes to each of the 2 others at once"), "%s", text);
	ck_assert_msg(strtod(y + 11, NULL) > 0, "%s", text);
	ck_assert_msg(strstr(y, "loopback_alltoall_by_ranks entry 3:"), "%s", text);
	/* and a round of the pairs' 8-byte exchange: the latency entry */
	const char *z = strstr(text, "l_exchange ");
	ck_assert_msg(z && strstr(z, "(3 ranks in pairs, 8 bytes each way at once"), "%s", text);
	ck_assert_msg(strtod(z + 11, NULL) > 0, "%s", text);
	ck_assert_msg(strstr(z, "loopback_latency_by_ranks entry 3:"), "%s", text);
	/* and one core's copy: the copy_rate */
	const char *c = strstr(text, "B_copy ");
	ck_assert_msg(c && strstr(c, "a platform's copy_rate"), "%s", text);
	ck_assert_msg(strtod(c + 7, NULL) > 0, "%s", text);
	/* and every rank blending at once: the sum of three ranks' rates, and
	 * its ratio to rank 0's alone as printed */
	const char *ba = strstr(text, "\nB_blend_all ");
	ck_assert_msg(ba, "%s", text);
	double all, times;
	int on;
	ck_assert_msg(sscanf(ba, "\nB_blend_all %lf B/s (every rank blending two dense sources at once, "
	                         "summed: %lf times B_blend; 2 on two independent cores, while the %d "
	                         "ranks",
	                      &all, &times, &on) == 3,
	              "%s", ba);
	const char *b1 = strstr(text, "B_blend ");
	ck_assert_msg(b1, "%s", text);
	ck_assert_msg(all > 0 && on == 3 && fabs(times - all / strtod(b1 + 8, NULL)) < 0.01 * times + 0.01,
	              "%s", ba);
	/* and four dense sources against two: the verdict is the ratio's */
	const char *j = strstr(text, "\nblend_cost ");
	ck_assert_msg(j, "%s", text);
	char cost[8];
	double b4, ratio;
	ck_assert_msg(sscanf(j, "\nblend_cost %7s (4 dense sources: %lf B/s of input, %lf times two "
	                        "sources' time per input byte; a platform's blend_cost = joins "
	                        "charges 1.5, input 1)",
	                     cost, &b4, &ratio) == 3,
	              "%s", j);
	ck_assert(b4 > 0 && ratio > 0);
	ck_assert_str_eq(cost, ratio > 1.25 ? "joins" : "input");
	/* and whether the transport moves a message while its sender computes:
	 * the verdict is the measurement's (under half the computing hidden:
	 * calls), whichever this machine's transport gives */
	const char *g = strstr(text, "\nprogress ");
	ck_assert_msg(g, "%s", text);
	char verdict[8], field[8];
	int bytes, hidden;
	double alone, computing, spin;
	ck_assert_msg(sscanf(g, "\nprogress %7s (%d bytes one way in pairs, %lf us a round; %lf us with "
	                        "each sender computing %lf us after posting: %d%% of it hidden; a "
	                        "platform's loopback_progress = %7[a-z])",
	                     verdict, &bytes, &alone, &computing, &spin, &hidden, field) == 7,
	              "%s", g);
	ck_assert_int_eq(bytes, 24576);
	ck_assert_str_eq(verdict, field);
	ck_assert_str_eq(verdict, hidden < 50 ? "calls" : "async");
	ck_assert(hidden >= 0 && hidden <= 100);
	ck_assert(alone > 0 && spin == alone && computing > 0);
	free(text);
	unlink(out);
	r = mpirun(2, ARGS("calibrate", "-p", "0x48"));
	ck_assert_int_eq(r.status, 2);
	ck_assert_msg(strstr(r.err, "-p: '0x48'"), "%s", r.err);
	free(r.err);
	r = mpirun(4, ARGS("bench", "-p", "64x48", "--repeat", "2"));
	ck_assert_msg(r.status == 0, "%s", r.err);
	free(r.err);
}
END_TEST

/* The rows of a TSV file, its header included; fields of row i in
 * cells[i] (tab-split in place). */
static size_t tsv_rows(char *text, char *cells[][8], size_t max_rows)
{
	size_t n = 0;
	for (char *save = NULL, *line = strtok_r(text, "\n", &save); line && n < max_rows;
	     line = strtok_r(NULL, "\n", &save), n++) {
		size_t k = 0;
		for (char *s2 = NULL, *c = strtok_r(line, "\t", &s2); c && k < 8; c = strtok_r(NULL, "\t", &s2))
			cells[n][k++] = c;
		for (; k < 8; k++)
			cells[n][k] = NULL;
	}
	return n;
}

/* calibrate --sizes: a row per pattern and size, in that order, each
 * round's time and rate the same bytes (at 3 ranks, the odd one idle, a
 * round moves 2 x 8 bytes in pairs, 8 one way, 3 x 2 x 8 all to all); its
 * options refused where they mean nothing. */
START_TEST(calibrate_by_size)
{
	char out[] = "/tmp/cs-mpi-sizes-XXXXXX";
	ck_assert(close(mkstemp(out)) == 0);
	struct run r = mpirun_of("COMPSCHED_MPI", 3,
	                         ARGS("calibrate", "--sizes", "8,5000,70000", "--rounds", "9"), out);
	ck_assert_msg(r.status == 0, "%s", r.err);
	free(r.err);
	char *text = read_text(out);
	char *cells[16][8];
	const size_t n = tsv_rows(text, cells, 16);
	ck_assert_uint_eq(n, 10);
	ck_assert_str_eq(cells[0][0], "ranks");
	ck_assert_str_eq(cells[0][3], "round_us");
	static const char *const pattern[] = {"pairs", "one-way", "all-to-all"};
	static const double bytes[] = {8, 5000, 70000};
	for (size_t i = 1; i < n; i++) {
		const size_t pat = (i - 1) / 3;
		const double b = bytes[(i - 1) % 3];
		ck_assert_str_eq(cells[i][0], "3");
		ck_assert_str_eq(cells[i][1], pattern[pat]);
		ck_assert(strtod(cells[i][2], NULL) == b);
		const double us = strtod(cells[i][3], NULL), rate = strtod(cells[i][4], NULL);
		const double moved = pat == 2 ? 3 * 2 * b : pat == 1 ? b : 2 * b;
		REQUIRE(us > 0 && rate > 0, "%s %s", cells[i][3], cells[i][4]);
		/* printed to 3 digits (the rate) and to 0.01 us (the round) */
		REQUIRE(fabs(moved / rate * 1e6 - us) <= 0.006 * us + 0.006, "%g B in %g us at %g B/s",
		        moved, us, rate);
	}
	free(text);
	unlink(out);
	bad(2, ARGS("calibrate", "--sizes", "8,0"), "--sizes: '0' is not a size in 1..1073741824 bytes");
	bad(2, ARGS("calibrate", "--sizes", "8,,9"), "--sizes: '8,,9' is not a list of 1 to 64 sizes");
	bad(2, ARGS("calibrate", "--rounds", "5"), "--rounds goes with --sizes");
	bad(2, ARGS("calibrate", "--sizes", "8", "-p", "64x48"), "--sizes sets the messages' sizes");
	bad(2, ARGS("calibrate", "--sizes", "8", "--format", "rgba8"),
	    "--sizes sets the messages' sizes in bytes: not with --format");
	bad(2, ARGS("-a", "tree", "-p", "64", "--sizes", "8"), "--sizes and --rounds go with calibrate");
	bad(1, ARGS("calibrate", "--sizes", "8"), "calibrate --sizes needs 2 ranks or more");
	bad(3, ARGS("calibrate", "--sizes", "1073741824"),
	    "--sizes: 1073741824 bytes to each of the 2 other ranks is more than one buffer");
}
END_TEST

/* --report: per rank exchange, blend, gather (Figures 8 and 9), the total
 * their sum; the summary's difference ratio is that of the totals. */
/* --trace of a 4-rank run: every rank's slices for each stage and the
 * gather, lasting what --report says; every link of the schedule one
 * arrow, from its sender to its receiver; each clock's offset within the
 * half round trip of its ping-pong (the ranks share the host's
 * CLOCK_REALTIME, which the trace gives as the reference: 1 us more for
 * reading it); --gantt an SVG. */
START_TEST(measured_trace)
{
	char dir[] = "/tmp/cs-mpi-trace-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	char trace[64], gantt[64], rep[64];
	snprintf(trace, sizeof trace, "%s/t.json", dir);
	snprintf(gantt, sizeof gantt, "%s/g.svg", dir);
	snprintf(rep, sizeof rep, "%s/r.tsv", dir);
	struct run r = mpirun(4, ARGS("-a", "2-3-swap", "-p", "64x48", "--scene", "bricks", "--repeat",
	                              "2", "--trace", trace, "--gantt", gantt, "--report", rep));
	ck_assert_msg(r.status == 0, "%s", r.err);
	free(r.err);
	char *text = read_text(trace);
	cJSON *j = cJSON_Parse(text);
	free(text);
	ck_assert_ptr_nonnull(j);
	const cJSON *other = cJSON_GetObjectItemCaseSensitive(j, "otherData");
	const cJSON *off = cJSON_GetObjectItemCaseSensitive(other, "clock_offset_s");
	const cJSON *er = cJSON_GetObjectItemCaseSensitive(other, "clock_error_s");
	const cJSON *ref = cJSON_GetObjectItemCaseSensitive(other, "clock_reference_s");
	ck_assert_int_eq(cJSON_GetArraySize(off), 4);
	const double ref0 = cJSON_GetArrayItem(ref, 0)->valuedouble;
	for (int k = 1; k < 4; k++) {
		const double o = cJSON_GetArrayItem(off, k)->valuedouble;
		const double e = cJSON_GetArrayItem(er, k)->valuedouble;
		const double truth = ref0 - cJSON_GetArrayItem(ref, k)->valuedouble;
		ck_assert_msg(e > 0 && fabs(o - truth) <= e + 1e-6,
		              "rank %d: offset %.9g, the host clock says %.9g, half round trip %.3g", k, o,
		              truth, e);
	}
	/* 2-3 swap at 4: two stages and the gather; threads 1-4 of each rank */
	double dur[3][4][5] = {{{0}}};
	int slices = 0, starts = 0, ends = 0;
	const cJSON *e;
	cJSON_ArrayForEach(e, cJSON_GetObjectItemCaseSensitive(j, "traceEvents")) {
		const char *ph = cJSON_GetObjectItemCaseSensitive(e, "ph")->valuestring;
		const int pid = cJSON_GetObjectItemCaseSensitive(e, "pid")->valueint;
		if (strcmp(ph, "s") == 0 || strcmp(ph, "f") == 0) {
			const cJSON *a = cJSON_GetObjectItemCaseSensitive(e, "args");
			if (ph[0] == 's') {
				starts++;
				ck_assert_int_eq(cJSON_GetObjectItemCaseSensitive(a, "src")->valueint, pid);
				ck_assert(cJSON_GetObjectItemCaseSensitive(a, "bytes")->valuedouble >= 8);
			} else {
				ends++;
			}
		}
		if (strcmp(ph, "X") != 0)
			continue;
		const int st = cJSON_GetObjectItemCaseSensitive(cJSON_GetObjectItemCaseSensitive(e, "args"),
		                                                "stage")->valueint;
		const int tid = cJSON_GetObjectItemCaseSensitive(e, "tid")->valueint;
		ck_assert(st >= 1 && st <= 3 && pid >= 0 && pid < 4 && tid >= 1 && tid <= 4);
		dur[st - 1][pid][tid] += cJSON_GetObjectItemCaseSensitive(e, "dur")->valuedouble;
		ck_assert(cJSON_GetObjectItemCaseSensitive(e, "ts")->valuedouble >= -1e-3);
		slices++;
	}
	cJSON_Delete(j);
	ck_assert_int_eq(slices, 3 * 4 * 4);
	/* the schedule's links: 2-3 swap at 4 is two stages of pairs */
	cs_schedule *s = plan_ok("2-3-swap", 4, 64, 48);
	bool seen[16];
	int links = 0;
	for (int32_t st = 1; st <= 2; st++)
		links += (int)schedule_links(s, st, seen);
	cs_schedule_free(s);
	ck_assert_int_eq(starts, links);
	ck_assert_int_eq(ends, links);
	/* the stage slices are --report's exchange + blend, the gather's its
	 * gather (the same repetition, the fastest) */
	text = read_text(rep);
	char *cells[8][8];
	ck_assert_uint_eq(tsv_rows(text, cells, 8), 5);
	for (int k = 0; k < 4; k++) {
		const double ex = atof(cells[k + 1][1]), bl = atof(cells[k + 1][2]), ga = atof(cells[k + 1][3]);
		ck_assert_msg(fabs(dur[0][k][1] + dur[1][k][1] - 1e6 * (ex + bl)) < 0.01,
		              "rank %d: stages %.3f us, report %.3f us", k, dur[0][k][1] + dur[1][k][1],
		              1e6 * (ex + bl));
		ck_assert_msg(fabs(dur[2][k][1] - 1e6 * ga) < 0.01, "rank %d: gather %.3f us, report %.3f us",
		              k, dur[2][k][1], 1e6 * ga);
	}
	free(text);
	text = read_text(gantt);
	ck_assert_ptr_nonnull(strstr(text, "<svg"));
	free(text);
	unlink(trace);
	unlink(gantt);
	unlink(rep);
	rmdir(dir);
}
END_TEST

/* The traffic the simulator counts (compsched/traffic.h) is what
 * compsched-mpi sends: every message's bytes in its trace, for three
 * scenes (one at rgba16f, one with a blank threshold) and four algorithms,
 * each pair at one of N = 4, 7 and 8 turning with the pair (binary swap
 * at 8 where the turn says 7), planned as compsched-mpi plans them (in the
 * scene's view order). */
START_TEST(traffic_is_what_mpi_sends)
{
	static const struct {
		const char *scene, *coverage, *format, *blank;
	} cases[] = {{"bricks", "1", "rgba32f", "0"}, {"thin", "0.3", "rgba16f", "0"},
	             {"mixed", "0.5", "rgba32f", "0.02"}};
	static const char *algs[] = {"2-3-swap", "radix-k", "direct-send", "binary-swap"};
	static const int32_t ns[] = {4, 7, 8};
	char dir[] = "/tmp/cs-mpi-traffic-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	char trace[64];
	snprintf(trace, sizeof trace, "%s/t.json", dir);
	int checked = 0;
	for (size_t c = 0; c < 3; c++)
		for (size_t a = 0; a < 4; a++) {
			int32_t n = ns[(c + a) % 3];
			if (cs_algorithm_supports(algs[a], n, NULL) != CS_OK)
				n = 8;
			int32_t order[8];
			struct cs_err err;
			struct cs_scene_params sp = {cases[c].scene, n, 48, 40, 1, 1.0, NULL};
			ck_assert_int_eq(cs_scene_order(&sp, order, &err), CS_OK);
			cs_schedule *s = plan_order(algs[a], n, 48, 40, order);
			cs_layers *l = scene_of(cases[c].scene, s, atof(cases[c].coverage));
			struct cs_sim_options o = cs_sim_options_default();
			ck_assert_int_eq(cs_format_parse(cases[c].format, &o.format, &err), CS_OK);
			o.blank_alpha = atof(cases[c].blank);
			cs_traffic *t = NULL;
			ck_assert_msg(cs_traffic_compute(s, l, &o, &t, &err) == CS_OK, "%s", err.msg);
			struct run r = mpirun(n, ARGS("-a", algs[a], "-p", "48x40", "--scene",
			                              cases[c].scene, "--coverage", cases[c].coverage,
			                              "--format", cases[c].format, "--blank-alpha",
			                              cases[c].blank, "--trace", trace));
			ck_assert_msg(r.status == 0, "%s", r.err);
			free(r.err);
			/* the trace's messages by stage, sender and receiver */
			static int64_t sent[8][8][8];
			memset(sent, -1, sizeof sent);
			char *text = read_text(trace);
			cJSON *j = cJSON_Parse(text);
			free(text);
			ck_assert_ptr_nonnull(j);
			const cJSON *e;
			int64_t messages = 0;
			cJSON_ArrayForEach(e, cJSON_GetObjectItemCaseSensitive(j, "traceEvents")) {
				if (strcmp(cJSON_GetObjectItemCaseSensitive(e, "ph")->valuestring, "s") != 0)
					continue;
				const cJSON *x = cJSON_GetObjectItemCaseSensitive(e, "args");
				const int st = cJSON_GetObjectItemCaseSensitive(x, "stage")->valueint;
				const int src = cJSON_GetObjectItemCaseSensitive(x, "src")->valueint;
				const int dst = cJSON_GetObjectItemCaseSensitive(x, "dst")->valueint;
				ck_assert(st >= 1 && st <= 8 && src >= 0 && src < n && dst >= 0 && dst < n);
				if (st > cs_schedule_stages(s))
					continue; /* the gather: dense, not a traffic's */
				sent[st - 1][src][dst] =
					(int64_t)cJSON_GetObjectItemCaseSensitive(x, "bytes")->valuedouble;
				messages++;
			}
			cJSON_Delete(j);
			size_t nl;
			const struct cs_link_traffic *L = cs_traffic_links(t, &nl);
			REQUIRE(messages == (int64_t)nl, "%s N=%d %s: %lld messages sent, %zu links",
			        algs[a], (int)n, cases[c].scene, (long long)messages, nl);
			for (size_t i = 0; i < nl; i++)
				REQUIRE(sent[L[i].stage - 1][L[i].src][L[i].dst] == L[i].bytes,
				        "%s N=%d %s %s: stage %d, %d to %d sent %lld bytes, the traffic "
				        "says %lld",
				        algs[a], (int)n, cases[c].scene, cases[c].format, (int)L[i].stage,
				        (int)L[i].src, (int)L[i].dst,
				        (long long)sent[L[i].stage - 1][L[i].src][L[i].dst],
				        (long long)L[i].bytes);
			checked++;
			cs_traffic_free(t);
			cs_layers_free(l);
			cs_schedule_free(s);
		}
	ck_assert_int_eq(checked, 12);
	unlink(trace);
	rmdir(dir);
}
END_TEST

START_TEST(report_per_rank_and_difference_ratio)
{
	char rep[] = "/tmp/cs-mpi-rep-XXXXXX", stg[] = "/tmp/cs-mpi-stg-XXXXXX", out[] = "/tmp/cs-mpi-out-XXXXXX";
	ck_assert(close(mkstemp(rep)) == 0 && close(mkstemp(stg)) == 0 && close(mkstemp(out)) == 0);
	struct run r = mpirun_of("COMPSCHED_MPI", 5,
	                         ARGS("-a", "2-3-swap", "-p", "64x48", "--repeat", "3", "--report", rep,
	                              "--stages", stg),
	                         out);
	ck_assert_msg(r.status == 0, "%s", r.err);
	free(r.err);
	char *text = read_text(rep), *cells[16][8];
	ck_assert_uint_eq(tsv_rows(text, cells, 16), 6);
	ck_assert_str_eq(cells[0][0], "rank");
	ck_assert_str_eq(cells[0][3], "gather_s");
	ck_assert_str_eq(cells[0][5], "total_s");
	double lo = INFINITY, hi = 0;
	for (int i = 1; i <= 5; i++) {
		ck_assert_int_eq(atoi(cells[i][0]), i - 1);
		ck_assert_ptr_nonnull(cells[i][5]);
		const double ex = atof(cells[i][1]), bl = atof(cells[i][2]), ga = atof(cells[i][3]);
		const double t = atof(cells[i][5]);
		ck_assert(ex >= 0 && bl >= 0 && ga >= 0);
		ck_assert_msg(fabs(t - (ex + bl + ga)) <= 1e-8 * (t + 1e-9) + 3e-9, "%g != %g", t, ex + bl + ga);
		lo = fmin(lo, t);
		hi = fmax(hi, t);
	}
	free(text);
	text = read_text(stg);
	ck_assert_uint_eq(tsv_rows(text, cells, 16), 3); /* 2-3 swap at N = 5: two stages */
	free(text);
	text = read_text(out);
	char want[64];
	snprintf(want, sizeof want, "difference ratio %.1f%%", 100 * (hi - lo) / hi);
	/* the file's 9 digits against the summary's own: the last digit of the
	 * percentage may round apart */
	ck_assert_msg(strstr(text, "difference ratio "), "%s", text);
	const double got = atof(strstr(text, "difference ratio ") + strlen("difference ratio "));
	ck_assert_msg(fabs(got - 100 * (hi - lo) / hi) <= 0.06, "%s vs %s", want, text);
	free(text);
	unlink(rep);
	unlink(stg);
	unlink(out);
}
END_TEST

/* -a auto, --k-rule and the memory limit, as compsched has them */
START_TEST(auto_k_rule_and_memory_limit)
{
	struct run r = mpirun(6, ARGS("-a", "auto", "-p", "64x48"));
	ck_assert_msg(r.status == 0 && strstr(r.err, "auto: chose "), "%d: %s", r.status, r.err);
	free(r.err);
	r = mpirun(4, ARGS("-a", "radix-k", "--k-rule", "icet", "-p", "64x48"));
	ck_assert_msg(r.status == 0, "%s", r.err);
	free(r.err);
	bad(4, ARGS("-a", "radix-k", "--k-rule", "fastest", "-p", "64x48"), "fastest");
	setenv("COMPSCHED_MAX_MEMORY", "1K", 1);
	bad(3, ARGS("-a", "direct-send", "-p", "1024x1024"), "beyond the limit of");
	unsetenv("COMPSCHED_MAX_MEMORY");
}
END_TEST

/* examples/volume.c composites its ray-cast slabs through the library;
 * compsched simulate on the same partial images writes the same PNG. */
START_TEST(example_renders_as_the_simulator)
{
	char dir[] = "/tmp/cs-volume-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	char png[256], sim[256], cmd[1024];
	snprintf(png, sizeof png, "%s/mpi.png", dir);
	snprintf(sim, sizeof sim, "%s/sim.png", dir);
	static const char *const algs[] = {"2-3-swap", "radix-k", "binary-swap"};
	for (size_t i = 0; i < 3; i++) {
		struct run r = mpirun_of("EXAMPLE_VOLUME", 4,
		                         ARGS("-a", algs[i], "-p", "96x80", "-o", png, "--layers", dir), NULL);
		ck_assert_msg(r.status == 0, "%s", r.err);
		free(r.err);
		snprintf(cmd, sizeof cmd, "%s simulate -a %s -n 4 -p 96x80 --images %s --png %s >/dev/null",
		         getenv("COMPSCHED"), algs[i], dir, sim);
		ck_assert_int_eq(system(cmd), 0);
		struct stat sa, sb;
		ck_assert(stat(png, &sa) == 0 && stat(sim, &sb) == 0);
		char *x = read_text(png), *y = read_text(sim);
		ck_assert_msg(sa.st_size == sb.st_size && memcmp(x, y, (size_t)sa.st_size) == 0,
		              "%s: the example's PNG differs", algs[i]);
		free(x);
		free(y);
	}
	snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
	ck_assert_int_eq(system(cmd), 0);
}
END_TEST

/* A libcompsched.so of another private-tier revision (a preloaded stand-in
 * for its cs__private_abi, tests/abi_skew.c) is refused by cs_mpi_create on
 * every rank, with both revisions named, before any kernel call. */
START_TEST(abi_mismatch_is_refused)
{
	const char *asan = getenv("ASAN_OPTIONS");
	char opts[512], preload[4096];
	/* the preloaded module comes before the sanitizer's runtime */
	snprintf(opts, sizeof opts, "ASAN_OPTIONS=%s%sverify_asan_link_order=0", asan ? asan : "",
	         asan ? ":" : "");
	snprintf(preload, sizeof preload, "LD_PRELOAD=%s", getenv("ABI_SKEW"));
	rank_env = ARGS(opts, preload);
	struct run r = mpirun(3, ARGS("-a", "2-3-swap", "-p", "64x48"));
	rank_env = NULL;
	ck_assert_msg(r.status == 2, "status %d: %s", r.status, r.err);
	ck_assert_msg(strstr(r.err, "compsched-mpi: rank ") &&
	                  strstr(r.err, ": libcompsched-mpi was built for " CS__PRIVATE_ABI_STRING
	                                ", but the libcompsched.so loaded is compsched 0.0.0-skew, "
	                                "private ABI 0: install the two from one build\n"),
	              "%s", r.err);
	free(r.err);
	/* without it, the same run works */
	r = mpirun(3, ARGS("-a", "2-3-swap", "-p", "64x48"));
	ck_assert_msg(r.status == 0, "status %d: %s", r.status, r.err);
	free(r.err);
}
END_TEST

/* The compsched-mpi processes whose parent is pid (mpirun's ranks) into
 * out (at most cap); their count. */
static size_t ranks_of(pid_t pid, pid_t *out, size_t cap)
{
	size_t n = 0;
	DIR *d = opendir("/proc");
	ck_assert_ptr_nonnull(d);
	for (struct dirent *e; (e = readdir(d)) && n < cap;) {
		char path[300], stat[512];
		snprintf(path, sizeof path, "/proc/%s/stat", e->d_name);
		FILE *f = fopen(path, "r");
		if (!f)
			continue;
		size_t got = fread(stat, 1, sizeof stat - 1, f);
		fclose(f);
		stat[got] = '\0';
		/* "pid (comm) state ppid ...": comm may hold spaces, so from its ')' */
		const char *close = strrchr(stat, ')');
		int ppid = 0;
		char state;
		if (strstr(stat, "(compsched-mpi)") && close &&
		    sscanf(close + 1, " %c %d", &state, &ppid) == 2 && ppid == pid)
			out[n++] = (pid_t)atoi(stat);
	}
	closedir(d);
	return n;
}

static void nap(double s)
{
	struct timespec t = {(time_t)s, (long)((s - (double)(time_t)s) * 1e9)};
	nanosleep(&t, NULL);
}

static double seconds(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* A rank killed in the middle of the composite ends the job within 10 s,
 * with a non-zero status, and leaves the output's folder as it was: no
 * file under the name and no temporary beside it (the output is created
 * only when the image is ready). */
START_TEST(killed_rank_leaves_no_file)
{
	char dir[] = "/tmp/cs-mpi-kill-XXXXXX", out[64];
	ck_assert_ptr_nonnull(mkdtemp(dir));
	snprintf(out, sizeof out, "%s/out.npy", dir);
	const char *mpi = getenv("MPIRUN"), *exe = getenv("COMPSCHED_MPI");
	const pid_t pid = fork();
	ck_assert(pid >= 0);
	if (pid == 0) {
		const int dn = open("/dev/null", O_WRONLY);
		dup2(dn, 1);
		dup2(dn, 2);
		/* enough repetitions to be compositing whenever the kill comes */
		execl(mpi, mpi, "--oversubscribe", "-np", "4", exe, "-a", "2-3-swap", "-p", "512x512",
		      "--repeat", "1000000", "-o", out, (char *)NULL);
		_exit(127);
	}
	pid_t ranks[8];
	size_t n = 0;
	for (double t0 = seconds(); n < 4 && seconds() - t0 < 60;) {
		nap(0.1);
		n = ranks_of(pid, ranks, 8);
	}
	bool ended = false;
	int st = 0;
	if (n == 4) {
		nap(1.5); /* past the scene's rendering, into the exchanges */
		ck_assert_int_eq(kill(ranks[2], SIGKILL), 0);
		for (double t0 = seconds(); !ended && seconds() - t0 < 10; nap(0.05))
			ended = waitpid(pid, &st, WNOHANG) == pid;
	}
	if (!ended) {
		kill(pid, SIGKILL);
		for (size_t i = 0; i < n; i++)
			kill(ranks[i], SIGKILL);
		waitpid(pid, &st, 0);
	}
	ck_assert_msg(n == 4, "mpirun started %zu ranks", n);
	ck_assert_msg(ended, "the job went on for 10 s after a rank was killed");
	ck_assert_msg(!(WIFEXITED(st) && WEXITSTATUS(st) == 0), "the job ended with status 0");
	DIR *d = opendir(dir);
	ck_assert_ptr_nonnull(d);
	for (struct dirent *e; (e = readdir(d));)
		ck_assert_msg(strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0,
		              "the killed job left %s/%s", dir, e->d_name);
	closedir(d);
	ck_assert_int_eq(rmdir(dir), 0);
}
END_TEST

/* What `nm` lists of a file, one symbol a line. */
static char *nm_of(const char *opts, const char *path)
{
	char cmd[4096];
	snprintf(cmd, sizeof cmd, "nm %s '%s' 2>/dev/null", opts, path);
	FILE *p = popen(cmd, "r");
	ck_assert_ptr_nonnull(p);
	char *text = calloc(1, 1 << 20);
	ck_assert_ptr_nonnull(text);
	size_t got = fread(text, 1, (1 << 20) - 1, p);
	ck_assert_int_eq(pclose(p), 0);
	ck_assert_uint_gt(got, 0);
	return text;
}

/* The program reaches no hidden symbol: what it needs is public API or
 * libcompsched-mpi's (what the library exports: test_libraries). */
START_TEST(no_hidden_symbols)
{
	char *text = nm_of("", getenv("COMPSCHED_MPI"));
	ck_assert_msg(!strstr(text, " cs__"), "compsched-mpi refers to a hidden symbol: %s",
	              strstr(text, " cs__"));
	ck_assert_msg(strstr(text, "U cs_mpi_composite"), "compsched-mpi does not use the library");
	free(text);
}
END_TEST

int main(int argc, char **argv)
{
	arg = argc > 1 ? argv[1] : "variants";
	Suite *s = suite_create("mpi");
	TCase *tc = tcase_create("mpi");
	tcase_set_timeout(tc, 900);
	if (strcmp(arg, "variants") == 0) {
		tcase_add_test(tc, formats_and_sparse_scenes);
		tcase_add_test(tc, bad_input_ends_every_rank);
		tcase_add_test(tc, calibrate_and_bench_run);
		tcase_add_test(tc, calibrate_by_size);
		tcase_add_test(tc, help_names_the_image_files);
		tcase_add_test(tc, measured_trace);
		tcase_add_test(tc, traffic_is_what_mpi_sends);
		tcase_add_test(tc, report_per_rank_and_difference_ratio);
		tcase_add_test(tc, auto_k_rule_and_memory_limit);
		tcase_add_test(tc, example_renders_as_the_simulator);
		tcase_add_test(tc, no_hidden_symbols);
		tcase_add_test(tc, abi_mismatch_is_refused);
		tcase_add_test(tc, killed_rank_leaves_no_file);
		tcase_add_test(tc, many_ranks_scattered);
	} else {
		tcase_add_test(tc, every_n_is_bit_identical);
	}
	suite_add_tcase(s, tc);
	return run_suite(s);
}
