/* Output files that appear whole or not at all: write to a temporary file
 * beside the target, rename on success, remove on failure.  "-" or NULL is
 * standard output. */
#ifndef COMPSCHED_CLI_OUTPUT_H
#define COMPSCHED_CLI_OUTPUT_H

#include <stdbool.h>
#include <stdio.h>

struct output {
	FILE *f;
	char *path; /* final name, NULL for stdout */
	char *tmp;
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

#endif
