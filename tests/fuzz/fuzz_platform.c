/* libFuzzer harness: the platform text form (docs/network.md) with the
 * mapping file it may name.  The input is the platform's text, optionally
 * followed by a NUL byte and a mapping file's contents; the harness writes
 * those to a file of its own and puts its path where the text says "@MAP"
 * (so `mapping = file:@MAP` reads them).  Any input must parse or be
 * refused with a message (and no platform); one that parses must write its
 * text form, which parses again and writes the same bytes. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <compsched/compsched.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* The mapping file, one per process, removed at exit: its name replaces
 * "@MAP". */
static char map_path[64];

static void remove_mapping_file(void)
{
	unlink(map_path);
}

static const char *mapping_file(void)
{
	if (!map_path[0]) {
		snprintf(map_path, sizeof map_path, "/tmp/fuzz-platform-map-XXXXXX");
		const int fd = mkstemp(map_path);
		if (fd < 0)
			abort();
		close(fd);
		atexit(remove_mapping_file);
	}
	return map_path;
}

/* p's text form, in a new buffer (the caller frees it). */
static char *written(const cs_platform *p, size_t *len)
{
	char *text = NULL;
	FILE *f = open_memstream(&text, len);
	if (!f)
		abort();
	struct cs_err err;
	if (cs_platform_write(p, f, &err) != CS_OK)
		__builtin_trap(); /* a platform that parsed always writes */
	fclose(f);
	return text;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	const uint8_t *nul = memchr(data, 0, size);
	const size_t tlen = nul ? (size_t)(nul - data) : size;
	const char *path = mapping_file();
	FILE *m = fopen(path, "wb");
	if (!m)
		abort();
	if (nul)
		fwrite(nul + 1, 1, size - tlen - 1, m);
	fclose(m);
	/* the text, "@MAP" replaced by the mapping file's path */
	const size_t plen = strlen(path);
	char *text = malloc(tlen * (plen + 1) + 1);
	if (!text)
		abort();
	size_t n = 0;
	for (size_t i = 0; i < tlen;) {
		if (tlen - i >= 4 && memcmp(data + i, "@MAP", 4) == 0) {
			memcpy(text + n, path, plen);
			n += plen;
			i += 4;
		} else {
			text[n++] = (char)data[i++];
		}
	}
	text[n] = '\0';
	cs_platform *p = (cs_platform *)1;
	struct cs_err err;
	enum cs_status st = cs_platform_parse(text, "input", &p, &err);
	free(text);
	if (st != CS_OK) {
		if (p || err.msg[0] == '\0')
			__builtin_trap(); /* a refusal returns nothing and says why */
		return 0;
	}
	size_t alen, blen;
	char *a = written(p, &alen);
	cs_platform *q = NULL;
	if (cs_platform_parse(a, "written", &q, &err) != CS_OK)
		__builtin_trap(); /* what it writes, it reads */
	char *b = written(q, &blen);
	if (alen != blen || memcmp(a, b, alen) != 0)
		__builtin_trap(); /* and writes the same again */
	free(a);
	free(b);
	cs_platform_free(q);
	cs_platform_free(p);
	return 0;
}
