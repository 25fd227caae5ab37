/* Helpers the tool's commands share: one-line failures (exit status 2) and
 * argument parsers that report what they reject. */
#ifndef COMPSCHED_CLI_H
#define COMPSCHED_CLI_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include <compsched/compsched.h>

/* "compsched COMMAND", the prefix of every message. */
extern const char *cmd;

/* Print "cmd: message" on stderr; returns 2. */
int fail(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
/* The error's message; 2, or 1 when the machine ran out of memory. */
int fail_err(const struct cs_err *e);
int write_failed(const char *path);

bool parse_i64(const char *s, int64_t min, int64_t max, int64_t *out);
/* --max-visits V (the flow engine's budget, 0: none) into *visits: 0, or
 * fail()'s status. */
int opt_max_visits(const char *s, int64_t *visits);
bool parse_double(const char *s, double *out);

/* The options both programs take, one parser each: they put what they
 * reject in e (CS_EINVAL and one line, without the program's prefix) and
 * print nothing, so that the caller decides who speaks (compsched prints
 * it with fail_err(); compsched-mpi's rank 0 prints it once for all
 * ranks).  0, or 2 on bad input. */
/* -p: "WxH" or a pixel count (width = P, height = 1). */
int opt_pixels(const char *s, int64_t *w, int64_t *h, struct cs_err *e);
/* --seed: an integer >= 0. */
int opt_seed(const char *v, uint64_t *seed, struct cs_err *e);
/* --coverage: a fraction in (0, 1]. */
int opt_coverage(const char *v, double *out, struct cs_err *e);
/* --blank-alpha, --opaque-alpha (name without the dashes): in [0, 1]. */
int opt_alpha(const char *name, const char *v, double *out, struct cs_err *e);
/* --k: a comma list of radix-k factors, each 2..CS_MAX_RANKS, at most
 * CS_RADIX_K_MAX_FACTORS of them, into k. */
int opt_factors(const char *v, int32_t *k, size_t *nk, struct cs_err *e);
/* Which of radix-k's options were given, for algorithm: they go with
 * radix-k only, and the factors exclude a rule or a target. */
int opt_k_given(const char *algorithm, bool k, bool k_target, bool k_rule, struct cs_err *e);
/* --k-rule: minigraphics or icet. */
int opt_k_rule(const char *v, enum cs_k_rule *rule, struct cs_err *e);
/* One MODEL option's value (the c of MODEL_OPTIONS) into net. */
int opt_model(int c, const char *v, struct cs_net *net, struct cs_err *e);

/* opt_pixels() for compsched, printing what it rejects. */
int parse_pixels(const char *s, int64_t *w, int64_t *h);
/* -a ALGO,...: up to 64 known algorithm names into names (pointing into
 * *list, the caller's to free); with only_n > 0, each must also take that N.
 * Prints its message and returns 2 on bad input (then *list is NULL). */
int parse_algorithms(const char *algs, int32_t only_n, const char **names, size_t *nalg,
                     char **list);
/* -n: comma-separated rank counts and ranges A..B, in the order given;
 * *out (count entries) is the caller's to free. */
int parse_rank_list(const char *s, int32_t **out, size_t *count);
/* -n A..B (or one N): the bounds; prints its message and returns 2 on bad
 * input. */
int parse_rank_range(const char *s, int32_t *lo, int32_t *hi);
/* -n N, -p WxH|PIXELS and --order front|reverse|LIST together: prints its
 * own message and returns 2 on bad input, else 0.  *order_out is NULL for
 * the default (front) order, else N ranks the caller frees. */
int parse_plan(const char *ranks, const char *pixels, const char *order, int32_t *n, int64_t *w,
               int64_t *h, int32_t **order_out);

/* cs_plan(), or cs_plan_auto() under net for the algorithm "auto" (by the
 * simulated time on pa's platform when pa names one): then
 * the choice's one-line reason (with explain, every candidate first) goes
 * to `say` unless it is NULL.  Prints its message and returns 2 (1 when out
 * of memory) on failure. */
struct platform_args;
int plan_with(const struct cs_plan_params *p, const struct cs_net *net,
              const struct platform_args *pa, FILE *say, bool explain, cs_schedule **s);
void print_choice(FILE *f, const struct cs_choice *w, int64_t pixels, bool all);

/* The cost model's options, shared by plan, cost and compare: getopt_long
 * entries (values 'L', 'B', 'R', 'b'), their help, and the parser of one
 * value into net (0, or 2 after printing what is wrong). */
#define MODEL_OPTIONS                                                                     \
	{"latency", required_argument, NULL, 'L'}, {"bandwidth", required_argument, NULL, 'B'}, \
	{"blend-rate", required_argument, NULL, 'R'}, {"bpp", required_argument, NULL, 'b'}
#define MODEL_HELP                                                                    \
	"MODEL options (equation 10), defaults resembling the paper's Cray XT4:\n"          \
	"  --latency S      l_sendrecv, seconds per send or receive (7e-6)\n"               \
	"  --bandwidth B    B_sendrecv, bytes per second (1.6e9)\n"                         \
	"  --blend-rate B   B_blend, bytes of input pixels blended per second (1.2e9)\n"    \
	"  --bpp N          bytes per pixel (16: RGBA float32)\n"
/* opt_model() for compsched, printing what it rejects. */
int parse_model_opt(int c, const char *v, struct cs_net *net);

/* --platform and its overrides, shared by time, sweep, compare and plan
 * -a auto (cli/time.c): getopt_long entries (values PO_*), their help, the
 * parser of one value (0, or 2 after printing what is wrong), and the
 * platform they describe (cs_platform_open() then each override in order;
 * 0 or 2). */
enum { PO_PLATFORM = 300, PO_RPN, PO_MAPPING, PO_SENDORDER, PO_SET, PO_ENGINE, PO_VISITS };
#define PLATFORM_OPTIONS                                                        \
	{"platform", required_argument, NULL, PO_PLATFORM},                         \
	{"ranks-per-node", required_argument, NULL, PO_RPN},                        \
	{"mapping", required_argument, NULL, PO_MAPPING},                           \
	{"send-order", required_argument, NULL, PO_SENDORDER},                      \
	{"set", required_argument, NULL, PO_SET}, {"engine", required_argument, NULL, PO_ENGINE}, \
	{"max-visits", required_argument, NULL, PO_VISITS}
#define PLATFORM_HELP                                                                   \
	"  --platform P        a preset (xt4, fat-tree, dragonfly, frontier, aurora, bgp,\n" \
	"                      crossbar, here; see `compsched platform`) or a platform\n"   \
	"                      file (docs/network.md)\n"                                     \
	"  --engine E          flow: the built-in max-min engine (the default);\n"       \
	"                      simgrid: the same rank programs timed by SimGrid, the\n"  \
	"                      reference (builds with -Dsimgrid), 10 to 60 times\n"      \
	"                      slower: on xt4 at 1024^2 a timing of binary swap at\n"    \
	"                      N = 1024 takes 0.6 s, direct send at N = 256 3 s, at\n"   \
	"                      N = 512 21 s (its N^2 messages; BENCHMARKS.md)\n"         \
	"  --ranks-per-node R  override the platform's ranks per node\n"                  \
	"  --mapping M         linear, round-robin, random:SEED or file:PATH (slots)\n"   \
	"  --send-order O      plain (destinations in rank order) or staggered\n"         \
	"                      (rank+1, rank+2, ...)\n"                                    \
	"  --set KEY=VALUE     override any platform field\n"
#define PLATFORM_CASES                                                          \
	case PO_PLATFORM:                                                           \
	case PO_ENGINE:                                                             \
	case PO_RPN:                                                                \
	case PO_MAPPING:                                                            \
	case PO_SENDORDER:                                                          \
	case PO_VISITS:                                                             \
	case PO_SET
struct scene_args;
struct platform_args {
	/* -a auto --platform: each candidate timed at what it sends for these
	 * images (scene.h), NULL: dense */
	const struct scene_args *scene;
	const char *platform;
	enum cs_engine engine;
	/* --max-visits: the engine's budget for each timing (each command's
	 * help says what past it means); platform_visits() reads it */
	bool visits_given;
	int64_t max_visits;
	size_t nsets;
	char keys[64][64];    /* field names, copied */
	const char *values[64]; /* into argv */
};
int parse_platform_opt(int c, const char *v, struct platform_args *a);
/* The engine's budget the options give: none with force (--force), else
 * --max-visits, else CS_TIME_VISITS_LIMIT. */
int64_t platform_visits(const struct platform_args *a, bool force);
/* The platform, or *p = NULL when no --platform was given (then an
 * override is an error). */
int open_platform(const struct platform_args *a, cs_platform **p);

/* compsched reproduce's simulated figures (cli/reproduce_net.c): writes
 * their data and plots into dir and hands back their summary text (the
 * caller frees it).  0, or 2 (1 when out of memory) after printing why. */
int reproduce_network(const char *dir, int32_t hi, char **summary);

/* The memory a command may plan or load for: COMPSCHED_MAX_MEMORY (bytes,
 * or with a K, M, G or T suffix; -1 when it is set to something else), else
 * the machine's physical memory.
 * check_memory() fails (status 2, one line with both sizes) when need is
 * beyond it; check_plan() asks cs_plan_size() for a plan's bound first. */
int64_t memory_limit(void);
int check_memory(const char *what, int64_t need, const char *detail);
int check_plan(const struct cs_plan_params *p);

/* A schedule from a file (or - for stdin), or planned from -a/-n/-p/--order;
 * exactly one of the two.  Prints its message and returns 2 on bad input. */
/* Load FILE ("-": standard input) after checking its size against the
 * memory limit; 0 or the exit status. */
int load_checked(const char *file, cs_schedule **s);
int load_or_plan(const char *file, const char *algorithm, const char *ranks, const char *pixels,
                 const char *order, cs_schedule **s);
/* algorithm planned for n ranks of w x h in that visibility order (NULL:
 * rank order) with the default model; 0, or 2. */
int plan_ordered(const char *algorithm, int32_t n, int64_t w, int64_t h, const int32_t *order,
                 cs_schedule **s);

/* The sweep summary: section 5's pixel figures and Figure 7's partners. */
void print_sweep_stats(const char *algorithm, const struct cs_sweep_stats *u, int32_t lo,
                       int32_t hi, int64_t pixels);

/* The commands (one file each; compsched.c's table dispatches to them). */
int cmd_plan(int argc, char **argv);
int cmd_validate(int argc, char **argv);
int cmd_cost(int argc, char **argv);
int cmd_sweep(int argc, char **argv);
int cmd_simulate(int argc, char **argv);
int cmd_dot(int argc, char **argv);
int cmd_matrix(int argc, char **argv);
int cmd_reproduce(int argc, char **argv);
int cmd_compare(int argc, char **argv);
int cmd_time(int argc, char **argv);
int cmd_traffic(int argc, char **argv);
int cmd_platform(int argc, char **argv);

#endif
