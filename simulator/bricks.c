/* The bricks scene's renderer (layers.c says what the scene is): the grid
 * of bricks, the camera, the procedural volume, each brick's screen
 * footprint and the ray caster that renders it front to back. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bricks.h"
#include "hash.h"
#include "kernel.h"

/* fmin and fmax without their NaN rules, which keep gcc from inlining
 * them (perf: 17% of a prime N's traffic pass in libm's); every value
 * here is a number or an infinity. */
static inline double min2(double a, double b) { return a < b ? a : b; }
static inline double max2(double a, double b) { return a > b ? a : b; }

void cs__bricks_free(struct cs__bricks *l)
{
	free(l->brick);
	free(l->grid);
	l->brick = NULL;
	l->grid = NULL;
}

/* N = nx ny nz, as even as the factors allow: each prime factor, largest
 * first, multiplies the smallest side. */
void cs__bricks_factor3(int32_t n, int32_t d[3])
{
	d[0] = d[1] = d[2] = 1;
	int32_t f[32], nf = 0, m = n;
	for (int32_t p = 2; (int64_t)p * p <= m; p++)
		while (m % p == 0) {
			f[nf++] = p;
			m /= p;
		}
	if (m > 1)
		f[nf++] = m;
	for (int32_t i = nf - 1; i >= 0; i--) {
		int k = d[0] <= d[1] && d[0] <= d[2] ? 0 : d[1] <= d[2] ? 1 : 2;
		d[k] *= f[i];
	}
}

void cs__bricks_camera(struct cs__bricks *l)
{
	/* An oblique view (35 degrees around y, 25 around x) so that bricks
	 * overlap on screen in a non-trivial visibility order. */
	const double deg = 3.14159265358979323846 / 180.0;
	const double yaw = 35.0 * deg, pitch = 25.0 * deg;
	double d[3] = {sin(yaw) * cos(pitch), sin(pitch), cos(yaw) * cos(pitch)};
	double up[3] = {0, 1, 0};
	/* u = up x d normalised, v = d x u */
	double u[3] = {up[1] * d[2] - up[2] * d[1], up[2] * d[0] - up[0] * d[2],
	               up[0] * d[1] - up[1] * d[0]};
	double nu = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
	for (int i = 0; i < 3; i++)
		u[i] /= nu;
	double v[3] = {d[1] * u[2] - d[2] * u[1], d[2] * u[0] - d[0] * u[2], d[0] * u[1] - d[1] * u[0]};
	memcpy(l->dir, d, sizeof d);
	memcpy(l->u, u, sizeof u);
	memcpy(l->v, v, sizeof v);
	/* The cube's diagonal (sqrt 3) fits the shorter image side. */
	double side = (double)(l->w < l->h ? l->w : l->h);
	l->scale = sqrt(3.0) / side; /* world units per pixel */
	for (int i = 0; i < 3; i++)
		l->origin[i] = 0.5 - d[i] * 1.0; /* rays start one unit in front of the centre */
	l->dt = sqrt(3.0) / CS__BRICKS_STEPS;
}

static void ray_of(const struct cs__bricks *l, int64_t x, int64_t y, double o[3])
{
	double sx = ((double)x + 0.5 - (double)l->w / 2) * l->scale;
	double sy = ((double)l->h / 2 - ((double)y + 0.5)) * l->scale;
	for (int i = 0; i < 3; i++)
		o[i] = l->origin[i] + sx * l->u[i] + sy * l->v[i];
}

static double depth_of(const struct cs__bricks *l, const struct cs__brick *b)
{
	double c = 0;
	for (int i = 0; i < 3; i++)
		c += (b->lo[i] + b->hi[i]) / 2 * l->dir[i];
	return c;
}

struct cs__brick cs__bricks_grid_brick(const int32_t d[3], int32_t r)
{
	int32_t ix = r % d[0], iy = (r / d[0]) % d[1], iz = r / (d[0] * d[1]);
	int32_t id[3] = {ix, iy, iz};
	struct cs__brick b;
	for (int i = 0; i < 3; i++) {
		b.lo[i] = (double)id[i] / d[i];
		b.hi[i] = (double)(id[i] + 1) / d[i];
	}
	return b;
}

/* Grid bricks sorted front to back (smaller depth along the view first);
 * ties, which only a degenerate view makes, by index. */
