/* .npy reading and writing for RGBA images (NumPy's format description,
 * versions 1.0, 2.0 and 3.0: magic, version, header length, a Python dict
 * literal padded with spaces to a 64-byte boundary).  Written as float32 in
 * C order; read also as numpy writes by default what a user computed in
 * float64 or transposed: '<f8' and fortran_order True, converted to float32
 * C order once (cs_npy_read, and cs_layers_npy for the simulator). */
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include <compsched/image.h>

#include <compsched/schedule.h>

#include "core.h"

enum cs_status cs_npy_write(FILE *f, const float *rgba, int64_t width, int64_t height,
                            struct cs_err *err)
{
	char dict[128];
	int len = snprintf(dict, sizeof dict,
	                   "{'descr': '<f4', 'fortran_order': False, 'shape': (%lld, %lld, 4), }",
	                   (long long)height, (long long)width);
	/* magic (6) + version (2) + length (2) + dict + padding + '\n' */
	size_t total = 10 + (size_t)len + 1;
	size_t pad = (64 - total % 64) % 64;
	if ((size_t)len + pad + 1 > 65535)
		return cs__fail(err, CS_EINVAL, "npy header too long");
	uint16_t hl = (uint16_t)((size_t)len + pad + 1);
	unsigned char pre[10] = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0, (unsigned char)(hl & 0xff),
	                         (unsigned char)(hl >> 8)};
	if (fwrite(pre, 1, sizeof pre, f) != sizeof pre || fwrite(dict, 1, (size_t)len, f) != (size_t)len)
		return cs__fail(err, CS_EIO, "write: %s", strerror(errno));
	for (size_t i = 0; i < pad; i++)
		if (fputc(' ', f) == EOF)
			return cs__fail(err, CS_EIO, "write: %s", strerror(errno));
	if (fputc('\n', f) == EOF)
		return cs__fail(err, CS_EIO, "write: %s", strerror(errno));
	size_t n = (size_t)(width * height) * 4;
	if (fwrite(rgba, sizeof *rgba, n, f) != n)
		return cs__fail(err, CS_EIO, "write: %s", strerror(errno));
	return CS_OK;
}

/* The value text after 'key': in a header dict, or NULL. */
static const char *dict_value(const char *h, const char *key)
{
	char pat[32];
	snprintf(pat, sizeof pat, "'%s'", key);
	const char *p = strstr(h, pat);
	if (!p) {
		snprintf(pat, sizeof pat, "\"%s\"", key);
		p = strstr(h, pat);
	}
	if (!p)
		return NULL;
	p += strlen(pat);
	while (*p == ' ')
		p++;
	if (*p != ':')
		return NULL;
	p++;
	while (*p == ' ')
		p++;
	return p;
}

enum cs_status cs_npy_info(FILE *f, const char *name, struct cs_npy_info *info,
                           struct cs_err *err)
{
	unsigned char pre[12];
	if (fread(pre, 1, 8, f) != 8 || memcmp(pre, "\x93NUMPY", 6) != 0)
		return cs__fail(err, CS_EINVAL, "%s: not an .npy file (no \\x93NUMPY magic)", name);
	int major = pre[6];
	size_t lenbytes = major == 1 ? 2 : major == 2 || major == 3 ? 4 : 0;
	if (!lenbytes)
		return cs__fail(err, CS_EINVAL, "%s: .npy version %d.%d not supported (1.0 to 3.0)", name,
		                major, pre[7]);
	if (fread(pre + 8, 1, lenbytes, f) != lenbytes)
		return cs__fail(err, CS_EINVAL, "%s: truncated .npy header", name);
	uint64_t hl = pre[8] | (uint64_t)pre[9] << 8;
	if (lenbytes == 4)
		hl |= (uint64_t)pre[10] << 16 | (uint64_t)pre[11] << 24;
	if (hl > 1 << 20)
		return cs__fail(err, CS_EINVAL, "%s: .npy header of %llu bytes is implausible", name,
		                (unsigned long long)hl);
	char *h = malloc(hl + 1);
	if (!h)
		return cs__fail(err, CS_ENOMEM, "out of memory");
	if (fread(h, 1, hl, f) != hl) {
		free(h);
		return cs__fail(err, CS_EINVAL, "%s: truncated .npy header", name);
	}
	h[hl] = '\0';
	enum cs_status st = CS_OK;
	const char *d = dict_value(h, "descr"), *fo = dict_value(h, "fortran_order"),
	           *sh = dict_value(h, "shape");
	long long dims[3];
	int nd = 0;
	if (!d || !fo || !sh) {
		st = cs__fail(err, CS_EINVAL, "%s: .npy header lacks descr, fortran_order or shape", name);
	} else if (!(d[0] == '\'' || d[0] == '"') || d[1] != '<' || d[2] != 'f' ||
	           (d[3] != '4' && d[3] != '8') || d[4] != d[0]) {
		int k = 0;
		while (d[k] && d[k] != ',' && k < 16)
			k++;
		st = cs__fail(err, CS_EINVAL,
		              "%s: dtype %.*s, need '<f4' or '<f8' (little-endian float32 or float64)", name,
		              k, d);
	} else if (strncmp(fo, "False", 5) != 0 && strncmp(fo, "True", 4) != 0) {
		st = cs__fail(err, CS_EINVAL, "%s: fortran_order is neither True nor False", name);
	} else if (*sh != '(') {
		st = cs__fail(err, CS_EINVAL, "%s: malformed shape", name);
	} else {
		const char *p = sh + 1;
		for (;;) {
			while (*p == ' ')
				p++;
			if (*p == ')')
				break;
			char *endp;
			errno = 0;
			long long v = strtoll(p, &endp, 10);
			if (endp == p || errno || nd == 3 || v < 0) {
				nd = -1;
				break;
			}
			dims[nd++] = v;
			p = endp;
			while (*p == ' ')
				p++;
			if (*p == ',')
				p++;
		}
		if (nd != 3 || dims[2] != 4) {
			char shape[64];
			int k = 0;
			while (sh[k] && sh[k] != ')' && k < 60)
				k++;
			snprintf(shape, sizeof shape, "%.*s)", k, sh);
			st = cs__fail(err, CS_EINVAL, "%s: shape %s, need (H, W, 4)", name, shape);
		} else if (dims[0] < 1 || dims[1] < 1 || dims[1] > CS_MAX_PIXELS / dims[0]) {
			st = cs__fail(err, CS_EINVAL, "%s: shape (%lld, %lld, 4) outside 1 <= H x W <= 2^53",
			              name, dims[0], dims[1]);
		}
	}
	if (!st)
		*info = (struct cs_npy_info){.width = dims[1], .height = dims[0],
			.data_offset = (int64_t)(8 + lenbytes + hl), .element_bytes = d[3] == '8' ? 8 : 4,
			.fortran_order = *fo == 'T'};
	free(h);
	return st;
}

