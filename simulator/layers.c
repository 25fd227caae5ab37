/* Partial images: the built-in scenes and folders of .npy files.
 *
 * Hash scenes (full and the stress scenes) give each pixel of each rank a
 * value from a 64-bit mix of (seed, rank, pixel), so any window of any rank
 * is produced on its own, in any order, with the same bits.  Their active
 * area is one rectangle covering `coverage` of the image at a seeded place,
 * the same for every rank (a dataset filling part of the screen), which
 * makes the sparse benchmarks' active fraction exact at every stage.
 *
 * bricks is sort-last volume rendering in miniature: a procedural volume in
 * the unit cube (seeded Gaussian blobs sampled on a 64^3 grid), split into N
 * bricks of a nx x ny x nz grid, seen through an orthographic camera from a
 * fixed oblique direction.  Every rank ray-casts its brick front to back
 * along rays that sample at t = k dt for integer k, so each sample of a ray
 * belongs to exactly one brick and the N partial images composite, in view
 * order, to the image of the whole volume.  Rays leave a brick's screen
 * footprint blank, which is where the sparse representation pays.  Choices
 * of ours: 128 samples across the cube's diagonal, opacity kappa sigma dt
 * (clamped to 1) per sample, a blue-to-orange colour ramp. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <compsched/image.h>

#include "core.h"
#include "hash.h"
#include "layers.h"


static const struct {
	const char *name, *summary;
} scenes[] = {
	{"full", "every pixel of every rank non-blank, alpha in [0.05, 0.95] (the paper's worst case)"},
	{"bricks", "a procedural volume in N bricks, each rank ray-casts its brick (sparse)"},
	{"thin", "stress: every layer alpha 1e-3"},
	{"opaque", "stress: every layer alpha 1 - 1e-7"},
	{"denormal", "stress: colours below FLT_MIN (subnormal), alpha in [0.05, 0.95]"},
	{"mixed", "stress: each pixel of each layer one of full, thin, opaque, denormal, blank"},
};
#define NSCENES (sizeof scenes / sizeof scenes[0])

size_t cs_scene_count(void) { return NSCENES; }
const char *cs_scene_name(size_t i) { return i < NSCENES ? scenes[i].name : NULL; }
const char *cs_scene_summary(size_t i) { return i < NSCENES ? scenes[i].summary : NULL; }

/* ---- creation ---------------------------------------------------------- */

static void kept_free(cs_layers *l)
{
	if (l->kept)
		for (int32_t r = 0; r < l->n; r++) {
			free(l->kept[r].run);
			free(l->kept[r].at);
			free(l->kept[r].px);
		}
	free(l->kept);
	l->kept = NULL;
	l->kept_bytes = 0;
}

void cs_layers_free(cs_layers *l)
{
	if (!l)
		return;
	kept_free(l);
	free(l->rect);
	cs__bricks_free(&l->bricks);
	free(l->dir_path);
	free(l->offset);
	free(l->converted);
	free(l->mem);
	if (l->scratch)
		fclose(l->scratch);
	free(l);
}

static enum cs_status check_dims(int32_t n, int64_t w, int64_t h, struct cs_err *err)
{
	if (n < 1 || n > CS_MAX_RANKS)
		return cs__fail(err, CS_EINVAL, "ranks %d outside 1..%d", (int)n, (int)CS_MAX_RANKS);
	if (w < 1 || h < 1 || w > CS_MAX_PIXELS / h)
		return cs__fail(err, CS_EINVAL, "image %lldx%lld: need 1 <= W x H <= 2^53", (long long)w,
		                (long long)h);
	return CS_OK;
}

static int find_scene(const char *name)
{
	for (size_t i = 0; name && i < NSCENES; i++)
		if (strcmp(scenes[i].name, name) == 0)
			return (int)i;
	return -1;
}

static enum cs_status unknown_scene(const char *name, struct cs_err *err)
{
	char list[256] = "";
	for (size_t i = 0; i < NSCENES; i++) {
		strncat(list, i ? ", " : "", sizeof list - strlen(list) - 1);
		strncat(list, scenes[i].name, sizeof list - strlen(list) - 1);
	}
	return cs__fail(err, CS_EINVAL, "unknown scene '%s' (known: %s)", name ? name : "(null)", list);
}