int32_t *cs__bricks_view_sorted(const struct cs__bricks *l, const int32_t d[3])
{
	int32_t n = l->n;
	int32_t *idx = malloc((size_t)n * sizeof *idx);
	double *key = malloc((size_t)n * sizeof *key);
	if (!idx || !key) {
		free(idx);
		free(key);
		return NULL;
	}
	for (int32_t r = 0; r < n; r++) {
		struct cs__brick b = cs__bricks_grid_brick(d, r);
		key[r] = depth_of(l, &b);
		idx[r] = r;
	}
	/* Shell sort: deterministic ties without qsort's comparator state */
	for (int32_t gap = n / 2; gap > 0; gap /= 2)
		for (int32_t i = gap; i < n; i++) {
			int32_t t = idx[i];
			int32_t j = i;
			while (j >= gap && (key[idx[j - gap]] > key[t] ||
			                    (key[idx[j - gap]] == key[t] && idx[j - gap] > t))) {
				idx[j] = idx[j - gap];
				j -= gap;
			}
			idx[j] = t;
		}
	free(key);
	return idx;
}

static float density_at(const float *g, const double p[3])
{
	double f[3];
	int32_t i0[3];
	for (int k = 0; k < 3; k++) {
		double x = p[k] * (CS__BRICKS_GRID - 1);
		if (x < 0)
			x = 0;
		if (x > CS__BRICKS_GRID - 1)
			x = CS__BRICKS_GRID - 1;
		int32_t i = (int32_t)x;
		if (i > CS__BRICKS_GRID - 2)
			i = CS__BRICKS_GRID - 2;
		i0[k] = i;
		f[k] = x - i;
	}
	const float *c = g + ((size_t)i0[2] * CS__BRICKS_GRID + (size_t)i0[1]) * CS__BRICKS_GRID + (size_t)i0[0];
	double v00 = c[0] + f[0] * (c[1] - c[0]);
	double v10 = c[CS__BRICKS_GRID] + f[0] * (c[CS__BRICKS_GRID + 1] - c[CS__BRICKS_GRID]);
	double v01 = c[CS__BRICKS_GRID * CS__BRICKS_GRID] + f[0] * (c[CS__BRICKS_GRID * CS__BRICKS_GRID + 1] - c[CS__BRICKS_GRID * CS__BRICKS_GRID]);
	double v11 = c[CS__BRICKS_GRID * CS__BRICKS_GRID + CS__BRICKS_GRID] + f[0] * (c[CS__BRICKS_GRID * CS__BRICKS_GRID + CS__BRICKS_GRID + 1] - c[CS__BRICKS_GRID * CS__BRICKS_GRID + CS__BRICKS_GRID]);
	double v0 = v00 + f[1] * (v10 - v00), v1 = v01 + f[1] * (v11 - v01);
	return (float)(v0 + f[2] * (v1 - v0));
}

bool cs__bricks_volume(struct cs__bricks *l)
{
	l->grid = malloc((size_t)CS__BRICKS_GRID * CS__BRICKS_GRID * CS__BRICKS_GRID * sizeof *l->grid);
	if (!l->grid)
		return false;
	enum { BLOBS = 16 };
	double c[BLOBS][3], s2[BLOBS], wgt[BLOBS];
	for (int k = 0; k < BLOBS; k++) {
		uint64_t h = cs__hash3(l->seed, 0xb10b, (uint64_t)k);
		for (int i = 0; i < 3; i++)
			c[k][i] = 0.12 + 0.76 * cs__u16f(h, i);
		double s = 0.05 + 0.09 * cs__u16f(h, 3);
		s2[k] = 2 * s * s;
		wgt[k] = 0.5 + 0.5 * cs__u16f(cs__hash3(l->seed, 0xb10c, (uint64_t)k), 0);
	}
	for (int z = 0; z < CS__BRICKS_GRID; z++)
		for (int y = 0; y < CS__BRICKS_GRID; y++)
			for (int x = 0; x < CS__BRICKS_GRID; x++) {
				double p[3] = {(double)x / (CS__BRICKS_GRID - 1), (double)y / (CS__BRICKS_GRID - 1), (double)z / (CS__BRICKS_GRID - 1)};
				double v = 0;
				for (int k = 0; k < BLOBS; k++) {
					double dd = 0;
					for (int i = 0; i < 3; i++)
						dd += (p[i] - c[k][i]) * (p[i] - c[k][i]);
					v += wgt[k] * exp(-dd / s2[k]);
				}
				/* a thin shell of each blob reads as a surface */
				l->grid[((size_t)z * CS__BRICKS_GRID + (size_t)y) * CS__BRICKS_GRID + (size_t)x] = (float)(v > 1 ? 1 : v);
			}
	return true;
}

/* The transfer function's floor: a sample below it adds nothing. */
#define FLOOR 0.15f

