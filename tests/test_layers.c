/* Partial images (simulator/layers.c, npy.c, png.c): the scenes' contract
 * and determinism, .npy round trips and refusals, PNG output, kept bricks. */
#include <float.h>
#include <math.h>
#include <sys/stat.h>
#include <unistd.h>

#include <compsched/diagram.h>

#include "common.h"

static cs_layers *make(const char *name, int32_t n, int64_t w, int64_t h, uint64_t seed,
                       double coverage)
{
	struct cs_err err;
	cs_layers *l = NULL;
	struct cs_scene_params p = {name, n, w, h, seed, coverage, NULL};
	ck_assert_msg(cs_layers_scene(&p, &l, &err) == CS_OK, "%s: %s", name, err.msg);
	return l;
}

static float *read_all(cs_layers *l, int32_t r)
{
	int64_t P = cs_layers_width(l) * cs_layers_height(l);
	float *v = malloc((size_t)P * 16);
	struct cs_err err;
	ck_assert_int_eq(cs_layers_read(l, r, 0, P, v, &err), CS_OK);
	return v;
}

START_TEST(scenes_keep_the_premultiplied_contract)
{
	for (size_t i = 0; i < cs_scene_count(); i++) {
		cs_layers *l = make(cs_scene_name(i), 9, 40, 30, 3, 1.0);
		for (int32_t r = 0; r < 9; r++) {
			float *v = read_all(l, r);
			for (int64_t x = 0; x < 1200; x++) {
				const float *p = v + 4 * x;
				REQUIRE(p[3] >= 0 && p[3] <= 1, "%s rank %d pixel %lld alpha %g", cs_scene_name(i),
				        (int)r, (long long)x, (double)p[3]);
				for (int c = 0; c < 3; c++)
					REQUIRE(p[c] >= 0 && p[c] <= p[3], "%s rank %d pixel %lld colour %g > alpha %g",
					        cs_scene_name(i), (int)r, (long long)x, (double)p[c], (double)p[3]);
			}
			free(v);
		}
		cs_layers_free(l);
	}
}
END_TEST

START_TEST(scenes_are_deterministic_and_seeded)
{
	for (size_t i = 0; i < cs_scene_count(); i++) {
		cs_layers *a = make(cs_scene_name(i), 5, 33, 21, 11, 1.0);
		cs_layers *b = make(cs_scene_name(i), 5, 33, 21, 11, 1.0);
		cs_layers *c = make(cs_scene_name(i), 5, 33, 21, 12, 1.0);
		float *va = read_all(a, 3), *vb = read_all(b, 3), *vc = read_all(c, 3);
		ck_assert_mem_eq(va, vb, 33 * 21 * 16);
		ck_assert_msg(memcmp(va, vc, 33 * 21 * 16) != 0, "%s ignores the seed", cs_scene_name(i));
		/* any window reads the same bits as the whole */
		float part[4 * 50];
		struct cs_err err;
		ck_assert_int_eq(cs_layers_read(a, 3, 100, 150, part, &err), CS_OK);
		ck_assert_mem_eq(part, va + 400, sizeof part);
		free(va);
		free(vb);
		free(vc);
		cs_layers_free(a);
		cs_layers_free(b);
		cs_layers_free(c);
	}
}
END_TEST

START_TEST(stress_scenes_are_what_they_say)
{
	cs_layers *thin = make("thin", 2, 16, 16, 1, 1.0), *op = make("opaque", 2, 16, 16, 1, 1.0);
	cs_layers *dn = make("denormal", 2, 16, 16, 1, 1.0);
	float *t = read_all(thin, 1), *o = read_all(op, 1), *d = read_all(dn, 1);
	int subnormal = 0;
	for (int x = 0; x < 256; x++) {
		ck_assert_float_eq(t[4 * x + 3], 1e-3f);
		ck_assert_float_eq(o[4 * x + 3], 1.0f - 1e-7f);
		for (int c = 0; c < 3; c++)
			subnormal += d[4 * x + c] > 0 && d[4 * x + c] < FLT_MIN;
	}
	ck_assert_int_gt(subnormal, 700);
	free(t);
	free(o);
	free(d);
	cs_layers_free(thin);
	cs_layers_free(op);
	cs_layers_free(dn);
}
END_TEST