enum cs_status cs_npy_header(FILE *f, const char *name, int64_t *width, int64_t *height,
                             int64_t *data_offset, struct cs_err *err)
{
	struct cs_npy_info in;
	enum cs_status st = cs_npy_info(f, name, &in, err);
	if (st)
		return st;
	if (in.element_bytes != 4)
		return cs__fail(err, CS_EINVAL, "%s: dtype '<f8', need '<f4' here (float32)", name);
	if (in.fortran_order)
		return cs__fail(err, CS_EINVAL, "%s: fortran_order is True, need C order here", name);
	*width = in.width;
	*height = in.height;
	*data_offset = in.data_offset;
	return CS_OK;
}

/* The n = H x W x 4 elements of an array, as numpy laid them out, to
 * float32 in C order: element (y, x, c) is at (y W + x) 4 + c in C order,
 * at y + H (x + W c) in Fortran order. */
static void to_float32_c(const struct cs_npy_info *in, const void *raw, float *out)
{
	const size_t h = (size_t)in->height, w = (size_t)in->width, n = h * w * 4;
	for (size_t i = 0; i < n; i++) {
		size_t from = i;
		if (in->fortran_order) {
			const size_t c = i % 4, x = (i / 4) % w, y = i / (4 * w);
			from = y + h * (x + w * c);
		}
		if (in->element_bytes == 8) {
			double v;
			memcpy(&v, (const unsigned char *)raw + 8 * from, sizeof v);
			out[i] = (float)v;
		} else {
			memcpy(&out[i], (const unsigned char *)raw + 4 * from, sizeof *out);
		}
	}
}

enum cs_status cs_npy_read(FILE *f, const char *name, float **rgba, int64_t *width,
                           int64_t *height, struct cs_err *err)
{
	*rgba = NULL;
	struct cs_npy_info in;
	enum cs_status st = cs_npy_info(f, name, &in, err);
	if (st)
		return st;
	/* a header can claim any shape: refuse one the data cannot fill before
	 * allocating for it */
	const int64_t need = in.width * in.height * 4 * in.element_bytes;
	long here = ftell(f);
	if (here >= 0 && fseek(f, 0, SEEK_END) == 0) {
		long end = ftell(f);
		if (end >= 0 && (int64_t)(end - here) < need)
			return cs__fail(err, CS_EINVAL,
			                "%s: shape (%lld, %lld, 4) needs %lld bytes of pixels, the file has %lld",
			                name, (long long)in.height, (long long)in.width, (long long)need,
			                (long long)(end - here));
		if (fseek(f, here, SEEK_SET) != 0)
			return cs__fail(err, CS_EIO, "%s: %s", name, strerror(errno));
	}
	const size_t n = (size_t)(in.width * in.height) * 4;
	const bool as_is = in.element_bytes == 4 && !in.fortran_order;
	float *p = malloc(n * sizeof *p);
	void *raw = as_is ? p : malloc(n * (size_t)in.element_bytes);
	if (!p || !raw) {
		free(p);
		if (raw != p)
			free(raw);
		return cs__fail(err, CS_ENOMEM, "%s: out of memory for %lldx%lld", name,
		                (long long)in.width, (long long)in.height);
	}
	if (fread(raw, (size_t)in.element_bytes, n, f) != n) {
		free(p);
		if (raw != p)
			free(raw);
		return cs__fail(err, CS_EINVAL, "%s: truncated pixel data", name);
	}
	if (!as_is) {
		to_float32_c(&in, raw, p);
		free(raw);
	}
	*rgba = p;
	*width = in.width;
	*height = in.height;
	return CS_OK;
}

enum cs_status cs_npy_load(const char *path, float **rgba, int64_t *width, int64_t *height,
                           struct cs_err *err)
{
	*rgba = NULL;
	FILE *f = fopen(path, "rb");
	if (!f)
		return cs__fail(err, CS_EIO, "%s: %s", path, strerror(errno));
	enum cs_status st = cs_npy_read(f, path, rgba, width, height, err);
	fclose(f);
	return st;
}
