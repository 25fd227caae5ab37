/* The images a command runs a schedule on (--scene or --images) and the
 * simulator's options over them, shared by simulate, traffic and time
 * (cli/scene.c): getopt_long entries (values SO_*), their help, the parser
 * of one value, the checks between them, the schedule planned in the
 * scene's visibility order, and the layers. */
#ifndef CS_CLI_SCENE_H
#define CS_CLI_SCENE_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include <compsched/compsched.h>

enum {
	SO_SCENE = 400, SO_SEED, SO_COVERAGE, SO_IMAGES, SO_CLAMP, SO_FORMAT, SO_BLANK, SO_OPAQUE,
	SO_DENSE, SO_WINDOW, SO_MEMORY,
};
#define SCENE_OPTIONS                                                                     \
	{"scene", required_argument, NULL, SO_SCENE}, {"seed", required_argument, NULL, SO_SEED}, \
	{"coverage", required_argument, NULL, SO_COVERAGE},                                   \
	{"images", required_argument, NULL, SO_IMAGES}, {"clamp", no_argument, NULL, SO_CLAMP},  \
	{"format", required_argument, NULL, SO_FORMAT},                                       \
	{"blank-alpha", required_argument, NULL, SO_BLANK},                                   \
	{"opaque-alpha", required_argument, NULL, SO_OPAQUE},                                 \
	{"dense", no_argument, NULL, SO_DENSE}, {"window", required_argument, NULL, SO_WINDOW}, \
	{"memory", required_argument, NULL, SO_MEMORY}
#define SCENE_CASES                                                                       \
	case SO_SCENE:                                                                        \
	case SO_SEED:                                                                         \
	case SO_COVERAGE:                                                                     \
	case SO_IMAGES:                                                                       \
	case SO_CLAMP:                                                                        \
	case SO_FORMAT:                                                                       \
	case SO_BLANK:                                                                        \
	case SO_OPAQUE:                                                                       \
	case SO_DENSE:                                                                        \
	case SO_WINDOW:                                                                       \
	case SO_MEMORY
#define SCENE_HELP_IMAGES                                                                 \
	"      --scene NAME      full, bricks, thin, opaque, denormal, mixed\n"                 \
	"      --seed S          scene seed (1)\n"                                             \
	"      --coverage F      active fraction of each rank's image, (0, 1] (1)\n"           \
	"      --images DIR      DIR/0.npy .. DIR/N-1.npy, RGBA (H, W, 4) float32 or\n"        \
	"                        float64, C or Fortran order (as numpy saves them),\n"         \
	"                        premultiplied; bad pixels are refused unless --clamp\n"       \
	"      --clamp           clamp images into 0 <= colour <= alpha <= 1\n"
#define SCENE_HELP_RUN                                                                    \
	"      --format F        rgba32f (default), rgba16f, rgba8\n"                          \
	"      --blank-alpha E   treat input alpha < E as blank (0: exact)\n"                  \
	"      --opaque-alpha E  stop blending behind alpha >= 1 - E (0: exact)\n"            \
	"      --dense           send and blend blank pixels too (the dense baseline)\n"       \
	"      --window PIXELS   pixels per window (default: what --memory allows)\n"          \
	"      --memory MIB      window buffers' budget in MiB (64)\n"

struct scene_args {
	const char *scene, *images, *format;
	uint64_t seed;
	double coverage, blank, opaque;
	bool clamp, dense;
	int64_t window, memory_mib;
	bool any; /* an option of these was given */
};

/* The defaults: no scene named (full), seed 1, coverage 1. */
struct scene_args scene_args_default(void);
/* One option's value: 0, or 2 after printing what is wrong. */
int scene_opt(int c, const char *v, struct scene_args *a);
/* The options together: 0, or 2. */
int scene_check(const struct scene_args *a);
/* The simulator's options they give: 0, or 2. */
int scene_sim_options(const struct scene_args *a, struct cs_sim_options *o);
/* A file, an explicit order or user images: planned or read as every
 * command does; otherwise -a planned in the scene's own visibility order
 * (bricks: the view's).  0, or 2. */
int scene_plan(const struct scene_args *a, const char *file, const char *algorithm,
               const char *ranks, const char *pixels, const char *order, cs_schedule **s);
/* The schedule's ranks' images; 0, or 2 (the layers NULL). */
int scene_layers(const struct scene_args *a, const cs_schedule *s, cs_layers **out);
/* The same for n ranks of w x h planned in `order` (NULL: rank order),
 * and that order for the scene (the view's for bricks) into order_out
 * (malloc'd; NULL for --images, whose ranks are in rank order). */
int scene_layers_for(const struct scene_args *a, int32_t n, int64_t w, int64_t h,
                     const int32_t *order, cs_layers **out);
int scene_order(const struct scene_args *a, int32_t n, int64_t w, int64_t h, int32_t **order_out);
/* Layers that several schedules will read (compare's rows at one N, -a
 * auto's candidates): the bricks kept once rendered, up to
 * CS_LAYERS_KEEP_DEFAULT (cs_layers_keep).  0, or 2. */
int scene_keep(cs_layers *l);
/* "bricks scene, seed 1, rgba32f" or "images DIR, rgba8, blank-alpha 0.01". */
void scene_describe(const struct scene_args *a, char *buf, size_t size);

/* The traffic of s on the images a names (cs_traffic_compute); 0, or 2. */
int traffic_of(const struct scene_args *a, const cs_schedule *s, cs_traffic **out);
/* One line to f: the links, their bytes on the wire against the dense
 * ones, the blank links, the pixels blended. */
void print_traffic_summary(FILE *f, const cs_traffic *t);
/* The visibility order a traffic file records ("# order" line) as an
 * --order list, malloc'd; NULL when it records none (rank order).  0, or 2
 * when the file cannot be read. */
int traffic_file_order(const char *path, char **order);

#endif
