/* The blend records of a schedule's first stage on a scene, run by the
 * kernel alone (BENCHMARKS.md, "What a record costs on the bricks"): each
 * record's sources are the ranks' own images within its range, as
 * libcompsched-mpi blends them in stage 1 (the rank's own image in place,
 * every other source packed as its message would be: runs, then pixels).
 * Per record: the pixels entering it and its overs (the kernel's counts),
 * its runs, and the best time of REPEATS with the sources in cache (the
 * record run again at once), cold (64 MiB touched before each run), with
 * only the own image and the output cold (64 MiB touched, then the
 * received sources read again, as the receiver's copy out of the transport
 * leaves them), and with only the output cold (every source read again), so
 * that the compositor's measured blend (compsched-mpi --report) can be
 * set against the kernel's own cost of the very same record.
 * Usage: bench-blend-records ALGO N WxH [SCENE [REPEATS]] */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <compsched/planner.h>
#include <compsched/simulate.h>

#include "kernel.h"
#include "layers.h"

static double now(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* rank r's image within [b, e), as the simulator reads it
 * (cs__layers_read_sparse): its runs (offsets from 0), its `active` pixels
 * packed, and a dense copy of the range (blank pixels zero) for the own
 * source */
struct layer_part {
	struct cs_run *runs;
	size_t nruns, active;
	float *packed, *dense;
};

static int part_of(cs_layers *L, int32_t r, int64_t b, int64_t e, struct layer_part *p)
{
	struct cs_err err = {0};
	const size_t n = (size_t)(e - b);
	struct cs_runs runs = {0};
	p->dense = calloc(n, 16);
	p->packed = malloc(n * 16);
	if (!p->dense || !p->packed)
		return 1;
	if (cs__layers_read_sparse(L, r, b, e, p->dense, &runs, &err) != CS_OK) {
		fprintf(stderr, "bench-blend-records: %s\n", err.msg);
		return 1;
	}
	p->active = 0;
	for (size_t i = 0; i < runs.n; i++) {
		struct cs_run *u = &runs.v[i];
		memcpy(p->packed + 4 * p->active, p->dense + 4 * (size_t)u->b, (size_t)(u->e - u->b) * 16);
		p->active += u->e - u->b;
		*u = (struct cs_run){u->b + (uint32_t)b, u->e + (uint32_t)b};
	}
	p->runs = runs.v;
	p->nruns = runs.n;
	return 0;
}

int main(int argc, char **argv)
{
	if (argc < 4) {
		fprintf(stderr, "usage: bench-blend-records ALGO N WxH [SCENE [REPEATS]]\n");
		return 2;
	}
	const int32_t n = (int32_t)atoi(argv[2]);
	long long w = 0, h = 0;
	if (n < 1 || sscanf(argv[3], "%lldx%lld", &w, &h) != 2 || w < 1 || h < 1) {
		fprintf(stderr, "bench-blend-records: N >= 1 and WxH\n");
		return 2;
	}
	const char *scene = argc > 4 ? argv[4] : "bricks";
	const int reps = argc > 5 ? atoi(argv[5]) : 20;
	struct cs_err err = {0};
	int32_t *order = malloc((size_t)n * sizeof *order);
	struct cs_scene_params sp = {scene, n, w, h, 1, 1.0, NULL};
	if (!order || cs_scene_order(&sp, order, &err) != CS_OK) {
		fprintf(stderr, "bench-blend-records: %s\n", err.msg);
		return 2;
	}
	sp.order = order;
	struct cs_plan_params pp = {.algorithm = argv[1], .ranks = n, .width = w, .height = h, .order = order};
	cs_schedule *s = NULL;
	cs_layers *L = NULL;
	if (cs_plan(&pp, &s, &err) != CS_OK || cs_layers_scene(&sp, &L, &err) != CS_OK) {
		fprintf(stderr, "bench-blend-records: %s\n", err.msg);
		return 2;
	}
	const size_t cold_bytes = (size_t)64 << 20;
	uint8_t *cold = malloc(cold_bytes);
	uint8_t *out = calloc((size_t)(w * h), 16), *img = calloc((size_t)(w * h), 16);
	if (!cold || !out || !img)
		return 1;
	memset(cold, 1, cold_bytes);
	size_t nb;
	const struct cs_blend *bb = cs_schedule_blends(s, 1, &nb);
	printf("rank\tsources\tbegin\tend\truns\tin_pixels\tover_ops\thot_us\tcold_us\thot_in_B_per_s\tcold_in_B_per_s\town_runs\town_cold_us\tout_cold_us\n");
	for (size_t i = 0; i < nb; i++) {
		const struct cs_blend *B = &bb[i];
		struct layer_part parts[64];
		struct cs_source src[64];
		if (B->nsources > 64)
			continue;
		size_t runs = 0;
		for (uint32_t j = 0; j < B->nsources; j++) {
			if (part_of(L, B->sources[j], B->begin, B->end, &parts[j]))
				return 1;
			runs += parts[j].nruns;
			const bool own = B->sources[j] == B->rank;
			/* in stage 1 the own source is the caller's image, indexed by
			 * offset, and the record writes another buffer (the held one) */
			if (own)
				memcpy(img + (size_t)B->begin * 16, parts[j].dense, (size_t)(B->end - B->begin) * 16);
			src[j] = own ? (struct cs_source){parts[j].runs, parts[j].nruns, img, false}
			             : (struct cs_source){parts[j].runs, parts[j].nruns,
			                                  (const uint8_t *)parts[j].packed, true};
		}
		struct cs_blend_scratch sc = {0};
		struct cs_runs orun = {0};
		if (!cs__blend_scratch_reserve(&sc, B->nsources))
			return 1;
		double best[4] = {INFINITY, INFINITY, INFINITY, INFINITY};
		struct cs_blend_count cnt = {0, 0};
		size_t own_runs = 0;
		for (uint32_t j = 0; j < B->nsources; j++)
			own_runs += B->sources[j] == B->rank ? parts[j].nruns : 0;
		for (int mode = 0; mode < 4; mode++)
			for (int r = 0; r < reps; r++) {
				if (mode >= 1)
					for (size_t x = 0; x < cold_bytes; x += 64)
						cold[x]++;
				volatile float warm = 0;
				/* a line (four pixels) at a time: the own source where
				 * it lies in the image, the others packed */
				for (uint32_t j = 0; mode >= 2 && j < B->nsources; j++) {
					if (B->sources[j] != B->rank) {
						for (size_t q = 0; q < 4 * parts[j].active; q += 16)
							warm += parts[j].packed[q];
					} else if (mode == 3) {
						const float *f = (const float *)(const void *)img;
						for (size_t q = 0; q < parts[j].nruns; q++)
							for (uint32_t x = parts[j].runs[q].b; x < parts[j].runs[q].e; x += 4)
								warm += f[4 * (size_t)x];
					}
				}
				orun.n = 0;
				cnt = (struct cs_blend_count){0, 0};
				const double t0 = now();
				if (cs__blend(CS_RGBA32F, src, B->nsources, (uint32_t)B->begin, (uint32_t)B->end, out,
				              &orun, 2.0f, &sc, &cnt) != CS_OK)
					return 1;
				const double t = now() - t0;
				best[mode] = t < best[mode] ? t : best[mode];
			}
		printf("%d\t%u\t%lld\t%lld\t%zu\t%lld\t%lld\t%.2f\t%.2f\t%.3g\t%.3g\t%zu\t%.2f\t%.2f\n", (int)B->rank,
		       B->nsources, (long long)B->begin, (long long)B->end, runs, (long long)cnt.in_pixels,
		       (long long)cnt.over_ops, best[0] * 1e6, best[1] * 1e6,
		       (double)cnt.in_pixels * 16 / best[0], (double)cnt.in_pixels * 16 / best[1], own_runs,
		       best[2] * 1e6, best[3] * 1e6);
		for (uint32_t j = 0; j < B->nsources; j++) {
			free(parts[j].runs);
			free(parts[j].packed);
			free(parts[j].dense);
		}
		free(orun.v);
		cs__blend_scratch_free(&sc);
	}
	free(cold);
	free(out);
	free(img);
	free(order);
	cs_layers_free(L);
	cs_schedule_free(s);
	return 0;
}