START_TEST(coverage_sets_the_active_area)
{
	cs_layers *l = make("full", 4, 100, 80, 5, 0.25);
	for (int32_t r = 0; r < 4; r++) {
		float *v = read_all(l, r);
		int active = 0;
		for (int x = 0; x < 8000; x++)
			active += v[4 * x + 3] > 0;
		ck_assert_int_eq(active, 50 * 40); /* a 0.5 x 0.5 rectangle */
		free(v);
	}
	cs_layers_free(l);
}
END_TEST

START_TEST(bricks_order_is_a_permutation_by_depth)
{
	for (int32_t n = 1; n <= 64; n++) {
		struct cs_err err;
		int32_t *o = malloc((size_t)n * sizeof *o);
		char *seen = calloc((size_t)n, 1);
		struct cs_scene_params p = {"bricks", n, 64, 64, 1, 1.0, NULL};
		ck_assert_int_eq(cs_scene_order(&p, o, &err), CS_OK);
		for (int32_t i = 0; i < n; i++) {
			REQUIRE(o[i] >= 0 && o[i] < n && !seen[o[i]], "N=%d: order[%d] = %d", (int)n, (int)i,
			        (int)o[i]);
			seen[o[i]] = 1;
		}
		free(o);
		free(seen);
	}
	/* bricks leave most of each rank's image blank */
	cs_layers *l = make("bricks", 27, 64, 64, 1, 1.0);
	float *v = read_all(l, 13);
	int active = 0;
	for (int x = 0; x < 4096; x++)
		active += v[4 * x + 3] > 0;
	ck_assert_int_lt(active, 4096 / 4);
	free(v);
	cs_layers_free(l);
}
END_TEST

static char dir_template[] = "/tmp/cs-npy-XXXXXX";

static char *path_in(const char *dir, const char *name)
{
	char *p = malloc(strlen(dir) + strlen(name) + 2);
	sprintf(p, "%s/%s", dir, name);
	return p;
}

static void write_npy(const char *dir, int32_t r, const float *v, int64_t w, int64_t h)
{
	char name[32];
	snprintf(name, sizeof name, "%d.npy", (int)r);
	char *p = path_in(dir, name);
	FILE *f = fopen(p, "wb");
	struct cs_err err;
	ck_assert_ptr_nonnull(f);
	ck_assert_int_eq(cs_npy_write(f, v, w, h, &err), CS_OK);
	fclose(f);
	free(p);
}

static void write_raw(const char *dir, const char *name, const void *bytes, size_t n)
{
	char *p = path_in(dir, name);
	FILE *f = fopen(p, "wb");
	ck_assert_ptr_nonnull(f);
	ck_assert_uint_eq(fwrite(bytes, 1, n, f), n);
	fclose(f);
	free(p);
}

/* A scene written as .npy files simulates to the very same image. */
START_TEST(npy_layers_simulate_like_the_scene)
{
	char *dir = mkdtemp(strdup(dir_template));
	ck_assert_ptr_nonnull(dir);
	cs_layers *l = make("mixed", 6, 23, 17, 9, 1.0);
	for (int32_t r = 0; r < 6; r++) {
		float *v = read_all(l, r);
		write_npy(dir, r, v, 23, 17);
		free(v);
	}
	struct cs_err err;
	cs_layers *f;
	ck_assert_int_eq(cs_layers_npy(dir, 6, 23, 17, false, &f, &err), CS_OK);
	cs_schedule *s = plan_ok("2-3-swap", 6, 23, 17);
	cs_sim_result *a, *b;
	ck_assert_int_eq(cs_simulate(s, l, NULL, &a, &err), CS_OK);
	ck_assert_int_eq(cs_simulate(s, f, NULL, &b, &err), CS_OK);
	ck_assert_mem_eq(cs_sim_image(a), cs_sim_image(b), 23 * 17 * 16);
	/* and the result's own .npy round-trips */
	char *out = path_in(dir, "out.npy");
	FILE *o = fopen(out, "wb");
	ck_assert_int_eq(cs_npy_write(o, cs_sim_image(a), 23, 17, &err), CS_OK);
	fclose(o);
	float *back;
	int64_t w, h;
	ck_assert_int_eq(cs_npy_load(out, &back, &w, &h, &err), CS_OK);
	ck_assert_int_eq(w, 23);
	ck_assert_int_eq(h, 17);
	ck_assert_mem_eq(back, cs_sim_image(a), 23 * 17 * 16);
	/* the header is what NumPy writes: 64-byte aligned, a dict, a newline */
	char *text = read_text(out);
	ck_assert_int_eq(memcmp(text + 10, "{'descr': '<f4', 'fortran_order': False, 'shape': (17, 23, 4), }", 63), 0);
	ck_assert_int_eq(text[127], '\n');
	free(text);
	free(back);
	remove(out);
	free(out);
	cs_sim_result_free(a);
	cs_sim_result_free(b);
	cs_schedule_free(s);
	cs_layers_free(f);
	cs_layers_free(l);
	for (int r = 0; r < 6; r++) {
		char name[32];
		snprintf(name, sizeof name, "%s/%d.npy", dir, r);
		remove(name);
	}
	rmdir(dir);
	free(dir);
}
END_TEST

