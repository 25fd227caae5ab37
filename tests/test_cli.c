/* The compsched tool (cli/compsched.c), run as a user would: output, exit
 * status, and one line on stderr for every bad input. */
#include <ctype.h>
#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cjson/cJSON.h>
#include <math.h>

#include "common.h"

struct run {
	int status;
	char *out, *err;
};

static char *slurp_fd(int fd)
{
	lseek(fd, 0, SEEK_SET);
	size_t cap = 4096, len = 0;
	char *buf = malloc(cap);
	ck_assert_ptr_nonnull(buf);
	ssize_t got;
	while ((got = read(fd, buf + len, cap - len - 1)) > 0) {
		len += (size_t)got;
		if (cap - len < 2) {
			cap *= 2;
			buf = realloc(buf, cap);
			ck_assert_ptr_nonnull(buf);
		}
	}
	buf[len] = '\0';
	close(fd);
	return buf;
}

/* argv without the program; input (or NULL) is fed on stdin */
static struct run run(const char *const *args, const char *input)
{
	const char *exe = getenv("COMPSCHED");
	ck_assert_msg(exe != NULL, "COMPSCHED is not set");
	char tin[] = "/tmp/cs-in-XXXXXX", tout[] = "/tmp/cs-out-XXXXXX", terr[] = "/tmp/cs-err-XXXXXX";
	int in = mkstemp(tin), out = mkstemp(tout), err = mkstemp(terr);
	ck_assert(in >= 0 && out >= 0 && err >= 0);
	unlink(tin);
	unlink(tout);
	unlink(terr);
	if (input)
		ck_assert(write(in, input, strlen(input)) == (ssize_t)strlen(input));
	lseek(in, 0, SEEK_SET);
	const char *argv[32] = {exe};
	int n = 1;
	for (; args[n - 1]; n++)
		argv[n] = args[n - 1];
	argv[n] = NULL;
	pid_t pid = fork();
	ck_assert(pid >= 0);
	if (pid == 0) {
		dup2(in, 0);
		dup2(out, 1);
		dup2(err, 2);
		execv(exe, (char *const *)argv);
		_exit(127);
	}
	int st;
	ck_assert(waitpid(pid, &st, 0) == pid);
	close(in);
	struct run r = {WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st), slurp_fd(out),
	                slurp_fd(err)};
	return r;
}

static void done(struct run *r)
{
	free(r->out);
	free(r->err);
}

#define ARGS(...) ((const char *const[]){__VA_ARGS__, NULL})

/* status 2, nothing on stdout, exactly one line on stderr containing needle */
static void bad(const char *const *args, const char *input, const char *needle)
{
	struct run r = run(args, input);
	ck_assert_msg(r.status == 2, "%s ...: status %d, stderr '%s'", args[0], r.status, r.err);
	ck_assert_str_eq(r.out, "");
	size_t len = strlen(r.err);
	ck_assert_msg(len > 0 && r.err[len - 1] == '\n' && strchr(r.err, '\n') == r.err + len - 1,
	              "stderr is not one line: '%s'", r.err);
	ck_assert_msg(strstr(r.err, needle) != NULL, "stderr '%s' lacks '%s'", r.err, needle);
	done(&r);
}

static char *golden(int n)
{
	char path[512];
	snprintf(path, sizeof path, "%s/schedules/2-3-swap-n%d-1024x1024.json", source_dir(), n);
	return read_text(path);
}

START_TEST(plan_prints_the_golden_schedule)
{
	struct run r = run(ARGS("plan", "-a", "2-3-swap", "-n", "7", "-p", "1024x1024"), NULL);
	ck_assert_int_eq(r.status, 0);
	char *want = golden(7);
	ck_assert_str_eq(r.out, want);
	ck_assert_str_eq(r.err, "");
	done(&r);
	/* long options and a pixel count work the same */
	r = run(ARGS("plan", "--algorithm", "2-3-swap", "--ranks", "7", "--pixels", "1024x1024"),
	        NULL);
	ck_assert_str_eq(r.out, want);
	done(&r);
	free(want);
}
END_TEST

/* -o /dev/null writes into the device: a temporary renamed over it would
 * replace it with a file (as root, which CI runs as, for the whole
 * machine). */
START_TEST(dev_null_stays_a_device)
{
	const char *const *cmds[] = {
		ARGS("plan", "-a", "2-3-swap", "-n", "7", "-p", "64", "-o", "/dev/null"),
		ARGS("sweep", "-a", "2-3-swap", "-n", "1..9", "-p", "64", "-o", "/dev/null"),
		ARGS("compare", "-n", "4,5", "-p", "64", "-o", "/dev/null"),
		ARGS("time", "-a", "2-3-swap", "-n", "5", "-p", "64", "--platform", "xt4", "--report",
		     "/dev/null", "--trace", "/dev/null"),
	};
	for (size_t i = 0; i < sizeof cmds / sizeof *cmds; i++) {
		struct run r = run(cmds[i], NULL);
		ck_assert_msg(r.status == 0, "%s: %s", cmds[i][0], r.err);
		done(&r);
		struct stat st;
		ck_assert_int_eq(stat("/dev/null", &st), 0);
		ck_assert_msg(S_ISCHR(st.st_mode), "%s -o /dev/null left /dev/null a file", cmds[i][0]);
	}
}
END_TEST

START_TEST(plan_writes_whole_files)
{
	char dir[] = "/tmp/cs-cli-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	char path[256];
	snprintf(path, sizeof path, "%s/s.json", dir);
	struct run r = run(ARGS("plan", "-a", "2-3-swap", "-n", "9", "-p", "1024x1024", "-o", path),
	                   NULL);
	ck_assert_int_eq(r.status, 0);
	ck_assert_str_eq(r.out, "");
	done(&r);
	char *got = read_text(path), *want = golden(9);
	ck_assert_str_eq(got, want);
	struct stat st;
	ck_assert_int_eq(stat(path, &st), 0);
	ck_assert_int_eq(st.st_mode & 0444, 0444); /* not mkstemp's 0600 */
	free(got);
	free(want);
	/* a failed plan leaves nothing under the output name */
	char other[256];
	snprintf(other, sizeof other, "%s/t.json", dir);
	bad(ARGS("plan", "-a", "binary-swap", "-n", "6", "-p", "10", "-o", other), NULL,
	    "power-of-two");
	ck_assert_int_ne(access(other, F_OK), 0);
	/* validate reads it back */
	r = run(ARGS("validate", path), NULL);
	ck_assert_int_eq(r.status, 0);
	ck_assert_ptr_nonnull(strstr(r.out, "valid 2-3-swap schedule, 9 ranks, 1048576 pixels, 3 stages"));
	done(&r);
	unlink(path);
	rmdir(dir);
}
END_TEST

START_TEST(bad_input_exits_2_with_one_line)
{
	bad(ARGS("plan", "-a", "2-3-swap", "-n", "0", "-p", "10"), NULL, "-n: 0 is outside 1..1048576");
	bad(ARGS("plan", "-a", "2-3-swap", "-n", "2000000", "-p", "10"), NULL, "outside 1..1048576");
	bad(ARGS("plan", "-a", "2-3-swap", "-n", "x", "-p", "10"), NULL, "not a rank count");
	bad(ARGS("plan", "-a", "2-3-swap", "-n", "99999999999999999999", "-p", "10"), NULL,
	    "not a rank count");
	bad(ARGS("sweep", "-a", "2-3-swap", "-n", "1..", "-p", "10"), NULL, "not a range");
	bad(ARGS("sweep", "-a", "2-3-swap", "-n", "5..2", "-p", "10"), NULL, "empty (5 > 2)");
	bad(ARGS("plan", "-a", "quad-swap", "-n", "4", "-p", "10"), NULL, "unknown algorithm 'quad-swap'");
	bad(ARGS("plan", "-a", "binary-swap", "-n", "6", "-p", "10"), NULL,
	    "binary-swap needs a power-of-two rank count, got 6");
	bad(ARGS("sweep", "-a", "binary-swap", "-n", "6", "-p", "10"), NULL, "power-of-two");
	bad(ARGS("plan", "-a", "radix-k", "-n", "8", "-p", "64", "--k", "2,3"), NULL,
	    "radix-k factors multiply to 6, not N = 8");
	bad(ARGS("plan", "-a", "radix-k", "-n", "8", "-p", "64", "--k", "2,,4"), NULL,
	    "is not a comma list of factors");
	bad(ARGS("plan", "-a", "radix-k", "-n", "8", "-p", "64", "--k", "8,1"), NULL,
	    "'1' is not a factor");
	bad(ARGS("cost", "-a", "tree", "-n", "8", "-p", "64", "--k-target", "4"), NULL,
	    "apply to radix-k only");
	bad(ARGS("plan", "-a", "2-3-swap", "-n", "4", "-p", "0"), NULL, "-p: '0'");
	bad(ARGS("plan", "-a", "2-3-swap", "-n", "4", "-p", "10x"), NULL, "-p: '10x'");
	bad(ARGS("plan", "-a", "2-3-swap", "-n", "4", "-p", "100000000x100000000"), NULL, "2^53");
	bad(ARGS("plan", "-a", "2-3-swap", "-n", "4"), NULL, "-p: missing");
	bad(ARGS("plan", "-n", "4", "-p", "4"), NULL, "-a ALGO is required");
	bad(ARGS("plan", "-a", "2-3-swap", "-n", "3", "-p", "4", "--order", "0,1"), NULL,
	    "2 ranks listed");
	bad(ARGS("plan", "-a", "2-3-swap", "-n", "3", "-p", "4", "--order", "0,1,1"), NULL,
	    "order[2]: 1 is repeated");
	bad(ARGS("plan", "-a", "2-3-swap", "-n", "3", "-p", "4", "-o", "/nonexistent/x.json"), NULL,
	    "cannot write /nonexistent/x.json");
	bad(ARGS("plan", "--frobnicate"), NULL, "unknown option --frobnicate");
	bad(ARGS("plan", "-a"), NULL, "needs a value");
	bad(ARGS("frobnicate"), NULL, "unknown command 'frobnicate'");
	bad(ARGS("sweep", "-a", "2-3-swap", "-n", "2", "-p", "4", "--format", "xml"), NULL,
	    "neither tsv nor csv");
	bad(ARGS("cost", "-a", "2-3-swap", "-n", "2", "-p", "4", "--bandwidth", "0"), NULL,
	    "not a positive number");
	bad(ARGS("validate", "/nonexistent/s.json"), NULL, "cannot open /nonexistent/s.json");
	bad(ARGS("validate", source_dir()), NULL, "Is a directory");
	bad(ARGS("validate"), NULL, "FILE");
	bad(ARGS("validate", "-"), "", "the input is empty");
	bad(ARGS("validate", "-"), "{\"format\": \"compsched-schedule\", \"version\"", "malformed JSON");
	bad(ARGS("validate", "-"), "{\"format\": \"compsched-schedule\", \"version\": 1, \"ranks\": \"5\"}",
	    "algorithm: expected a non-empty string");
}
END_TEST

START_TEST(validate_names_the_field)
{
	char *text = golden(5);
	/* the first message's end beyond the image */
	char *at = strstr(text, "\"end\": 1048576}");
	ck_assert_ptr_nonnull(at);
	memcpy(at, "\"end\": 1048577}", 15);
	bad(ARGS("validate", "-"), text, "stages[0].messages[0].end: 1048577 > pixels");
	bad(ARGS("cost", "-"), text, "stages[0].messages[0].end: 1048577 > pixels");
	free(text);
	text = golden(5);
	struct run r = run(ARGS("validate", "-"), text);
	ck_assert_int_eq(r.status, 0);
	ck_assert_str_eq(r.out, "stdin: valid 2-3-swap schedule, 5 ranks, 1048576 pixels, 2 stages, "
	                        "16 messages\n");
	done(&r);
	free(text);
}
END_TEST

