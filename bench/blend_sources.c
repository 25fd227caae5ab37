/* A blend record's cost against its number of sources (BENCHMARKS.md, the
 * here platform on sparse images): cs__blend of k = 2..8 packed float32
 * sources over n pixels, each dense or in runs of RUN pixels with gaps of
 * RUN between them (each source's runs shifted by 7 pixels from the
 * last's, so that they overlap in part).  Prints per k the pixels entering
 * the record and its over operations (the kernel's own counts), the best
 * time of REPEATS, and the rates per input byte and per over: the network
 * model charges a record its input bytes at one blend_rate, measured on
 * two dense sources (compsched-mpi calibrate's B_blend).
 * Usage: bench-blend-sources [PIXELS [RUN [REPEATS]]]   (RUN 0: dense) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "kernel.h"

static double now(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

enum { KMAX = 8 };

int main(int argc, char **argv)
{
	const size_t n = argc > 1 ? strtoul(argv[1], NULL, 10) : (size_t)1 << 20;
	const size_t run = argc > 2 ? strtoul(argv[2], NULL, 10) : 0;
	const int reps = argc > 3 ? atoi(argv[3]) : 15;
	if (n == 0 || n > UINT32_MAX || reps <= 0) {
		fprintf(stderr, "bench-blend-sources: PIXELS in 1..2^32-1, REPEATS at least 1\n");
		return 2;
	}
	printf("sources\tpixels\trun\tin_pixels\tover_ops\tbest_s\tinput_B_per_s\tover_per_s\n");
	for (size_t k = 2; k <= KMAX; k++) {
		float *data[KMAX] = {0};
		struct cs_run *runs[KMAX] = {0};
		struct cs_source src[KMAX];
		bool ok = true;
		for (size_t j = 0; j < k && ok; j++) {
			data[j] = malloc(n * 16);
			runs[j] = malloc((n / 2 + 2) * sizeof **runs);
			ok = data[j] && runs[j];
			if (!ok)
				break;
			size_t m = 0, active = 0;
			if (run == 0) {
				runs[j][m++] = (struct cs_run){0, (uint32_t)n};
				active = n;
			} else {
				for (size_t x = (j * 7) % (2 * run); x + run <= n; x += 2 * run) {
					runs[j][m++] = (struct cs_run){(uint32_t)x, (uint32_t)(x + run)};
					active += run;
				}
			}
			/* premultiplied, alpha 0.3: every over does its arithmetic */
			for (size_t i = 0; i < active; i++) {
				for (int c = 0; c < 3; c++)
					data[j][4 * i + (size_t)c] = 0.1f + 0.001f * (float)((i + (size_t)c) % 100);
				data[j][4 * i + 3] = 0.3f;
			}
			src[j] = (struct cs_source){runs[j], m, (const uint8_t *)data[j], true};
		}
		uint8_t *out = ok ? calloc(n, 16) : NULL;
		struct cs_blend_scratch sc = {0};
		struct cs_runs orun = {0};
		ok = ok && out && cs__blend_scratch_reserve(&sc, k);
		double best = INFINITY;
		struct cs_blend_count cnt = {0, 0};
		for (int r = 0; ok && r < reps; r++) {
			orun.n = 0;
			cnt = (struct cs_blend_count){0, 0};
			const double t0 = now();
			ok = cs__blend(CS_RGBA32F, src, k, 0, (uint32_t)n, out, &orun, 1.0f, &sc, &cnt) == CS_OK;
			const double t = now() - t0;
			best = t < best ? t : best;
		}
		if (ok)
			printf("%zu\t%zu\t%zu\t%lld\t%lld\t%.3e\t%.3g\t%.3g\n", k, n, run, (long long)cnt.in_pixels,
			       (long long)cnt.over_ops, best, (double)cnt.in_pixels * 16 / best,
			       (double)cnt.over_ops / best);
		for (size_t j = 0; j < k; j++) {
			free(data[j]);
			free(runs[j]);
		}
		free(out);
		free(orun.v);
		cs__blend_scratch_free(&sc);
		if (!ok) {
			fprintf(stderr, "bench-blend-sources: out of memory at %zu sources\n", k);
			return 1;
		}
	}
	return 0;
}