/* The scene's index, after checking its name and size. */
static enum cs_status scene_of(const struct cs_scene_params *p, int *id, struct cs_err *err)
{
	*id = find_scene(p->name);
	if (*id < 0)
		return unknown_scene(p->name, err);
	return check_dims(p->ranks, p->width, p->height, err);
}

enum cs_status cs_scene_order(const struct cs_scene_params *p, int32_t *order, struct cs_err *err)
{
	int id;
	enum cs_status st = scene_of(p, &id, err);
	if (st)
		return st;
	if (id != SC_BRICKS) {
		for (int32_t r = 0; r < p->ranks; r++)
			order[r] = r;
		return CS_OK;
	}
	struct cs__bricks b = {.n = p->ranks, .w = p->width, .h = p->height};
	cs__bricks_camera(&b);
	int32_t d[3];
	cs__bricks_factor3(p->ranks, d);
	int32_t *idx = cs__bricks_view_sorted(&b, d);
	if (!idx)
		return cs__fail(err, CS_ENOMEM, "out of memory ordering %d bricks", (int)p->ranks);
	memcpy(order, idx, (size_t)p->ranks * sizeof *order);
	free(idx);
	return CS_OK;
}

enum cs_status cs_layers_scene(const struct cs_scene_params *p, cs_layers **out, struct cs_err *err)
{
	*out = NULL;
	int id;
	enum cs_status st = scene_of(p, &id, err);
	if (st)
		return st;
	if (!(p->coverage > 0 && p->coverage <= 1))
		return cs__fail(err, CS_EINVAL, "coverage %g outside (0, 1]", p->coverage);
	cs_layers *l = calloc(1, sizeof *l);
	if (!l)
		return cs__fail(err, CS_ENOMEM, "out of memory");
	l->kind = (enum scene_id)id;
	l->n = p->ranks;
	l->w = p->width;
	l->h = p->height;
	l->seed = p->seed;
	l->bricks = (struct cs__bricks){.n = l->n, .w = l->w, .h = l->h, .seed = l->seed};
	size_t n = (size_t)p->ranks;
	l->rect = malloc(n * sizeof *l->rect);
	if (!l->rect)
		goto oom;
	if (l->kind == SC_BRICKS) {
		if (p->order) {
			/* every rank exactly once */
			char *seen = calloc(n, 1);
			if (!seen)
				goto oom;
			for (size_t i = 0; i < n; i++) {
				if (p->order[i] < 0 || p->order[i] >= p->ranks || seen[p->order[i]]) {
					free(seen);
					cs_layers_free(l);
					return cs__fail(err, CS_EINVAL, "order[%zu]: not a permutation of 0..%d", i,
					                (int)p->ranks - 1);
				}
				seen[p->order[i]] = 1;
			}
			free(seen);
		}
		struct cs__bricks *b = &l->bricks;
		cs__bricks_camera(b);
		int32_t d[3];
		cs__bricks_factor3(p->ranks, d);
		int32_t *idx = cs__bricks_view_sorted(b, d);
		b->brick = malloc(n * sizeof *b->brick);
		if (!idx || !b->brick || !cs__bricks_volume(b)) {
			free(idx);
			goto oom;
		}
		/* the brick at view depth i is rendered by order[i] */
		for (size_t i = 0; i < n; i++) {
			int32_t r = p->order ? p->order[i] : (int32_t)i;
			b->brick[r] = cs__bricks_grid_brick(d, idx[i]);
			l->rect[r] = cs__bricks_footprint(b, &b->brick[r]);
			/* an empty brick renders nothing: no footprint to cast rays in */
			if (cs__bricks_empty(b, &b->brick[r]))
				l->rect[r].x1 = l->rect[r].x0, l->rect[r].y1 = l->rect[r].y0;
		}
		free(idx);
	} else {
		double side = sqrt(p->coverage);
		int64_t rw = (int64_t)llround(side * (double)l->w), rh = (int64_t)llround(side * (double)l->h);
		rw = rw < 1 ? 1 : rw;
		rh = rh < 1 ? 1 : rh;
		/* one rectangle for every rank: a dataset that fills `coverage` of
		 * the screen, so the composite is as sparse as each layer */
		uint64_t hsh = cs__hash3(l->seed, 0x5ec7, 0);
		int64_t x0 = (int64_t)((hsh & 0xffffffffu) % (uint64_t)(l->w - rw + 1));
		int64_t y0 = (int64_t)((hsh >> 32) % (uint64_t)(l->h - rh + 1));
		for (size_t r = 0; r < n; r++)
			l->rect[r] = (struct cs__rect){x0, y0, x0 + rw, y0 + rh};
	}
	*out = l;
	return CS_OK;
oom:
	cs_layers_free(l);
	return cs__fail(err, CS_ENOMEM, "out of memory creating scene '%s'", p->name);
}

