/* The core, below every other layer of libcompsched: the error helper,
 * the containers and reading a stream whole (status.c, util.c), and the
 * macros that mark libcompsched's private tier.  Not installed.
 *
 * The private tier: cs__ functions the project's other libraries
 * (libcompsched-mpi, libcompsched-diagram) call in libcompsched.so.  They
 * are marked CS_PRIVATE where they are declared and listed by name in the
 * version script's COMPSCHED_PRIVATE node (libcompsched.map); everything
 * else named cs__ stays hidden.  They are not API: they change with any
 * release, so a sibling library checks cs__private_abi() against the one
 * it was built with before it calls any of them.  cs__private_abi() and
 * cs__fail() are the two fixed points: their signatures never change, so
 * that a mismatch can be found and reported. */
#ifndef COMPSCHED_CORE_H
#define COMPSCHED_CORE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <compsched/status.h>

#if defined(__GNUC__)
#define CS_PRINTF(f, a) __attribute__((format(printf, f, a)))
#else
#define CS_PRINTF(f, a)
#endif

#if defined(__GNUC__) && defined(CS_BUILDING_LIBRARY)
#define CS_PRIVATE __attribute__((visibility("default")))
#else
#define CS_PRIVATE
#endif

/* The private tier's revision: raise it with any change to a CS_PRIVATE
 * declaration or to a struct one of them takes (struct cs_runs, the blend
 * scratch, the kernel's format codes). */
#define CS__PRIVATE_ABI 1
/* "compsched <version>, private ABI <n>" of the libcompsched.so that is
 * running; a sibling library compares it with CS__PRIVATE_ABI_STRING, the
 * same text as it was when the sibling was compiled. */
#define CS__STR2(x) #x
#define CS__STR(x) CS__STR2(x)
#define CS__PRIVATE_ABI_STRING "compsched " CS_VERSION ", private ABI " CS__STR(CS__PRIVATE_ABI)
CS_PRIVATE const char *cs__private_abi(void);

/* Fill err (if any) and return status, so callers can `return cs__fail(...)`. */
CS_PRIVATE enum cs_status cs__fail(struct cs_err *err, enum cs_status status, const char *fmt, ...)
	CS_PRINTF(3, 4);

/* Read f to its end into a new NUL-terminated buffer (*buf, the caller
 * frees it; *len bytes before the NUL).  More than `max` bytes (0: no
 * limit) is CS_ELIMIT; messages name `path`. */
enum cs_status cs__read_stream(FILE *f, const char *path, size_t max, char **buf, size_t *len,
                               struct cs_err *err);

/* JSON values, for the library's writers (the schedule, the trace): a
 * string with the quote, the backslash and the control characters escaped
 * (RFC 8259), and the shortest decimal that reads back as the same double
 * (as Python's repr), so a document written, read and written again is the
 * same bytes.  A failing stream is caught where the document ends (ferror). */
void cs__json_string(FILE *out, const char *v);
void cs__json_double(FILE *out, double d);

/* A growable array of fixed-size elements. */
struct cs__vec {
	void *data;
	size_t len, cap, elem;
};
void cs__vec_init(struct cs__vec *v, size_t elem);
void cs__vec_free(struct cs__vec *v);
/* Append one element; NULL when out of memory. */
void *cs__vec_push(struct cs__vec *v);
bool cs__vec_reserve(struct cs__vec *v, size_t cap);

/* Bump allocator for variable-length parts (blend sources, group entries,
 * tree children) whose addresses must not move while the schedule grows. */
struct cs__arena_block;
struct cs__arena {
	struct cs__arena_block *head;
};
void *cs__arena_alloc(struct cs__arena *a, size_t bytes);
void cs__arena_free(struct cs__arena *a);

#endif
