/* A pull parser for JSON text (RFC 8259), read whole or from a stream in
 * pieces (jsonpull.c).  Library-internal: the schedule reader
 * (json_read.c) is its one user.  Not installed.
 *
 * Each cs__jpull_next() returns the next event and has checked the syntax
 * up to it; commas and colons never surface.  A syntax error is CS_EPARSE
 * with the line and column in err; what the values mean is the caller's. */
#ifndef COMPSCHED_JSONPULL_H
#define COMPSCHED_JSONPULL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <compsched/status.h>

enum cs_jev {
	CS_J_OBJECT, /* { */
	CS_J_ARRAY,  /* [ */
	CS_J_CLOSE,  /* } or ] */
	CS_J_KEY,    /* a field name; its value's event comes next */
	CS_J_STRING,
	CS_J_NUMBER, /* the text as written, its syntax checked */
	CS_J_TRUE,
	CS_J_FALSE,
	CS_J_NULL,
	CS_J_END,    /* the document ended, nothing but blanks after it */
};

/* Deeper nesting is refused (the schedule's own limits are lower). */
#define CS_JPULL_DEPTH 2048

struct cs_jpull {
	FILE *in;                   /* NULL: the whole text is in buf */
	unsigned char *own;         /* the stream's buffer (ours) */
	const unsigned char *buf;   /* the text held: buf[0..len) */
	size_t len, cap, pos;       /* pos: the next byte to read */
	bool eof, ioerr, started;
	int errnum;                 /* the read error's errno */
	int64_t line, col;          /* where buf[0] is in the text */
	int state;
	int depth;
	unsigned char stack[CS_JPULL_DEPTH]; /* '{' or '[' of each open level */
	char *scratch;              /* strings with escapes, decoded */
	size_t scratch_cap;
	struct cs_err *err;
};

/* Parse text[0..length) (borrowed: it must outlive the parser). */
void cs__jpull_text(struct cs_jpull *j, const char *text, size_t length, struct cs_err *err);
/* Parse what `in` holds, read in 64 KiB pieces (the stream stays the
 * caller's); false when out of memory. */
bool cs__jpull_stream(struct cs_jpull *j, FILE *in, struct cs_err *err);
void cs__jpull_free(struct cs_jpull *j);

/* The next event.  For a key, string or number, *text and *length hold
 * its bytes (a string's decoded, possibly with NUL bytes), valid until the
 * next call.  CS_EPARSE names what is malformed and where; CS_EIO a read
 * error ("cannot read: ..."); CS_ENOMEM. */
enum cs_status cs__jpull_next(struct cs_jpull *j, enum cs_jev *ev, const char **text,
                              size_t *length);

#endif
