/* The per-rank step: formats, the over operator, packing and blend records.
 *
 * The over operator is the paper's (section 3, after Porter and Duff) on
 * premultiplied colour: out = front + (1 - alpha_front) back, per channel,
 * alpha included.  A blank pixel (all zero) is its identity on both sides,
 * exactly, in floating point: f + (1 - 0) 0 = f and 0 + (1 - 0) b = b.  So
 * skipping blank pixels changes no bit of the result, which is what lets the
 * sparse path and the dense path agree bit for bit.
 *
 * Association order: a blend record folds its sources as a balanced tree
 * in visibility order, in float32, and rounds to the storage format once at
 * the end: the first p sources (p the largest power of two below k) as a
 * tree, over the rest as a tree, so that ((s0 s1)(s2 s3)) s4 for five.  A
 * chain ((s0 over s1) over s2) ... is as many operations, but a layer's
 * value then passes through up to k - 1 roundings instead of ceil(log2 k),
 * and at N = 1024 thin layers direct send's one record per piece was 12
 * times less accurate than 2-3 swap (issue 29; docs/error-bound.md,
 * docs/stability.md).  At N = 2^m direct send's tree is binary swap's, bit
 * for bit (tested).  Two and three sources fold as a chain does.  Blank
 * sources are skipped per pixel, which by the identity above is the same
 * tree. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "kernel.h"

#define CHUNK 256 /* pixels decoded at a time: 4 KiB of float32, in L1 */

/* Grow *v (of *cap elements of size elem) to hold at least need, doubling
 * from first; false when out of memory, leaving *v as it was. */
static bool grow(void **v, size_t *cap, size_t need, size_t elem, size_t first)
{
	if (need <= *cap)
		return true;
	size_t n = *cap ? *cap : first;
	while (n < need)
		n *= 2;
	void *p = realloc(*v, n * elem);
	if (!p)
		return false;
	*v = p;
	*cap = n;
	return true;
}

bool cs__runs_reserve(struct cs_runs *r, size_t cap)
{
	void *v = r->v;
	bool ok = grow(&v, &r->cap, cap, sizeof *r->v, 64);
	r->v = v;
	return ok;
}

void cs__runs_free(struct cs_runs *r)
{
	free(r->v);
	*r = (struct cs_runs){0};
}

bool cs__bytes_reserve(struct cs_bytes *b, size_t cap)
{
	void *v = b->v;
	bool ok = grow(&v, &b->cap, cap, 1, 4096);
	b->v = v;
	return ok;
}

void cs__bytes_free(struct cs_bytes *b)
{
	free(b->v);
	*b = (struct cs_bytes){0};
}

/* ---- formats ----------------------------------------------------------- */

uint16_t cs__float_to_half(float x)
{
	uint32_t u;
	memcpy(&u, &x, sizeof u);
	uint16_t sign = (uint16_t)((u >> 16) & 0x8000u);
	uint32_t a = u & 0x7fffffffu;
	if (a >= 0x7f800000u) /* Inf stays Inf, NaN stays a quiet NaN */
		return (uint16_t)(sign | 0x7c00u | (a > 0x7f800000u ? 0x200u : 0u));
	if (a >= 0x477ff000u) /* >= 65520 rounds to Inf */
		return (uint16_t)(sign | 0x7c00u);
	if (a < 0x38800000u) {
		/* Below 2^-14 the half is subnormal, in units of 2^-24; adding and
		 * removing 2^23 rounds |x| 2^24 (< 2^10) to an integer, to nearest
		 * even, in the current (default) rounding mode. */
		float v = fabsf(x) * 16777216.0f;
		volatile float t = v + 8388608.0f;
		float r = t - 8388608.0f;
		return (uint16_t)(sign | (uint16_t)r);
	}
	uint32_t h = ((a >> 23) - 112u) << 10 | ((a >> 13) & 0x3ffu);
	uint32_t rem = a & 0x1fffu;
	if (rem > 0x1000u || (rem == 0x1000u && (h & 1u)))
		h++; /* a carry into the exponent is the correct rounding too */
	return (uint16_t)(sign | h);
}

float cs__half_to_float(uint16_t h)
{
	uint32_t sign = (uint32_t)(h & 0x8000u) << 16;
	uint32_t e = (h >> 10) & 0x1fu, m = h & 0x3ffu;
	uint32_t u;
	if (e == 0) {
		float v = (float)m * 5.9604644775390625e-8f; /* m 2^-24, exact */
		return sign ? -v : v;
	}
	if (e == 31)
		u = sign | 0x7f800000u | (m << 13);
	else
		u = sign | ((e + 112u) << 23) | (m << 13);
	float f;
	memcpy(&f, &u, sizeof f);
	return f;
}

/* Half conversions in hardware where the CPU has F16C (every x86-64 with
 * AVX2 does): eight values per instruction instead of a branchy scalar
 * loop, which made rgba16f 17 times slower than rgba32f.  The instruction
 * rounds to nearest even, as cs__float_to_half does, and handles subnormals
 * exactly, so the bits agree (tested on every finite half and on ties). */
#if defined(__x86_64__) && defined(__GNUC__)
#include <cpuid.h>
#include <stdatomic.h>
#include <immintrin.h>
#define CS_F16C 1
__attribute__((target("avx,f16c"))) static void decode_half_f16c(float *out, const uint8_t *in,
                                                                 size_t n)
{
	size_t i = 0;
	for (; i + 8 <= n; i += 8)
		_mm256_storeu_ps(out + i, _mm256_cvtph_ps(_mm_loadu_si128((const __m128i *)(in + 2 * i))));
	for (; i < n; i++) {
		uint16_t h;
		memcpy(&h, in + 2 * i, 2);
		out[i] = cs__half_to_float(h);
	}
}