bool cs__bricks_empty(const struct cs__bricks *l, const struct cs__brick *b)
{
	/* a sample inside the brick interpolates the grid points of the cells
	 * it falls in (density_at): the brick's, one more each side against
	 * rounding; an interpolation is no more than its largest corner */
	int32_t lo[3], hi[3];
	for (int k = 0; k < 3; k++) {
		lo[k] = (int32_t)floor(b->lo[k] * (CS__BRICKS_GRID - 1)) - 1;
		hi[k] = (int32_t)floor(b->hi[k] * (CS__BRICKS_GRID - 1)) + 2;
		lo[k] = lo[k] < 0 ? 0 : lo[k];
		hi[k] = hi[k] > CS__BRICKS_GRID - 1 ? CS__BRICKS_GRID - 1 : hi[k];
	}
	float most = 0;
	for (int32_t z = lo[2]; z <= hi[2]; z++)
		for (int32_t y = lo[1]; y <= hi[1]; y++)
			for (int32_t x = lo[0]; x <= hi[0]; x++) {
				const float v = l->grid[((size_t)z * CS__BRICKS_GRID + (size_t)y) * CS__BRICKS_GRID + (size_t)x];
				most = v > most ? v : most;
			}
	return most < FLOOR * (1 - 1e-6f);
}

/* The box's eight corners on the screen, in pixel coordinates (the
 * inverse of ray_of). */
static void corners(const struct cs__bricks *l, const struct cs__brick *b, double px[8], double py[8])
{
	for (int k = 0; k < 8; k++) {
		double p[3] = {k & 1 ? b->hi[0] : b->lo[0], k & 2 ? b->hi[1] : b->lo[1],
		               k & 4 ? b->hi[2] : b->lo[2]};
		double su = 0, sv = 0;
		for (int i = 0; i < 3; i++) {
			su += (p[i] - l->origin[i]) * l->u[i];
			sv += (p[i] - l->origin[i]) * l->v[i];
		}
		px[k] = su / l->scale + (double)l->w / 2 - 0.5;
		py[k] = (double)l->h / 2 - sv / l->scale - 0.5;
	}
}

struct cs__rect cs__bricks_footprint(const struct cs__bricks *l, const struct cs__brick *b)
{
	double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
	double px[8], py[8];
	corners(l, b, px, py);
	for (int k = 0; k < 8; k++) {
		xmin = min2(xmin, px[k]);
		xmax = max2(xmax, px[k]);
		ymin = min2(ymin, py[k]);
		ymax = max2(ymax, py[k]);
	}
	struct cs__rect r = {(int64_t)floor(xmin) - 1, (int64_t)floor(ymin) - 1, (int64_t)ceil(xmax) + 2,
	                 (int64_t)ceil(ymax) + 2};
	r.x0 = r.x0 < 0 ? 0 : r.x0;
	r.y0 = r.y0 < 0 ? 0 : r.y0;
	r.x1 = r.x1 > l->w ? l->w : r.x1;
	r.y1 = r.y1 > l->h ? l->h : r.y1;
	if (r.x1 < r.x0)
		r.x1 = r.x0;
	if (r.y1 < r.y0)
		r.y1 = r.y0;
	return r;
}

void cs__bricks_row_span(const struct cs__bricks *l, const struct cs__brick *b, int64_t y, int64_t *xa,
                         int64_t *xb)
{
	double px[8], py[8];
	corners(l, b, px, py);
	/* the projected box is the convex hull of its corners, and a row of it
	 * runs between the leftmost and rightmost crossings of that row by
	 * the segments between corners (the hull's edges are among them, and
	 * every segment lies inside the hull) */
	const double yc = (double)y;
	double lo = INFINITY, hi = -INFINITY;
	for (int i = 0; i < 8; i++)
		for (int j = i; j < 8; j++) {
			const double y0 = py[i], y1 = py[j];
			if ((yc < y0 && yc < y1) || (yc > y0 && yc > y1))
				continue;
			double x;
			if (y0 == y1) {
				lo = min2(lo, min2(px[i], px[j]));
				hi = max2(hi, max2(px[i], px[j]));
				continue;
			}
			x = px[i] + (px[j] - px[i]) * (yc - y0) / (y1 - y0);
			lo = min2(lo, x);
			hi = max2(hi, x);
		}
	if (!(lo <= hi)) {
		*xa = *xb = 0;
		return;
	}
	/* two pixels' slack each side, as the footprint rectangle has: the
	 * hull is where ray centres hit the box up to rounding */
	*xa = (int64_t)floor(lo) - 2;
	*xb = (int64_t)ceil(hi) + 3;
}