/* cs_npy_read() from a stream: a header whose shape the data cannot fill
 * is refused with both sizes, before any allocation for it. */
START_TEST(npy_read_refuses_a_shape_beyond_the_data)
{
	float px[8] = {0.25f, 0.25f, 0.25f, 0.5f, 0, 0, 0, 0};
	char *buf = NULL;
	size_t len = 0;
	FILE *f = open_memstream(&buf, &len);
	ck_assert_int_eq(cs_npy_write(f, px, 2, 1, NULL), CS_OK);
	fclose(f);
	/* the same header claiming 100000 x 100000 pixels (160 GB) */
	/* (the magic holds a NUL byte: search the bytes, not a string) */
	char *at = NULL;
	for (size_t i = 0; i + 9 <= len && !at; i++)
		if (memcmp(buf + i, "(1, 2, 4)", 9) == 0)
			at = buf + i;
	ck_assert_ptr_nonnull(at);
	char *big = malloc(len);
	ck_assert_ptr_nonnull(big);
	/* the header keeps its length: the longer shape runs into its padding */
	const char *shape = "(100000, 100000, 4), }";
	memcpy(big, buf, len);
	memcpy(big + (at - buf), shape, strlen(shape));
	struct cs_err err;
	float *rgba;
	int64_t w, h;
	FILE *g = fmemopen(big, len, "rb");
	ck_assert_int_eq(cs_npy_read(g, "big.npy", &rgba, &w, &h, &err), CS_EINVAL);
	ck_assert_ptr_null(rgba);
	ck_assert_str_eq(err.msg, "big.npy: shape (100000, 100000, 4) needs 160000000000 bytes of "
	                          "pixels, the file has 32");
	fclose(g);
	/* the real one reads back */
	g = fmemopen(buf, len, "rb");
	ck_assert_int_eq(cs_npy_read(g, "ok.npy", &rgba, &w, &h, &err), CS_OK);
	ck_assert_mem_eq(rgba, px, sizeof px);
	fclose(g);
	free(rgba);
	free(big);
	free(buf);
}
END_TEST

static enum cs_status open_one(const char *dir, bool clamp, struct cs_err *err, float *first)
{
	cs_layers *l;
	enum cs_status st = cs_layers_npy(dir, 1, 4, 3, clamp, &l, err);
	if (st)
		return st;
	float v[48];
	st = cs_layers_read(l, 0, 0, 12, v, err);
	if (first)
		memcpy(first, v, sizeof v);
	cs_layers_free(l);
	return st;
}

/* Each way of breaking the premultiplied contract is named with file,
 * pixel and value; --clamp accepts them. */