__attribute__((target("avx,f16c"))) static void encode_half_f16c(uint8_t *out, const float *in,
                                                                 size_t n)
{
	size_t i = 0;
	for (; i + 8 <= n; i += 8)
		_mm_storeu_si128((__m128i *)(out + 2 * i),
		                 _mm256_cvtps_ph(_mm256_loadu_ps(in + i), _MM_FROUND_TO_NEAREST_INT));
	for (; i < n; i++) {
		uint16_t h = cs__float_to_half(in[i]);
		memcpy(out + 2 * i, &h, 2);
	}
}

static bool have_f16c(void)
{
	/* F16C is CPUID.1:ECX bit 29; asked of cpuid directly because clang's
	 * __builtin_cpu_supports does not know "f16c" (AVX also covers the OS
	 * saving the YMM state).  Asked once: cpuid traps to the hypervisor in
	 * a VM, and asked at every decode (256 pixels or fewer) it took 2-3
	 * swap's rgba16f composite at N = 64, 1024x1024 to 1.72 s on this VM,
	 * against 0.135 s asked once (`simulate --format rgba16f`).  Every
	 * thread computes the same answer, so a relaxed race on the cache is
	 * harmless. */
	static _Atomic int known = -1;
	int k = atomic_load_explicit(&known, memory_order_relaxed);
	if (k < 0) {
		unsigned a, b, c, d;
		k = __builtin_cpu_supports("avx") && __get_cpuid(1, &a, &b, &c, &d) && (c >> 29 & 1u);
		atomic_store_explicit(&known, k, memory_order_relaxed);
	}
	return k;
}
#endif

void cs__decode(enum cs_format f, float *out, const uint8_t *in, size_t n)
{
	switch (f) {
	case CS_RGBA32F:
		memcpy(out, in, n * 16);
		return;
	case CS_RGBA16F:
#ifdef CS_F16C
		if (have_f16c()) {
			decode_half_f16c(out, in, 4 * n);
			return;
		}
#endif
		for (size_t i = 0; i < 4 * n; i++) {
			uint16_t h;
			memcpy(&h, in + 2 * i, 2);
			out[i] = cs__half_to_float(h);
		}
		return;
	case CS_RGBA8:
		/* x / 255 correctly rounded: the decoded value nearest the unorm
		 * (a vector division; a 256-entry table measured slower) */
		for (size_t i = 0; i < 4 * n; i++)
			out[i] = (float)in[i] / 255.0f;
		return;
	}
}

void cs__encode(enum cs_format f, uint8_t *out, const float *in, size_t n)
{
	switch (f) {
	case CS_RGBA32F:
		memcpy(out, in, n * 16);
		return;
	case CS_RGBA16F:
#ifdef CS_F16C
		if (have_f16c()) {
			encode_half_f16c(out, in, 4 * n);
			return;
		}
#endif
		for (size_t i = 0; i < 4 * n; i++) {
			uint16_t h = cs__float_to_half(in[i]);
			memcpy(out + 2 * i, &h, 2);
		}
		return;
	case CS_RGBA8:
		/* Nearest unorm8; inputs are in [0, 1] by the premultiplied
		 * contract, and rounding is monotonic, so colour <= alpha survives. */
		for (size_t i = 0; i < 4 * n; i++) {
			float v = in[i] * 255.0f + 0.5f;
			out[i] = v <= 0.0f ? 0 : v >= 255.0f ? 255 : (uint8_t)v;
		}
		return;
	}
}

/* The kernels the simulator spends its blend time in.  On x86-64 they are
 * also compiled for AVX2 and picked at load time (two pixels per vector
 * instead of one); with no FMA contraction in ISO C mode both versions do
 * the same IEEE operations, so the bits do not depend on the machine. */
#if defined(__x86_64__) && defined(__GNUC__) && defined(__has_attribute)
#if __has_attribute(target_clones)
#define CS_KERNEL __attribute__((target_clones("avx2", "default")))
#endif
#endif
#ifndef CS_KERNEL
#define CS_KERNEL
#endif

/* The clones are static, called through the two functions below: clang
 * (14) names a target_clones function's ifunc NAME.ifunc and leaves calls
 * to NAME from other files unresolved, so the name other files call must
 * be a plain function. */
static CS_KERNEL void over_px(float *out, const float *front, const float *back, size_t n)
{
	for (size_t i = 0; i < n; i++) {
		const float *fp = front + 4 * i, *bp = back + 4 * i;
		float t = 1.0f - fp[3];
		float r = fp[0] + t * bp[0], g = fp[1] + t * bp[1];
		float bl = fp[2] + t * bp[2], a = fp[3] + t * bp[3];
		out[4 * i] = r;
		out[4 * i + 1] = g;
		out[4 * i + 2] = bl;
		out[4 * i + 3] = a;
	}
}

void cs__over(float *out, const float *front, const float *back, size_t n)
{
	over_px(out, front, back, n);
}

void cs_over(float *out, const float *front, const float *back, size_t n)
{
	over_px(out, front, back, n);
}

