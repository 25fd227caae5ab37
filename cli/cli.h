/* Helpers the tool's commands share: one-line failures (exit status 2) and
 * argument parsers that report what they reject. */
#ifndef COMPSCHED_CLI_H
#define COMPSCHED_CLI_H

#include <stdbool.h>
#include <stdint.h>

#include <compsched/compsched.h>

/* "compsched COMMAND", the prefix of every message. */
extern const char *cmd;

/* Print "cmd: message" on stderr; returns 2. */
int fail(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
/* The error's message; 2, or 1 when the machine ran out of memory. */
int fail_err(const struct cs_err *e);
int write_failed(const char *path);

bool parse_i64(const char *s, int64_t min, int64_t max, int64_t *out);
bool parse_double(const char *s, double *out);
/* -n N, -p WxH|PIXELS and --order front|reverse|LIST together: prints its
 * own message and returns 2 on bad input, else 0.  *order_out is NULL for
 * the default (front) order, else N ranks the caller frees. */
int parse_plan(const char *ranks, const char *pixels, const char *order, int32_t *n, int64_t *w,
               int64_t *h, int32_t **order_out);

/* A schedule from a file (or - for stdin), or planned from -a/-n/-p/--order;
 * exactly one of the two.  Prints its message and returns 2 on bad input. */
int load_or_plan(const char *file, const char *algorithm, const char *ranks, const char *pixels,
                 const char *order, cs_schedule **s);

/* The sweep summary: section 5's pixel figures and Figure 7's partners. */
void print_sweep_stats(const char *algorithm, const struct cs_sweep_stats *u, int32_t lo,
                       int32_t hi, int64_t pixels);

int cmd_simulate(int argc, char **argv);
int cmd_dot(int argc, char **argv);
int cmd_matrix(int argc, char **argv);
int cmd_reproduce(int argc, char **argv);

#endif