START_TEST(sweep_columns)
{
	struct run r = run(ARGS("sweep", "-a", "2-3-swap,binary-swap", "-n", "1..9", "-p", "1024x1024"),
	                   NULL);
	ck_assert_int_eq(r.status, 0);
	const char *header = "algorithm\tranks\tstages\tmax_partners_per_stage\tnsendrecv\tpsendrecv\t"
	                     "pblend\t";
	ck_assert_int_eq(strncmp(r.out, header, strlen(header)), 0);
	int lines = 0;
	for (const char *p = r.out; *p; p++)
		lines += *p == '\n';
	ck_assert_int_eq(lines, 1 + 9 + 4); /* binary swap: 1, 2, 4, 8 */
	/* Figure 1: two stages with at most two partners each; 2-3 swap N = 7 */
	ck_assert_ptr_nonnull(strstr(r.out, "\n2-3-swap\t5\t2\t2,2\t4\t"));
	ck_assert_ptr_nonnull(strstr(r.out, "\n2-3-swap\t7\t2\t2,4\t6\t"));
	ck_assert_ptr_nonnull(strstr(r.out, "\nbinary-swap\t8\t3\t1,1,1\t3\t0.875000\t1.750000\t"));
	ck_assert_ptr_nonnull(strstr(r.out, "\n2-3-swap\t1\t0\t\t0\t0.000000\t0.000000\t"));
	done(&r);
	r = run(ARGS("sweep", "-a", "2-3-swap", "-n", "7", "-p", "1024x1024", "--format", "csv"), NULL);
	ck_assert_int_eq(r.status, 0);
	ck_assert_ptr_nonnull(strstr(r.out, "\n2-3-swap,7,2,\"2,4\",6,"));
	done(&r);
	r = run(ARGS("sweep", "-a", "2-3-swap", "-n", "1..64", "-p", "1024x1024", "--summary"), NULL);
	ck_assert_int_eq(r.status, 0);
	ck_assert_ptr_nonnull(strstr(r.out, "2-3-swap, N = 1..64, P = 1048576: 63 schedules"));
	ck_assert_ptr_nonnull(strstr(r.out, "psendrecv: max "));
	/* N = 2..64: nsendrecv against both normalisations */
	ck_assert_ptr_nonnull(strstr(r.out, " x ceil(log2 N) ("));
	ck_assert_ptr_nonnull(strstr(r.out, " x floor(log2 N))\n"));
	ck_assert_ptr_null(strstr(r.out, "algorithm\t"));
	done(&r);
}
END_TEST

START_TEST(cost_table)
{
	struct run r = run(ARGS("cost", "-a", "2-3-swap", "-n", "5", "-p", "10", "--latency", "1",
	                        "--bandwidth", "1", "--blend-rate", "1", "--bpp", "1"),
	                   NULL);
	ck_assert_int_eq(r.status, 0);
	ck_assert_ptr_nonnull(strstr(r.out, "Nsendrecv 4   Psendrecv 1.100000 P   Pblend 1.600000 P"));
	ck_assert_ptr_nonnull(strstr(r.out, "T_comp (equation 10) 31.000000 s"));
	ck_assert_ptr_nonnull(strstr(r.out, "(equation 8) 29.000000 s"));
	done(&r);
	char *text = golden(9);
	r = run(ARGS("cost", "-"), text);
	ck_assert_int_eq(r.status, 0);
	ck_assert_ptr_nonnull(strstr(r.out, "2-3-swap, 9 ranks, 1048576 pixels (1024x1024)"));
	done(&r);
	free(text);
}
END_TEST

/* plan --rank and cost --rank: rank 2's slice of 2-3 swap at N = 7 (the
 * golden schedule) and its own costs */
START_TEST(rank_slices)
{
	struct run r = run(ARGS("plan", "-a", "2-3-swap", "-n", "7", "-p", "1024x1024", "--rank", "2"),
	                   NULL);
	ck_assert_int_eq(r.status, 0);
	ck_assert_ptr_nonnull(strstr(r.out, "\"slice\": 2,\n  \"depth\": 2,"));
	ck_assert_ptr_null(strstr(r.out, "\"order\": [0"));
	ck_assert_ptr_null(strstr(r.out, "\"tree\""));
	/* the slice loads, validates, and is rank 2's: no record of rank 5 */
	struct run v = run(ARGS("validate", "-"), r.out);
	ck_assert_msg(v.status == 0, "%s", v.err);
	done(&v);
	ck_assert_ptr_null(strstr(r.out, "\"rank\": 5"));
	/* its costs are rank 2's row of the whole schedule's */
	struct run c = run(ARGS("cost", "-", "--latency", "1", "--bandwidth", "1", "--blend-rate", "1",
	                        "--bpp", "1"), r.out);
	ck_assert_msg(c.status == 0, "%s", c.err);
	struct run w = run(ARGS("cost", "-a", "2-3-swap", "-n", "7", "-p", "1024x1024", "--rank", "2",
	                        "--latency", "1", "--bandwidth", "1", "--blend-rate", "1", "--bpp", "1"),
	                   NULL);
	ck_assert_msg(w.status == 0, "%s", w.err);
	ck_assert_ptr_nonnull(strstr(w.out, "2-3-swap, rank 2 of 7 (depth 2), 1048576 pixels"));
	ck_assert_str_eq(c.out, w.out); /* a slice's file costs as --rank does */
	/* what needs every rank refuses a slice, in one line */
	bad(ARGS("simulate", "-", "-o", "/tmp/cs-slice-never.png"), r.out,
	    "the schedule is rank 2's slice; the simulator needs the whole schedule");
	bad(ARGS("time", "-", "--platform", "crossbar"), r.out,
	    "the schedule is rank 2's slice; timing needs the whole schedule");
	bad(ARGS("dot", "-"), r.out, "the schedule is rank 2's slice, which has no tree");
	ck_assert_int_ne(access("/tmp/cs-slice-never.png", F_OK), 0);
	/* rank 2 of 7 in 2-3 swap: the pair {2, 3}, then one record from each
	 * of its three partners' pieces at stage 2 (the golden schedule) */
	ck_assert_ptr_nonnull(strstr(w.out, "\n    1      1      1      1         1    0.500000"));
	ck_assert_ptr_nonnull(strstr(w.out, "\n    2      3      3      2         3    0.357143"));
	ck_assert_ptr_nonnull(strstr(w.out, "T_comp of rank 2 (equation 8)"));
	done(&c);
	done(&w);
	done(&r);
}
END_TEST

START_TEST(help_everywhere)
{
	const char *cmds[] = {"plan",   "validate", "cost",      "sweep",  "simulate",
	                      "dot",    "matrix",   "reproduce", "compare", "time", "platform"};
	for (size_t i = 0; i < sizeof cmds / sizeof cmds[0]; i++) {
		struct run r = run(ARGS(cmds[i], "--help"), NULL);
		ck_assert_int_eq(r.status, 0);
		ck_assert_ptr_nonnull(strstr(r.out, "usage: compsched "));
		done(&r);
	}
	struct run r = run(ARGS("--help"), NULL);
	ck_assert_int_eq(r.status, 0);
	ck_assert_ptr_nonnull(strstr(r.out, "Commands:"));
	done(&r);
	r = run(ARGS("algorithms"), NULL);
	ck_assert_ptr_nonnull(strstr(r.out, "padded-binary-swap"));
	done(&r);
}
END_TEST

static bool exists(const char *path) { return access(path, F_OK) == 0; }

/* --engine simgrid: the same time as the flow engine where the build has
 * SimGrid (binary swap on the crossbar has no ties to break), exit status
 * 2 and one line where it has not. */
START_TEST(time_engine_simgrid)
{
	struct run r = run(ARGS("time", "-a", "binary-swap", "-n", "8", "-p", "1024x1024",
	                        "--platform", "crossbar", "--engine", "simgrid"),
	                   NULL);
	if (cs_engine_available(CS_ENGINE_SIMGRID)) {
		ck_assert_msg(r.status == 0, "%s", r.err);
		ck_assert_ptr_nonnull(strstr(r.out, "makespan: free running 0.033663 s, lockstep 0.033663 s"));
		ck_assert_ptr_nonnull(strstr(r.out, "engine: SimGrid"));
	} else {
		ck_assert_int_eq(r.status, 2);
		ck_assert_str_eq(r.out, "");
		ck_assert_ptr_nonnull(strstr(r.err, "--engine simgrid: this build has no SimGrid"));
		ck_assert_ptr_eq(strchr(r.err, '\n'), r.err + strlen(r.err) - 1);
	}
	done(&r);
}
END_TEST

static double tsv_field(const char *row, int col);

/* The line of out that starts with `key` (a copy), or NULL. */
static char *line_of(const char *out, const char *key)
{
	for (const char *p = out; p && *p; p = strchr(p, '\n') ? strchr(p, '\n') + 1 : NULL)
		if (strncmp(p, key, strlen(key)) == 0)
			return strndup(p, strcspn(p, "\n"));
	return NULL;
}

/* compsched traffic writes what time --traffic reads back, to the same
 * makespans as time --scene; a file for another schedule or a broken row
 * ends with one line naming the file and line. */