START_TEST(npy_pixels_that_break_the_contract)
{
	char *dir = mkdtemp(strdup(dir_template));
	struct {
		int chan;
		float value;
		const char *says;
	} cases[] = {
		{0, NAN, "R = nan is NaN"},      {3, INFINITY, "A = inf is infinite"},
		{3, 1.5f, "A = 1.5 exceeds 1"}, {3, -0.25f, "A = -0.25 is negative"},
		{1, 0.75f, "G = 0.75 exceeds alpha"}, {2, -0.125f, "B = -0.125 is negative"},
	};
	for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
		float v[48];
		for (int x = 0; x < 12; x++) {
			v[4 * x + 3] = 0.5f;
			v[4 * x] = v[4 * x + 1] = v[4 * x + 2] = 0.25f;
		}
		v[4 * 6 + cases[i].chan] = cases[i].value; /* pixel 6: x 2, y 1 */
		write_npy(dir, 0, v, 4, 3);
		struct cs_err err;
		ck_assert_int_eq(open_one(dir, false, &err, NULL), CS_EINVAL);
		ck_assert_msg(strstr(err.msg, "/0.npy: pixel (x 2, y 1) ") && strstr(err.msg, cases[i].says),
		              "case %zu: %s", i, err.msg);
		float got[48];
		ck_assert_int_eq(open_one(dir, true, &err, got), CS_OK);
		const float *p = got + 24;
		ck_assert(p[3] >= 0 && p[3] <= 1);
		for (int c = 0; c < 3; c++)
			ck_assert(p[c] >= 0 && p[c] <= p[3]);
	}
	char *p = path_in(dir, "0.npy");
	remove(p);
	free(p);
	rmdir(dir);
	free(dir);
}
END_TEST

/* Headers of the wrong kind are refused before any pixel is read. */
START_TEST(npy_headers_that_do_not_fit)
{
	char *dir = mkdtemp(strdup(dir_template));
	struct cs_err err;
	ck_assert_int_eq(open_one(dir, false, &err, NULL), CS_EIO); /* missing */
	ck_assert_ptr_nonnull(strstr(err.msg, "0.npy: No such file"));
	struct {
		const char *dict, *says;
	} cases[] = {
		{"{'descr': '>f8', 'fortran_order': False, 'shape': (3, 4, 4), }",
		 "dtype '>f8', need '<f4' or '<f8'"},
		{"{'descr': '<f4', 'fortran_order': 0, 'shape': (3, 4, 4), }",
		 "fortran_order is neither True nor False"},
		{"{'descr': '<f4', 'fortran_order': False, 'shape': (3, 4, 3), }", "shape (3, 4, 3)"},
		{"{'descr': '<f4', 'fortran_order': False, 'shape': (12, 4), }", "shape (12, 4)"},
		{"{'descr': '<f4', 'fortran_order': False, 'shape': (4, 3, 4), }", "image is 3x4"},
		{"{'descr': '<f4', 'fortran_order': False, 'shape': (3, 4, 4), }", "bytes, the header needs"},
	};
	for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
		unsigned char buf[256 + 192] = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0, 118, 0};
		memset(buf + 10, ' ', 118);
		memcpy(buf + 10, cases[i].dict, strlen(cases[i].dict));
		buf[127] = '\n';
		/* the last case is one pixel short */
		size_t len = 128 + (i == 5 ? 11 * 16 : 12 * 16);
		write_raw(dir, "0.npy", buf, len);
		ck_assert_int_eq(open_one(dir, false, &err, NULL), CS_EINVAL);
		ck_assert_msg(strstr(err.msg, cases[i].says), "case %zu: %s", i, err.msg);
	}
	write_raw(dir, "0.npy", "PK\3\4 not numpy", 14);
	ck_assert_int_eq(open_one(dir, false, &err, NULL), CS_EINVAL);
	ck_assert_ptr_nonnull(strstr(err.msg, "not an .npy file"));
	char *p = path_in(dir, "0.npy");
	remove(p);
	free(p);
	rmdir(dir);
	free(dir);
}
END_TEST

/* An (H, W, 4) array of element type e (4 or 8 bytes) in C or Fortran
 * order, as numpy's np.save writes it. */
