/* A pull parser for JSON (RFC 8259): strict syntax, no document tree, the
 * text read whole or in 64 KiB pieces.
 *
 * Why not a library: cJSON builds a tree (2.7 GiB for the 277 MB N = 65535
 * schedule), and Debian's yajl 2.1, the event parser the issue suggested,
 * took 0.70-1.06 s on this machine only to tokenize that file with empty
 * callbacks, and a reader on it 2.0-2.9 s for the whole load (tried while
 * writing this, not kept), against the 2 s the load may take.  A schedule
 * is a few kinds of small records, so the lexer here is a few tight loops
 * over a buffer (the whole load: 1.8-2.0 s, BENCHMARKS.md "Big files").
 *
 * Details chosen here: strings are not checked to be valid UTF-8 (cJSON,
 * which wrote and read them before, did not either); \u escapes are
 * decoded, surrogate pairs joined, a lone surrogate refused; a number is
 * returned as text, its syntax checked, for the caller to convert. */
#include <errno.h>
#include <inttypes.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"
#include "jsonpull.h"

enum {
	ST_VALUE,       /* a value must come */
	ST_FIRST_VALUE, /* just after '[': a value or ']' */
	ST_KEY,         /* after ',' in an object: a field name */
	ST_FIRST_KEY,   /* just after '{': a field name or '}' */
	ST_COLON,
	ST_NEXT,        /* after a value in an array or object: ',' or the close */
	ST_DONE,        /* the document's value is complete */
};

enum { CHUNK = 1 << 16 };

void cs__jpull_text(struct cs_jpull *j, const char *text, size_t length, struct cs_err *err)
{
	memset(j, 0, offsetof(struct cs_jpull, stack));
	j->buf = (const unsigned char *)text;
	j->len = length;
	j->eof = true;
	j->line = j->col = 1;
	j->state = ST_VALUE;
	j->scratch = NULL;
	j->scratch_cap = 0;
	j->err = err;
}

bool cs__jpull_stream(struct cs_jpull *j, FILE *in, struct cs_err *err)
{
	cs__jpull_text(j, NULL, 0, err);
	j->in = in;
	j->eof = false;
	j->own = malloc(CHUNK);
	j->buf = j->own;
	j->cap = CHUNK;
	return j->own != NULL;
}

void cs__jpull_free(struct cs_jpull *j)
{
	free(j->own);
	free(j->scratch);
	j->own = NULL;
	j->scratch = NULL;
}

/* Line and column of buf[at]. */
static void locate(const struct cs_jpull *j, size_t at, int64_t *line, int64_t *col)
{
	*line = j->line;
	*col = j->col;
	for (size_t i = 0; i < at && i < j->len; i++) {
		if (j->buf[i] == '\n') {
			(*line)++;
			*col = 1;
		} else {
			(*col)++;
		}
	}
}

static enum cs_status syntax(struct cs_jpull *j, size_t at, const char *what, ...) CS_PRINTF(3, 4);
static enum cs_status syntax(struct cs_jpull *j, size_t at, const char *what, ...)
{
	int64_t line, col;
	locate(j, at, &line, &col);
	char detail[160];
	va_list ap;
	va_start(ap, what);
	vsnprintf(detail, sizeof detail, what, ap);
	va_end(ap);
	return cs__fail(j->err, CS_EPARSE, "malformed JSON at line %" PRId64 ", column %" PRId64 ": %s",
	                line, col, detail);
}

/* The text stopped inside the document: located at its last byte, which
 * more() always keeps, as cJSON's reader located it. */
static enum cs_status early_end(struct cs_jpull *j)
{
	if (j->ioerr && j->errnum == ENOMEM) /* a token longer than memory allows */
		return cs__fail(j->err, CS_ENOMEM, "out of memory reading JSON");
	if (j->ioerr)
		return cs__fail(j->err, CS_EIO, "cannot read: %s", strerror(j->errnum));
	if (!j->started)
		return cs__fail(j->err, CS_EPARSE, "malformed JSON: the input is empty");
	int64_t line, col;
	locate(j, j->len ? j->len - 1 : 0, &line, &col);
	return cs__fail(j->err, CS_EPARSE,
	                "malformed JSON at line %" PRId64 ", column %" PRId64
	                " (the input ends too early)",
	                line, col);
}