static char *join(const char *dir, int32_t r)
{
	size_t len = strlen(dir) + 24;
	char *s = malloc(len);
	if (s)
		snprintf(s, len, "%s/%d.npy", dir, (int)r);
	return s;
}

enum cs_status cs_layers_memory(int32_t ranks, int64_t width, int64_t height,
                                const float *const *images, bool clamp, cs_layers **out,
                                struct cs_err *err)
{
	*out = NULL;
	enum cs_status st = check_dims(ranks, width, height, err);
	if (st)
		return st;
	for (int32_t r = 0; r < ranks; r++)
		if (!images || !images[r])
			return cs__fail(err, CS_EINVAL, "image %d: no pixels", (int)r);
	cs_layers *l = calloc(1, sizeof *l);
	if (!l || !(l->mem = malloc((size_t)ranks * sizeof *l->mem))) {
		cs_layers_free(l);
		return cs__fail(err, CS_ENOMEM, "out of memory");
	}
	memcpy(l->mem, images, (size_t)ranks * sizeof *l->mem);
	l->kind = SC_MEMORY;
	l->n = ranks;
	l->w = width;
	l->h = height;
	l->clamp = clamp;
	*out = l;
	return CS_OK;
}

/* Rank r's image (f, at its start) into the scratch file as float32 C
 * order. */
static enum cs_status convert(cs_layers *l, int32_t r, FILE *f, const char *path,
                              struct cs_err *err)
{
	if (!l->scratch && !(l->scratch = tmpfile()))
		return cs__fail(err, CS_EIO, "a scratch file for converting %s: %s", path, strerror(errno));
	rewind(f);
	float *px;
	int64_t w, h;
	enum cs_status st = cs_npy_read(f, path, &px, &w, &h, err);
	if (st)
		return st;
	if (fseeko(l->scratch, 0, SEEK_END) != 0) {
		free(px);
		return cs__fail(err, CS_EIO, "scratch file: %s", strerror(errno));
	}
	l->offset[r] = (int64_t)ftello(l->scratch);
	const size_t n = (size_t)(w * h) * 4;
	if (fwrite(px, sizeof *px, n, l->scratch) != n || fflush(l->scratch) != 0)
		st = cs__fail(err, CS_EIO, "scratch file for %s: %s", path, strerror(errno));
	free(px);
	l->converted[r] = true;
	l->nconverted++;
	return st;
}

int32_t cs_layers_npy_converted(const cs_layers *l) { return l->kind == SC_NPY ? l->nconverted : 0; }

enum cs_status cs_layers_npy(const char *dir, int32_t ranks, int64_t width, int64_t height,
                             bool clamp, cs_layers **out, struct cs_err *err)
{
	*out = NULL;
	enum cs_status st = check_dims(ranks, width, height, err);
	if (st)
		return st;
	cs_layers *l = calloc(1, sizeof *l);
	if (!l || !(l->dir_path = strdup(dir)) ||
	    !(l->offset = malloc((size_t)ranks * sizeof *l->offset)) ||
	    !(l->converted = calloc((size_t)ranks, sizeof *l->converted))) {
		cs_layers_free(l);
		return cs__fail(err, CS_ENOMEM, "out of memory");
	}
	l->kind = SC_NPY;
	l->n = ranks;
	l->w = width;
	l->h = height;
	l->clamp = clamp;
	for (int32_t r = 0; r < ranks; r++) {
		char *path = join(dir, r);
		if (!path) {
			cs_layers_free(l);
			return cs__fail(err, CS_ENOMEM, "out of memory");
		}
		FILE *f = fopen(path, "rb");
		if (!f) {
			st = cs__fail(err, CS_EIO, "%s: %s", path, strerror(errno));
			free(path);
			cs_layers_free(l);
			return st;
		}
		struct cs_npy_info in;
		st = cs_npy_info(f, path, &in, err);
		const int64_t w = st ? 0 : in.width, h = st ? 0 : in.height;
		if (!st && (w != width || h != height))
			st = cs__fail(err, CS_EINVAL, "%s: image is %lldx%lld, the schedule's is %lldx%lld",
			              path, (long long)w, (long long)h, (long long)width, (long long)height);
		if (!st && (in.element_bytes != 4 || in.fortran_order)) {
			/* as numpy writes float64 or transposed images: read whole (one
			 * image at a time), once, into the scratch file in float32 C
			 * order, where the windows are read from */
			st = convert(l, r, f, path, err);
		} else if (!st) {
			l->offset[r] = in.data_offset;
			/* the file must hold all the pixels its header promises */
			if (fseeko(f, 0, SEEK_END) != 0) {
				st = cs__fail(err, CS_EIO, "%s: %s", path, strerror(errno));
			} else {
				off_t size = ftello(f);
				int64_t need = l->offset[r] + w * h * 16;
				if (size < need)
					st = cs__fail(err, CS_EINVAL, "%s: %lld bytes, the header needs %lld", path,
					              (long long)size, (long long)need);
			}
		}
		fclose(f);
		free(path);
		if (st) {
			cs_layers_free(l);
			return st;
		}
	}
	*out = l;
	return CS_OK;
}