START_TEST(traffic_file_and_time)
{
	char dir[] = "/tmp/cs-traffic-cli-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	char tsv[96], bad_tsv[96], missing[96];
	snprintf(tsv, sizeof tsv, "%s/t.tsv", dir);
	snprintf(bad_tsv, sizeof bad_tsv, "%s/bad.tsv", dir);
	snprintf(missing, sizeof missing, "%s/never.tsv", dir);
	struct run r = run(ARGS("traffic", "-a", "radix-k", "-n", "12", "-p", "96x64", "--scene",
	                        "bricks", "-o", tsv),
	                   NULL);
	ck_assert_msg(r.status == 0, "%s", r.err);
	ck_assert_ptr_nonnull(strstr(r.out, "traffic: "));
	done(&r);
	/* bricks at 12 ranks: a 3x2x2 grid, planned in the view's order */
	char *text = read_text(tsv);
	ck_assert_ptr_nonnull(strstr(text, "\n# order "));
	struct run a = run(ARGS("time", "-a", "radix-k", "-n", "12", "-p", "96x64", "--platform",
	                        "frontier", "--scene", "bricks"),
	                   NULL);
	struct run b = run(ARGS("time", "-a", "radix-k", "-n", "12", "-p", "96x64", "--platform",
	                        "frontier", "--traffic", tsv),
	                   NULL);
	struct run d = run(ARGS("time", "-a", "radix-k", "-n", "12", "-p", "96x64", "--platform",
	                        "frontier"),
	                   NULL);
	ck_assert_msg(a.status == 0 && b.status == 0 && d.status == 0, "%s %s %s", a.err, b.err, d.err);
	char *ma = line_of(a.out, "makespan:"), *mb = line_of(b.out, "makespan:"),
	     *md = line_of(d.out, "makespan:");
	ck_assert_ptr_nonnull(ma);
	ck_assert_ptr_nonnull(mb);
	ck_assert_ptr_nonnull(md);
	ck_assert_str_eq(ma, mb);
	ck_assert_str_ne(ma, md);
	ck_assert_ptr_nonnull(strstr(b.out, "traffic: "));
	free(ma);
	free(mb);
	free(md);
	done(&a);
	done(&b);
	done(&d);
	/* another schedule: another N, another algorithm */
	bad(ARGS("time", "-a", "radix-k", "-n", "11", "-p", "96x64", "--platform", "xt4", "--traffic",
	         tsv),
	    NULL, ":2: a traffic of 12 ranks");
	bad(ARGS("time", "-a", "2-3-swap", "-n", "12", "-p", "96x64", "--platform", "xt4", "--traffic",
	         tsv),
	    NULL, "t.tsv:");
	/* a negative byte count on the first link's row */
	char *row = strstr(text, "\nlink\t");
	ck_assert_ptr_nonnull(row);
	int line = 2;
	for (const char *c = text; c < row; c++)
		line += *c == '\n';
	const size_t at = (size_t)(row - text) + 1 + strcspn(row + 1, "\n");
	FILE *f = fopen(bad_tsv, "w");
	ck_assert_ptr_nonnull(f);
	/* the row with its last field (bytes) replaced by -1 */
	size_t last = at;
	while (last > 0 && text[last - 1] != '\t')
		last--;
	fprintf(f, "%.*s-1%s", (int)last, text, text + at);
	fclose(f);
	char want[160];
	snprintf(want, sizeof want, "bad.tsv:%d: negative", line);
	bad(ARGS("time", "-a", "radix-k", "-n", "12", "-p", "96x64", "--platform", "xt4", "--traffic",
	         bad_tsv),
	    NULL, want);
	bad(ARGS("time", "-a", "radix-k", "-n", "12", "-p", "96x64", "--platform", "xt4", "--traffic",
	         missing),
	    NULL, "never.tsv");
	bad(ARGS("time", "-a", "radix-k", "-n", "12", "-p", "96x64", "--platform", "xt4", "--traffic",
	         tsv, "--scene", "bricks"),
	    NULL, "--traffic replaces");
	/* bad input writes nothing under -o */
	bad(ARGS("traffic", "-a", "radix-k", "-n", "12", "-p", "96x64", "--scene", "fog", "-o",
	         missing),
	    NULL, "fog");
	ck_assert_int_ne(access(missing, F_OK), 0);
	bad(ARGS("traffic", "-a", "radix-k", "-n", "12", "-p", "96x64", "--scene", "bricks"), NULL,
	    "-o FILE is required");
	bad(ARGS("compare", "-n", "12", "-p", "96x64", "--scene", "bricks"), NULL, "give --platform");
	bad(ARGS("sweep", "-a", "radix-k", "-n", "12", "-p", "96x64", "--scene", "bricks"), NULL,
	    "give --platform");
	bad(ARGS("plan", "-a", "auto", "-n", "12", "-p", "96x64", "--scene", "bricks"), NULL,
	    "apply to -a auto --platform");
	bad(ARGS("validate", "-", "--scene", "bricks"), NULL, "apply to -a auto --platform");
	/* sweep on the scene: radix-k's t_sim is time --scene's makespan */
	struct run sw = run(ARGS("sweep", "-a", "radix-k", "-n", "12", "-p", "320x240", "--platform",
	                         "frontier", "--scene", "bricks"),
	                    NULL);
	struct run tw = run(ARGS("time", "-a", "radix-k", "-n", "12", "-p", "320x240", "--platform",
	                         "frontier", "--scene", "bricks"),
	                    NULL);
	ck_assert_msg(sw.status == 0 && tw.status == 0, "%s %s", sw.err, tw.err);
	const char *row2 = strchr(sw.out, '\n') + 1;
	double t_sim = tsv_field(row2, 14), free_run = 0;
	char *mline = line_of(tw.out, "makespan:");
	ck_assert_ptr_nonnull(mline);
	ck_assert_int_eq(sscanf(mline, "makespan: free running %lf", &free_run), 1);
	REQUIRE(free_run > 1e-5 && fabs(t_sim - free_run) <= 5e-7, "sweep t_sim %g, time %g", t_sim,
	        free_run);
	free(mline);
	done(&sw);
	done(&tw);
	/* too many messages to time on a scene: bounds of no byte moved, said so */
	struct run big = run(ARGS("time", "-a", "direct-send", "-n", "4096", "-p", "64x64",
	                          "--platform", "frontier", "--scene", "bricks"),
	                     NULL);
	ck_assert_msg(big.status == 0, "%s", big.err);
	ck_assert_ptr_nonnull(strstr(big.out, "not timed: 16773120 messages"));
	ck_assert_ptr_nonnull(strstr(big.out, "true of any images"));
	done(&big);
	/* too large to plan on a scene: no traffic, so no bound (not a 0) */
	struct run up = run(ARGS("compare", "-a", "direct-send", "-n", "8192", "-p", "64x64",
	                         "--platform", "frontier", "--scene", "bricks"),
	                    NULL);
	struct run us = run(ARGS("sweep", "-a", "direct-send", "-n", "8192", "-p", "64x64",
	                         "--platform", "frontier", "--scene", "bricks"),
	                    NULL);
	ck_assert_msg(up.status == 0 && us.status == 0, "%s %s", up.err, us.err);
	ck_assert_ptr_nonnull(strstr(up.out, "not planned: about 67100672 messages; no bound on the images"));
	ck_assert_ptr_nonnull(strstr(us.out, "\t67100672\t-\t-\t-\t-\t-\n"));
	done(&up);
	done(&us);
	/* -a auto on the scene writes a schedule; --explain shows the dense choice too */
	struct run au = run(ARGS("plan", "-a", "auto", "-n", "12", "-p", "96x64", "--platform",
	                         "frontier", "--scene", "bricks", "--explain", "-o", missing),
	                    NULL);
	ck_assert_msg(au.status == 0, "%s", au.err);
	ck_assert_ptr_nonnull(strstr(au.err, "on the images (bricks scene"));
	ck_assert_ptr_nonnull(strstr(au.err, "dense, every pixel active"));
	ck_assert_int_eq(access(missing, F_OK), 0);
	unlink(missing);
	done(&au);
	/* compare on the scene: the same makespan as time for radix-k */
	struct run c = run(ARGS("compare", "-n", "12", "-p", "96x64", "-a", "radix-k,2-3-swap",
	                        "--platform", "frontier", "--scene", "bricks", "--all"),
	                   NULL);
	ck_assert_msg(c.status == 0, "%s", c.err);
	ck_assert_ptr_nonnull(strstr(c.out, "simulated at what each schedule sends"));
	done(&c);
	free(text);
	unlink(tsv);
	unlink(bad_tsv);
	rmdir(dir);
}
END_TEST

/* --single times the table's run alone: everything above the makespan
 * line as with both runs, the makespan that run's, the other not named. */
START_TEST(time_single_run)
{
	struct run both = run(ARGS("time", "-a", "2-3-swap", "-n", "11", "-p", "128x96", "--platform",
	                           "xt4"),
	                      NULL);
	ck_assert_msg(both.status == 0, "%s", both.err);
	double fm, lm;
	const char *m = strstr(both.out, "makespan: ");
	ck_assert_ptr_nonnull(m);
	ck_assert_int_eq(sscanf(m, "makespan: free running %lf s, lockstep %lf s", &fm, &lm), 2);
	ck_assert(fm != lm); /* 2-3 swap at 11: the runs differ, so the test tells them apart */
	for (int lockstep = 0; lockstep < 2; lockstep++) {
		struct run full = lockstep ? run(ARGS("time", "-a", "2-3-swap", "-n", "11", "-p", "128x96",
		                                      "--platform", "xt4", "--lockstep"),
		                                 NULL)
		                           : both;
		struct run one = run(lockstep ? ARGS("time", "-a", "2-3-swap", "-n", "11", "-p", "128x96",
		                                     "--platform", "xt4", "--lockstep", "--single")
		                              : ARGS("time", "-a", "2-3-swap", "-n", "11", "-p", "128x96",
		                                     "--platform", "xt4", "--single"),
		                     NULL);
		ck_assert_msg(full.status == 0 && one.status == 0, "%s%s", full.err, one.err);
		const char *a = strstr(full.out, "makespan: "), *b = strstr(one.out, "makespan: ");
		ck_assert_ptr_nonnull(b);
		ck_assert_int_eq(a - full.out, b - one.out);
		ck_assert(strncmp(full.out, one.out, (size_t)(a - full.out)) == 0);
		char want[128];
		snprintf(want, sizeof want, "makespan: %s %.6f s (--single: the other run not timed)\n",
		         lockstep ? "lockstep" : "free running", lockstep ? lm : fm);
		ck_assert_msg(strncmp(b, want, strlen(want)) == 0, "%s", b);
		ck_assert_ptr_nonnull(strstr(b, lockstep ? "(lockstep run)" : "(free run)"));
		/* both bounds printed, a ratio to the makespan only for the run timed */
		for (int k = 0; k < 2; k++) {
			const char *at = strstr(b, k ? "lower bound (lockstep): " : "lower bound (free running): ");
			ck_assert_ptr_nonnull(at);
			char *line = strndup(at, strcspn(at, "\n"));
			ck_assert_msg((strstr(line, " of the makespan)") != NULL) == (k == lockstep), "%s", line);
			free(line);
		}
		if (lockstep)
			done(&full);
		done(&one);
	}
	done(&both);
}
END_TEST

START_TEST(time_and_platform)
{
	/* binary swap, N = 8, on equation 8's crossbar: the model's time is
	 * equation 8's (tests/test_network.c proves it to 1e-9) */
	char report[] = "/tmp/cs-report-XXXXXX";
	int fd = mkstemp(report);
	ck_assert_int_ge(fd, 0);
	close(fd);
	struct run r = run(ARGS("time", "-a", "binary-swap", "-n", "8", "-p", "1024x1024",
	                        "--platform", "crossbar", "--report", report),
	                   NULL);
	ck_assert_msg(r.status == 0, "%s", r.err);
	ck_assert_ptr_nonnull(strstr(r.out, "binary-swap, 8 ranks, 1048576 pixels (1024x1024) on crossbar"));
	ck_assert_ptr_nonnull(strstr(r.out, "makespan: free running 0.033663 s, lockstep 0.033663 s"));
	ck_assert_ptr_nonnull(strstr(r.out, "equation 8 (slowest rank, no contention) 0.033663 s"));
	ck_assert_ptr_nonnull(strstr(r.out, "nic-out 0"));
	done(&r);
	/* the report: a header and one row per stage and rank */
	char *text = read_text(report);
	ck_assert(strncmp(text, "stage\trank\tstart\t", 17) == 0);
	int lines = 0;
	for (const char *c = text; *c; c++)
		lines += *c == '\n';
	ck_assert_int_eq(lines, 1 + 3 * 8);
	free(text);
	/* a preset printed by `platform` is a platform file that times the same */
	r = run(ARGS("platform", "xt4"), NULL);
	ck_assert_int_eq(r.status, 0);
	FILE *f = fopen(report, "w");
	ck_assert_ptr_nonnull(f);
	fputs(r.out, f);
	fclose(f);
	done(&r);
	struct run a = run(ARGS("time", "-a", "2-3-swap", "-n", "100", "-p", "256x256", "--platform", "xt4"),
	                   NULL);
	struct run b = run(ARGS("time", "-a", "2-3-swap", "-n", "100", "-p", "256x256", "--platform", report),
	                   NULL);
	ck_assert_int_eq(a.status, 0);
	ck_assert_int_eq(b.status, 0);
	ck_assert_str_eq(a.out, b.out);
	done(&a);
	done(&b);
	unlink(report);
	r = run(ARGS("platform"), NULL);
	ck_assert_int_eq(r.status, 0);
	for (const char *name = "xt4\0fat-tree\0dragonfly\0crossbar\0here\0"; *name; name += strlen(name) + 1)
		ck_assert_msg(strstr(r.out, name), "platform list lacks %s", name);
	done(&r);
}
END_TEST

/* --trace and --gantt: the trace's slices last what --report says, to the
 * nanosecond it is written in; every link of every stage is one arrow;
 * the Gantt picture is a PNG or an SVG, whole. */
static double tsv_field(const char *row, int col)
{
	for (int i = 0; i < col; i++) {
		row = strchr(row, '\t');
		ck_assert_ptr_nonnull(row);
		row++;
	}
	return strtod(row, NULL);
}