/* More text after buf[len): bytes before pos are dropped (but the last
 * one), so offsets from pos stay valid.  False at the end of the input. */
static bool more(struct cs_jpull *j)
{
	if (!j->in || j->eof)
		return false;
	size_t drop = j->pos < j->len ? j->pos : j->len ? j->len - 1 : 0;
	/* where the new buf[0] is: memchr keeps this pass over every byte cheap */
	const unsigned char *c = j->own, *e = c + drop, *nl, *last = NULL;
	while (c < e && (nl = memchr(c, '\n', (size_t)(e - c)))) {
		j->line++;
		last = nl;
		c = nl + 1;
	}
	j->col = last ? (int64_t)(e - last) : j->col + (int64_t)drop;
	memmove(j->own, j->own + drop, j->len - drop);
	j->len -= drop;
	j->pos -= drop;
	if (j->cap - j->len < CHUNK / 2) {
		/* one token longer than the buffer (a long string) */
		unsigned char *grown = j->cap <= SIZE_MAX / 2 ? realloc(j->own, 2 * j->cap) : NULL;
		if (!grown) {
			j->eof = j->ioerr = true;
			j->errnum = ENOMEM;
			return false;
		}
		j->own = grown;
		j->buf = grown;
		j->cap *= 2;
	}
	size_t got = fread(j->own + j->len, 1, j->cap - j->len, j->in);
	if (got == 0) {
		j->eof = true;
		j->ioerr = ferror(j->in) != 0;
		j->errnum = errno;
		return false;
	}
	j->len += got;
	return true;
}

static bool blank(unsigned char c) { return c == ' ' || c == '\n' || c == '\t' || c == '\r'; }

/* The next byte that is not blank (pos stays on it), or -1 at the end. */
static int next_byte(struct cs_jpull *j)
{
	for (;;) {
		while (j->pos < j->len) {
			unsigned char c = j->buf[j->pos];
			if (!blank(c))
				return c;
			j->pos++;
		}
		if (!more(j))
			return -1;
	}
}

static int hex(unsigned char c)
{
	return c >= '0' && c <= '9' ? c - '0'
	     : c >= 'a' && c <= 'f' ? c - 'a' + 10
	     : c >= 'A' && c <= 'F' ? c - 'A' + 10 : -1;
}

/* The code unit of \uXXXX at buf[at] (the backslash), or -1. */
static long unit(const struct cs_jpull *j, size_t at, size_t end)
{
	if (at + 6 > end || j->buf[at] != '\\' || j->buf[at + 1] != 'u')
		return -1;
	long u = 0;
	for (size_t k = 2; k < 6; k++) {
		int h = hex(j->buf[at + k]);
		if (h < 0)
			return -1;
		u = u * 16 + h;
	}
	return u;
}