static void write_numpy(const char *dir, int32_t r, const float *v, int64_t w, int64_t h, int e,
                        bool fortran)
{
	char dict[128], name[32];
	int len = snprintf(dict, sizeof dict, "{'descr': '<f%d', 'fortran_order': %s, 'shape': (%d, %d, 4), }",
	                   e, fortran ? "True" : "False", (int)h, (int)w);
	size_t hl = (size_t)len + 1 + (64 - ((size_t)len + 11) % 64) % 64;
	size_t n = (size_t)(w * h) * 4, total = 10 + hl + n * (size_t)e;
	unsigned char *buf = malloc(total);
	ck_assert_ptr_nonnull(buf);
	memcpy(buf, "\x93NUMPY\x01\x00", 8);
	buf[8] = (unsigned char)(hl & 0xff);
	buf[9] = (unsigned char)(hl >> 8);
	memset(buf + 10, ' ', hl);
	memcpy(buf + 10, dict, (size_t)len);
	buf[10 + hl - 1] = '\n';
	unsigned char *data = buf + 10 + hl;
	for (int64_t y = 0; y < h; y++)
		for (int64_t x = 0; x < w; x++)
			for (int c = 0; c < 4; c++) {
				const float f = v[4 * (y * w + x) + c];
				const size_t at = fortran ? (size_t)(y + h * (x + w * c)) : (size_t)(4 * (y * w + x) + c);
				if (e == 8) {
					/* a float64 a little off the float32 value, as a float64
					 * pipeline gives: it must round back to f */
					const double d = (double)f * (1 + 0x1p-30);
					memcpy(data + 8 * at, &d, 8);
				} else {
					memcpy(data + 4 * at, &f, 4);
				}
			}
	snprintf(name, sizeof name, "%d.npy", (int)r);
	write_raw(dir, name, buf, total);
	free(buf);
}

/* numpy's defaults for float64 and transposed arrays: read as the float32
 * C-order file of the same values, converted once (and counted). */
START_TEST(npy_float64_and_fortran_as_numpy_writes)
{
	const int64_t w = 23, h = 17;
	cs_layers *l = make("mixed", 4, w, h, 9, 1.0);
	cs_schedule *s = plan_ok("2-3-swap", 4, w, h);
	struct cs_err err;
	cs_sim_result *want;
	ck_assert_int_eq(cs_simulate(s, l, NULL, &want, &err), CS_OK);
	static const struct {
		int e;
		bool fortran;
	} kinds[] = {{4, false}, {8, false}, {4, true}, {8, true}};
	for (size_t k = 0; k < 4; k++) {
		char *dir = mkdtemp(strdup(dir_template));
		ck_assert_ptr_nonnull(dir);
		/* ranks mix the kinds: rank r is written as kind (k + r) % 4 */
		int32_t expect = 0;
		for (int32_t r = 0; r < 4; r++) {
			float *v = read_all(l, r);
			const size_t kr = (k + (size_t)r) % 4;
			write_numpy(dir, r, v, w, h, kinds[kr].e, kinds[kr].fortran);
			expect += kinds[kr].e == 8 || kinds[kr].fortran;
			/* cs_npy_load converts alike */
			char name[32];
			snprintf(name, sizeof name, "%d.npy", (int)r);
			char *path = path_in(dir, name);
			float *back;
			int64_t bw, bh;
			ck_assert_int_eq(cs_npy_load(path, &back, &bw, &bh, &err), CS_OK);
			ck_assert(bw == w && bh == h);
			ck_assert_mem_eq(back, v, (size_t)(w * h) * 16);
			free(back);
			free(path);
			free(v);
		}
		cs_layers *f;
		ck_assert_msg(cs_layers_npy(dir, 4, w, h, false, &f, &err) == CS_OK, "%s", err.msg);
		ck_assert_int_eq(cs_layers_npy_converted(f), expect);
		cs_sim_result *got;
		ck_assert_int_eq(cs_simulate(s, f, NULL, &got, &err), CS_OK);
		ck_assert_mem_eq(cs_sim_image(got), cs_sim_image(want), (size_t)(w * h) * 16);
		cs_sim_result_free(got);
		cs_layers_free(f);
		for (int32_t r = 0; r < 4; r++) {
			char name[32];
			snprintf(name, sizeof name, "%d.npy", (int)r);
			char *path = path_in(dir, name);
			remove(path);
			free(path);
		}
		rmdir(dir);
		free(dir);
	}
	ck_assert_int_eq(cs_layers_npy_converted(l), 0);
	/* a bad value in a converted file is named with that file and pixel */
	char *dir = mkdtemp(strdup(dir_template));
	float v[48] = {0};
	v[4 * 6 + 3] = NAN;
	write_numpy(dir, 0, v, 4, 3, 8, true);
	ck_assert_int_eq(open_one(dir, false, &err, NULL), CS_EINVAL);
	ck_assert_msg(strstr(err.msg, "/0.npy: pixel (x 2, y 1) A = nan is NaN"), "%s", err.msg);
	char *p = path_in(dir, "0.npy");
	remove(p);
	free(p);
	rmdir(dir);
	free(dir);
	cs_sim_result_free(want);
	cs_schedule_free(s);
	cs_layers_free(l);
}
END_TEST