int32_t cs_layers_ranks(const cs_layers *l) { return l->n; }
int64_t cs_layers_width(const cs_layers *l) { return l->w; }
int64_t cs_layers_height(const cs_layers *l) { return l->h; }

/* ---- keeping the bricks' pixels ------------------------------------------ */

enum cs_status cs_layers_keep(cs_layers *l, int64_t bytes, struct cs_err *err)
{
	if (bytes < 0)
		return cs__fail(err, CS_EINVAL, "keep %lld bytes of rendered pixels: negative",
		                (long long)bytes);
	if (bytes == 0 || l->kind != SC_BRICKS) {
		kept_free(l);
		l->keep_budget = 0;
		return CS_OK;
	}
	if (!l->kept && !(l->kept = calloc((size_t)l->n, sizeof *l->kept)))
		return cs__fail(err, CS_ENOMEM, "out of memory");
	l->keep_budget = bytes;
	return CS_OK;
}

int64_t cs_layers_kept(const cs_layers *l) { return l->kept_bytes; }

enum { KEPT_RUN_BYTES = 3 * sizeof(int64_t), KEPT_PIXEL_BYTES = 16 };

/* Row y's pixels where rank r's rays may take a sample of its brick,
 * within its footprint: n intervals in iv (2 CS__BRICKS_HITS_MAX), n
 * returned; outside them every pixel is blank. */
static int64_t row_hits(const cs_layers *l, int32_t r, int64_t y, int64_t *iv)
{
	const struct cs__rect *rc = &l->rect[r];
	int64_t xa, xb;
	cs__bricks_row_span(&l->bricks, &l->bricks.brick[r], y, &xa, &xb);
	xa = xa > rc->x0 ? xa : rc->x0;
	xb = xb < rc->x1 ? xb : rc->x1;
	return cs__bricks_row_hits(&l->bricks, &l->bricks.brick[r], y, xa, xb, iv);
}

/* Render rank r whole into its kept image, if the most it can take (its
 * rows' hits, every pixel active, a run each other pixel) fits the budget
 * left; the hits are cheap to find, so a rank that does not fit costs
 * nothing here and is rendered window by window, as unkept.  False on
 * out of memory. */