/* Why by samples rather than by pixels: a ray's samples sit at t = k dt
 * on one grid for every brick (cs__bricks_cast), so along row y the k-th
 * sample point is O + x S + k D, linear in the pixel x (S the pixel step,
 * D the sample step).  For each k the brick's slab tests bound x to one
 * interval; the pixels outside all of them take no sample.  A cube
 * brick's row meets a few k and the intervals cover its span; a slab's
 * intervals are a fraction of a pixel each, so its row is a few casts
 * rather than thousands.  The bounds are widened (EPS_X pixels, EPS_W
 * world units) far beyond the casts' rounding, so the set is a superset
 * and cs__bricks_cast() alone decides each pixel: images are unchanged
 * to the bit. */
#define EPS_X 1e-6
#define EPS_W 1e-9

/* The k with alpha + beta k <= 0, intersected into [*klo, *khi]. */
static void clip_k(double alpha, double beta, double *klo, double *khi)
{
	if (beta > 0) {
		const double k = -alpha / beta;
		*khi = k < *khi ? k : *khi;
	} else if (beta < 0) {
		const double k = -alpha / beta;
		*klo = k > *klo ? k : *klo;
	} else if (alpha > 0) {
		*khi = -INFINITY;
	}
}

int64_t cs__bricks_row_hits(const struct cs__bricks *l, const struct cs__brick *b, int64_t y, int64_t xa,
                            int64_t xb, int64_t *iv)
{
	xa = xa < 0 ? 0 : xa;
	if (xb <= xa)
		return 0;
	/* the brick's extent along the view: o lies in the plane through
	 * origin normal to dir (ray_of), so a point's t is (p - origin) . dir */
	double tmin = INFINITY, tmax = -INFINITY;
	for (int c = 0; c < 8; c++) {
		double t = 0;
		for (int i = 0; i < 3; i++)
			t += ((c >> i & 1 ? b->hi[i] : b->lo[i]) - l->origin[i]) * l->dir[i];
		tmin = t < tmin ? t : tmin;
		tmax = t > tmax ? t : tmax;
	}
	int64_t k0 = (int64_t)floor(tmin / l->dt) - 1, k1 = (int64_t)ceil(tmax / l->dt) + 1;
	k0 = k0 < 0 ? 0 : k0; /* cs__bricks_cast samples t >= 0 only */
	if (k1 < k0)
		return 0;
	if (k1 - k0 + 1 > CS__BRICKS_HITS_MAX) {
		/* not a brick of the unit cube: the whole span, still a superset */
		iv[0] = xa;
		iv[1] = xb;
		return 1;
	}
	/* Per axis the k-th sample's coordinate o + x s + k d lies in [lo, hi]
	 * for x in [L + k m, H + k m] (L, H: (lo - o) / s and (hi - o) / s in
	 * order; m = -d / s); an axis the row does not move along (s = 0)
	 * bounds k alone.  The constraints are linear in k, so the k that can
	 * meet the row's span at all are one range, found first (one of slack
	 * each end; each k is then tested as if the range were not there). */
	const double sy = ((double)l->h / 2 - ((double)y + 0.5)) * l->scale;
	const double sx0 = (0.5 - (double)l->w / 2) * l->scale;
	const double xlo = (double)xa, xhi = (double)(xb - 1);
	double L[3], H[3], m[3];
	int moving = 0;
	double klo = (double)k0, khi = (double)k1, flo = -INFINITY, fhi = INFINITY;
	for (int i = 0; i < 3; i++) {
		const double o = l->origin[i] + sx0 * l->u[i] + sy * l->v[i], s = l->scale * l->u[i];
		const double blo = b->lo[i] - EPS_W - o, bhi = b->hi[i] + EPS_W - o, d = l->dt * l->dir[i];
		if (s == 0) {
			/* exact, not widened: EPS_W is already far beyond rounding */
			clip_k(blo, -d, &flo, &fhi); /* blo - k d <= 0 */
			clip_k(-bhi, d, &flo, &fhi); /* bhi - k d >= 0 */
			continue;
		}
		const double a = blo / s, e = bhi / s;
		L[moving] = a < e ? a : e;
		H[moving] = a < e ? e : a;
		m[moving++] = -d / s;
	}
	for (int i = 0; i < moving; i++) {
		clip_k(L[i] - xhi, m[i], &klo, &khi);
		clip_k(xlo - H[i], -m[i], &klo, &khi);
		for (int j = 0; j < moving; j++)
			if (j != i)
				clip_k(L[i] - H[j], m[i] - m[j], &klo, &khi);
	}
	if (!(klo <= khi + 2) || !(flo <= fhi))
		return 0;
	int64_t ka = klo - 1 > (double)k0 ? (int64_t)floor(klo) - 1 : k0;
	int64_t kb = khi + 1 < (double)k1 ? (int64_t)ceil(khi) + 1 : k1;
	if (flo > (double)ka)
		ka = (int64_t)ceil(flo);
	if (fhi < (double)kb)
		kb = (int64_t)floor(fhi);
	int64_t n = 0;
	for (int64_t k = ka; k <= kb; k++) {
		const double kk = (double)k;
		double lo = xlo, hi = xhi;
		for (int i = 0; i < moving; i++) {
			const double p = L[i] + kk * m[i], q = H[i] + kk * m[i];
			lo = p > lo ? p : lo;
			hi = q < hi ? q : hi;
		}
		if (!(lo <= hi + 2 * EPS_X))
			continue;
		/* ceil and floor of values above -1 (lo >= xa >= 0) */
		const double va = lo - EPS_X, vb = hi + EPS_X;
		const int64_t ta = (int64_t)va, pa = ta + (va > (double)ta);
		const int64_t pb = (int64_t)vb + 1;
		if (pb <= pa)
			continue;
		/* insertion by start: a slab's intervals come in order of k, or
		 * its reverse */
		int64_t j = n++;
		while (j > 0 && iv[2 * (j - 1)] > pa) {
			iv[2 * j] = iv[2 * (j - 1)];
			iv[2 * j + 1] = iv[2 * (j - 1) + 1];
			j--;
		}
		iv[2 * j] = pa;
		iv[2 * j + 1] = pb;
	}
	/* merged where they touch or overlap */
	int64_t nm = 0;
	for (int64_t i = 0; i < n; i++) {
		if (nm > 0 && iv[2 * i] <= iv[2 * nm - 1]) {
			if (iv[2 * i + 1] > iv[2 * nm - 1])
				iv[2 * nm - 1] = iv[2 * i + 1];
			continue;
		}
		iv[2 * nm] = iv[2 * i];
		iv[2 * nm + 1] = iv[2 * i + 1];
		nm++;
	}
	return nm;
}