static CS_KERNEL void over_cut_px(float *out, const float *front, const float *back, size_t n,
                                  float opaque)
{
	for (size_t i = 0; i < n; i++) {
		const float *fp = front + 4 * i, *bp = back + 4 * i;
		/* a 0/1 factor, not a branch, so the loop vectorises; t is exactly
		 * 1 - alpha or +0 either way */
		float t = (float)(fp[3] < opaque) * (1.0f - fp[3]);
		float r = fp[0] + t * bp[0], g = fp[1] + t * bp[1];
		float bl = fp[2] + t * bp[2], a = fp[3] + t * bp[3];
		out[4 * i] = r;
		out[4 * i + 1] = g;
		out[4 * i + 2] = bl;
		out[4 * i + 3] = a;
	}
}

void cs__over_cut(float *out, const float *front, const float *back, size_t n, float opaque)
{
	over_cut_px(out, front, back, n, opaque);
}

/* ---- runs and packing -------------------------------------------------- */

size_t cs__runs_seek(const struct cs_run *runs, size_t nruns, uint32_t x)
{
	size_t lo = 0, hi = nruns;
	while (lo < hi) {
		size_t mid = lo + (hi - lo) / 2;
		if (runs[mid].e <= x)
			lo = mid + 1;
		else
			hi = mid;
	}
	return lo;
}

int64_t cs__pack(size_t bpp, const struct cs_run *runs, size_t nruns, const uint8_t *dense,
                 uint32_t b, uint32_t e, struct cs_runs *out_runs, struct cs_bytes *out_data)
{
	size_t i = cs__runs_seek(runs, nruns, b), j = i;
	int64_t active = 0;
	while (j < nruns && runs[j].b < e) {
		uint32_t rb = runs[j].b > b ? runs[j].b : b, re = runs[j].e < e ? runs[j].e : e;
		active += re - rb;
		j++;
	}
	if (!cs__runs_reserve(out_runs, out_runs->n + (j - i)) ||
	    !cs__bytes_reserve(out_data, out_data->n + (size_t)active * bpp))
		return -1;
	for (; i < j; i++) {
		uint32_t rb = runs[i].b > b ? runs[i].b : b, re = runs[i].e < e ? runs[i].e : e;
		out_runs->v[out_runs->n++] = (struct cs_run){rb, re};
		memcpy(out_data->v + out_data->n, dense + (size_t)rb * bpp, (size_t)(re - rb) * bpp);
		out_data->n += (size_t)(re - rb) * bpp;
	}
	return active;
}

/* ---- blend records ----------------------------------------------------- */

/* A source being walked along [b, e): the current run clipped to [b, e)
 * and where its pixels are. */
struct cs_walk {
	const struct cs_source *s;
	const uint8_t *data; /* s->data */
	size_t i;     /* current run */
	size_t poff;  /* packed: pixel index of runs[i].b in data */
	int64_t shift; /* offset x's pixel is pixel x + shift of data, so that
	                * reaching it reads no run (a cache miss at large k) */
	uint32_t rb, re; /* current run clipped; rb == re == UINT32_MAX at end */
};

static void walk_load(struct cs_walk *w, uint32_t b, uint32_t e)
{
	const struct cs_source *s = w->s;
	if (w->i < s->nruns && s->runs[w->i].b < e) {
		w->rb = s->runs[w->i].b > b ? s->runs[w->i].b : b;
		w->re = s->runs[w->i].e < e ? s->runs[w->i].e : e;
		w->shift = s->packed ? (int64_t)w->poff - s->runs[w->i].b : 0;
	} else {
		w->rb = w->re = UINT32_MAX;
	}
}

static void walk_start(struct cs_walk *w, const struct cs_source *s, uint32_t b, uint32_t e)
{
	w->s = s;
	w->data = s->data;
	w->poff = 0;
	w->shift = 0;
	/* Messages carry exactly their range, so packed runs start at 0 and
	 * their offsets need no search; dense runs do. */
	w->i = s->packed ? 0 : cs__runs_seek(s->runs, s->nruns, b);
	if (s->packed)
		while (w->i < s->nruns && s->runs[w->i].e <= b) {
			w->poff += s->runs[w->i].e - s->runs[w->i].b;
			w->i++;
		}
	walk_load(w, b, e);
}

static void walk_next(struct cs_walk *w, uint32_t b, uint32_t e)
{
	const struct cs_source *s = w->s;
	w->poff += s->runs[w->i].e - s->runs[w->i].b;
	w->i++;
	walk_load(w, b, e);
}

/* The storage-format pixels of offset x (inside the current run). */
static inline const uint8_t *walk_at(const struct cs_walk *w, uint32_t x, size_t bpp)
{
	return w->data + (size_t)((int64_t)x + w->shift) * bpp;
}

/* out[x..y) = decode(front) over decode(back), through the chunk buffers
 * when the format is not float32. */
static void over_stored(enum cs_format f, uint8_t *out, const uint8_t *front, const uint8_t *back,
                        size_t n, float opaque, float *tmp)
{
	if (f == CS_RGBA32F) {
		/* Buffers are malloc'd and only ever hold floats at 16-byte pixel
		 * offsets; out is element-wise front, back, or apart from both. */
		if (opaque < 1.0f)
			cs__over_cut((float *)out, (const float *)front, (const float *)back, n, opaque);
		else
			cs__over((float *)out, (const float *)front, (const float *)back, n);
		return;
	}
	size_t bpp = cs_format_bytes(f);
	float *fb = tmp, *bb = tmp + 4 * CHUNK;
	for (size_t i = 0; i < n; i += CHUNK) {
		size_t m = n - i < CHUNK ? n - i : CHUNK;
		cs__decode(f, fb, front + bpp * i, m);
		cs__decode(f, bb, back + bpp * i, m);
		if (opaque < 1.0f)
			cs__over_cut(fb, fb, bb, m, opaque);
		else
			cs__over(fb, fb, bb, m);
		cs__encode(f, out + bpp * i, fb, m);
	}
}

