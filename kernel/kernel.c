/* The per-rank step: formats, the over operator, packing and blend records.
 *
 * The over operator is the paper's (section 3, after Porter and Duff) on
 * premultiplied colour: out = front + (1 - alpha_front) back, per channel,
 * alpha included.  A blank pixel (all zero) is its identity on both sides,
 * exactly, in floating point: f + (1 - 0) 0 = f and 0 + (1 - 0) b = b.  So
 * skipping blank pixels changes no bit of the result, which is what lets the
 * sparse path and the dense path agree bit for bit.
 *
 * Association order: a blend record folds its sources left to right,
 * ((s0 over s1) over s2) ..., in float32, and rounds to the storage format
 * once at the end.  Blank sources are skipped per pixel, which by the
 * identity above is the same fold.  Direct send's one record per piece is
 * therefore sequential front-to-back compositing, bit for bit. */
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

void cs__blend_scratch_free(struct cs_blend_scratch *s)
{
	free(s->acc);
	free(s->tmp);
	free(s->sat);
	cs__runs_free(&s->ra);
	cs__runs_free(&s->rb);
	*s = (struct cs_blend_scratch){0};
}

bool cs__blend_scratch_reserve(struct cs_blend_scratch *s, size_t pixels)
{
	if (!s->tmp && !(s->tmp = malloc(8 * CHUNK * sizeof(float))))
		return false;
	const size_t nchunks = (pixels + CHUNK - 1) / CHUNK;
	if (s->sat_cap < nchunks) {
		uint8_t *v = realloc(s->sat, nchunks);
		if (!v)
			return false;
		s->sat = v;
		s->sat_cap = nchunks;
	}
	if (s->acc_cap < pixels) {
		float *a = realloc(s->acc, pixels * 4 * sizeof(float));
		if (!a)
			return false;
		/* touched now, not in the first blend that needs it */
		for (size_t i = 0; i < pixels * 4; i += 1024)
			a[i] = 0;
		s->acc = a;
		s->acc_cap = pixels;
	}
	return true;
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
	 * saving the YMM state) */
	unsigned a, b, c, d;
	return __builtin_cpu_supports("avx") && __get_cpuid(1, &a, &b, &c, &d) && (c >> 29 & 1u);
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

CS_KERNEL void cs__over(float *out, const float *front, const float *back, size_t n)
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

void cs_over(float *out, const float *front, const float *back, size_t n)
{
	cs__over(out, front, back, n);
}