START_TEST(time_trace_and_gantt)
{
	char dir[] = "/tmp/cs-trace-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	char report[64], trace[64], png[64], svg[64];
	snprintf(report, sizeof report, "%s/r.tsv", dir);
	snprintf(trace, sizeof trace, "%s/t.json", dir);
	snprintf(png, sizeof png, "%s/g.png", dir);
	snprintf(svg, sizeof svg, "%s/g.svg", dir);
	int otf2_links = 0;
	for (int lockstep = 0; lockstep < 2; lockstep++) {
		struct run r = run(lockstep ? ARGS("time", "-a", "2-3-swap", "-n", "11", "-p", "128x96",
		                                   "--platform", "xt4", "--gather", "--lockstep",
		                                   "--report", report, "--trace", trace, "--gantt", svg)
		                            : ARGS("time", "-a", "2-3-swap", "-n", "11", "-p", "128x96",
		                                   "--platform", "xt4", "--gather", "--report", report,
		                                   "--trace", trace, "--gantt", png),
		                   NULL);
		ck_assert_msg(r.status == 0, "%s", r.err);
		done(&r);
		char *text = read_text(trace);
		cJSON *j = cJSON_Parse(text);
		free(text);
		ck_assert_ptr_nonnull(j);
		const cJSON *other = cJSON_GetObjectItemCaseSensitive(j, "otherData");
		ck_assert_str_eq(cJSON_GetObjectItemCaseSensitive(other, "title")->valuestring,
		                 lockstep ? "2-3-swap, 11 ranks, 128x96 on xt4, lockstep"
		                          : "2-3-swap, 11 ranks, 128x96 on xt4, free running");
		/* 2-3 swap at 11: three stages and the gather */
		double dur[4][11][5] = {{{0}}};
		int flows = 0, ends = 0;
		const cJSON *e;
		cJSON_ArrayForEach(e, cJSON_GetObjectItemCaseSensitive(j, "traceEvents")) {
			const char *ph = cJSON_GetObjectItemCaseSensitive(e, "ph")->valuestring;
			if (strcmp(ph, "s") == 0)
				flows++;
			if (strcmp(ph, "f") == 0)
				ends++;
			if (strcmp(ph, "X") != 0)
				continue;
			const int st = cJSON_GetObjectItemCaseSensitive(
			                   cJSON_GetObjectItemCaseSensitive(e, "args"), "stage")->valueint;
			const int pid = cJSON_GetObjectItemCaseSensitive(e, "pid")->valueint;
			const int tid = cJSON_GetObjectItemCaseSensitive(e, "tid")->valueint;
			ck_assert(st >= 1 && st <= 4 && pid >= 0 && pid < 11 && tid >= 1 && tid <= 4);
			dur[st - 1][pid][tid] += cJSON_GetObjectItemCaseSensitive(e, "dur")->valuedouble;
		}
		cJSON_Delete(j);
		/* the links of the three stages and the 10 pieces gathered to rank 0 */
		cs_schedule *s = plan_ok("2-3-swap", 11, 128, 96);
		bool seen[121];
		ck_assert_int_eq(schedule_links(s, 4, seen), 10);
		int links = 0;
		for (int32_t st = 1; st <= 4; st++)
			links += (int)schedule_links(s, st, seen);
		cs_schedule_free(s);
		ck_assert_int_eq(flows, links);
		ck_assert_int_eq(ends, links);
		otf2_links = links;
		/* stage rank start send_end recv_end blend_start blend_end blend_busy end */
		text = read_text(report);
		int rows = 0;
		for (char *row = strchr(text, '\n') + 1; *row; row = strchr(row, '\n') + 1, rows++) {
			const int st = (int)tsv_field(row, 0), rk = (int)tsv_field(row, 1);
			const double start = tsv_field(row, 2);
			const double want[5] = {0, tsv_field(row, 8) - start, tsv_field(row, 3) - start,
			                        tsv_field(row, 4) - start, tsv_field(row, 6) - tsv_field(row, 5)};
			for (int k = 1; k <= 4; k++)
				REQUIRE(fabs(dur[st - 1][rk][k] - want[k] * 1e6) < 1e-2,
				        "stage %d rank %d thread %d: %.4f us in the trace, %.9g s reported", st,
				        rk, k, dur[st - 1][rk][k], want[k]);
		}
		ck_assert_int_eq(rows, 4 * 11);
		free(text);
	}
	/* OTF2: the same slices and messages, read back by otf2-print; a build
	 * without OTF2 refuses the name at once */
	char otf2[64], cmd[256];
	snprintf(otf2, sizeof otf2, "%s/t.otf2", dir);
	struct run o = run(ARGS("time", "-a", "2-3-swap", "-n", "11", "-p", "128x96", "--platform",
	                        "xt4", "--gather", "--trace", otf2),
	                   NULL);
	if (!getenv("CS_HAVE_OTF2")) {
		ck_assert_int_eq(o.status, 2);
		ck_assert_ptr_nonnull(strstr(o.err, "this build has no OTF2"));
	} else {
		ck_assert_msg(o.status == 0, "%s", o.err);
		ck_assert_int_eq(access(otf2, R_OK), 0);
		if (getenv("OTF2_PRINT")) {
			snprintf(cmd, sizeof cmd, "%s %s", getenv("OTF2_PRINT"), otf2);
			FILE *p = popen(cmd, "r");
			ck_assert_ptr_nonnull(p);
			char line[512];
			int enter = 0, leave = 0, send = 0, recv = 0;
			while (fgets(line, sizeof line, p)) {
				enter += strncmp(line, "ENTER ", 6) == 0;
				leave += strncmp(line, "LEAVE ", 6) == 0;
				send += strncmp(line, "MPI_SEND ", 9) == 0;
				recv += strncmp(line, "MPI_RECV ", 9) == 0;
			}
			ck_assert_int_eq(pclose(p), 0);
			/* four regions a rank a stage (three stages and the gather);
			 * the JSON trace's arrows, counted above (the last run's) */
			ck_assert_int_eq(enter, 4 * 4 * 11);
			ck_assert_int_eq(leave, enter);
			ck_assert_int_eq(send, otf2_links);
			ck_assert_int_eq(recv, otf2_links);
		}
		char part[80];
		snprintf(part, sizeof part, "%s/t.def", dir);
		unlink(part);
		snprintf(cmd, sizeof cmd, "rm -rf %s/t", dir);
		ck_assert_int_eq(system(cmd), 0);
		unlink(otf2);
	}
	done(&o);
	/* the pictures: a PNG's signature, an SVG's root */
	char *img = read_text(png);
	ck_assert(memcmp(img, "\x89PNG\r\n\x1a\n", 8) == 0);
	free(img);
	img = read_text(svg);
	ck_assert_ptr_nonnull(strstr(img, "<svg"));
	ck_assert_ptr_nonnull(strstr(img, "2-3-swap, 11 ranks, 128x96 on xt4, lockstep"));
	free(img);
	unlink(report);
	unlink(trace);
	unlink(png);
	unlink(svg);
	rmdir(dir);
}
END_TEST

START_TEST(simulate_writes_image_png_and_report)
{
	char dir[] = "/tmp/cs-sim-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	char npy[256], png[256], tsv[256];
	snprintf(npy, sizeof npy, "%s/out.npy", dir);
	snprintf(png, sizeof png, "%s/out.png", dir);
	snprintf(tsv, sizeof tsv, "%s/ranks.tsv", dir);
	struct run r = run(ARGS("simulate", "-a", "2-3-swap", "-n", "5", "-p", "32x16", "--scene",
	                        "bricks", "-o", npy, "--png", png, "--report", tsv),
	                   NULL);
	ck_assert_msg(r.status == 0, "status %d: %s", r.status, r.err);
	ck_assert_str_eq(r.err, "");
	ck_assert_ptr_nonnull(strstr(r.out, "2-3-swap, 5 ranks, 32x16, bricks, rgba32f"));
	ck_assert_ptr_nonnull(strstr(r.out, "(within)"));
	ck_assert_ptr_nonnull(strstr(r.out, "error of schedule vs float64: max "));
	done(&r);
	char *t = read_text(npy);
	ck_assert_mem_eq(t, "\x93NUMPY", 6);
	free(t);
	t = read_text(png);
	ck_assert_mem_eq(t, "\x89PNG", 4);
	free(t);
	t = read_text(tsv);
	int lines = 0;
	for (char *c = t; *c; c++)
		lines += *c == '\n';
	ck_assert_int_eq(lines, 1 + 2 * 5); /* header + 2 stages x 5 ranks */
	free(t);
	/* the file form runs the same schedule */
	char js[256];
	snprintf(js, sizeof js, "%s/s.json", dir);
	r = run(ARGS("plan", "-a", "direct-send", "-n", "4", "-p", "8x8", "-o", js), NULL);
	ck_assert_int_eq(r.status, 0);
	done(&r);
	r = run(ARGS("simulate", js, "--format", "rgba8", "--sequential"), NULL);
	ck_assert_int_eq(r.status, 0);
	ck_assert_ptr_nonnull(strstr(r.out, "direct-send, 4 ranks, 8x8, full, rgba8"));
	ck_assert_ptr_nonnull(strstr(r.out, "error of sequential back-to-front vs float64"));
	done(&r);
	/* a failing run writes none of its outputs */
	unlink(npy);
	unlink(png);
	bad(ARGS("simulate", "-a", "2-3-swap", "-n", "5", "-p", "32x16", "--images", dir, "-o", npy,
	         "--png", png),
	    NULL, "0.npy: No such file");
	ck_assert(!exists(npy) && !exists(png));
	char nodir[300];
	snprintf(nodir, sizeof nodir, "%s/no/such/dir/x.png", dir);
	bad(ARGS("simulate", "-a", "2-3-swap", "-n", "5", "-p", "32x16", "-o", npy, "--png", nodir),
	    NULL, "cannot write");
	ck_assert(!exists(npy));
	unlink(tsv);
	unlink(js);
	rmdir(dir);
}
END_TEST

START_TEST(simulate_bad_input)
{
	bad(ARGS("simulate", "-a", "2-3-swap", "-n", "5", "-p", "8x8", "--scene", "nebula"), NULL,
	    "unknown scene 'nebula'");
	bad(ARGS("simulate", "-a", "2-3-swap", "-n", "5", "-p", "8x8", "--format", "rgba64"), NULL,
	    "unknown pixel format 'rgba64'");
	bad(ARGS("simulate", "-a", "2-3-swap", "-n", "5", "-p", "8x8", "--coverage", "0"), NULL,
	    "--coverage");
	bad(ARGS("simulate", "-a", "2-3-swap", "-n", "5", "-p", "8x8", "--window", "0"), NULL,
	    "--window");
	bad(ARGS("simulate", "-a", "2-3-swap", "-n", "5", "-p", "8x8", "--blank-alpha", "2"), NULL,
	    "--blank-alpha");
	bad(ARGS("simulate", "-a", "2-3-swap", "-n", "5", "-p", "8x8", "--clamp"), NULL,
	    "--clamp applies to --images only");
	bad(ARGS("simulate", "x.json", "-a", "2-3-swap"), NULL, "not both");
	bad(ARGS("simulate"), NULL, "is required");
	bad(ARGS("simulate", "/nonexistent/s.json"), NULL, "/nonexistent/s.json");
	bad(ARGS("simulate", "-a", "binary-swap", "-n", "6", "-p", "8x8"), NULL, "power-of-two");
}
END_TEST