/* Whether a source is the output buffer itself (a dense source blended in
 * place), so its pixels need no copy; out holds offset x at out + (x -
 * origin) x bpp. */
static bool same_place(const struct cs_source *s, const uint8_t *out, uint32_t origin)
{
	return !s->packed && s->data == out && origin == 0;
}

/* Where offset x goes in out. */
static inline uint8_t *out_at(uint8_t *out, uint32_t origin, uint32_t x, size_t bpp)
{
	return out + (size_t)(x - origin) * bpp;
}

/* Two sources straight into out: the common case (binary swap, most of
 * 2-3 swap), one pass over the pixels. */
/* Room for the runs a blend over [b, e) appends to r, given a bound from
 * the sources' run counts: the appended runs are merged, disjoint and
 * never adjacent inside [b, e), so there are at most ceil((e - b) / 2) of
 * them whatever the sources hold; the smaller bound keeps a record's room
 * to its own size (an executor reserves it once, per record). */
static bool reserve_within(struct cs_runs *r, size_t bound, uint32_t b, uint32_t e)
{
	const size_t most = (size_t)(e - b + 1) / 2 + 1;
	return cs__runs_reserve(r, r->n + (bound < most ? bound : most));
}

static enum cs_status blend2(enum cs_format f, const struct cs_source *src, uint32_t b, uint32_t e,
                             uint8_t *out, uint32_t origin, struct cs_runs *out_runs, float opaque,
                             struct cs_blend_scratch *sc, struct cs_blend_count *cnt)
{
	size_t bpp = cs_format_bytes(f);
	struct cs_walk A, B;
	walk_start(&A, &src[0], b, e);
	walk_start(&B, &src[1], b, e);
	if (!reserve_within(out_runs, src[0].nruns + src[1].nruns + 1, b, e))
		return CS_ENOMEM;
	uint32_t x = b;
	while (A.rb != UINT32_MAX || B.rb != UINT32_MAX) {
		bool a_on = A.rb <= x, b_on = B.rb <= x;
		if (!a_on && !b_on) {
			x = A.rb < B.rb ? A.rb : B.rb;
			continue;
		}
		uint32_t y;
		if (a_on && b_on) {
			y = A.re < B.re ? A.re : B.re;
			over_stored(f, out_at(out, origin, x, bpp), walk_at(&A, x, bpp), walk_at(&B, x, bpp),
			            y - x, opaque, sc->tmp);
			cnt->in_pixels += 2 * (int64_t)(y - x);
			cnt->over_ops += y - x;
		} else {
			const struct cs_walk *on = a_on ? &A : &B;
			uint32_t other = a_on ? B.rb : A.rb;
			y = on->re < other ? on->re : other;
			if (!same_place(on->s, out, origin))
				memcpy(out_at(out, origin, x, bpp), walk_at(on, x, bpp), (size_t)(y - x) * bpp);
			cnt->in_pixels += y - x;
		}
		cs__runs_append(out_runs, x, y);
		x = y;
		if (A.re == x)
			walk_next(&A, b, e);
		if (B.re == x)
			walk_next(&B, b, e);
	}
	return CS_OK;
}

void cs__blend_scratch_free(struct cs_blend_scratch *s)
{
	free(s->buf);
	free(s->runs);
	free(s->tmp);
	free(s->walks);
	free(s->live);
	*s = (struct cs_blend_scratch){0};
}

/* The tiles a tree fold of k sources holds at once: a front operand held
 * at each level of the tree while the back one is folded (ceil(log2 k)),
 * and one more for a pair of leaves being joined. */
static size_t tiles_for(size_t k)
{
	size_t d = 0;
	while (((size_t)1 << d) < k)
		d++;
	return d + 1;
}

#define TILE_RUNS (CS_TILE / 2 + 1)
/* Floats from one tile buffer to the next. */
#define TILE_STRIDE ((size_t)CS_TILE * 4)

bool cs__blend_scratch_reserve(struct cs_blend_scratch *s, size_t sources)
{
	if (!s->tmp && !(s->tmp = malloc(8 * CHUNK * sizeof(float))))
		return false;
	if (sources < 3)
		return true;
	if (s->walk_cap < sources) {
		void *w = realloc(s->walks, sources * sizeof *s->walks);
		if (w)
			s->walks = w;
		void *l = realloc(s->live, sources * sizeof *s->live);
		if (l)
			s->live = l;
		if (!w || !l)
			return false;
		s->walk_cap = sources;
	}
	const size_t nb = tiles_for(sources);
	if (s->nbuf < nb) {
		/* one block of buffers and one of run lists, touched now and not
		 * in the first blend that needs them */
		float *f = malloc(nb * TILE_STRIDE * sizeof *f);
		struct cs_run **r = malloc((nb + 1) * (sizeof *r + TILE_RUNS * sizeof **r));
		if (!f || !r) {
			free(f);
			free(r);
			return false;
		}
		memset(f, 0, nb * TILE_STRIDE * sizeof *f);
		struct cs_run *v = (struct cs_run *)(void *)(r + nb + 1);
		memset(v, 0, (nb + 1) * TILE_RUNS * sizeof *v);
		for (size_t i = 0; i <= nb; i++)
			r[i] = v + i * TILE_RUNS;
		free(s->buf);
		free(s->runs);
		s->buf = f;
		s->runs = r;
		s->nbuf = nb;
	}
	return true;
}

