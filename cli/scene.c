/* The images a command runs a schedule on and the simulator's options
 * over them (scene.h): one parser for simulate, traffic and time. */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "scene.h"

struct scene_args scene_args_default(void)
{
	return (struct scene_args){.seed = 1, .coverage = 1.0};
}

int scene_opt(int c, const char *v, struct scene_args *a)
{
	struct cs_err e;
	a->any = true;
	switch (c) {
	case SO_SCENE: a->scene = v; return 0;
	case SO_SEED: return opt_seed(v, &a->seed, &e) ? fail_err(&e) : 0;
	case SO_COVERAGE: return opt_coverage(v, &a->coverage, &e) ? fail_err(&e) : 0;
	case SO_IMAGES: a->images = v; return 0;
	case SO_CLAMP: a->clamp = true; return 0;
	case SO_FORMAT: a->format = v; return 0;
	case SO_BLANK: return opt_alpha("blank-alpha", v, &a->blank, &e) ? fail_err(&e) : 0;
	case SO_OPAQUE: return opt_alpha("opaque-alpha", v, &a->opaque, &e) ? fail_err(&e) : 0;
	case SO_DENSE: a->dense = true; return 0;
	case SO_WINDOW:
		if (!parse_i64(v, 1, (int64_t)1 << 30, &a->window))
			return fail("--window: '%s' is not a pixel count in 1..2^30", v);
		return 0;
	case SO_MEMORY:
		if (!parse_i64(v, 1, (int64_t)1 << 30, &a->memory_mib))
			return fail("--memory: '%s' is not a size in MiB (1..2^30)", v);
		return 0;
	default: return fail("internal: option %d is not a scene option", c);
	}
}

int scene_check(const struct scene_args *a)
{
	if (a->images && (a->scene || a->coverage != 1 || a->seed != 1))
		return fail("--images replaces --scene, --seed and --coverage");
	if (a->clamp && !a->images)
		return fail("--clamp applies to --images only");
	return 0;
}

int scene_sim_options(const struct scene_args *a, struct cs_sim_options *o)
{
	struct cs_err err;
	*o = cs_sim_options_default();
	if (a->format && cs_format_parse(a->format, &o->format, &err) != CS_OK)
		return fail_err(&err);
	o->blank_alpha = a->blank;
	o->opaque_alpha = a->opaque;
	o->dense = a->dense;
	o->window = a->window;
	o->memory_budget = a->memory_mib << 20;
	return 0;
}

int scene_plan(const struct scene_args *a, const char *file, const char *algorithm,
               const char *ranks, const char *pixels, const char *order, cs_schedule **s)
{
	if (file || order || a->images || !algorithm)
		return load_or_plan(file, algorithm, ranks, pixels, order, s);
	int32_t n;
	int64_t w, h;
	int32_t *ord;
	int rc = parse_plan(ranks, pixels, NULL, &n, &w, &h, &ord);
	if (!rc)
		rc = scene_order(a, n, w, h, &ord);
	if (!rc)
		rc = plan_ordered(algorithm, n, w, h, ord, s);
	free(ord);
	return rc;
}

int scene_layers(const struct scene_args *a, const cs_schedule *s, cs_layers **out)
{
	return scene_layers_for(a, cs_schedule_ranks(s), cs_schedule_width(s), cs_schedule_height(s),
	                        cs_schedule_order(s), out);
}

int scene_layers_for(const struct scene_args *a, int32_t n, int64_t w, int64_t h,
                     const int32_t *order, cs_layers **out)
{
	struct cs_err err;
	enum cs_status st;
	*out = NULL;
	if (a->images) {
		st = cs_layers_npy(a->images, n, w, h, a->clamp, out, &err);
	} else {
		struct cs_scene_params sp = {a->scene ? a->scene : "full", n, w, h, a->seed, a->coverage,
		                             order};
		st = cs_layers_scene(&sp, out, &err);
	}
	return st == CS_OK ? 0 : fail_err(&err);
}

/* Ray casting the bricks was 93% of a compare at N = 64 that rendered
 * each brick once a row and twice a timed row; CS_LAYERS_KEEP_DEFAULT
 * (simulate.h) says what the budget holds. */