/* Kept bricks (cs_layers_keep) read as rendered: every rank, ranges that
 * cut its runs, the whole image; a simulation the same to the bit (the
 * traffic: test_traffic.c); a budget too small keeps nothing, half of it some ranks and no
 * more than it; the other scenes keep nothing. */
static void same_reads(cs_layers *a, cs_layers *b, int32_t n, int64_t P)
{
	struct cs_err err;
	float *va = malloc((size_t)P * 16), *vb = malloc((size_t)P * 16);
	const int64_t cuts[][2] = {{0, P}, {0, 1}, {P / 3, P / 2}, {P / 2 + 7, P - 5}, {P - 1, P}, {5, 5}};
	for (int32_t r = 0; r < n; r++)
		for (size_t c = 0; c < sizeof cuts / sizeof *cuts; c++) {
			const int64_t b0 = cuts[c][0], b1 = cuts[c][1];
			ck_assert_int_eq(cs_layers_read(a, r, b0, b1, va, &err), CS_OK);
			ck_assert_int_eq(cs_layers_read(b, r, b0, b1, vb, &err), CS_OK);
			ck_assert_msg(memcmp(va, vb, (size_t)(b1 - b0) * 16) == 0, "rank %d [%lld, %lld)", (int)r,
			              (long long)b0, (long long)b1);
		}
	free(va);
	free(vb);
}

START_TEST(kept_bricks_read_as_rendered)
{
	const int32_t n = 12;
	const int64_t w = 96, h = 80, P = w * h;
	cs_schedule *s = plan_ok("radix-k", n, w, h);
	struct cs_err err;
	cs_layers *plain = make("bricks", n, w, h, 4, 1.0), *kept = make("bricks", n, w, h, 4, 1.0);
	ck_assert_int_eq(cs_layers_keep(kept, -1, &err), CS_EINVAL);
	ck_assert_int_eq(cs_layers_keep(kept, (int64_t)1 << 30, &err), CS_OK);
	ck_assert_int_eq(cs_layers_kept(kept), 0);
	same_reads(plain, kept, n, P);
	const int64_t all = cs_layers_kept(kept);
	ck_assert_int_gt(all, 0);
	same_reads(plain, kept, n, P); /* now from what is kept */
	ck_assert_int_eq(cs_layers_kept(kept), all);
	/* a simulation, windows cutting the runs */
	struct cs_sim_options o = cs_sim_options_default();
	o.window = 61;
	cs_sim_result *ra, *rb;
	ck_assert_int_eq(cs_simulate(s, plain, &o, &ra, &err), CS_OK);
	ck_assert_int_eq(cs_simulate(s, kept, &o, &rb, &err), CS_OK);
	ck_assert_mem_eq(cs_sim_image(ra), cs_sim_image(rb), (size_t)P * 16);
	cs_sim_result_free(ra);
	cs_sim_result_free(rb);
	/* budgets: none fits one byte; half keeps some, within it */
	const int64_t budgets[] = {1, all / 2};
	for (size_t i = 0; i < 2; i++) {
		cs_layers *part = make("bricks", n, w, h, 4, 1.0);
		ck_assert_int_eq(cs_layers_keep(part, budgets[i], &err), CS_OK);
		same_reads(plain, part, n, P);
		same_reads(plain, part, n, P);
		ck_assert_int_le(cs_layers_kept(part), budgets[i]);
		if (i == 0)
			ck_assert_int_eq(cs_layers_kept(part), 0);
		else
			ck_assert_int_gt(cs_layers_kept(part), 0);
		cs_layers_free(part);
	}
	/* 0 frees what is kept, and reads go on as rendered */
	ck_assert_int_eq(cs_layers_keep(kept, 0, &err), CS_OK);
	ck_assert_int_eq(cs_layers_kept(kept), 0);
	same_reads(plain, kept, n, P);
	ck_assert_int_eq(cs_layers_kept(kept), 0);
	cs_layers *thin = make("thin", n, w, h, 4, 0.5);
	ck_assert_int_eq(cs_layers_keep(thin, (int64_t)1 << 30, &err), CS_OK);
	same_reads(thin, thin, n, P);
	ck_assert_int_eq(cs_layers_kept(thin), 0);
	cs_layers_free(thin);
	cs_layers_free(plain);
	cs_layers_free(kept);
	cs_schedule_free(s);
}
END_TEST