static bool keep_rank(cs_layers *l, int32_t r)
{
	struct cs__kept *k = &l->kept[r];
	k->done = true; /* tried: kept, or rendered on every read */
	const struct cs__rect *rc = &l->rect[r];
	const struct cs__brick *b = &l->bricks.brick[r];
	int64_t most = 0, most_runs = 0, iv[2 * CS__BRICKS_HITS_MAX];
	for (int64_t y = rc->y0; y < rc->y1; y++)
		for (int64_t i = 0, n = row_hits(l, r, y, iv); i < n; i++) {
			most += iv[2 * i + 1] - iv[2 * i];
			most_runs += (iv[2 * i + 1] - iv[2 * i] + 1) / 2;
		}
	if (most * KEPT_PIXEL_BYTES + most_runs * (int64_t)KEPT_RUN_BYTES > l->keep_budget - l->kept_bytes)
		return true;
	float *px = malloc((size_t)(most > 0 ? most : 1) * 16);
	int64_t *run = malloc((size_t)(most_runs > 0 ? most_runs : 1) * 2 * sizeof *run);
	int64_t *at = malloc((size_t)(most_runs > 0 ? most_runs : 1) * sizeof *at);
	if (!px || !run || !at) {
		free(px);
		free(run);
		free(at);
		return false;
	}
	int64_t npx = 0, nruns = 0;
	for (int64_t y = rc->y0; y < rc->y1; y++) {
		const int64_t n = row_hits(l, r, y, iv);
		for (int64_t i = 0; i < n; i++)
			for (int64_t x = iv[2 * i]; x < iv[2 * i + 1]; x++) {
				if (!cs__bricks_cast(&l->bricks, b, x, y, px + 4 * npx))
					continue;
				const int64_t p = y * l->w + x;
				if (nruns && run[2 * nruns - 1] == p) {
					run[2 * nruns - 1] = p + 1;
				} else {
					run[2 * nruns] = p;
					run[2 * nruns + 1] = p + 1;
					at[nruns++] = npx;
				}
				npx++;
			}
	}
	/* down to what was found, so that the budget is the memory held (the
	 * hits, with their slack, hold more pixels than the brick covers) */
	float *px2 = realloc(px, (size_t)(npx > 0 ? npx : 1) * 16);
	int64_t *run2 = realloc(run, (size_t)(nruns > 0 ? nruns : 1) * 2 * sizeof *run);
	int64_t *at2 = realloc(at, (size_t)(nruns > 0 ? nruns : 1) * sizeof *at);
	k->nruns = nruns;
	k->run = run2 ? run2 : run;
	k->at = at2 ? at2 : at;
	k->px = px2 ? px2 : px;
	l->kept_bytes += npx * KEPT_PIXEL_BYTES + nruns * (int64_t)KEPT_RUN_BYTES;
	return true;
}

/* read_sparse's pixels and runs from a kept image */
static bool read_kept(const struct cs__kept *k, int64_t begin, int64_t end, float *rgba,
                      struct cs_runs *runs)
{
	int64_t lo = 0, hi = k->nruns;
	while (lo < hi) {
		const int64_t mid = lo + (hi - lo) / 2;
		if (k->run[2 * mid + 1] <= begin)
			lo = mid + 1;
		else
			hi = mid;
	}
	int64_t last = lo;
	while (last < k->nruns && k->run[2 * last] < end)
		last++;
	if (!cs__runs_reserve(runs, runs->n + (size_t)(last - lo)))
		return false;
	for (int64_t i = lo; i < last; i++) {
		const int64_t a = k->run[2 * i] > begin ? k->run[2 * i] : begin;
		const int64_t e = k->run[2 * i + 1] < end ? k->run[2 * i + 1] : end;
		memcpy(rgba + 4 * (a - begin), k->px + 4 * (k->at[i] + (a - k->run[2 * i])),
		       (size_t)(e - a) * 16);
		cs__runs_append(runs, (uint32_t)(a - begin), (uint32_t)(e - begin));
	}
	return true;
}

/* ---- reading ----------------------------------------------------------- */

static void hash_pixel(enum scene_id kind, uint64_t h, float px[4])
{
	if (kind == SC_MIXED) {
		static const enum scene_id pick[8] = {SC_FULL, SC_THIN, SC_OPAQUE, SC_DENORMAL,
		                                      SC_FULL, SC_THIN, SC_OPAQUE, SC_NPY};
		kind = pick[h >> 61];
		if (kind == SC_NPY) { /* blank */
			px[0] = px[1] = px[2] = px[3] = 0;
			return;
		}
		h = cs__mix64(h);
	}
	float a;
	switch (kind) {
	case SC_THIN: a = 1e-3f; break;
	case SC_OPAQUE: a = 1.0f - 1e-7f; break;
	default: a = 0.05f + 0.9f * cs__u16f(h, 3); break;
	}
	if (kind == SC_DENORMAL) {
		/* colours of at most 2^-127: subnormal in float32 */
		for (int c = 0; c < 3; c++)
			px[c] = cs__u16f(h, c) * 0x1p-127f;
	} else {
		for (int c = 0; c < 3; c++)
			px[c] = a * cs__u16f(h, c);
	}
	px[3] = a;
}

/* Pixels [begin, end) of rank r's user image, read into rgba: refuse (or
 * clamp) what breaks the premultiplied contract, naming `name` and the
 * pixel, and append the runs of pixels with any non-zero channel. */