/* ---- the tree fold of three or more sources ---------------------------
 *
 * A record's range is folded one tile of at most CS_TILE pixels at a
 * time, a tile starting where some source next holds a pixel (so blank
 * stretches cost nothing).  Inside a tile, only the sources holding pixels
 * there (the live ones) are visited, down the tree kernel.h defines: the
 * first p of a span of sources (p the largest power of two below its
 * length) over the rest, a span with one live source being that source.
 * The tree's shape is k's alone and a blank pixel is the identity of over
 * on both sides (the file's opening note), so skipping blank sources,
 * blank stretches or a tile's choice of start changes no bit: every split
 * of a record gives the same bits, as the simulator's windows need.
 * Leaves are read where they lie (a message or the rank's own buffer); a
 * join writes into the float32 tile of one operand (the one with more
 * pixels, so that what is copied is the smaller side) or, for two leaves,
 * into a free one. */

struct node {
	int32_t buf;    /* tile buffer; -1: a leaf; -2: nothing (no live source) */
	uint32_t n;     /* buffer nodes: runs in runs[buf]; leaves: the source, whose
	                 * walk stands at its first run in the tile */
	int64_t active; /* buffer nodes: pixels in those runs */
};

struct fold {
	enum cs_format f;
	size_t bpp;
	uint32_t b, e, t0, t1; /* the record, the tile */
	uint32_t origin;       /* out's first offset */
	float opaque;
	struct cs_blend_scratch *sc;
	struct cs_blend_count *cnt;
	int32_t free_buf[64];
	int nfree;
	/* the opaque cut: chunks of the tile past which no source matters */
	uint8_t done[CS_TILE / CHUNK];
	size_t ndone, nchunks;
	size_t nlive, next_leaf; /* live sources; the next leaf the fold reaches */
};

/* One operand walked along the tile. */
struct cursor {
	const struct node *n;
	const struct cs_run *r;
	size_t i;
	struct cs_walk w;
	uint32_t rb, re; /* clipped to the tile; UINT32_MAX at the end */
};

static inline void cursor_load(struct cursor *c, const struct fold *F)
{
	if (c->n->buf >= 0) {
		bool on = c->i < c->n->n;
		c->rb = on ? c->r[c->i].b : UINT32_MAX;
		c->re = on ? c->r[c->i].e : UINT32_MAX;
	} else if (c->w.rb != UINT32_MAX && c->w.rb < F->t1) {
		c->rb = c->w.rb > F->t0 ? c->w.rb : F->t0;
		c->re = c->w.re < F->t1 ? c->w.re : F->t1;
	} else {
		c->rb = c->re = UINT32_MAX;
	}
}

static inline void cursor_start(struct cursor *c, const struct node *n, const struct fold *F)
{
	c->n = n;
	c->i = 0;
	if (n->buf >= 0) {
		c->r = F->sc->runs[n->buf];
		c->w = (struct cs_walk){0};
	} else {
		c->r = NULL;
		c->w = F->sc->walks[n->n];
	}
	cursor_load(c, F);
}

static inline void cursor_next(struct cursor *c, const struct fold *F)
{
	if (c->n->buf >= 0) {
		c->i++;
	} else if (c->w.re > F->t1) {
		c->rb = c->re = UINT32_MAX; /* the run goes on in the next tile */
		return;
	} else {
		walk_next(&c->w, F->b, F->e);
	}
	cursor_load(c, F);
}

static inline bool node_empty(const struct node *n)
{
	return n->buf == -2;
}

/* Pixel x of a tile buffer. */
static inline float *tile_at(const struct fold *F, int32_t buf, uint32_t x)
{
	return F->sc->buf + (size_t)buf * TILE_STRIDE + (size_t)(x - F->t0) * 4;
}

/* Operand c's float32 pixels from x, m <= CHUNK of them: in place for a
 * buffer or a float32 leaf, else decoded into tmp. */
static const float *operand(const struct fold *F, const struct cursor *c, uint32_t x, size_t m,
                            float *tmp)
{
	if (c->n->buf >= 0)
		return tile_at(F, c->n->buf, x);
	const uint8_t *p = walk_at(&c->w, x, F->bpp);
	if (F->f == CS_RGBA32F)
		return (const float *)(const void *)p;
	cs__decode(F->f, tmp, p, m);
	return tmp;
}

/* A join's segment where both operands hold pixels: D = A over B. */
static void over_into(const struct fold *F, float *D, const struct cursor *A, const struct cursor *B,
                      uint32_t x, uint32_t y)
{
	float *ta = F->sc->tmp, *tb = F->sc->tmp + 4 * CHUNK;
	if (F->f == CS_RGBA32F) {
		const float *fp = operand(F, A, x, 0, ta), *bp = operand(F, B, x, 0, tb);
		if (F->opaque < 1.0f)
			cs__over_cut(D, fp, bp, y - x, F->opaque);
		else
			cs__over(D, fp, bp, y - x);
		return;
	}
	for (uint32_t c = x; c < y; c += CHUNK) {
		const size_t m = y - c < CHUNK ? y - c : CHUNK;
		const float *fp = operand(F, A, c, m, ta), *bp = operand(F, B, c, m, tb);
		float *o = D + 4 * (size_t)(c - x);
		if (F->opaque < 1.0f)
			cs__over_cut(o, fp, bp, m, F->opaque);
		else
			cs__over(o, fp, bp, m);
	}
}