/* Decode the escapes of buf[from..end) into scratch. */
static enum cs_status decode(struct cs_jpull *j, size_t from, size_t end, size_t *n)
{
	if (j->scratch_cap < end - from + 1) {
		char *grown = realloc(j->scratch, end - from + 1);
		if (!grown)
			return cs__fail(j->err, CS_ENOMEM, "out of memory reading JSON");
		j->scratch = grown;
		j->scratch_cap = end - from + 1;
	}
	char *o = j->scratch;
	for (size_t i = from; i < end;) {
		unsigned char c = j->buf[i];
		if (c != '\\') {
			*o++ = (char)c;
			i++;
			continue;
		}
		static const char from_c[] = "\"\\/bfnrt", to_c[] = "\"\\/\b\f\n\r\t";
		const char *k = i + 1 < end && j->buf[i + 1] ? strchr(from_c, j->buf[i + 1]) : NULL;
		if (k) {
			*o++ = to_c[k - from_c];
			i += 2;
			continue;
		}
		long u = unit(j, i, end);
		size_t used = 6;
		if (u >= 0xd800 && u <= 0xdbff) {
			long lo = unit(j, i + 6, end);
			u = lo >= 0xdc00 && lo <= 0xdfff ? 0x10000 + ((u - 0xd800) << 10) + (lo - 0xdc00) : -1;
			used = 12;
		} else if (u >= 0xdc00 && u <= 0xdfff) {
			u = -1;
		}
		if (u < 0)
			return syntax(j, i, "a bad escape in a string");
		/* UTF-8: 6 bytes of escape always hold the encoding's 1 to 4 */
		if (u < 0x80) {
			*o++ = (char)u;
		} else if (u < 0x800) {
			*o++ = (char)(0xc0 | (u >> 6));
			*o++ = (char)(0x80 | (u & 0x3f));
		} else if (u < 0x10000) {
			*o++ = (char)(0xe0 | (u >> 12));
			*o++ = (char)(0x80 | ((u >> 6) & 0x3f));
			*o++ = (char)(0x80 | (u & 0x3f));
		} else {
			*o++ = (char)(0xf0 | (u >> 18));
			*o++ = (char)(0x80 | ((u >> 12) & 0x3f));
			*o++ = (char)(0x80 | ((u >> 6) & 0x3f));
			*o++ = (char)(0x80 | (u & 0x3f));
		}
		i += used;
	}
	*n = (size_t)(o - j->scratch);
	return CS_OK;
}

/* The string whose opening quote is at pos. */
static enum cs_status string(struct cs_jpull *j, const char **text, size_t *length)
{
	size_t i = j->pos + 1;
	bool escaped = false;
	for (;;) {
		/* the common case first: no escape, no control character */
		while (i < j->len && j->buf[i] != '"' && j->buf[i] != '\\' && j->buf[i] >= 0x20)
			i++;
		if (i < j->len) {
			const unsigned char c = j->buf[i];
			if (c == '"')
				break;
			if (c < 0x20)
				return syntax(j, i, "a control character in a string (write it as \\u%04x)", c);
			/* a backslash: the byte after it is escaped, whatever it is */
			escaped = true;
			if (i + 1 < j->len) {
				if (j->buf[i + 1] < 0x20)
					return syntax(j, i + 1, "a control character in a string (write it as \\u%04x)",
					              j->buf[i + 1]);
				i += 2;
				continue;
			}
		}
		size_t off = i - j->pos;
		if (!more(j))
			return early_end(j);
		i = j->pos + off;
	}
	const size_t from = j->pos + 1;
	j->pos = i + 1;
	if (!escaped) {
		*text = (const char *)j->buf + from;
		*length = i - from;
		return CS_OK;
	}
	enum cs_status st = decode(j, from, i, length);
	*text = j->scratch;
	return st;
}

static bool digit(unsigned char c) { return c >= '0' && c <= '9'; }

/* The number starting at pos: the longest run of number characters, then
 * RFC 8259's grammar over it. */
static enum cs_status number(struct cs_jpull *j, const char **text, size_t *length)
{
	size_t i = j->pos;
	for (;;) {
		while (i < j->len && (digit(j->buf[i]) || j->buf[i] == '-' || j->buf[i] == '+' ||
		                      j->buf[i] == '.' || j->buf[i] == 'e' || j->buf[i] == 'E'))
			i++;
		if (i < j->len)
			break;
		const size_t off = i - j->pos;
		const bool got = more(j);
		i = j->pos + off; /* more() moves the text, whether or not it read */
		if (!got) {
			/* inside an array or object, a number must be followed by more */
			if (j->depth > 0 || j->ioerr)
				return early_end(j);
			break;
		}
	}
	const unsigned char *b = j->buf;
	size_t k = j->pos;
	if (b[k] == '-')
		k++;
	if (k < i && b[k] == '0') {
		k++;
	} else if (k < i && digit(b[k])) {
		while (k < i && digit(b[k]))
			k++;
	} else {
		return syntax(j, k, "a bad number");
	}
	if (k < i && b[k] == '.') {
		if (++k >= i || !digit(b[k]))
			return syntax(j, k, "a bad number (a digit must follow '.')");
		while (k < i && digit(b[k]))
			k++;
	}
	if (k < i && (b[k] == 'e' || b[k] == 'E')) {
		if (++k < i && (b[k] == '+' || b[k] == '-'))
			k++;
		if (k >= i || !digit(b[k]))
			return syntax(j, k, "a bad number (a digit must follow the exponent)");
		while (k < i && digit(b[k]))
			k++;
	}
	if (k != i)
		return syntax(j, k, "a bad number");
	*text = (const char *)b + j->pos;
	*length = i - j->pos;
	j->pos = i;
	return CS_OK;
}