static enum cs_status check_user_pixels(const cs_layers *l, const char *name, int64_t begin,
                                        int64_t end, float *rgba, struct cs_runs *runs,
                                        struct cs_err *err)
{
	static const char chan[] = "RGBA";
	if (!cs__runs_reserve(runs, runs->n + (size_t)(end - begin + 1) / 2 + 1))
		return cs__fail(err, CS_ENOMEM, "out of memory");
	for (int64_t x = 0; x < end - begin; x++) {
		float *p = rgba + 4 * x;
		/* alpha first, so a bad alpha is named as such */
		static const int check_order[4] = {3, 0, 1, 2};
		for (int ci = 0; ci < 4; ci++) {
			int c = check_order[ci];
			float v = p[c], hi = c == 3 ? 1.0f : p[3];
			const char *why = NULL;
			if (isnan(v))
				why = "is NaN";
			else if (isinf(v))
				why = "is infinite";
			else if (v < 0)
				why = "is negative";
			else if (c == 3 && v > 1)
				why = "exceeds 1";
			else if (c < 3 && v > hi)
				why = "exceeds alpha";
			if (!why)
				continue;
			if (!l->clamp) {
				int64_t pix = begin + x;
				return cs__fail(err, CS_EINVAL,
				                "%s: pixel (x %lld, y %lld) %c = %.9g %s (premultiplied RGBA needs "
				                "0 <= colour <= alpha <= 1)",
				                name, (long long)(pix % l->w), (long long)(pix / l->w), chan[c],
				                (double)v, why);
			}
		}
		if (l->clamp) {
			float a = p[3];
			a = isnan(a) || a < 0 ? 0 : a > 1 ? 1 : a;
			p[3] = a;
			for (int c = 0; c < 3; c++)
				p[c] = isnan(p[c]) || p[c] < 0 ? 0 : p[c] > a ? a : p[c];
		}
		if (cs__pixel_active(p[3], 0))
			cs__runs_append(runs, (uint32_t)x, (uint32_t)x + 1);
	}
	return CS_OK;
}

static enum cs_status read_npy(cs_layers *l, int32_t rank, int64_t begin, int64_t end, float *rgba,
                               struct cs_runs *runs, struct cs_err *err)
{
	char *path = join(l->dir_path, rank);
	if (!path)
		return cs__fail(err, CS_ENOMEM, "out of memory");
	enum cs_status st = CS_OK;
	/* a converted image: from the scratch file (its own descriptor, so
	 * that the reads below may close it) */
	int fd = l->converted[rank] ? dup(fileno(l->scratch)) : open(path, O_RDONLY);
	if (fd < 0) {
		st = cs__fail(err, CS_EIO, "%s: %s", path, strerror(errno));
		free(path);
		return st;
	}
	size_t want = (size_t)(end - begin) * 16, got = 0;
	off_t at = (off_t)(l->offset[rank] + begin * 16);
	while (got < want) {
		ssize_t k = pread(fd, (char *)rgba + got, want - got, at + (off_t)got);
		if (k < 0 && errno == EINTR)
			continue;
		if (k <= 0) {
			st = cs__fail(err, CS_EIO, "%s: %s", path, k < 0 ? strerror(errno) : "file shrank");
			break;
		}
		got += (size_t)k;
	}
	close(fd);
	if (st) {
		free(path);
		return st;
	}
	/* .npy is little endian; so are the machines we build for. */
	st = check_user_pixels(l, path, begin, end, rgba, runs, err);
	free(path);
	return st;
}

static enum cs_status read_memory(cs_layers *l, int32_t rank, int64_t begin, int64_t end, float *rgba,
                                  struct cs_runs *runs, struct cs_err *err)
{
	memcpy(rgba, l->mem[rank] + 4 * begin, (size_t)(end - begin) * 16);
	char name[32];
	snprintf(name, sizeof name, "image %d", (int)rank);
	return check_user_pixels(l, name, begin, end, rgba, runs, err);
}

bool cs__layers_footprint(const cs_layers *l, int32_t rank, int64_t *x0, int64_t *y0, int64_t *x1,
                          int64_t *y1)
{
	if (l->kind == SC_NPY || l->kind == SC_MEMORY || !l->rect)
		return false;
	const struct cs__rect *rc = &l->rect[rank];
	*x0 = rc->x0;
	*y0 = rc->y0;
	*x1 = rc->x1;
	*y1 = rc->y1;
	return true;
}