/* A segment only c holds, copied into D. */
static void copy_into(const struct fold *F, float *D, const struct cursor *c, uint32_t x, uint32_t y)
{
	if (c->n->buf >= 0)
		memcpy(D, tile_at(F, c->n->buf, x), (size_t)(y - x) * 16);
	else
		cs__decode(F->f, D, walk_at(&c->w, x, F->bpp), y - x);
}

/* Whether n holds every pixel of the tile (one run over it). */
static inline bool covers(const struct fold *F, const struct node *n)
{
	if (n->buf >= 0) {
		const struct cs_run *r = F->sc->runs[n->buf];
		return n->n == 1 && r[0].b == F->t0 && r[0].e == F->t1;
	}
	if (n->buf == -2)
		return false;
	const struct cs_walk *w = &F->sc->walks[n->n];
	return w->rb != UINT32_MAX && w->rb <= F->t0 && w->re >= F->t1;
}

/* The operands' tiles other than the join's result go back to the pool. */
static inline void release(struct fold *F, const struct node *front, const struct node *back,
                           int32_t dst)
{
	if (front->buf >= 0 && front->buf != dst)
		F->free_buf[F->nfree++] = front->buf;
	if (back->buf >= 0 && back->buf != dst)
		F->free_buf[F->nfree++] = back->buf;
}

/* front over back, within the tile.  Nodes pass by value: one written
 * through a pointer and read back at once stalled every load on its store
 * (store-to-load forwarding fails on a part of a 16-byte store here, AMD
 * EPYC: a record of 1024 four-pixel sources took 1.3 times as long). */
static struct node join(struct fold *F, const struct node fr, const struct node bk)
{
	const struct node *front = &fr, *back = &bk;
	if (node_empty(back))
		return fr;
	if (node_empty(front))
		return bk;
	int32_t dst;
	if (front->buf >= 0 && back->buf >= 0)
		dst = front->active >= back->active ? front->buf : back->buf;
	else if (front->buf >= 0)
		dst = front->buf;
	else if (back->buf >= 0)
		dst = back->buf;
	else
		dst = F->free_buf[--F->nfree]; /* tiles_for() keeps one free */
	struct cs_blend_scratch *sc = F->sc;
	struct node r = {.buf = dst, .n = 1, .active = F->t1 - F->t0};
	if (covers(F, front) && covers(F, back)) {
		/* dense operands, the common case of full scenes: one over, no
		 * walking of runs */
		if (F->f == CS_RGBA32F) {
			float *D = tile_at(F, dst, F->t0);
			const float *fp = front->buf >= 0 ? tile_at(F, front->buf, F->t0)
			                                  : (const float *)(const void *)walk_at(
			                                        &sc->walks[front->n], F->t0, F->bpp);
			const float *bp = back->buf >= 0 ? tile_at(F, back->buf, F->t0)
			                                 : (const float *)(const void *)walk_at(
			                                       &sc->walks[back->n], F->t0, F->bpp);
			if (F->opaque < 1.0f)
				cs__over_cut(D, fp, bp, F->t1 - F->t0, F->opaque);
			else
				cs__over(D, fp, bp, F->t1 - F->t0);
		} else {
			struct cursor A, B;
			cursor_start(&A, front, F);
			cursor_start(&B, back, F);
			over_into(F, tile_at(F, dst, F->t0), &A, &B, F->t0, F->t1);
		}
		F->cnt->over_ops += r.active;
		F->cnt->in_pixels += r.active * ((front->buf < 0) + (back->buf < 0));
		sc->runs[dst][0] = (struct cs_run){F->t0, F->t1};
		release(F, front, back, dst);
		return r;
	}
	struct cs_run *out = sc->runs[sc->nbuf];
	size_t nr = 0;
	int64_t active = 0, leaf_px = 0, ops = 0;
	struct cursor A, B;
	cursor_start(&A, front, F);
	cursor_start(&B, back, F);
	uint32_t x = F->t0;
	while (A.rb != UINT32_MAX || B.rb != UINT32_MAX) {
		const bool a_on = A.rb <= x, b_on = B.rb <= x;
		if (!a_on && !b_on) {
			x = A.rb < B.rb ? A.rb : B.rb;
			continue;
		}
		uint32_t y;
		if (a_on && b_on) {
			y = A.re < B.re ? A.re : B.re;
			over_into(F, tile_at(F, dst, x), &A, &B, x, y);
			ops += y - x;
			leaf_px += (int64_t)(y - x) * ((front->buf < 0) + (back->buf < 0));
		} else if (a_on) {
			y = A.re < B.rb ? A.re : B.rb;
			if (front->buf != dst)
				copy_into(F, tile_at(F, dst, x), &A, x, y);
			leaf_px += front->buf < 0 ? y - x : 0;
		} else {
			y = B.re < A.rb ? B.re : A.rb;
			if (back->buf != dst)
				copy_into(F, tile_at(F, dst, x), &B, x, y);
			leaf_px += back->buf < 0 ? y - x : 0;
		}
		if (nr && out[nr - 1].e == x)
			out[nr - 1].e = y;
		else
			out[nr++] = (struct cs_run){x, y};
		active += y - x;
		x = y;
		if (A.re == x)
			cursor_next(&A, F);
		if (B.re == x)
			cursor_next(&B, F);
	}
	F->cnt->over_ops += ops;
	F->cnt->in_pixels += leaf_px;
	sc->runs[sc->nbuf] = sc->runs[dst];
	sc->runs[dst] = out;
	r.n = (uint32_t)nr;
	r.active = active;
	release(F, front, back, dst);
	return r;
}