static enum cs_status literal(struct cs_jpull *j, const char *word, enum cs_jev ev, enum cs_jev *out)
{
	const size_t n = strlen(word);
	while (j->len - j->pos < n && more(j))
		;
	if (j->len - j->pos < n) {
		if (j->ioerr || memcmp(j->buf + j->pos, word, j->len - j->pos) == 0)
			return early_end(j);
		return syntax(j, j->pos, "expected a value");
	}
	if (memcmp(j->buf + j->pos, word, n) != 0)
		return syntax(j, j->pos, "expected a value");
	j->pos += n;
	*out = ev;
	return CS_OK;
}

static void after_value(struct cs_jpull *j) { j->state = j->depth > 0 ? ST_NEXT : ST_DONE; }

enum cs_status cs__jpull_next(struct cs_jpull *j, enum cs_jev *ev, const char **text,
                              size_t *length)
{
	*text = NULL;
	*length = 0;
	for (;;) {
		const int c = next_byte(j);
		if (c < 0) {
			if (j->state == ST_DONE && !j->ioerr) {
				*ev = CS_J_END;
				return CS_OK;
			}
			return early_end(j);
		}
		switch (j->state) {
		case ST_DONE: {
			int64_t line, col;
			locate(j, j->pos, &line, &col);
			return cs__fail(j->err, CS_EPARSE,
			                "malformed JSON: text after the document at line %" PRId64
			                ", column %" PRId64,
			                line, col);
		}
		case ST_COLON:
			if (c != ':')
				return syntax(j, j->pos, "expected ':' after the field name");
			j->pos++;
			j->state = ST_VALUE;
			continue;
		case ST_NEXT: {
			const unsigned char close = j->stack[j->depth - 1] == '{' ? '}' : ']';
			if (c == ',') {
				j->pos++;
				j->state = close == '}' ? ST_KEY : ST_VALUE;
				continue;
			}
			if (c != close)
				return syntax(j, j->pos, "expected ',' or '%c'", close);
			goto closing;
		}
		case ST_FIRST_KEY:
			if (c == '}')
				goto closing;
			/* fall through */
		case ST_KEY:
			if (c != '"')
				return syntax(j, j->pos, "expected a field name in double quotes");
			j->state = ST_COLON;
			*ev = CS_J_KEY;
			return string(j, text, length);
		case ST_FIRST_VALUE:
			if (c == ']')
				goto closing;
			/* fall through */
		default:
			break;
		}
		/* a value */
		j->started = true;
		switch (c) {
		case '{':
		case '[':
			if (j->depth == CS_JPULL_DEPTH)
				return syntax(j, j->pos, "nested deeper than %d levels", CS_JPULL_DEPTH);
			j->stack[j->depth++] = (unsigned char)c;
			j->pos++;
			j->state = c == '{' ? ST_FIRST_KEY : ST_FIRST_VALUE;
			*ev = c == '{' ? CS_J_OBJECT : CS_J_ARRAY;
			return CS_OK;
		case '"':
			after_value(j);
			*ev = CS_J_STRING;
			return string(j, text, length);
		case 't':
			after_value(j);
			return literal(j, "true", CS_J_TRUE, ev);
		case 'f':
			after_value(j);
			return literal(j, "false", CS_J_FALSE, ev);
		case 'n':
			after_value(j);
			return literal(j, "null", CS_J_NULL, ev);
		default:
			if (c == '-' || digit((unsigned char)c)) {
				after_value(j);
				*ev = CS_J_NUMBER;
				return number(j, text, length);
			}
			return syntax(j, j->pos, "expected a value");
		}
	closing:
		j->pos++;
		j->depth--;
		after_value(j);
		*ev = CS_J_CLOSE;
		return CS_OK;
	}
}