enum cs_status cs__layers_read_sparse(cs_layers *l, int32_t rank, int64_t begin, int64_t end,
                                      float *rgba, struct cs_runs *runs, struct cs_err *err)
{
	if (rank < 0 || rank >= l->n || begin < 0 || end > l->w * l->h || begin > end)
		return cs__fail(err, CS_EINVAL, "read of rank %d [%lld, %lld) outside the layers",
		                (int)rank, (long long)begin, (long long)end);
	if (end - begin > UINT32_MAX)
		return cs__fail(err, CS_ELIMIT, "read of %lld pixels at once", (long long)(end - begin));
	if (l->kind == SC_NPY)
		return read_npy(l, rank, begin, end, rgba, runs, err);
	if (l->kind == SC_MEMORY)
		return read_memory(l, rank, begin, end, rgba, runs, err);
	if (l->kept) {
		if (!l->kept[rank].done && !keep_rank(l, rank))
			return cs__fail(err, CS_ENOMEM, "out of memory");
		if (l->kept[rank].px)
			return read_kept(&l->kept[rank], begin, end, rgba, runs)
			           ? CS_OK
			           : cs__fail(err, CS_ENOMEM, "out of memory");
	}
	const struct cs__rect *rc = &l->rect[rank];
	int64_t y0 = begin / l->w, y1 = (end - 1) / l->w;
	if (y0 < rc->y0)
		y0 = rc->y0;
	if (y1 > rc->y1 - 1)
		y1 = rc->y1 - 1;
	for (int64_t y = y0; y <= y1; y++) {
		int64_t a = y * l->w + rc->x0, b = y * l->w + rc->x1;
		a = a < begin ? begin : a;
		b = b > end ? end : b;
		if (a >= b)
			continue;
		if (!cs__runs_reserve(runs, runs->n + (size_t)(b - a + 1) / 2 + 1))
			return cs__fail(err, CS_ENOMEM, "out of memory");
		if (l->kind == SC_BRICKS) {
			/* only where the rays may take a sample of the brick: its
			 * footprint rectangle is twice its area or more, and a slab
			 * thinner than the rays' step a few pixels a row */
			int64_t iv[2 * CS__BRICKS_HITS_MAX];
			const int64_t n = row_hits(l, rank, y, iv);
			for (int64_t i = 0; i < n; i++) {
				const int64_t pa = y * l->w + iv[2 * i], pb = y * l->w + iv[2 * i + 1];
				for (int64_t p = pa > a ? pa : a; p < (pb < b ? pb : b); p++)
					if (cs__bricks_cast(&l->bricks, &l->bricks.brick[rank], p % l->w, y,
					                    rgba + 4 * (p - begin)))
						cs__runs_append(runs, (uint32_t)(p - begin),
						                (uint32_t)(p - begin + 1));
			}
			continue;
		}
		for (int64_t p = a; p < b; p++) {
			float *px = rgba + 4 * (p - begin);
			hash_pixel(l->kind, cs__hash3(l->seed, (uint64_t)rank, (uint64_t)p), px);
			if (cs__pixel_active(px[3], 0))
				cs__runs_append(runs, (uint32_t)(p - begin), (uint32_t)(p - begin + 1));
		}
	}
	return CS_OK;
}

enum cs_status cs_layers_read(cs_layers *l, int32_t rank, int64_t begin, int64_t end, float *rgba,
                              struct cs_err *err)
{
	if (begin < 0 || end < begin || end > l->w * l->h)
		return cs__fail(err, CS_EINVAL, "read [%lld, %lld) outside [0, %lld)", (long long)begin,
		                (long long)end, (long long)(l->w * l->h));
	memset(rgba, 0, (size_t)(end - begin) * 16);
	struct cs_runs runs = {0};
	enum cs_status st = CS_OK;
	/* in slices, so the 32-bit run offsets hold for any range */
	for (int64_t b = begin; b < end && !st; b += (int64_t)1 << 30) {
		int64_t e = end - b > ((int64_t)1 << 30) ? b + ((int64_t)1 << 30) : end;
		runs.n = 0;
		st = cs__layers_read_sparse(l, rank, b, e, rgba + 4 * (b - begin), &runs, err);
	}
	cs__runs_free(&runs);
	return st;
}