START_TEST(diagrams)
{
	struct run r = run(ARGS("dot", "-a", "2-3-swap", "-n", "7", "-p", "1024x1024"), NULL);
	ck_assert_int_eq(r.status, 0);
	ck_assert_ptr_nonnull(strstr(r.out, "digraph compositing_tree"));
	ck_assert_ptr_nonnull(strstr(r.out, "stage 2\\n4 0 2 5 1 3 6"));
	done(&r);
	char *golden7 = golden(7);
	r = run(ARGS("matrix", "-", "--stage", "2", "-T", "dot"), golden7);
	free(golden7);
	ck_assert_int_eq(r.status, 0);
	ck_assert_ptr_nonnull(strstr(r.out, "<B>stage 2</B>"));
	ck_assert_ptr_null(strstr(r.out, "<B>stage 1</B>"));
	done(&r);
	char dir[] = "/tmp/cs-dia-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	char png[256];
	snprintf(png, sizeof png, "%s/m.png", dir);
	r = run(ARGS("matrix", "-a", "2-3-swap", "-n", "9", "-p", "1024x1024", "-T", "png", "-o", png), NULL);
	ck_assert_int_eq(r.status, 0);
	done(&r);
	char *t = read_text(png);
	ck_assert_mem_eq(t, "\x89PNG", 4);
	free(t);
	unlink(png);
	bad(ARGS("dot", "-a", "2-3-swap", "-n", "7", "-p", "64", "-T", "gif"), NULL,
	    "unknown diagram format 'gif'");
	bad(ARGS("matrix", "-a", "2-3-swap", "-n", "200", "-p", "64", "-o", png), NULL,
	    "at most 128 ranks");
	ck_assert_int_ne(access(png, F_OK), 0);
	bad(ARGS("dot", "-a", "2-3-swap", "-n", "7", "-p", "64", "--stage", "1"), NULL,
	    "--stage applies to matrix only");
	bad(ARGS("dot"), NULL, "is required");
	rmdir(dir);
}
END_TEST

START_TEST(reproduce_small)
{
	char dir[] = "/tmp/cs-rep-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	struct run r = run(ARGS("reproduce", "-o", dir, "--max-n", "40"), NULL);
	ck_assert_msg(r.status == 0, "status %d: %s", r.status, r.err);
	ck_assert_ptr_nonnull(strstr(r.out, "Figure 7 (2-3 swap, 1024^2)"));
	ck_assert_ptr_nonnull(strstr(r.out, "0 beyond that"));
	/* N = 132 is beyond 40: no drop yet */
	ck_assert_ptr_nonnull(strstr(r.out, "1024x1024: no direct-send drop up to N = 40"));
	static const char *files[] = {"figure7.tsv", "table1.tsv", "figure6.tsv", "summary.txt"};
	for (int i = 0; i < 4; i++) {
		char p[300];
		snprintf(p, sizeof p, "%s/%s", dir, files[i]);
		char *t = read_text(p);
		int lines = 0;
		for (char *c = t; *c; c++)
			lines += *c == '\n';
		/* figure 7: header + 40 N; Table 1: header + 40 N x 3 algorithms + 6
		 * powers of two for binary swap; Figure 6: three sizes of those */
		static const int want[] = {41, 1 + 3 * 40 + 6, 1 + 3 * (3 * 40 + 6), 0};
		if (want[i])
			ck_assert_int_eq(lines, want[i]);
		else
			ck_assert_str_eq(t, r.out);
		free(t);
		unlink(p);
	}
	/* simulated on xt4: the same sample of N at each of the three sizes;
	 * Figures 8 and 9 begin at N = 61 */
	char p[300];
	snprintf(p, sizeof p, "%s/figure6-simulated.tsv", dir);
	char *t = read_text(p);
	const char *h6 = "side\talgorithm\tranks\tt_exchange\tt_total\n";
	ck_assert(strncmp(t, h6, strlen(h6)) == 0);
	ck_assert_ptr_nonnull(strstr(t, "\n1024\t2-3-swap\t33\t"));
	ck_assert_ptr_nonnull(strstr(t, "\n4096\tdirect-send\t32\t"));
	ck_assert_ptr_null(strstr(t, "\t41\t"));
	int lines = 0;
	for (char *c = t; *c; c++)
		lines += *c == '\n';
	ck_assert_int_eq((lines - 1) % 3, 0);
	free(t);
	unlink(p);
	snprintf(p, sizeof p, "%s/figures8-9.tsv", dir);
	t = read_text(p);
	ck_assert_str_eq(t, "ranks\trank\tt_exchange\tt_blend\tt_gather\tt_total\n");
	free(t);
	unlink(p);
	ck_assert_ptr_nonnull(strstr(r.out, "Figure 6, simulated on xt4"));
	done(&r);
	char cmdline[400];
	snprintf(cmdline, sizeof cmdline, "rm -f %s/*.gp %s/*.png %s/*.svg", dir, dir, dir);
	ck_assert_int_eq(system(cmdline), 0);
	ck_assert_int_eq(rmdir(dir), 0);
	bad(ARGS("reproduce", "-o", "/nonexistent/dir/x"), NULL, "cannot create /nonexistent/dir/x");
	bad(ARGS("reproduce", "--max-n", "1"), NULL, "--max-n");
}
END_TEST

START_TEST(auto_and_compare)
{
	/* plan -a auto: the JSON on stdout, the reason on stderr in one line */
	struct run r = run(ARGS("plan", "-a", "auto", "-n", "7", "-p", "1024x1024"), NULL);
	ck_assert_int_eq(r.status, 0);
	ck_assert_ptr_nonnull(strstr(r.out, "\"format\": \"compsched-schedule\""));
	ck_assert_ptr_nonnull(strstr(r.err, "auto: chose "));
	ck_assert_ptr_eq(strchr(r.err, '\n'), r.err + strlen(r.err) - 1);
	done(&r);
	/* a latency-bound model picks a log2 N algorithm; --explain ranks all */
	r = run(ARGS("cost", "-a", "auto", "-n", "1024", "-p", "1024x1024", "--latency", "1",
	             "--explain"),
	        NULL);
	ck_assert_int_eq(r.status, 0);
	ck_assert_ptr_nonnull(strstr(r.out, "candidate"));
	ck_assert_ptr_nonnull(strstr(r.out, "radix-k                  8,8,8,2"));
	ck_assert_ptr_nonnull(strstr(r.out, "auto: chose 2-3-swap: predicted T_comp 10"));
	ck_assert_ptr_nonnull(strstr(r.out, "\n2-3-swap, 1024 ranks, 1048576 pixels"));
	done(&r);
	bad(ARGS("plan", "-a", "2-3-swap", "-n", "4", "-p", "4", "--latency", "1"), NULL,
	    "MODEL options apply to -a auto only");
	bad(ARGS("plan", "-a", "2-3-swap", "-n", "4", "-p", "4", "--explain"), NULL,
	    "--explain applies to -a auto only");
	bad(ARGS("plan", "-a", "auto", "-n", "0", "-p", "4"), NULL, "-n: 0 is outside");

	/* compare: a row per algorithm that takes N, one fastest per N */
	r = run(ARGS("compare", "-n", "7,8", "-p", "1024x1024", "--format", "tsv"), NULL);
	ck_assert_int_eq(r.status, 0);
	const char *header = "ranks\talgorithm\tstages\tnsendrecv\tpsendrecv\tpblend\tmessages\t"
	                     "bytes_moved\tt_comp\tfastest\n";
	ck_assert_int_eq(strncmp(r.out, header, strlen(header)), 0);
	int lines = 0, fastest = 0;
	for (const char *q = r.out; *q; q++) {
		lines += *q == '\n';
		fastest += q[0] == '\t' && q[1] == '1' && q[2] == '\n';
	}
	const int algs = (int)cs_algorithm_count();
	ck_assert_int_eq(lines, 1 + (algs - 1) + algs); /* no binary swap at 7 */
	ck_assert_int_eq(fastest, 2);
	/* 2-3 swap at N = 7 (Figure 1): 2 stages, 6 partners in all, (N - 1) P on the network */
	ck_assert_ptr_nonnull(strstr(r.out, "\n7\t2-3-swap\t2\t6\t1.023811\t1.428575\t28\t100663296\t"));
	done(&r);
	r = run(ARGS("compare", "-n", "5..6", "-p", "64", "-a", "tree,234-swap"), NULL);
	ck_assert_int_eq(r.status, 0);
	ck_assert_ptr_nonnull(strstr(r.out, "T_comp (s)"));
	ck_assert_ptr_nonnull(strstr(r.out, "\n     6  tree "));
	done(&r);
	char dir[] = "/tmp/cs-cmp-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	char png[256];
	snprintf(png, sizeof png, "%s/t.png", dir);
	r = run(ARGS("compare", "-n", "1..20", "-p", "1024x1024", "-o", "/dev/null", "--plot", png),
	        NULL);
	ck_assert_msg(r.status == 0, "compare --plot: %s", r.err);
	char *img = read_text(png);
	ck_assert_int_eq(memcmp(img, "\x89PNG", 4), 0);
	free(img);
	unlink(png);
	done(&r);
	/* what the plot draws: times over the fastest, in the two panels (an
	 * SVG keeps its text readable) */
	char svg[256];
	snprintf(svg, sizeof svg, "%s/t.svg", dir);
	r = run(ARGS("compare", "-n", "1..20", "-p", "1024x1024", "-o", "/dev/null", "--plot", svg),
	        NULL);
	ck_assert_msg(r.status == 0, "compare --plot: %s", r.err);
	img = read_text(svg);
	ck_assert_ptr_nonnull(strstr(img, "over the fastest at each N"));
	ck_assert_ptr_nonnull(strstr(img, "at most 4 partners for every rank in every stage"));
	ck_assert_ptr_nonnull(strstr(img, "more than 4 partners for some rank in some stage"));
	ck_assert_ptr_nonnull(strstr(img, "time / fastest"));
	free(img);
	unlink(svg);
	done(&r);
	/* one family alone is one panel */
	r = run(ARGS("compare", "-n", "1..20", "-p", "64", "-a", "2-3-swap,tree", "-o", "/dev/null",
	             "--plot", svg),
	        NULL);
	ck_assert_msg(r.status == 0, "compare --plot: %s", r.err);
	img = read_text(svg);
	ck_assert_ptr_nonnull(strstr(img, "at most 4 partners"));
	ck_assert_ptr_null(strstr(img, "more than 4 partners"));
	free(img);
	unlink(svg);
	rmdir(dir);
	done(&r);
	bad(ARGS("compare", "-n", "5..2", "-p", "64"), NULL, "empty (5 > 2)");
	bad(ARGS("compare", "-n", "1..", "-p", "64"), NULL, "not a range");
	bad(ARGS("compare", "-n", "6", "-p", "64", "-a", "binary-swap"), NULL, "power-of-two");
	bad(ARGS("compare", "-n", "6", "-p", "64", "-a", "quad-swap"), NULL, "unknown algorithm");
	bad(ARGS("compare", "-n", "6", "-p", "64", "--plot", "x.jpg"), NULL, "must end in .png or .svg");
	bad(ARGS("compare", "-n", "6", "-p", "64", "--format", "xml"), NULL, "neither table nor tsv");
	bad(ARGS("compare", "-p", "64"), NULL, "-n LIST is required");
}
END_TEST

/* The first number after `key` in text. */
static double number_after(const char *text, const char *key)
{
	const char *q = strstr(text, key);
	ck_assert_msg(q, "no '%s' in: %s", key, text);
	return strtod(q + strlen(key), NULL);
}

/* The simulated time where the user chooses: -a auto --platform ranks by
 * it, compare and sweep print it, and every one of them is what `compsched
 * time` says of that schedule. */