/* One ray through one brick, front to back; false when it leaves the
 * pixel blank. */
bool cs__bricks_cast(const struct cs__bricks *l, const struct cs__brick *b, int64_t x, int64_t y, float out[4])
{
	double o[3];
	ray_of(l, x, y, o);
	double t0 = 0, t1 = INFINITY;
	for (int i = 0; i < 3; i++) {
		if (l->dir[i] == 0) {
			if (o[i] < b->lo[i] || o[i] >= b->hi[i])
				return false;
			continue;
		}
		double ta = (b->lo[i] - o[i]) / l->dir[i], tb = (b->hi[i] - o[i]) / l->dir[i];
		if (ta > tb) {
			double t = ta;
			ta = tb;
			tb = t;
		}
		t0 = max2(t0, ta);
		t1 = min2(t1, tb);
	}
	if (!(t0 < t1))
		return false;
	/* samples t = k dt with t0 <= t < t1: a sample on a shared face goes to
	 * the brick that starts there */
	int64_t k0 = (int64_t)ceil(t0 / l->dt), k1 = (int64_t)ceil(t1 / l->dt);
	float r = 0, g = 0, bl = 0, a = 0;
	const float kappa = 24.0f;
	for (int64_t k = k0; k < k1 && a < 1.0f; k++) {
		double t = (double)k * l->dt, p[3];
		for (int i = 0; i < 3; i++)
			p[i] = o[i] + t * l->dir[i];
		float s = density_at(l->grid, p);
		if (s < FLOOR)
			continue; /* transparent below the transfer function's floor */
		float sa = kappa * (s - FLOOR) * (float)l->dt;
		sa = sa > 1 ? 1 : sa;
		float w = (1 - a) * sa;
		r += w * (0.2f + 0.8f * s);
		g += w * (0.3f + 0.4f * s * s);
		bl += w * (0.9f - 0.7f * s);
		a += w;
	}
	if (!cs__pixel_active(a, 0))
		return false;
	/* colour <= alpha by construction (each ramp value is <= 1); keep it so
	 * after rounding */
	out[0] = r < a ? r : a;
	out[1] = g < a ? g : a;
	out[2] = bl < a ? bl : a;
	out[3] = a > 1 ? 1 : a;
	return true;
}
