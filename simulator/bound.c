/* The simulator's error bound, docs/error-bound.md: how deep the schedule
 * nests "over" (D, the most sources a blend record folds, less one, summed
 * over stages), and what that and the storage format allow a pixel to
 * differ from the float64 reference. */
#include <compsched/simulate.h>

#include "internal.h"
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
		d += m - 1;
	}
	return d;
}

void cs__error_bound(int64_t depth, int32_t levels, enum cs_format fmt, double *depth_term,
                     double *level_rel, double *level_abs)
{
	/* 6 u32 per over level (D of them), plus 2 (u_s + a_s Wsum) per
	 * storage rounding level (the input and each stage) */
	const double u32 = 0x1p-24;
	*depth_term = 6.0 * (double)depth * u32 + (double)depth * 0x1p-148;
	*level_rel = *level_abs = 0;
	if (fmt == CS_RGBA16F) {
		*level_rel = 2.0 * levels * 0x1p-11;
		*level_abs = 2.0 * levels * 0x1p-25;
	} else if (fmt == CS_RGBA8) {
		*level_abs = 2.0 * levels * (0.5 / 255.0);
	}
	if (*depth_term + *level_rel == 0)
		*depth_term = u32; /* N = 1 or no blends: exact, but allow the last ulp */
}