/* Marks the chunks of the tile (CHUNK pixels from its start) where n holds
 * every pixel, each with alpha at least the opaque cut: there over_cut
 * keeps n, bit for bit, whatever lies behind, so no source after n matters
 * to them (nor does n's place in the tree: a join with n in front returns
 * n there, and one with n behind reads nothing after it). */
static void saturate(struct fold *F, const struct node *n)
{
	if (node_empty(n))
		return;
	uint8_t *done = F->done;
	size_t added = 0;
	struct cursor c;
	cursor_start(&c, n, F);
	for (size_t ci = 0; F->t0 + ci * CHUNK < F->t1; ci++) {
		const uint32_t c0 = F->t0 + (uint32_t)ci * CHUNK;
		const uint32_t c1 = F->t1 - c0 < CHUNK ? F->t1 : c0 + CHUNK;
		if (done[ci])
			continue;
		while (c.rb != UINT32_MAX && c.re <= c0)
			cursor_next(&c, F);
		if (c.rb == UINT32_MAX)
			break;
		if (c.rb > c0 || c.re < c1)
			continue;
		const float *p = operand(F, &c, c0, c1 - c0, F->sc->tmp);
		bool all = true;
		for (uint32_t i = 0; i < c1 - c0 && all; i++)
			all = p[4 * (size_t)i + 3] >= F->opaque;
		if (all) {
			done[ci] = 1;
			added++;
		}
	}
	F->ndone += added;
}

/* The tile's result into out (stored) and out_runs. */
static enum cs_status emit(struct fold *F, const struct node *n, uint8_t *out, struct cs_runs *out_runs)
{
	if (node_empty(n))
		return CS_OK;
	struct cursor c;
	cursor_start(&c, n, F);
	if (!reserve_within(out_runs, n->buf >= 0 ? n->n : CS_TILE, F->t0, F->t1))
		return CS_ENOMEM;
	for (; c.rb != UINT32_MAX; cursor_next(&c, F)) {
		uint8_t *o = out_at(out, F->origin, c.rb, F->bpp);
		if (n->buf >= 0) {
			cs__encode(F->f, o, tile_at(F, n->buf, c.rb), c.re - c.rb);
		} else {
			if (!same_place(c.w.s, out, F->origin))
				memcpy(o, walk_at(&c.w, c.rb, F->bpp), (size_t)(c.re - c.rb) * F->bpp);
			F->cnt->in_pixels += c.re - c.rb;
		}
		cs__runs_append(out_runs, c.rb, c.re);
	}
	return CS_OK;
}

/* The tree over the sources [j0, j0 + len), of which live[lo, hi) hold
 * pixels in the tile. */
static struct node fold_span(struct fold *F, size_t j0, size_t len, size_t lo, size_t hi)
{
	const uint32_t *live = F->sc->live;
	struct node r = {.buf = -2, .n = 0, .active = 0};
	if (lo == hi || (F->nchunks && F->ndone == F->nchunks))
		return r; /* nothing here, or nothing after a saturated node matters */
	if (hi - lo == 1) {
		r = (struct node){.buf = -1, .n = live[lo], .active = 0};
		/* The leaves of a large record lie in as many messages, each a
		 * cache miss of its own (a direct-send record at N = 1024 reads
		 * 1024 of them for a few pixels each); asking for the first two
		 * lines of the leaf four ahead took the blends of `simulate -a
		 * direct-send -n 1024 -p 64x64 --scene thin` from 0.184 s to
		 * 0.116 s here. */
		if (F->next_leaf + 4 < F->nlive) {
			const struct cs_walk *w = &F->sc->walks[live[F->next_leaf + 4]];
			const uint8_t *p = walk_at(w, w->rb > F->t0 ? w->rb : F->t0, F->bpp);
			__builtin_prefetch(p);
			__builtin_prefetch(p + 64);
		}
		F->next_leaf++;
	} else {
		size_t p = 1;
		while (2 * p < len)
			p *= 2;
		/* the first live source of the back span: at once where every
		 * source of the span is live (dense tiles), else by bisection */
		size_t mid = lo + p;
		if (hi - lo != len) {
			size_t l = lo, h = hi;
			while (l < h) {
				const size_t m = l + (h - l) / 2;
				if (live[m] < j0 + p)
					l = m + 1;
				else
					h = m;
			}
			mid = l;
		}
		r = fold_span(F, j0, p, lo, mid);
		const struct node back = fold_span(F, j0 + p, len - p, mid, hi);
		r = join(F, r, back);
	}
	if (F->nchunks)
		saturate(F, &r);
	return r;
}

