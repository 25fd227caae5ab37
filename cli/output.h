/* Output files that appear whole or not at all: write to a temporary file
 * beside the target, rename on success, remove on failure.  "-" or NULL is
 * standard output; a device, FIFO or socket (/dev/null) is written as it
 * is. */
#ifndef COMPSCHED_CLI_OUTPUT_H
#define COMPSCHED_CLI_OUTPUT_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

struct output {
	FILE *f;
	char *path; /* final name, NULL for stdout and for a device */
	char *tmp;
	bool direct; /* a device, FIFO or socket, written in place */
};

/* On failure prints nothing; returns false with errno set. */
bool output_open(struct output *o, const char *path);
/* Flush and rename into place (or just flush stdout); false with errno. */
bool output_commit(struct output *o);
/* Drop a failed output: close and remove the temporary file. */
void output_abort(struct output *o);
/* Whether output_open(path) would succeed now, leaving nothing behind (the
 * temporary is made and removed at once): for a program that must refuse
 * an unwritable output before long work but should create its temporary
 * only when the result is ready, so that a kill in between leaves no
 * file.  False with errno. */
bool output_probe(const char *path);

/* Run `gnuplot SCRIPT` (its stdout to /dev/null).  A missing gnuplot sets
 * *missing and returns 0; a failing one prints a message and returns 2. */
int run_gnuplot(const char *script, bool *missing);

struct cs_rank_time;
struct cs_err;
/* A picture's FILE (--plot, --gantt): it must end in .png or .svg and be
 * fit for gnuplot's quotes; 0, or 2 with e's message naming `option`
 * (printed by the caller, as cli.h's option parsers). */
int opt_plot_file(const char *option, const char *file, struct cs_err *e);

/* A gnuplot picture in the making: its data and script in a private
 * temporary folder, the image under a temporary name beside FILE that
 * replaces FILE only when gnuplot succeeded (cli/gnuplot.c).  Write the
 * data to d, the script to g (its `set output` is img.tmp). */
struct plot {
	char dir[40], data[64], script[64];
	FILE *d, *g;
	struct output img;
	bool svg;
};
/* 0, or 2 when a file could not be made (said, and cleaned up). */
int plot_open(struct plot *p, const char *file);
/* Run gnuplot and put the image in place when rc is 0, else drop it;
 * clean up either way.  The outcome: 0 or 2 (said; `option` names what
 * asked for the picture when gnuplot is missing). */
int plot_finish(struct plot *p, int rc, const char *option);
struct cs_trace;
typedef struct cs_timing cs_timing;
/* --trace FILE: refused at once when FILE ends in .otf2 and the build has
 * no OTF2; 0 or 2 with e's message (cli/trace.c). */
int opt_trace(const char *path, struct cs_err *e);
/* t as FILE: trace-event JSON, or OTF2 for a .otf2 name; for the model,
 * `model` adds its counters to the JSON (cs_timing_write_trace).  0, or
 * 2 after saying why. */
int write_trace(const char *path, const struct cs_trace *t, const cs_timing *model);

/* The timeline of nstages x nranks records (stage-major, as
 * cs_timing_ranks() lays them out) drawn by gnuplot into FILE, whole or
 * not at all (cli/gantt.c); 0 or 2. */
int write_gantt(const char *file, const char *title, int32_t nranks, int32_t nstages,
                const struct cs_rank_time *ranks);

#endif