START_TEST(on_a_platform)
{
	/* compsched time's free-running makespan of 2-3 swap, N = 8 */
	struct run r = run(ARGS("time", "-a", "2-3-swap", "-n", "8", "-p", "1024x1024",
	                        "--platform", "xt4"),
	                   NULL);
	ck_assert_int_eq(r.status, 0);
	const double t23 = number_after(r.out, "makespan: free running ");
	done(&r);
	r = run(ARGS("sweep", "-a", "2-3-swap", "-n", "7..8", "-p", "1024x1024", "--platform", "xt4"),
	        NULL);
	ck_assert_msg(r.status == 0, "%s", r.err);
	ck_assert_ptr_nonnull(strstr(r.out, "\tt_comp_rank\tt_sim\tt_bound\n"));
	const char *row8 = strstr(r.out, "\n2-3-swap\t8\t");
	ck_assert_ptr_nonnull(row8);
	const char *last = strrchr(row8, '\t'); /* the row is the last line: t_bound */
	const double bound8 = strtod(last + 1, NULL);
	const char *tsim = last - 1;
	while (*tsim != '\t')
		tsim--;
	/* time prints 6 decimals, sweep 6 significant digits */
	ck_assert_double_eq_tol(strtod(tsim + 1, NULL), t23, 1e-6);
	ck_assert(bound8 > 0 && bound8 <= t23 * (1 + 1e-5));
	done(&r);
	/* compare: the column, and `*` on the fastest by it */
	r = run(ARGS("compare", "-n", "64", "-p", "1024x1024", "--platform", "xt4", "--format", "tsv",
	             "-a", "2-3-swap,direct-send,radix-k", "--all"),
	        NULL);
	ck_assert_msg(r.status == 0, "%s", r.err);
	ck_assert_ptr_nonnull(strstr(r.out, "\tt_comp\tsimulated\tbound\tfastest\tbinding\n"));
	double best = INFINITY, marked = -1;
	for (const char *q = strchr(r.out, '\n') + 1; *q; q = strchr(q, '\n') + 1) {
		const char *end = strchr(q, '\n');
		/* binding, last: the bound's term in words */
		while (end[-1] != '\t')
			end--;
		REQUIRE(end[0] != '\t' && strchr(end, '\n') - end > 8, "a row without its binding");
		end--;
		const char *f = end - 1; /* fastest */
		const char *t = f - 2; /* the bound's last digit */
		while (*t != '\t')
			t--;
		const double bound = strtod(t + 1, NULL);
		t--;
		while (*t != '\t')
			t--;
		const double sim = strtod(t + 1, NULL);
		ck_assert(bound > 0 && bound <= sim * (1 + 1e-5));
		best = sim < best ? sim : best;
		if (*f == '1')
			marked = sim;
	}
	ck_assert(marked == best);
	done(&r);
	/* -a auto --platform: the candidates by simulated time, equation 10 beside */
	r = run(ARGS("cost", "-a", "auto", "-n", "64", "-p", "1024x1024", "--platform", "xt4",
	             "--explain"),
	        NULL);
	ck_assert_msg(r.status == 0, "%s", r.err);
	ck_assert_ptr_nonnull(strstr(r.out, "T_comp (s)  simulated (s)\n"));
	ck_assert_ptr_nonnull(strstr(r.out, "s on the platform (equation 10: "));
	double prev = 0;
	int rows = 0;
	/* the numbered rows (the pruned and skipped, "-", come after them) */
	for (const char *q = strstr(r.out, "\n   1  "); q && q[1] == ' ' && q[4] != '-';
	     q = strchr(q + 1, '\n')) {
		const char *end = strchr(q + 1, '\n');
		const char *t = end;
		while (t[-1] != ' ')
			t--;
		const double sim = strtod(t, NULL);
		ck_assert_msg(sim >= prev, "candidates out of order at %.17g", sim);
		prev = sim;
		rows++;
	}
	ck_assert_int_ge(rows, 6);
	/* what is not timed says why */
	ck_assert_ptr_nonnull(strstr(r.out, "pruned: lower bound "));
	/* direct send: fastest by equation 10 at N = 64, not on the torus */
	ck_assert_ptr_null(strstr(r.out, "auto: chose direct-send"));
	done(&r);
	r = run(ARGS("cost", "-a", "auto", "-n", "64", "-p", "1024x1024"), NULL);
	ck_assert_ptr_nonnull(strstr(r.out, "auto: chose direct-send"));
	done(&r);
}
END_TEST

/* compare on a platform times from the lowest bound up and leaves out the
 * rows whose bound is above the fastest time: the `*` is the one timing
 * every row gives, and every row left out is bounded above it. */
START_TEST(compare_prunes)
{
	static const char *const platforms[] = {"xt4", "fat-tree", "bgp"};
	for (size_t pi = 0; pi < 3; pi++) {
		struct run all = run(ARGS("compare", "-n", "7,64,100,256,512", "-p", "512x512",
		                          "--platform", platforms[pi], "--format", "tsv", "--all"),
		                     NULL);
		struct run some = run(ARGS("compare", "-n", "7,64,100,256,512", "-p", "512x512",
		                           "--platform", platforms[pi], "--format", "tsv"),
		                      NULL);
		ck_assert_msg(all.status == 0 && some.status == 0, "%s%s", all.err, some.err);
		int pruned = 0;
		for (const char *a = strchr(all.out, '\n') + 1, *b = strchr(some.out, '\n') + 1; *a;
		     a = strchr(a, '\n') + 1, b = strchr(b, '\n') + 1) {
			REQUIRE(*b, "%s: fewer rows pruned than timed", platforms[pi]);
			/* fields: 1 ranks, 2 algorithm, ..., 10 simulated, 11 bound,
			 * 12 fastest */
			char fa[16][64], fb[16][64];
			for (int k = 0, ia = 0, ib = 0; k < 12; k++) {
				int la = (int)strcspn(a + ia, "\t\n"), lb = (int)strcspn(b + ib, "\t\n");
				snprintf(fa[k], sizeof fa[k], "%.*s", la, a + ia);
				snprintf(fb[k], sizeof fb[k], "%.*s", lb, b + ib);
				ia += la + 1;
				ib += lb + 1;
			}
			REQUIRE(strcmp(fa[1], fb[1]) == 0 && strcmp(fa[0], fb[0]) == 0, "row order");
			REQUIRE(strcmp(fa[11], fb[11]) == 0, "%s N=%s %s: fastest %s with --all, %s without",
			        platforms[pi], fa[0], fa[1], fa[11], fb[11]);
			REQUIRE(strcmp(fa[10], fb[10]) == 0, "the bound moved");
			if (strcmp(fb[9], "-") == 0 && strcmp(fa[9], "-") != 0) {
				/* pruned: its bound is above the fastest of its N, which
				 * --all timed below its own time */
				pruned++;
				REQUIRE(strtod(fa[10], NULL) <= strtod(fa[9], NULL) * (1 + 1e-5), "bound");
			} else {
				REQUIRE(strcmp(fa[9], fb[9]) == 0, "%s N=%s %s: %s timed, %s", platforms[pi],
				        fa[0], fa[1], fa[9], fb[9]);
			}
		}
		REQUIRE(pruned > 0, "%s: nothing pruned", platforms[pi]);
		done(&all);
		done(&some);
	}
}
END_TEST

/* The flow engine's budget in the tools: `time` past it prints the bounds
 * and where the engine stopped, `compare` keeps the row's bound and marks
 * it, --force and --max-visits 0 lift it. */
START_TEST(engine_budget)
{
	struct run t = run(ARGS("time", "-a", "radix-k", "-n", "64", "-p", "4096x1", "--platform",
	                        "dragonfly", "--max-visits", "500"),
	                   NULL);
	ck_assert_msg(t.status == 0, "%s", t.err);
	REQUIRE(strstr(t.out, "not timed: the flow engine stopped at its budget") &&
	            strstr(t.out, "lower bound (free running)") && !strstr(t.out, "makespan:") &&
	            strstr(t.out, "every message is shared here: --set unshared_bytes=B"),
	        "%s", t.out);
	done(&t);
	/* with unshared_bytes set, no such hint */
	t = run(ARGS("time", "-a", "radix-k", "-n", "64", "-p", "4096x1", "--platform", "dragonfly",
	             "--max-visits", "500", "--set", "unshared_bytes=8"),
	        NULL);
	REQUIRE(t.status == 0 && strstr(t.out, "not timed: the flow engine stopped") &&
	            !strstr(t.out, "every message is shared"),
	        "%s%s", t.out, t.err);
	done(&t);
	t = run(ARGS("time", "-a", "radix-k", "-n", "64", "-p", "4096x1", "--platform", "dragonfly",
	             "--max-visits", "500", "--force"),
	        NULL);
	ck_assert_msg(t.status == 0 && strstr(t.out, "makespan: free running"), "%s%s", t.out, t.err);
	done(&t);
	struct run c = run(ARGS("compare", "-a", "radix-k,tree", "-n", "64", "-p", "4096x1",
	                        "--platform", "dragonfly", "--max-visits", "500"),
	                   NULL);
	ck_assert_msg(c.status == 0, "%s", c.err);
	const char *rk = strstr(c.out, "radix-k"), *tr = strstr(c.out, "*tree");
	REQUIRE(rk && tr && strstr(rk, "not timed, lower bound") &&
	            strstr(rk, "the engine stopped at its budget") < tr,
	        "%s", c.out);
	done(&c);
	/* sweep: the row's t_sim - past the budget, its bound kept; --force
	 * times it */
	struct run w = run(ARGS("sweep", "-a", "radix-k", "-n", "64..64", "-p", "4096", "--platform",
	                        "dragonfly", "--max-visits", "500"),
	                   NULL);
	ck_assert_msg(w.status == 0, "%s", w.err);
	const char *row = strstr(w.out, "\nradix-k\t64\t");
	REQUIRE(row && strstr(row, "\t-\t") && strtod(strrchr(row, '\t') + 1, NULL) > 0, "%s", w.out);
	done(&w);
	w = run(ARGS("sweep", "-a", "radix-k", "-n", "64..64", "-p", "4096", "--platform", "dragonfly",
	             "--max-visits", "500", "--force"),
	        NULL);
	ck_assert_msg(w.status == 0, "%s", w.err);
	row = strstr(w.out, "\nradix-k\t64\t");
	REQUIRE(row && !strstr(row, "\t-\t"), "%s", w.out);
	done(&w);
	/* a budget between the free run's visits and the lockstep run's: the
	 * free run shown, the lockstep one said to have stopped */
	struct run f = run(ARGS("time", "-a", "2-3-swap", "-n", "100", "-p", "65536x1", "--platform",
	                        "xt4", "--single"),
	                   NULL);
	struct run l = run(ARGS("time", "-a", "2-3-swap", "-n", "100", "-p", "65536x1", "--platform",
	                        "xt4", "--single", "--lockstep"),
	                   NULL);
	ck_assert_msg(f.status == 0 && l.status == 0, "%s%s", f.err, l.err);
	const double fv = number_after(f.out, "rate recomputations, "),
	             lv = number_after(l.out, "rate recomputations, ");
	REQUIRE(lv > fv, "lockstep %g visits, free %g: the case needs more in lockstep", lv, fv);
	char budget[32];
	snprintf(budget, sizeof budget, "%.0f", (fv + lv) / 2);
	t = run(ARGS("time", "-a", "2-3-swap", "-n", "100", "-p", "65536x1", "--platform", "xt4",
	             "--max-visits", budget),
	        NULL);
	REQUIRE(t.status == 0 && strstr(t.out, "makespan: free running ") &&
	            strstr(t.out, "lockstep not timed: the flow engine stopped at its budget"),
	        "%s%s", t.out, t.err);
	REQUIRE(number_after(t.out, "makespan: free running ") ==
	            number_after(f.out, "makespan: free running "),
	        "%s", t.out);
	done(&t);
	/* the same with the lockstep run shown: it stops, its bounds are
	 * printed, and the free run that ended is not hidden behind them */
	t = run(ARGS("time", "-a", "2-3-swap", "-n", "100", "-p", "65536x1", "--platform", "xt4",
	             "--max-visits", budget, "--lockstep"),
	        NULL);
	REQUIRE(t.status == 0 && strstr(t.out, "lockstep not timed: the flow engine stopped") &&
	            strstr(t.out, "lower bound (lockstep)") && !strstr(t.out, "busiest link"),
	        "%s%s", t.out, t.err);
	REQUIRE(number_after(t.out, "makespan: free running ") ==
	            number_after(f.out, "makespan: free running "),
	        "%s", t.out);
	done(&t);
	done(&f);
	done(&l);
	/* -a auto: radix-k's factorings and direct send stop at half radix-k
	 * 8,8's visits, the others are timed; --explain says which stopped, and
	 * that a bound below the choice leaves it unproven */
	struct run a = run(ARGS("plan", "-a", "auto", "-n", "64", "-p", "4096x1", "--platform",
	                        "dragonfly", "--explain", "--max-visits", "544", "-o", "/dev/null"),
	                   NULL);
	ck_assert_msg(a.status == 0, "%s", a.err);
	REQUIRE(strstr(a.err, "radix-k                  8,8") &&
	            strstr(strstr(a.err, "radix-k                  8,8"),
	                   "not timed (the engine stopped at its budget), lower bound") &&
	            strstr(a.err, "auto: chose 2-3-swap") &&
	            strstr(a.err, ", 6 stopped at the engine's budget") &&
	            strstr(a.err, "is below the choice: not proven the fastest"),
	        "%s", a.err);
	done(&a);
	/* every candidate stopped: the least lower bound chooses, and the file
	 * says so (radix-k 8,8's bound, 6.38976 us, is the least) */
	char out[] = "/tmp/cs-auto-XXXXXX";
	ck_assert(close(mkstemp(out)) == 0);
	a = run(ARGS("plan", "-a", "auto", "-n", "64", "-p", "4096x1", "--platform", "dragonfly",
	             "--max-visits", "10", "-o", out),
	        NULL);
	REQUIRE(a.status == 0 &&
	            strstr(a.err, "auto: chose radix-k (k = 8,8) by the least lower bound, 6.38976e-06 "
	                          "s, none of the candidates timed") &&
	            strstr(a.err, "14 stopped at the engine's budget"),
	        "%s%s", a.out, a.err);
	done(&a);
	char *text = read_text(out);
	REQUIRE(strstr(text, "\"auto\": {\"by\": \"lower bound\", \"platform\": \"dragonfly\"") &&
	            strstr(text, "\"time\": 6.38976e-06") && !strstr(text, "runner_up"),
	        "%.400s", strstr(text, "\"parameters\""));
	free(text);
	struct run v = run(ARGS("validate", out), NULL);
	ck_assert_msg(v.status == 0, "%s", v.err);
	done(&v);
	unlink(out);
	a = run(ARGS("plan", "-a", "auto", "-n", "64", "-p", "4096x1", "--platform", "dragonfly",
	             "--explain", "--max-visits", "0", "-o", "/dev/null"),
	        NULL);
	REQUIRE(a.status == 0 && strstr(a.err, "auto: chose radix-k (k = 32,2)") &&
	            !strstr(a.err, "budget"),
	        "%s%s", a.out, a.err);
	done(&a);
	c = run(ARGS("compare", "-a", "radix-k,tree", "-n", "64", "-p", "4096x1", "--platform",
	             "dragonfly", "--max-visits", "0"),
	        NULL);
	ck_assert_msg(c.status == 0 && strstr(c.out, "*radix-k") && !strstr(c.out, "budget"), "%s%s",
	              c.out, c.err);
	done(&c);
}
END_TEST

