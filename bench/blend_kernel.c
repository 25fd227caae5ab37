/* Blend kernel throughput against a plain memory copy of the same bytes,
 * measured in the same run (BENCHMARKS.md): out = front over back for n
 * float32 RGBA pixels, and memcpy of the 2n input pixels' bytes.  Arrays
 * stay in cache (the simulator's windows are sized to) or, with a large n,
 * stream from memory.  Prints pixels per second for both and the ratio.
 * Usage: bench-blend-kernel [PIXELS] [REPEATS] */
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

int main(int argc, char **argv)
{
	size_t n = argc > 1 ? strtoul(argv[1], NULL, 10) : 4096;
	int reps = argc > 2 ? atoi(argv[2]) : 0;
	if (n == 0)
		return 2;
	if (reps <= 0)
		reps = (int)(4e8 / (double)n) + 1;
	float *f = malloc(n * 16), *b = malloc(n * 16), *o = malloc(n * 16);
	float *src = malloc(n * 32), *dst = malloc(n * 32);
	if (!f || !b || !o || !src || !dst)
		return 1;
	for (size_t i = 0; i < n; i++)
		for (int c = 0; c < 4; c++) {
			f[4 * i + (size_t)c] = 0.25f + 0.5f * (float)((i * 7 + (size_t)c) % 13) / 13.0f;
			b[4 * i + (size_t)c] = 0.25f + 0.5f * (float)((i * 5 + (size_t)c) % 11) / 11.0f;
		}
	memcpy(src, f, n * 16);
	memcpy(src + 4 * n, b, n * 16);
	double best_over = 1e30, best_copy = 1e30;
	volatile float sink = 0;
	for (int round = 0; round < 5; round++) {
		double t0 = now();
		for (int r = 0; r < reps; r++) {
			cs__over(o, f, b, n);
			sink += o[(size_t)r % n];
		}
		double t1 = now();
		for (int r = 0; r < reps; r++) {
			memcpy(dst, src, n * 32);
			sink += dst[(size_t)r % n];
		}
		double t2 = now();
		best_over = t1 - t0 < best_over ? t1 - t0 : best_over;
		best_copy = t2 - t1 < best_copy ? t2 - t1 : best_copy;
	}
	(void)sink; /* read once more: the loops' results are used */
	double px = (double)n * reps;
	printf("pixels\t%zu\nover_Mpx_s\t%.0f\ncopy_Mpx_s\t%.0f\nratio\t%.3f\n", n,
	       px / best_over / 1e6, px / best_copy / 1e6, best_copy / best_over);
	return 0;
}
