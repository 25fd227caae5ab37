/* The two containers the library uses, and reading a stream whole. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core.h"

void cs__vec_init(struct cs__vec *v, size_t elem)
{
	v->data = NULL;
	v->len = v->cap = 0;
	v->elem = elem;
}

void cs__vec_free(struct cs__vec *v)
{
	free(v->data);
	v->data = NULL;
	v->len = v->cap = 0;
}

bool cs__vec_reserve(struct cs__vec *v, size_t cap)
{
	if (cap <= v->cap)
		return true;
	if (cap > SIZE_MAX / v->elem)
		return false;
	void *p = realloc(v->data, cap * v->elem);
	if (!p)
		return false;
	v->data = p;
	v->cap = cap;
	return true;
}

void *cs__vec_push(struct cs__vec *v)
{
	if (v->len == v->cap && !cs__vec_reserve(v, v->cap ? v->cap * 2 : 16))
		return NULL;
	return (char *)v->data + v->len++ * v->elem;
}

struct cs__arena_block {
	struct cs__arena_block *next;
	size_t used, size;
	max_align_t data[];
};

#define CS_ARENA_BLOCK ((size_t)1 << 16)

void *cs__arena_alloc(struct cs__arena *a, size_t bytes)
{
	bytes = (bytes + sizeof(max_align_t) - 1) / sizeof(max_align_t) * sizeof(max_align_t);
	if (bytes == 0)
		bytes = sizeof(max_align_t);
	struct cs__arena_block *b = a->head;
	if (!b || b->size - b->used < bytes) {
		size_t size = bytes > CS_ARENA_BLOCK ? bytes : CS_ARENA_BLOCK;
		b = malloc(sizeof *b + size);
		if (!b)
			return NULL;
		b->size = size;
		b->used = 0;
		b->next = a->head;
		a->head = b;
	}
	void *p = (char *)b->data + b->used;
	b->used += bytes;
	return p;
}

void cs__arena_free(struct cs__arena *a)
{
	struct cs__arena_block *b = a->head;
	while (b) {
		struct cs__arena_block *next = b->next;
		free(b);
		b = next;
	}
	a->head = NULL;
}

enum cs_status cs__read_stream(FILE *f, const char *path, size_t max, char **out, size_t *len,
                               struct cs_err *err)
{
	char *buf = NULL;
	size_t n = 0, cap = 0;
	*out = NULL;
	*len = 0;
	for (;;) {
		if (cap - n < 65536) {
			size_t ncap = cap ? cap * 2 : 1 << 20;
			char *nb = realloc(buf, ncap + 1);
			if (!nb) {
				free(buf);
				return cs__fail(err, CS_ENOMEM, "out of memory reading %s", path);
			}
			buf = nb;
			cap = ncap;
		}
		size_t got = fread(buf + n, 1, cap - n, f);
		n += got;
		if (max && n > max) {
			free(buf);
			return cs__fail(err, CS_ELIMIT, "%s: larger than %zu bytes", path, max);
		}
		if (got == 0) {
			if (ferror(f)) {
				free(buf);
				return cs__fail(err, CS_EIO, "cannot read %s: %s", path, strerror(errno));
			}
			break;
		}
	}
	buf[n] = '\0';
	*out = buf;
	*len = n;
	return CS_OK;
}

void cs__json_double(FILE *out, double d)
{
	char buf[32];
	for (int prec = 1; prec <= 17; prec++) {
		snprintf(buf, sizeof buf, "%.*g", prec, d);
		if (strtod(buf, NULL) == d)
			break;
	}
	fputs(buf, out);
}

void cs__json_string(FILE *out, const char *v)
{
	/* by c - 0x08: \b \t \n, none for 0x0b, \f \r; other control
	 * characters as \u00xx (lower-case hex, as cJSON writes them); other
	 * bytes, UTF-8 included, as they are */
	static const char shortform[] = "btn\0fr";
	fputc('"', out);
	for (const unsigned char *c = (const unsigned char *)v; *c; c++) {
		if (*c == '"' || *c == '\\')
			fprintf(out, "\\%c", *c);
		else if (*c >= 0x08 && *c <= 0x0d && *c != 0x0b)
			fprintf(out, "\\%c", shortform[*c - 0x08]);
		else if (*c < 0x20)
			fprintf(out, "\\u%04x", *c);
		else
			fputc(*c, out);
	}
	fputc('"', out);
}