/* docs/bad-input.md, row by row: the table users read is the one tested. */
static void npy_variant(const char *root, const char *name, const char *from, const char *to,
                        long cut)
{
	char dir[512], path[600];
	snprintf(dir, sizeof dir, "%s/%s", root, name);
	ck_assert_int_eq(mkdir(dir, 0755), 0);
	float px[32];
	for (int i = 0; i < 32; i++)
		px[i] = i % 4 == 3 ? 0.5f : 0.25f;
	for (int r = 0; r < 2; r++) {
		if (r == 1 && strcmp(name, "missing") == 0)
			continue;
		char *buf = NULL;
		size_t len = 0;
		FILE *m = open_memstream(&buf, &len);
		ck_assert_int_eq(cs_npy_write(m, px, 4, 2, NULL), CS_OK);
		fclose(m);
		if (r == 1 && from) /* the header is text after 10 bytes of magic and length */
			for (size_t i = 10; i + strlen(from) <= len; i++)
				if (memcmp(buf + i, from, strlen(from)) == 0) {
					memcpy(buf + i, to, strlen(to));
					break;
				}
		if (r == 1)
			len -= (size_t)cut;
		snprintf(path, sizeof path, "%s/%d.npy", dir, r);
		FILE *f = fopen(path, "wb");
		ck_assert_ptr_nonnull(f);
		ck_assert_uint_eq(fwrite(buf, 1, len, f), len);
		fclose(f);
		free(buf);
	}
}

/* the text between the first pair of backticks in cell, or NULL */
static char *backticked(const char *cell, const char **rest)
{
	const char *a = strchr(cell, '`');
	const char *b = a ? strchr(a + 1, '`') : NULL;
	if (!b)
		return NULL;
	*rest = b + 1;
	return strndup(a + 1, (size_t)(b - a - 1));
}