CS_KERNEL void cs__over_cut(float *out, const float *front, const float *back, size_t n,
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
struct walk {
	const struct cs_source *s;
	size_t i;     /* current run */
	size_t poff;  /* packed: pixel index of runs[i].b in data */
	uint32_t rb, re; /* current run clipped; rb == re == UINT32_MAX at end */
};

static void walk_load(struct walk *w, uint32_t b, uint32_t e)
{
	const struct cs_source *s = w->s;
	if (w->i < s->nruns && s->runs[w->i].b < e) {
		w->rb = s->runs[w->i].b > b ? s->runs[w->i].b : b;
		w->re = s->runs[w->i].e < e ? s->runs[w->i].e : e;
	} else {
		w->rb = w->re = UINT32_MAX;
	}
}

static void walk_start(struct walk *w, const struct cs_source *s, uint32_t b, uint32_t e)
{
	w->s = s;
	w->poff = 0;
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

static void walk_next(struct walk *w, uint32_t b, uint32_t e)
{
	const struct cs_source *s = w->s;
	w->poff += s->runs[w->i].e - s->runs[w->i].b;
	w->i++;
	walk_load(w, b, e);
}

/* The storage-format pixels of offset x (inside the current run). */
static inline const uint8_t *walk_at(const struct walk *w, uint32_t x, size_t bpp)
{
	const struct cs_source *s = w->s;
	if (s->packed)
		return s->data + (w->poff + (x - s->runs[w->i].b)) * bpp;
	return s->data + (size_t)x * bpp;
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

/* acc[x..y) = acc over decode(back). */
static void over_acc(enum cs_format f, float *acc, const uint8_t *back, size_t n, float opaque,
                     float *tmp)
{
	size_t bpp = cs_format_bytes(f);
	for (size_t i = 0; i < n; i += CHUNK) {
		size_t m = n - i < CHUNK ? n - i : CHUNK;
		cs__decode(f, tmp, back + bpp * i, m);
		if (opaque < 1.0f)
			cs__over_cut(acc + 4 * i, acc + 4 * i, tmp, m, opaque);
		else
			cs__over(acc + 4 * i, acc + 4 * i, tmp, m);
	}
}

/* Mark the chunks of [b, e) (CHUNK pixels from b) that lie inside one run
 * of the accumulator and whose every alpha is >= opaque; returns how many
 * became marked. */
static size_t saturate(const struct cs_runs *runs, const float *acc, uint32_t b, uint32_t e,
                       float opaque, uint8_t *sat)
{
	size_t added = 0;
	for (size_t i = 0; i < runs->n; i++) {
		uint32_t rb = runs->v[i].b, re = runs->v[i].e;
		for (size_t c = (rb - b + CHUNK - 1) / CHUNK;; c++) {
			uint32_t c0 = b + (uint32_t)c * CHUNK, c1 = c0 + CHUNK < e ? c0 + CHUNK : e;
			if (c0 >= re || c1 > re)
				break;
			if (sat[c])
				continue;
			bool all = true;
			for (uint32_t x = c0; x < c1 && all; x++)
				all = acc[4 * (size_t)x + 3] >= opaque;
			if (all) {
				sat[c] = 1;
				added++;
			}
		}
	}
	return added;
}

static bool same_place(const struct cs_source *s, const uint8_t *out)
{
	return !s->packed && s->data == out;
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
                             uint8_t *out, struct cs_runs *out_runs, float opaque,
                             struct cs_blend_scratch *sc, struct cs_blend_count *cnt)
{
	size_t bpp = cs_format_bytes(f);
	struct walk A, B;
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
			over_stored(f, out + (size_t)x * bpp, walk_at(&A, x, bpp), walk_at(&B, x, bpp),
			            y - x, opaque, sc->tmp);
			cnt->in_pixels += 2 * (int64_t)(y - x);
			cnt->over_ops += y - x;
		} else {
			const struct walk *on = a_on ? &A : &B;
			uint32_t other = a_on ? B.rb : A.rb;
			y = on->re < other ? on->re : other;
			if (!same_place(on->s, out))
				memcpy(out + (size_t)x * bpp, walk_at(on, x, bpp), (size_t)(y - x) * bpp);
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

enum cs_status cs__blend(enum cs_format f, const struct cs_source *sources, size_t k, uint32_t b,
                         uint32_t e, uint8_t *out, struct cs_runs *out_runs, float opaque,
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
		struct walk A;
		walk_start(&A, &sources[0], b, e);
		if (!reserve_within(out_runs, sources[0].nruns + 1, b, e))
			return CS_ENOMEM;
		for (; A.rb != UINT32_MAX; walk_next(&A, b, e)) {
			if (!same_place(A.s, out))
				memcpy(out + (size_t)A.rb * bpp, walk_at(&A, A.rb, bpp),
				       (size_t)(A.re - A.rb) * bpp);
			cnt->in_pixels += A.re - A.rb;
			cs__runs_append(out_runs, A.rb, A.re);
		}
		return CS_OK;
	}
	if (k == 2)
		return blend2(f, sources, b, e, out, out_runs, opaque, sc, cnt);

	/* k >= 3: fold into a float32 accumulator over [b, e), whose runs
	 * ping-pong between ra and rb; out is written only at the end, so a
	 * source living in out is read intact. */
	if (!cs__blend_scratch_reserve(sc, e - b))
		return CS_ENOMEM;
	float *acc = sc->acc - 4 * (size_t)b; /* acc[4x] is offset x */
	/* The opaque cut: a chunk of the accumulator whose every pixel is
	 * active and at least `opaque` opaque would come out of over_cut
	 * unchanged, bit for bit, whatever lies behind; so the fold skips it,
	 * and stops once every chunk is skipped.  Direct send, which folds all
	 * N layers in one record, saves most of its blends this way. */
	size_t nchunks = (e - b + CHUNK - 1) / CHUNK, nsat = 0;
	bool cut = opaque < 1.0f;
	if (cut)
		memset(sc->sat, 0, nchunks); /* reserved with acc */
	struct cs_runs *cur = &sc->ra, *nxt = &sc->rb;
	cur->n = 0;
	{
		struct walk A;
		walk_start(&A, &sources[0], b, e);
		if (!reserve_within(cur, sources[0].nruns + 1, b, e))
			return CS_ENOMEM;
		for (; A.rb != UINT32_MAX; walk_next(&A, b, e)) {
			cs__decode(f, acc + 4 * (size_t)A.rb, walk_at(&A, A.rb, bpp), A.re - A.rb);
			cnt->in_pixels += A.re - A.rb;
			cs__runs_append(cur, A.rb, A.re);
		}
	}
	for (size_t j = 1; j < k; j++) {
		if (cut && (nsat += saturate(cur, acc, b, e, opaque, sc->sat)) == nchunks)
			break;
		struct walk B;
		walk_start(&B, &sources[j], b, e);
		nxt->n = 0;
		if (!reserve_within(nxt, cur->n + sources[j].nruns + 1, b, e))
			return CS_ENOMEM;
		size_t ai = 0;
		uint32_t x = b;
		for (;;) {
			uint32_t arb = ai < cur->n ? (cur->v[ai].b > x ? cur->v[ai].b : x) : UINT32_MAX;
			uint32_t are = ai < cur->n ? cur->v[ai].e : UINT32_MAX;
			if (arb == UINT32_MAX && B.rb == UINT32_MAX)
				break;
			bool a_on = arb <= x, b_on = B.rb <= x;
			if (!a_on && !b_on) {
				x = arb < B.rb ? arb : B.rb;
				continue;
			}
			uint32_t y;
			if (a_on && b_on) {
				y = are < B.re ? are : B.re;
				for (uint32_t c0 = x, c1; c0 < y; c0 = c1) {
					size_t c = (c0 - b) / CHUNK;
					c1 = b + (uint32_t)(c + 1) * CHUNK;
					c1 = c1 < y ? c1 : y;
					if (cut && sc->sat[c])
						continue;
					over_acc(f, acc + 4 * (size_t)c0, walk_at(&B, c0, bpp), c1 - c0, opaque,
					         sc->tmp);
					cnt->in_pixels += c1 - c0;
					cnt->over_ops += c1 - c0;
				}
			} else if (a_on) {
				y = are < B.rb ? are : B.rb;
			} else {
				y = B.re < arb ? B.re : arb;
				cs__decode(f, acc + 4 * (size_t)x, walk_at(&B, x, bpp), y - x);
				cnt->in_pixels += y - x;
			}
			cs__runs_append(nxt, x, y);
			x = y;
			if (ai < cur->n && are == x)
				ai++;
			if (B.re == x)
				walk_next(&B, b, e);
		}
		struct cs_runs *t = cur;
		cur = nxt;
		nxt = t;
	}
	if (!reserve_within(out_runs, cur->n, b, e))
		return CS_ENOMEM;
	for (size_t i = 0; i < cur->n; i++) {
		cs__encode(f, out + (size_t)cur->v[i].b * bpp, acc + 4 * (size_t)cur->v[i].b,
		           cur->v[i].e - cur->v[i].b);
		cs__runs_append(out_runs, cur->v[i].b, cur->v[i].e);
	}
	return CS_OK;
}
