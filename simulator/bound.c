/* The simulator's yardstick: the float64 reference a window's layers fold
 * into, front to back; the error of an image against it; and the bound of
 * docs/error-bound.md, from how deep the schedule nests "over" (D: per stage
 * the depth of its deepest record's tree, ceil(log2 sources), summed over
 * stages) and the storage format. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <compsched/simulate.h>

#include "core.h"
#include "bound.h"

int64_t cs_schedule_over_depth(const cs_schedule *s)
{
	int64_t d = 0;
	for (int32_t st = 1; st <= cs_schedule_stages(s); st++) {
		size_t nb;
		const struct cs_blend *b = cs_schedule_blends(s, st, &nb);
		uint32_t m = 1;
		for (size_t i = 0; i < nb; i++)
			m = b[i].nsources > m ? b[i].nsources : m;
		/* a record of m sources folds as a balanced tree (kernel.h):
		 * ceil(log2 m) joins deep */
		int64_t depth = 0;
		while (((uint64_t)1 << depth) < m)
			depth++;
		d += depth;
	}
	return d;
}

bool cs__meter_init(struct cs__meter *m, int64_t w)
{
	*m = (struct cs__meter){0};
	m->ref = malloc((size_t)w * 4 * sizeof *m->ref);
	m->wsum = malloc((size_t)w * sizeof *m->wsum);
	return m->ref && m->wsum;
}

void cs__meter_free(struct cs__meter *m)
{
	free(m->ref);
	free(m->wsum);
	m->ref = m->wsum = NULL;
}

void cs__meter_clear(struct cs__meter *m, uint32_t len)
{
	memset(m->ref, 0, (size_t)len * 4 * sizeof *m->ref);
	memset(m->wsum, 0, (size_t)len * sizeof *m->wsum);
}

void cs__meter_under(struct cs__meter *m, const float *layer, const struct cs_runs *runs)
{
	for (size_t k = 0; k < runs->n; k++)
		for (uint32_t x = runs->v[k].b; x < runs->v[k].e; x++) {
			const float *p = layer + 4 * (size_t)x;
			double *q = m->ref + 4 * (size_t)x;
			double t = 1.0 - q[3];
			m->wsum[x] += t;
			for (int c = 0; c < 4; c++)
				q[c] += t * (double)p[c];
		}
}

void cs__meter_measure(struct cs__meter *m, int kind, const float *img, int64_t w0, int64_t w1,
                       bool bound)
{
	for (int64_t x = 0; x < w1 - w0; x++) {
		const double *q = m->ref + 4 * x;
		double lim = m->depth_term + m->level_rel + m->level_abs * m->wsum[x];
		for (int c = 0; c < 4; c++) {
			double d = fabs((double)img[4 * x + c] - q[c]);
			m->sq[kind] += d * d;
			if (d > m->maxe[kind]) {
				m->maxe[kind] = d;
				m->maxp[kind] = w0 + x;
			}
			if (bound && d / lim > m->bound_ratio)
				m->bound_ratio = d / lim;
		}
		if (bound && lim > m->bound_max)
			m->bound_max = lim;
	}
}

void cs__error_bound(int64_t depth, int32_t levels, enum cs_format fmt, struct cs__meter *m)
{
	/* 6 u32 per over level (D of them), plus 2 (u_s + a_s Wsum) per
	 * storage rounding level (the input and each stage) */
	const double u32 = 0x1p-24;
	m->depth_term = 6.0 * (double)depth * u32 + (double)depth * 0x1p-148;
	m->level_rel = m->level_abs = 0;
	if (fmt == CS_RGBA16F) {
		m->level_rel = 2.0 * levels * 0x1p-11;
		m->level_abs = 2.0 * levels * 0x1p-25;
	} else if (fmt == CS_RGBA8) {
		m->level_abs = 2.0 * levels * (0.5 / 255.0);
	}
	if (m->depth_term + m->level_rel == 0)
		m->depth_term = u32; /* N = 1 or no blends: exact, but allow the last ulp */
}
