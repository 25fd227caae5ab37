/* PNG output through libpng, the only file that includes it.  Viewers
 * expect straight alpha, so colour is divided by alpha before rounding to
 * 8 bits; fully transparent pixels are written as (0, 0, 0, 0). */
#include <png.h>
#include <stdlib.h>
#include <string.h>

#include <compsched/diagram.h>

#include "core.h"

static uint8_t unorm8(float v)
{
	float x = v * 255.0f + 0.5f;
	return x <= 0.0f ? 0 : x >= 255.0f ? 255 : (uint8_t)x;
}

struct png_state {
	png_structp png;
	png_infop info;
	uint8_t *row;
	char msg[200];
};

static void on_error(png_structp png, png_const_charp msg)
{
	struct png_state *s = png_get_error_ptr(png);
	snprintf(s->msg, sizeof s->msg, "%s", msg);
	png_longjmp(png, 1);
}

static void on_warning(png_structp png, png_const_charp msg)
{
	(void)png;
	(void)msg;
}

enum cs_status cs_png_write(FILE *f, const float *rgba, int64_t width, int64_t height,
                            struct cs_err *err)
{
	if (width < 1 || height < 1 || width > 0x7fffffff || height > 0x7fffffff)
		return cs__fail(err, CS_EINVAL, "PNG of %lldx%lld: dimensions outside 1..2^31-1",
		                (long long)width, (long long)height);
	/* volatile: the state must survive libpng's longjmp */
	struct png_state s_storage = {0};
	struct png_state *volatile s = &s_storage;
	s->png = png_create_write_struct(PNG_LIBPNG_VER_STRING, s, on_error, on_warning);
	if (!s->png)
		return cs__fail(err, CS_ENOMEM, "out of memory");
	s->info = png_create_info_struct(s->png);
	s->row = malloc((size_t)width * 4);
	if (!s->info || !s->row) {
		png_destroy_write_struct(&s->png, &s->info);
		free(s->row);
		return cs__fail(err, CS_ENOMEM, "out of memory");
	}
	if (setjmp(png_jmpbuf(s->png))) {
		png_destroy_write_struct(&s->png, &s->info);
		free(s->row);
		return cs__fail(err, CS_EIO, "PNG: %s", s->msg);
	}
	png_init_io(s->png, f);
	png_set_IHDR(s->png, s->info, (png_uint_32)width, (png_uint_32)height, 8, PNG_COLOR_TYPE_RGBA,
	             PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
	png_write_info(s->png, s->info);
	for (int64_t y = 0; y < height; y++) {
		const float *p = rgba + (size_t)(y * width) * 4;
		for (int64_t x = 0; x < width; x++, p += 4) {
			uint8_t *q = s->row + 4 * x;
			float a = p[3];
			if (a > 0) {
				for (int c = 0; c < 3; c++)
					q[c] = unorm8(p[c] / a);
			} else {
				q[0] = q[1] = q[2] = 0;
			}
			q[3] = unorm8(a);
		}
		png_write_row(s->png, s->row);
	}
	png_write_end(s->png, NULL);
	png_destroy_write_struct(&s->png, &s->info);
	free(s->row);
	if (fflush(f) != 0 || ferror(f))
		return cs__fail(err, CS_EIO, "PNG: write failed");
	return CS_OK;
}