/* The caller's images in memory simulate as the scene they were read from;
 * a bad pixel is named with its image. */
START_TEST(memory_layers_as_the_scene)
{
	const int64_t w = 19, h = 13;
	cs_layers *l = make("mixed", 5, w, h, 3, 1.0);
	float *v[5];
	for (int32_t r = 0; r < 5; r++)
		v[r] = read_all(l, r);
	struct cs_err err;
	cs_layers *m;
	ck_assert_int_eq(cs_layers_memory(5, w, h, (const float *const *)v, false, &m, &err), CS_OK);
	cs_schedule *s = plan_ok("radix-k", 5, w, h);
	cs_sim_result *a, *b;
	ck_assert_int_eq(cs_simulate(s, l, NULL, &a, &err), CS_OK);
	ck_assert_int_eq(cs_simulate(s, m, NULL, &b, &err), CS_OK);
	ck_assert_mem_eq(cs_sim_image(a), cs_sim_image(b), (size_t)(w * h) * 16);
	cs_sim_result_free(a);
	cs_sim_result_free(b);
	v[2][4 * (3 * w + 4) + 1] = 2.0f; /* G > alpha at (4, 3) */
	ck_assert_int_eq(cs_simulate(s, m, NULL, &b, &err), CS_EINVAL);
	ck_assert_msg(strstr(err.msg, "image 2: pixel (x 4, y 3) G = 2 exceeds alpha"), "%s", err.msg);
	cs_layers_free(m);
	const float *none[5] = {v[0], v[1], NULL, v[3], v[4]};
	ck_assert_int_eq(cs_layers_memory(5, w, h, none, false, &m, &err), CS_EINVAL);
	ck_assert_ptr_nonnull(strstr(err.msg, "image 2: no pixels"));
	for (int32_t r = 0; r < 5; r++)
		free(v[r]);
	cs_schedule_free(s);
	cs_layers_free(l);
}
END_TEST

START_TEST(png_has_the_image_size)
{
	float v[4 * 6 * 5];
	for (int i = 0; i < 120; i++)
		v[i] = 0.25f;
	FILE *f = tmpfile();
	struct cs_err err;
	ck_assert_int_eq(cs_png_write(f, v, 6, 5, &err), CS_OK);
	rewind(f);
	unsigned char head[24];
	ck_assert_uint_eq(fread(head, 1, 24, f), 24);
	ck_assert_mem_eq(head, "\x89PNG\r\n\x1a\n", 8);
	ck_assert_mem_eq(head + 12, "IHDR", 4);
	ck_assert_uint_eq(head[19], 6); /* big-endian width */
	ck_assert_uint_eq(head[23], 5);
	fclose(f);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("layers");
	TCase *tc = tcase_create("layers");
	tcase_set_timeout(tc, 300);
	tcase_add_test(tc, scenes_keep_the_premultiplied_contract);
	tcase_add_test(tc, scenes_are_deterministic_and_seeded);
	tcase_add_test(tc, stress_scenes_are_what_they_say);
	tcase_add_test(tc, coverage_sets_the_active_area);
	tcase_add_test(tc, bricks_order_is_a_permutation_by_depth);
	tcase_add_test(tc, npy_layers_simulate_like_the_scene);
	tcase_add_test(tc, npy_read_refuses_a_shape_beyond_the_data);
	tcase_add_test(tc, npy_pixels_that_break_the_contract);
	tcase_add_test(tc, npy_headers_that_do_not_fit);
	tcase_add_test(tc, png_has_the_image_size);
	tcase_add_test(tc, npy_float64_and_fortran_as_numpy_writes);
	tcase_add_test(tc, memory_layers_as_the_scene);
	tcase_add_test(tc, kept_bricks_read_as_rendered);
	suite_add_tcase(s, tc);
	return run_suite(s);
}
