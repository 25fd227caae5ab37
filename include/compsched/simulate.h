/* compsched: the single-process simulator.
 *
 * cs_simulate() executes any valid schedule as its N ranks would, in one
 * process: each rank owns its buffers, the messages of a stage copy the
 * active spans of the sender's pre-stage data, each blend record folds its
 * sources with the premultiplied-alpha over operator, as a balanced tree in
 * visibility order (adjacent pairs, then pairs of pairs), and the final
 * pieces are gathered into one image.  Compositing is independent per
 * pixel, so the simulator streams through windows of pixels, running the
 * schedule restricted to each window: memory grows with N x window, never
 * with N x P.  Blank pixels (alpha 0) are neither sent nor blended.  In the
 * same pass it composites every pixel serially in float64, so the result
 * carries its own error.
 *
 * Ownership: cs_layers and cs_sim_result objects belong to the caller, who
 * releases them with their _free function (NULL accepted).  Pointers
 * returned by accessors point into the object and live as long as it does.
 * cs_simulate() does not keep the schedule or the layers. */
#ifndef COMPSCHED_SIMULATE_H
#define COMPSCHED_SIMULATE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <compsched/schedule.h>

#ifdef __cplusplus
extern "C" {
#endif

/* How ranks store and send pixels.  All three are premultiplied RGBA;
 * blends always compute in float32 and round to the format once per blend
 * record (the value a rank stores and sends). */
enum cs_format {
	CS_RGBA32F, /* 16 bytes per pixel */
	CS_RGBA16F, /* 8: IEEE binary16, round to nearest even */
	CS_RGBA8,   /* 4: unorm8, v = round(255 x), ties away from zero */
};

CS_API const char *cs_format_name(enum cs_format format);
CS_API size_t cs_format_bytes(enum cs_format format);
/* "rgba32f", "rgba16f" or "rgba8". */
CS_API enum cs_status cs_format_parse(const char *name, enum cs_format *out, struct cs_err *err);

/* ---- Partial images ---------------------------------------------------- */

/* The partial images of N ranks: a built-in scene or a folder of .npy files.
 * Both are read window by window; nothing holds N whole images. */
typedef struct cs_layers cs_layers;

/* Scenes are seeded and deterministic: the same name, N, size and seed give
 * the same float32 pixels on any machine (no libm transcendentals in the
 * hash scenes; bricks uses exp() in its transfer function). */
CS_API size_t cs_scene_count(void);
CS_API const char *cs_scene_name(size_t index);
CS_API const char *cs_scene_summary(size_t index);

struct cs_scene_params {
	const char *name;     /* full, bricks, thin, opaque, denormal, mixed */
	int32_t ranks;
	int64_t width, height;
	uint64_t seed;
	/* Fraction of the image that is active (non-blank) in the hash scenes:
	 * one rectangle of that area at a seeded place, the same for every
	 * rank (a dataset filling part of the screen).  1 = all. */
	double coverage;
	/* Visibility order of the schedule, front to back (N ranks).  For
	 * bricks, the brick at view depth i goes to rank order[i], so any
	 * schedule composites a physically correct image.  NULL = identity. */
	const int32_t *order;
};

CS_API enum cs_status cs_layers_scene(const struct cs_scene_params *p, cs_layers **out,
                                      struct cs_err *err);

/* The visibility order a scene's geometry implies when rank r renders the
 * r-th piece of the scene (bricks: grid order, x fastest): N ranks written
 * to order.  Scenes without geometry give the identity. */
CS_API enum cs_status cs_scene_order(const struct cs_scene_params *p, int32_t *order,
                                     struct cs_err *err);

/* dir/0.npy ... dir/(N-1).npy, each RGBA (H, W, 4) as numpy writes it:
 * float32 or float64, C or Fortran order.  float32 C-order files are read
 * in place, window by window; the others are converted once, here, one
 * image at a time, into a scratch file of float32 C order (the conversion
 * rounds float64 to float32, as a float32 pipeline would; memory for one
 * image).  The headers are checked here; the pixels when they are read.  Pixels that
 * break the premultiplied contract (NaN, Inf, alpha outside [0, 1], colour
 * outside [0, alpha]) fail the read with file, pixel and value in the
 * message, unless clamp is set, which clamps them into the contract.  dir
 * is copied. */
CS_API enum cs_status cs_layers_npy(const char *dir, int32_t ranks, int64_t width, int64_t height,
                                    bool clamp, cs_layers **out, struct cs_err *err);
/* The ranks' images in memory, images[r] rank r's H x W x 4 float32
 * premultiplied RGBA in C order, checked as cs_layers_npy's pixels are
 * (messages name "image R").  The pointer array is copied; the images
 * stay the caller's and must outlive the layers (no pixel is copied until
 * a simulation reads it).  For bindings (Python's numpy arrays) and
 * programs that render in-process. */
CS_API enum cs_status cs_layers_memory(int32_t ranks, int64_t width, int64_t height,
                                       const float *const *images, bool clamp, cs_layers **out,
                                       struct cs_err *err);
CS_API void cs_layers_free(cs_layers *layers);
/* Keep up to `bytes` of the bricks scene's rendered pixels (a rank's
 * active pixels at 16 bytes and its runs at 24, whole ranks, in the order
 * they are first read), so that further passes over the same layers
 * (timing or simulating several schedules on one scene: compare and
 * -a auto do) read them instead of casting the rays again.  The kept pixels
 * are the ones rendering gives, so no result changes; a rank that does not
 * fit the budget left is rendered on every read, as without keeping.
 * The other scenes cost a hash a pixel and images in files or memory are
 * the caller's: for them this keeps nothing.  bytes = 0 frees what is
 * kept and stops keeping.  CS_EINVAL when bytes < 0. */
CS_API enum cs_status cs_layers_keep(cs_layers *layers, int64_t bytes, struct cs_err *err);
/* The budget compare, -a auto and Python's choose() keep (1 GiB): the
 * bricks at 2048^2 keep 0.11, 0.23 and 0.34 GiB whole at N = 1K, 16K and
 * 64K (cs_layers_kept after a traffic pass of radix-k in the view order;
 * BENCHMARKS.md, "Rendering a scene once for every schedule"). */
#define CS_LAYERS_KEEP_DEFAULT ((int64_t)1 << 30)
/* Bytes kept so far (0 unless cs_layers_keep). */
CS_API int64_t cs_layers_kept(const cs_layers *layers);
/* How many of cs_layers_npy's images were converted (float64 or Fortran
 * order); 0 for the built-in scenes. */
CS_API int32_t cs_layers_npy_converted(const cs_layers *l);

CS_API int32_t cs_layers_ranks(const cs_layers *l);
CS_API int64_t cs_layers_width(const cs_layers *l);
CS_API int64_t cs_layers_height(const cs_layers *l);

/* front over back for n premultiplied float32 RGBA pixels into out
 * (out = front + (1 - front alpha) back, channel by channel); out may be
 * front or back itself.  The simulator's own kernel, for programs that
 * composite beside it (an MPI_Op for MPI_Reduce_scatter, a reference). */
CS_API void cs_over(float *out, const float *front, const float *back, size_t n);

/* Rank r's pixels [begin, end) as float32 RGBA (4 (end - begin) floats),
 * blank pixels written as zeros. */
CS_API enum cs_status cs_layers_read(cs_layers *l, int32_t rank, int64_t begin, int64_t end,
                                     float *rgba, struct cs_err *err);

/* ---- Simulation -------------------------------------------------------- */

struct cs_sim_options {
	enum cs_format format;
	/* Skip thresholds that trade error for time (0 = exact).  An input
	 * pixel with alpha < blank_alpha is blank; a blend stops adding sources
	 * behind a pixel once its accumulated alpha is >= 1 - opaque_alpha. */
	double blank_alpha;
	double opaque_alpha;
	/* Treat every pixel as active (blank ones included): the dense
	 * baseline, bit-identical to the sparse run for exact thresholds. */
	bool dense;
	/* Also composite serially in float32, front to back and back to front,
	 * and report their errors (reads every layer twice). */
	bool sequential;
	/* Pixels per window; 0 = as many as fit in memory_budget (at least
	 * 4096).  Any window gives the same bits. */
	int64_t window;
	/* Bytes the window buffers may take; 0 = 64 MiB. */
	int64_t memory_budget;
};

CS_API struct cs_sim_options cs_sim_options_default(void);

/* Error of an image against the float64 serial reference over all pixels
 * and channels.  PSNR is 20 log10(1 / RMSE) dB (infinite when exact). */
struct cs_sim_error {
	double max_abs, rmse, psnr;
	int64_t max_pixel; /* where max_abs occurs (-1 when exact) */
};

/* What actually moved in one stage, and what the schedule says would move
 * if every pixel were active (the worst case). */
struct cs_sim_stage {
	double time_exchange, time_blend; /* seconds, summed over windows */
	int64_t sent_pixels, sent_bytes, runs; /* all messages of the stage */
	int64_t blend_pixels;     /* pixels entering blends (cost model's pblend) */
	int64_t over_ops;         /* over operations actually performed */
	int64_t max_rank_sent_bytes, max_rank_recv_bytes, max_rank_blend_pixels;
	int64_t worst_pixels, worst_bytes, worst_blend_pixels;
};

/* One rank in one stage. */
struct cs_sim_rank {
	int64_t sent_pixels, sent_bytes, recv_pixels, recv_bytes, blend_pixels, over_ops;
};

typedef struct cs_sim_result cs_sim_result;

CS_API enum cs_status cs_simulate(const cs_schedule *s, cs_layers *layers,
                                  const struct cs_sim_options *opt, cs_sim_result **out,
                                  struct cs_err *err);
CS_API void cs_sim_result_free(cs_sim_result *r);

/* The composited image, H x W x 4 float32 premultiplied RGBA, row-major. */
CS_API const float *cs_sim_image(const cs_sim_result *r);
CS_API int64_t cs_sim_width(const cs_sim_result *r);
CS_API int64_t cs_sim_height(const cs_sim_result *r);
CS_API int32_t cs_sim_stages(const cs_sim_result *r);
/* stage in 1..stages, NULL outside. */
CS_API const struct cs_sim_stage *cs_sim_stage_stats(const cs_sim_result *r, int32_t stage);
/* The N per-rank records of a stage, NULL outside. */
CS_API const struct cs_sim_rank *cs_sim_rank_stats(const cs_sim_result *r, int32_t stage);

enum cs_sim_image_kind {
	CS_SIM_SCHEDULE,      /* the schedule's result */
	CS_SIM_SEQUENTIAL_F2B, /* float32, front to back (options.sequential) */
	CS_SIM_SEQUENTIAL_B2F, /* float32, back to front (options.sequential) */
};
/* Error of one image against the float64 reference; NULL for a sequential
 * kind that was not computed. */
CS_API const struct cs_sim_error *cs_sim_error_of(const cs_sim_result *r,
                                                  enum cs_sim_image_kind kind);

/* The a-priori bound of docs/error-bound.md, evaluated per pixel: the
 * largest (error / bound) over all pixels and channels.  <= 1 means the
 * result is within the bound everywhere. */
CS_API double cs_sim_bound_ratio(const cs_sim_result *r);
/* The largest per-pixel bound itself, and the over-operation depth D and
 * rounding levels R it was computed from. */
CS_API double cs_sim_bound(const cs_sim_result *r);
CS_API int64_t cs_sim_depth(const cs_sim_result *r);
CS_API int32_t cs_sim_levels(const cs_sim_result *r);

CS_API int64_t cs_sim_window(const cs_sim_result *r);   /* pixels per window used */
CS_API int64_t cs_sim_windows(const cs_sim_result *r);  /* number of windows */
CS_API double cs_sim_time_total(const cs_sim_result *r); /* compositing, all stages */
CS_API double cs_sim_time_reference(const cs_sim_result *r); /* reading + reference */

/* Over-operation depth of a schedule: the sum over stages of the deepest
 * blend record's tree, ceil(log2 sources) (a record folds its sources as a
 * balanced tree), the most over operations a pixel's value can pass
 * through (the D of the bound). */
CS_API int64_t cs_schedule_over_depth(const cs_schedule *s);

#ifdef __cplusplus
}
#endif
#endif