int scene_keep(cs_layers *l)
{
	struct cs_err err;
	return cs_layers_keep(l, CS_LAYERS_KEEP_DEFAULT, &err) == CS_OK ? 0 : fail_err(&err);
}

int scene_order(const struct scene_args *a, int32_t n, int64_t w, int64_t h, int32_t **order_out)
{
	*order_out = NULL;
	if (a->images)
		return 0;
	struct cs_err err;
	struct cs_scene_params sp = {a->scene ? a->scene : "full", n, w, h, a->seed, 1.0, NULL};
	int32_t *ord = malloc((size_t)n * sizeof *ord);
	if (!ord)
		return fail("out of memory");
	if (cs_scene_order(&sp, ord, &err) != CS_OK) {
		free(ord);
		return fail_err(&err);
	}
	*order_out = ord;
	return 0;
}

static void append(char *buf, size_t size, size_t *at, const char *fmt, ...)
	__attribute__((format(printf, 4, 5)));
static void append(char *buf, size_t size, size_t *at, const char *fmt, ...)
{
	if (*at >= size)
		return;
	va_list ap;
	va_start(ap, fmt);
	const int k = vsnprintf(buf + *at, size - *at, fmt, ap);
	va_end(ap);
	*at = k < 0 ? size : *at + (size_t)k;
}

void scene_describe(const struct scene_args *a, char *buf, size_t size)
{
	size_t at = 0;
	if (size)
		buf[0] = '\0';
	if (a->images)
		append(buf, size, &at, "images %s", a->images);
	else
		append(buf, size, &at, "%s scene, seed %llu, coverage %g", a->scene ? a->scene : "full",
		       (unsigned long long)a->seed, a->coverage);
	append(buf, size, &at, ", %s", a->format ? a->format : "rgba32f");
	if (a->blank > 0)
		append(buf, size, &at, ", blank-alpha %g", a->blank);
	if (a->opaque > 0)
		append(buf, size, &at, ", opaque-alpha %g", a->opaque);
	if (a->dense)
		append(buf, size, &at, ", dense");
}

void print_traffic_summary(FILE *f, const cs_traffic *t)
{
	size_t nl, nb;
	const struct cs_link_traffic *L = cs_traffic_links(t, &nl);
	const struct cs_blend_traffic *B = cs_traffic_blends(t, &nb);
	size_t blank = 0;
	int64_t px = 0, bpx = 0;
	for (size_t i = 0; i < nl; i++) {
		blank += L[i].pixels == 0;
		px += L[i].pixels;
	}
	for (size_t i = 0; i < nb; i++)
		bpx += B[i].pixels;
	const int64_t bytes = cs_traffic_total_bytes(t), dense = cs_traffic_dense_bytes(t);
	fprintf(f, "traffic: %zu links (%zu blank), %" PRId64 " active pixels, %.3f MiB on the wire "
	           "against %.3f MiB dense (%.4g); %zu blend records, %" PRId64 " pixels blended\n",
	        nl, blank, px, (double)bytes / 1048576.0, (double)dense / 1048576.0,
	        dense ? (double)bytes / (double)dense : 0.0, nb, bpx);
}

int traffic_of(const struct scene_args *a, const cs_schedule *s, cs_traffic **out)
{
	struct cs_sim_options o;
	cs_layers *layers = NULL;
	struct cs_err err;
	int rc = scene_sim_options(a, &o);
	if (!rc)
		rc = scene_layers(a, s, &layers);
	if (!rc && cs_traffic_compute(s, layers, &o, out, &err) != CS_OK)
		rc = fail_err(&err);
	cs_layers_free(layers);
	return rc;
}


int traffic_file_order(const char *path, char **order)
{
	*order = NULL;
	FILE *f = fopen(path, "r");
	if (!f)
		return fail("%s: %s", path, strerror(errno));
	char *line = NULL;
	size_t cap = 0;
	ssize_t len;
	/* the comment lines open the file */
	while ((len = getline(&line, &cap, f)) > 0 && line[0] == '#') {
		if (strncmp(line, "# order ", 8) == 0) {
			line[strcspn(line, "\r\n")] = '\0';
			*order = strdup(line + 8);
			break;
		}
	}
	free(line);
	fclose(f);
	return 0;
}