START_TEST(bad_input_table)
{
	char path[512];
	snprintf(path, sizeof path, "%s/docs/bad-input.md", source_dir());
	char *doc = read_text(path), *gold = golden(5);
	char root[] = "/tmp/cs-bad-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(root));
	npy_variant(root, "dtype", "'<f4'", "'>f4'", 0);
	npy_variant(root, "shape", "(2, 4, 4)", "(2, 4, 3)", 0);
	npy_variant(root, "size", "(2, 4, 4)", "(4, 2, 4)", 0);
	npy_variant(root, "short", NULL, NULL, 20);
	npy_variant(root, "missing", NULL, NULL, 0);
	int rows = 0;
	char *save = NULL;
	bool in_table = false;
	for (char *line = strtok_r(doc, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
		if (strncmp(line, "|---", 4) == 0) {
			in_table = true;
			continue;
		}
		if (!in_table || line[0] != '|')
			continue;
		/* | what | `command` | stdin | `message` | */
		char *cells[4] = {0};
		char *p = line + 1;
		for (int c = 0; c < 4 && p; c++) {
			char *bar = strchr(p, '|');
			if (bar)
				*bar = '\0';
			cells[c] = p;
			p = bar ? bar + 1 : NULL;
		}
		ck_assert_ptr_nonnull(cells[3]);
		const char *rest;
		char *command = backticked(cells[1], &rest), *want = backticked(cells[3], &rest);
		ck_assert_msg(command && want, "row '%s' lacks a command or a message", cells[0]);
		/* standard input: none, empty, literal, or the golden file edited */
		char *input = NULL;
		if (strstr(cells[2], "(empty)")) {
			input = strdup("");
		} else if (strstr(cells[2], "golden:")) {
			const char *r2;
			char *from = backticked(cells[2], &r2), *to = from ? backticked(r2, &r2) : NULL;
			ck_assert(from && to);
			char *at = strstr(gold, from);
			ck_assert_msg(at != NULL, "'%s' is not in the golden schedule", from);
			input = malloc(strlen(gold) + strlen(to) + 1);
			sprintf(input, "%.*s%s%s", (int)(at - gold), gold, to, at + strlen(from));
			free(from);
			free(to);
		} else {
			const char *r2;
			input = backticked(cells[2], &r2);
		}
		/* the argv: words after "compsched", IMAGES/ replaced by the fixtures */
		const char *argv[32] = {0};
		char *words[32] = {0};
		int n = 0;
		char *wsave = NULL;
		for (char *w = strtok_r(command, " ", &wsave); w; w = strtok_r(NULL, " ", &wsave)) {
			if (n == 0 && strcmp(w, "compsched") == 0)
				continue;
			ck_assert_int_lt(n, 31);
			char *src = strstr(w, "SRC/");
			if (strncmp(w, "IMAGES/", 7) == 0) {
				words[n] = malloc(strlen(root) + strlen(w));
				sprintf(words[n], "%s/%s", root, w + 7);
			} else if (src) { /* a file of the source tree */
				words[n] = malloc(strlen(source_dir()) + strlen(w) + 1);
				sprintf(words[n], "%.*s%s/%s", (int)(src - w), w, source_dir(), src + 4);
			} else {
				words[n] = strdup(w);
			}
			argv[n] = words[n];
			n++;
		}
		bad(argv, input, want);
		/* an -o target is not left behind */
		for (int i = 0; i + 1 < n; i++)
			if (strcmp(argv[i], "-o") == 0 || strcmp(argv[i], "--plot") == 0)
				ck_assert_int_ne(access(argv[i + 1], F_OK), 0);
		for (int i = 0; i < n; i++)
			free(words[i]);
		free(input);
		free(command);
		free(want);
		rows++;
	}
	ck_assert_int_ge(rows, 25);
	static const char *const dirs[] = {"dtype", "shape", "size", "short", "missing"};
	for (size_t d = 0; d < 5; d++)
		for (int r = 0; r < 2; r++) {
			snprintf(path, sizeof path, "%s/%s/%d.npy", root, dirs[d], r);
			unlink(path);
			if (r == 1) {
				snprintf(path, sizeof path, "%s/%s", root, dirs[d]);
				rmdir(path);
			}
		}
	rmdir(root);
	free(gold);
	free(doc);
}
END_TEST

/* COMPSCHED_MAX_MEMORY: what would not fit is refused up front, naming
 * what it would need and the limit. */
START_TEST(memory_limits)
{
	ck_assert_int_eq(setenv("COMPSCHED_MAX_MEMORY", "64M", 1), 0);
	/* direct send at N = 4096: 16.8 million messages */
	bad(ARGS("plan", "-a", "direct-send", "-n", "4096", "-p", "64", "-o", "/tmp/cs-never.json"),
	    NULL, "planning direct-send for 4096 ranks would need about");
	ck_assert_int_ne(access("/tmp/cs-never.json", F_OK), 0);
	bad(ARGS("sweep", "-a", "radix-k", "-n", "4093", "-p", "64"), NULL,
	    "beyond the limit of 64 MiB (set COMPSCHED_MAX_MEMORY");
	bad(ARGS("compare", "-n", "4096", "-p", "64", "-a", "direct-send"), NULL,
	    "(up to 16773120 messages)");
	bad(ARGS("simulate", "-a", "2-3-swap", "-n", "2", "-p", "4096x4096"), NULL,
	    "simulating this image would need about 320 MiB");
	/* a schedule file is sized before cJSON builds its tree */
	char path[512];
	snprintf(path, sizeof path, "%s/schedules/2-3-swap-n9-1024x1024.json", source_dir());
	ck_assert_int_eq(setenv("COMPSCHED_MAX_MEMORY", "4K", 1), 0);
	bad(ARGS("validate", path), NULL, "would need about");
	/* a limit that is not a size is bad input too */
	ck_assert_int_eq(setenv("COMPSCHED_MAX_MEMORY", "lots", 1), 0);
	bad(ARGS("plan", "-a", "2-3-swap", "-n", "4", "-p", "64"), NULL,
	    "COMPSCHED_MAX_MEMORY: 'lots' is not a size");
	/* what fits still runs */
	ck_assert_int_eq(setenv("COMPSCHED_MAX_MEMORY", "64M", 1), 0);
	struct run r = run(ARGS("cost", "-a", "2-3-swap", "-n", "4096", "-p", "64"), NULL);
	ck_assert_int_eq(r.status, 0);
	done(&r);
	unsetenv("COMPSCHED_MAX_MEMORY");
}
END_TEST


/* Help that cannot drift: the main help lists the commands (it is made
 * from the dispatcher's table); each one answers --help with its usage;
 * every command the README's Commands section runs is listed. */
START_TEST(every_command_has_help)
{
	struct run r = run(ARGS("--help"), NULL);
	ck_assert_int_eq(r.status, 0);
	const char *p = strstr(r.out, "Commands:\n");
	ck_assert_ptr_nonnull(p);
	p += strlen("Commands:\n");
	char names[32][32];
	size_t n = 0;
	while (p[0] == ' ' && p[1] == ' ' && n < 32) {
		ck_assert_int_eq(sscanf(p, "%31s", names[n]), 1);
		n++;
		p = strchr(p, '\n') + 1;
	}
	REQUIRE_I(n, >=, 12);
	/* compsched(1), written from the same help at build time: a section a
	 * command, every option of its help an entry there */
	char *page = man_page("compsched.1");
	for (size_t i = 0; i < n; i++) {
		struct run h = run(ARGS(names[i], "--help"), NULL);
		REQUIRE(h.status == 0, "%s --help: status %d", names[i], h.status);
		char want[64];
		snprintf(want, sizeof want, "usage: compsched %.31s", names[i]);
		REQUIRE(strncmp(h.out, want, strlen(want)) == 0, "%s --help begins '%.40s'", names[i],
		        h.out);
		ck_assert_str_eq(h.err, "");
		char head[64];
		snprintf(head, sizeof head, ".SH \"COMPSCHED ");
		for (const char *c = names[i]; *c; c++)
			snprintf(head + strlen(head), sizeof head - strlen(head), "%s",
			         *c == '-' ? "\\-" : (char[]){(char)toupper((unsigned char)*c), 0});
		REQUIRE(strstr(page, head) != NULL, "compsched.1 has no section %s\"", head);
		options_in_page(h.out, page, names[i]);
		done(&h);
	}
	free(page);
	done(&r);
	/* the README's commands */
	char path[512];
	snprintf(path, sizeof path, "%s/README.md", source_dir());
	char *readme = read_text(path);
	for (const char *q = strstr(readme, "    compsched "); q; q = strstr(q + 1, "    compsched ")) {
		char name[32];
		if (sscanf(q, " compsched %31[a-z]", name) != 1)
			continue;
		bool listed = false;
		for (size_t i = 0; i < n && !listed; i++)
			listed = strcmp(names[i], name) == 0;
		REQUIRE(listed, "the README runs 'compsched %s', which --help does not list", name);
	}
	free(readme);
	bad(ARGS("frobnicate"), NULL, "unknown command 'frobnicate'; see --help");
	/* compsched-platform(5): every field `platform --fields` lists, an entry */
	struct run fl = run(ARGS("platform", "--fields"), NULL);
	ck_assert_int_eq(fl.status, 0);
	page = man_page("compsched-platform.5");
	int fields = 0;
	for (const char *l = strchr(fl.out, '\n') + 1; *l; l = strchr(l, '\n') + 1, fields++) {
		char key[64], want[160];
		ck_assert_int_eq(sscanf(l, "%63[^\t]", key), 1);
		char esc[128];
		roff_escape(key, strlen(key), esc, sizeof esc);
		snprintf(want, sizeof want, "\n.B %s\n", esc);
		REQUIRE(strstr(page, want) != NULL, "compsched-platform.5 lacks the field %s", key);
	}
	REQUIRE_I(fields, ==, (int)cs_platform_field_count());
	free(page);
	done(&fl);
}
END_TEST


/* N = 1 and P = 1: every figure is 0 or 1 there, and a ratio of two zeros
 * must not come out as "nan" (issue 15: "next binary-swap at 0 s (-nan%)") */
START_TEST(no_nan_at_one_rank_and_pixel)
{
	const char *const *cmds[] = {
		ARGS("plan", "-a", "auto", "-n", "1", "-p", "1", "-o", "/dev/null"),
		ARGS("plan", "-a", "auto", "-n", "1", "-p", "7", "-o", "/dev/null"),
		ARGS("cost", "-a", "auto", "-n", "1", "-p", "1", "--explain"),
		ARGS("cost", "-a", "2-3-swap", "-n", "1", "-p", "1"),
		ARGS("cost", "-a", "2-3-swap", "-n", "1", "-p", "1", "--rank", "0"),
		ARGS("cost", "-a", "direct-send", "-n", "2", "-p", "1"),
		ARGS("sweep", "-a", "2-3-swap,direct-send,radix-k", "-n", "1..2", "-p", "1", "--summary"),
		ARGS("compare", "-n", "1,2", "-p", "1"),
		ARGS("simulate", "-a", "2-3-swap", "-n", "1", "-p", "1x1"),
		ARGS("simulate", "-a", "binary-swap", "-n", "2", "-p", "1x1"),
		ARGS("time", "-a", "2-3-swap", "-n", "1", "-p", "1", "--platform", "crossbar"),
		ARGS("time", "-a", "direct-send", "-n", "2", "-p", "1", "--platform", "xt4"),
		ARGS("plan", "-a", "auto", "-n", "2", "-p", "1", "--platform", "here", "-o", "/dev/null"),
	};
	for (size_t i = 0; i < sizeof cmds / sizeof cmds[0]; i++) {
		struct run r = run(cmds[i], NULL);
		REQUIRE(r.status == 0, "%s %s: status %d: %s", cmds[i][0], cmds[i][2], r.status, r.err);
		for (char *c = r.out; *c; c++)
			*c = (char)tolower((unsigned char)*c);
		for (char *c = r.err; *c; c++)
			*c = (char)tolower((unsigned char)*c);
		REQUIRE(!strstr(r.out, "nan") && !strstr(r.err, "nan"), "%s %s %s: a NaN in '%s%s'",
		        cmds[i][0], cmds[i][1], cmds[i][2], r.out, r.err);
		done(&r);
	}
}
END_TEST


/* The folders that hold the project's C sources, and a walk over their
 * .c files (and .h files, with headers) calling fn with the folder and the
 * file's name. */
static const char *const source_dirs[] = {"core",    "planner", "kernel", "simulator",    "cli",
                                          "network", "diagram", "mpi",    "programs/mpi", "simgrid",
                                          "otf2"};

static void each_source(bool headers, void (*fn)(const char *dir, const char *name, void *ctx),
                        void *ctx)
{
	char path[512];
	for (size_t d = 0; d < sizeof source_dirs / sizeof source_dirs[0]; d++) {
		snprintf(path, sizeof path, "%s/%s", source_dir(), source_dirs[d]);
		DIR *dir = opendir(path);
		ck_assert_msg(dir != NULL, "%s", path);
		for (struct dirent *e; (e = readdir(dir));) {
			const size_t len = strlen(e->d_name);
			if (len >= 3 && (strcmp(e->d_name + len - 2, ".c") == 0 ||
			                 (headers && strcmp(e->d_name + len - 2, ".h") == 0)))
				fn(source_dirs[d], e->d_name, ctx);
		}
		closedir(dir);
	}
}

static void named_in_layout(const char *dir, const char *name, void *layout)
{
	REQUIRE(strstr(layout, name) != NULL, "README's Layout does not name %s/%s", dir, name);
}

/* The README's Layout section names every source file there is, so it
 * cannot fall behind the tree. */
START_TEST(layout_names_every_file)
{
	char path[512];
	snprintf(path, sizeof path, "%s/README.md", source_dir());
	char *readme = read_text(path);
	char *start = strstr(readme, "\n## Layout\n");
	ck_assert_ptr_nonnull(start);
	char *end = strstr(start + 1, "\n## ");
	if (end)
		*end = '\0';
	each_source(false, named_in_layout, start);
	free(readme);
}
END_TEST

/* Which layers may include each private header (the layer of a folder is
 * its name; mpi/ is "mpi-lib", programs/mpi/ "mpi-program"). */
static const struct {
	const char *header, *layers;
} include_rules[] = {
	{"core.h", " core planner kernel simulator network simgrid diagram mpi-lib "},
	{"internal.h", " planner "},
	{"algorithm.h", " planner "},
	{"jsonpull.h", " planner "},
	{"planner_tier.h", " planner simulator network "},
	{"kernel.h", " kernel simulator network mpi-lib "},
	{"layers.h", " simulator "},
	{"bricks.h", " simulator "},
	{"hash.h", " simulator "},
	{"bound.h", " simulator "},
	{"traffic.h", " simulator "},
	{"net.h", " network simgrid "},
	{"sg_comm.h", " simgrid "},
	{"run.h", " network "},
	{"private.h", " mpi-lib "},
	{"compsched_mpi.h", " mpi-program "},
	{"cli.h", " cli mpi-program "},
	{"plan.h", " cli "},
	{"scene.h", " cli "},
	{"output.h", " cli mpi-program "},
	{"cs_otf2.h", " cli otf2 "},
};

static void includes_allowed(const char *dir, const char *name, void *unused)
{
	(void)unused;
	char layer[64], path[1024];
	snprintf(layer, sizeof layer, " %s ",
	         strcmp(dir, "mpi") == 0            ? "mpi-lib"
	         : strcmp(dir, "programs/mpi") == 0 ? "mpi-program"
	                                            : dir);
	snprintf(path, sizeof path, "%s/%s/%s", source_dir(), dir, name);
	char *text = read_text(path);
	const size_t nrules = sizeof include_rules / sizeof include_rules[0];
	for (const char *p = text; (p = strstr(p, "#include \"")); p++) {
		const char *h = p + strlen("#include \""), *q = strchr(h, '"');
		ck_assert_ptr_nonnull(q);
		size_t r = 0;
		while (r < nrules && !(strlen(include_rules[r].header) == (size_t)(q - h) &&
		                       strncmp(include_rules[r].header, h, (size_t)(q - h)) == 0))
			r++;
		REQUIRE(r < nrules, "%s/%s includes \"%.*s\", which no rule names", dir, name,
		        (int)(q - h), h);
		REQUIRE(strstr(include_rules[r].layers, layer) != NULL, "%s/%s includes %s, private to%s",
		        dir, name, include_rules[r].header, include_rules[r].layers);
	}
	free(text);
}

/* Each private header is included by its own layer and the layers that
 * README's Layout says may use it, and by nobody else: the planner's
 * struct (internal.h) by the planner, its offer to the layers above
 * (planner_tier.h) by those, the kernel by its callers, and so on; the
 * programs (cli/, programs/mpi/) by nothing private at all. */
START_TEST(private_headers_stay_in_their_layers)
{
	each_source(true, includes_allowed, NULL);
}
END_TEST

int main(void)
{
	Suite *suite = suite_create("cli");
	TCase *tc = tcase_create("cli");
	tcase_set_timeout(tc, 120);
	tcase_add_test(tc, plan_prints_the_golden_schedule);
	tcase_add_test(tc, plan_writes_whole_files);
	tcase_add_test(tc, dev_null_stays_a_device);
	tcase_add_test(tc, bad_input_exits_2_with_one_line);
	tcase_add_test(tc, validate_names_the_field);
	tcase_add_test(tc, sweep_columns);
	tcase_add_test(tc, cost_table);
	tcase_add_test(tc, rank_slices);
	tcase_add_test(tc, help_everywhere);
	tcase_add_test(tc, simulate_writes_image_png_and_report);
	tcase_add_test(tc, simulate_bad_input);
	tcase_add_test(tc, diagrams);
	tcase_add_test(tc, reproduce_small);
	tcase_add_test(tc, auto_and_compare);
	tcase_add_test(tc, bad_input_table);
	tcase_add_test(tc, time_engine_simgrid);
	tcase_add_test(tc, on_a_platform);
	tcase_add_test(tc, compare_prunes);
	tcase_add_test(tc, engine_budget);
	tcase_add_test(tc, time_and_platform);
	tcase_add_test(tc, time_single_run);
	tcase_add_test(tc, memory_limits);
	tcase_add_test(tc, every_command_has_help);
	tcase_add_test(tc, time_trace_and_gantt);
	tcase_add_test(tc, traffic_file_and_time);
	tcase_add_test(tc, no_nan_at_one_rank_and_pixel);
	tcase_add_test(tc, layout_names_every_file);
	tcase_add_test(tc, private_headers_stay_in_their_layers);
	suite_add_tcase(suite, tc);
	return run_suite(suite);
}