static enum cs_status tree_fold(enum cs_format f, const struct cs_source *sources, size_t k,
                                uint32_t b, uint32_t e, uint8_t *out, uint32_t origin,
                                struct cs_runs *out_runs, float opaque,
                                struct cs_blend_scratch *sc, struct cs_blend_count *cnt)
{
	if (!cs__blend_scratch_reserve(sc, k))
		return CS_ENOMEM;
	struct fold F = {.f = f, .bpp = cs_format_bytes(f), .b = b, .e = e, .origin = origin,
	                 .opaque = opaque, .sc = sc, .cnt = cnt};
	for (size_t j = 0; j < k; j++)
		walk_start(&sc->walks[j], &sources[j], b, e);
	for (uint32_t t0 = b, t1; t0 < e; t0 = t1) {
		/* the tile starts at the next pixel any source holds */
		uint32_t first = UINT32_MAX;
		for (size_t j = 0; j < k; j++) {
			struct cs_walk *w = &sc->walks[j];
			while (w->re <= t0)
				walk_next(w, b, e);
			first = w->rb < first ? w->rb : first;
		}
		if (first == UINT32_MAX)
			break;
		t0 = first > t0 ? first : t0;
		t1 = e - t0 > CS_TILE ? t0 + CS_TILE : e;
		F.t0 = t0;
		F.t1 = t1;
		F.nlive = 0;
		for (size_t j = 0; j < k; j++)
			if (sc->walks[j].rb < t1)
				sc->live[F.nlive++] = (uint32_t)j;
		F.next_leaf = 0;
		F.nfree = 0;
		for (size_t i = sc->nbuf; i-- > 0;)
			F.free_buf[F.nfree++] = (int32_t)i;
		F.ndone = 0;
		F.nchunks = opaque < 1.0f ? (t1 - t0 + CHUNK - 1) / CHUNK : 0;
		memset(F.done, 0, sizeof F.done);
		const struct node r = fold_span(&F, 0, k, 0, F.nlive);
		if (emit(&F, &r, out, out_runs) != CS_OK)
			return CS_ENOMEM;
	}
	return CS_OK;
}

enum cs_status cs__blend(enum cs_format f, const struct cs_source *sources, size_t k, uint32_t b,
                         uint32_t e, uint8_t *out, struct cs_runs *out_runs, float opaque,
                         struct cs_blend_scratch *sc, struct cs_blend_count *cnt)
{
	return cs__blend_at(f, sources, k, b, e, out, 0, out_runs, opaque, sc, cnt);
}

enum cs_status cs__blend_at(enum cs_format f, const struct cs_source *sources, size_t k,
                            uint32_t b, uint32_t e, uint8_t *out, uint32_t origin,
                            struct cs_runs *out_runs, float opaque,
                            struct cs_blend_scratch *sc, struct cs_blend_count *cnt)
{
	size_t bpp = cs_format_bytes(f);
	if (!cs__blend_scratch_reserve(sc, 0))
		return CS_ENOMEM;
	if (b >= e)
		return CS_OK;
	if (k == 0)
		return CS_OK;
	if (k == 1) {
		struct cs_walk A;
		walk_start(&A, &sources[0], b, e);
		if (!reserve_within(out_runs, sources[0].nruns + 1, b, e))
			return CS_ENOMEM;
		for (; A.rb != UINT32_MAX; walk_next(&A, b, e)) {
			if (!same_place(A.s, out, origin))
				memcpy(out_at(out, origin, A.rb, bpp), walk_at(&A, A.rb, bpp),
				       (size_t)(A.re - A.rb) * bpp);
			cnt->in_pixels += A.re - A.rb;
			cs__runs_append(out_runs, A.rb, A.re);
		}
		return CS_OK;
	}
	if (k == 2)
		return blend2(f, sources, b, e, out, origin, out_runs, opaque, sc, cnt);

	return tree_fold(f, sources, k, b, e, out, origin, out_runs, opaque, sc, cnt);
}

static int cmp_run_begin(const void *a, const void *b)
{
	const uint32_t x = ((const struct cs_run *)a)->b, y = ((const struct cs_run *)b)->b;
	return (x > y) - (x < y);
}

enum cs_status cs__blend_runs(const struct cs_source *sources, size_t k, uint32_t b, uint32_t e,
                              struct cs_runs *out_runs, struct cs_runs *tmp,
                              struct cs_blend_count *cnt)
{
	if (b >= e || k == 0)
		return CS_OK;
	/* every source's runs within [b, e): the pixels entering the record */
	tmp->n = 0;
	int64_t in = 0;
	for (size_t j = 0; j < k; j++) {
		const struct cs_run *r = sources[j].runs;
		const size_t nr = sources[j].nruns;
		size_t i = cs__runs_seek(r, nr, b), last = i;
		while (last < nr && r[last].b < e)
			last++;
		if (!cs__runs_reserve(tmp, tmp->n + (last - i)))
			return CS_ENOMEM;
		for (; i < last; i++) {
			const uint32_t rb = r[i].b > b ? r[i].b : b, re = r[i].e < e ? r[i].e : e;
			tmp->v[tmp->n++] = (struct cs_run){rb, re};
			in += re - rb;
		}
	}
	if (tmp->n == 0)
		return CS_OK;
	/* one source's runs are sorted already; several interleave */
	if (k > 1)
		qsort(tmp->v, tmp->n, sizeof *tmp->v, cmp_run_begin);
	if (!cs__runs_reserve(out_runs, out_runs->n + tmp->n))
		return CS_ENOMEM;
	int64_t uni = 0;
	struct cs_run cur = tmp->v[0];
	for (size_t i = 1; i <= tmp->n; i++) {
		if (i < tmp->n && tmp->v[i].b <= cur.e) {
			cur.e = tmp->v[i].e > cur.e ? tmp->v[i].e : cur.e;
			continue;
		}
		cs__runs_append(out_runs, cur.b, cur.e);
		uni += cur.e - cur.b;
		if (i < tmp->n)
			cur = tmp->v[i];
	}
	cnt->in_pixels += in;
	cnt->over_ops += in - uni;
	return CS_OK;
}
