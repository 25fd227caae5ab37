/* libcompsched-mpi (compsched/mpi.h), run on real ranks: every rank runs
 * this suite under `mpirun -np N` (tests/meson.build, N in 1, 2, 3, 4, 5, 7,
 * 8), Check without forking so that the ranks stay in step.  Caller images
 * composite bit for bit as the simulator's; strided and active-rectangle
 * images as dense ones; repeated calls allocate nothing; every error found
 * before an exchange comes back the same on all ranks.  A test that fails
 * on one rank says so on stderr and aborts the job (EXPECT); mpirun's
 * --timeout ends a job that hangs all the same. */
#include <math.h>

#include <compsched/mpi.h>

#include "common.h"

/* A failure on one rank leaves the others waiting in the next collective,
 * and Check (not forking here) would report it only at the end of the run,
 * which the job never reaches: say it at once, with the rank, and end the
 * job. */
#define EXPECT(cond, ...)                                                         \
	do {                                                                          \
		if (!(cond)) {                                                            \
			fprintf(stderr, "rank %d: %s:%d: %s: ", me, __FILE__, __LINE__, #cond); \
			fprintf(stderr, __VA_ARGS__);                                         \
			fputc('\n', stderr);                                                  \
			MPI_Abort(MPI_COMM_WORLD, 1);                                         \
		}                                                                         \
	} while (0)
#define EXPECT_T(cond) EXPECT(cond, "failed")

static int me, nranks;
static const char *const algorithms[] = {"2-3-swap", "binary-swap", "reduced-binary-swap",
	"padded-binary-swap", "direct-send", "radix-k", "tree", "telescoping-binary-swap", "234-swap"};

/* Rank me's partial image of the scene, dense float32 (the renderer's). */
static float *layer_of(cs_layers *l, int64_t p)
{
	float *im = malloc((size_t)p * 16);
	struct cs_err err;
	EXPECT_T(im);
	EXPECT(cs_layers_read(l, me, 0, p, im, &err) == CS_OK, "%s", err.msg);
	return im;
}

static cs_layers *scene_of(const char *name, const cs_schedule *s, double coverage)
{
	struct cs_scene_params sp = {name, cs_schedule_ranks(s), cs_schedule_width(s),
	                             cs_schedule_height(s), 7, coverage, cs_schedule_order(s)};
	cs_layers *l = NULL;
	struct cs_err err;
	EXPECT(cs_layers_scene(&sp, &l, &err) == CS_OK, "%s", err.msg);
	return l;
}

/* Composite im and gather on rank 0; returns the image there (NULL
 * elsewhere). */
static float *composite(cs_mpi *c, const struct cs_mpi_image *im, int64_t p)
{
	struct cs_err err;
	const struct cs_mpi_piece *pc;
	size_t n;
	float *out = me == 0 ? calloc((size_t)p * 4, sizeof *out) : NULL;
	EXPECT(cs_mpi_composite(c, im, &pc, &n, &err) == CS_OK, "%s", err.msg);
	EXPECT(cs_mpi_gather(c, 0, out, &err) == CS_OK, "%s", err.msg);
	return out;
}

/* Whether every rank holds the same (status, message) as rank 0. */
static bool same_everywhere(enum cs_status st, const struct cs_err *err)
{
	struct {
		int status;
		char msg[CS_ERR_MSG_SIZE];
	} m = {(int)st, {0}}, root;
	snprintf(m.msg, sizeof m.msg, "%s", st == CS_OK ? "" : err->msg);
	root = m;
	MPI_Bcast(&root, (int)sizeof root, MPI_BYTE, 0, MPI_COMM_WORLD);
	int same = root.status == m.status && strcmp(root.msg, m.msg) == 0, all = 0;
	MPI_Allreduce(&same, &all, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
	return all == 1;
}

/* The library's composite of one schedule against cs_simulate's, byte for
 * byte, on rank 0. */
static void against_simulator(const char *alg, int64_t w, int64_t h, const char *scene,
                              double coverage, const struct cs_mpi_options *o, bool slice)
{
	cs_schedule *s = plan_ok(alg, nranks, w, h);
	cs_layers *l = scene_of(scene, s, coverage);
	float *layer = layer_of(l, w * h);
	cs_schedule *mine = NULL;
	struct cs_err err;
	if (slice)
		EXPECT(cs_schedule_slice(s, me, &mine, &err) == CS_OK, "%s", err.msg);
	cs_mpi *c;
	EXPECT(cs_mpi_create(MPI_COMM_WORLD, slice ? mine : s, o, &c, &err) == CS_OK, "%s",
	              err.msg);
	cs_schedule_free(mine); /* the compositor keeps a copy */
	const struct cs_mpi_image im = {.pixels = layer};
	float *got = composite(c, &im, w * h);
	if (me == 0) {
		struct cs_sim_options so = cs_sim_options_default();
		so.format = o->format;
		so.blank_alpha = o->blank_alpha;
		so.opaque_alpha = o->opaque_alpha;
		so.dense = o->dense;
		cs_sim_result *r;
		EXPECT(cs_simulate(s, l, &so, &r, &err) == CS_OK, "%s", err.msg);
		const float *want = cs_sim_image(r);
		int64_t bad = -1;
		for (int64_t i = 0; i < 4 * w * h && bad < 0; i++)
			if (memcmp(&got[i], &want[i], sizeof *got) != 0)
				bad = i / 4;
		EXPECT(bad < 0, "%s N=%d %s %s%s: pixel %lld differs from the simulator's", alg,
		              nranks, scene, cs_format_name(o->format), slice ? " (slice)" : "",
		              (long long)bad);
		cs_sim_result_free(r);
	}
	free(got);
	cs_mpi_free(c);
	free(layer);
	cs_layers_free(l);
	cs_schedule_free(s);
}

START_TEST(every_algorithm_as_the_simulator)
{
	const struct cs_mpi_options o = cs_mpi_options_default();
	for (size_t a = 0; a < sizeof algorithms / sizeof *algorithms; a++) {
		if (cs_algorithm_supports(algorithms[a], nranks, NULL) != CS_OK)
			continue;
		against_simulator(algorithms[a], 40, 30, "full", 1.0, &o, false);
		against_simulator(algorithms[a], 37, 23, "mixed", 1.0, &o, true);
		against_simulator(algorithms[a], 64, 48, "bricks", 1.0, &o, true);
	}
}
END_TEST

START_TEST(formats_thresholds_and_sparse)
{
	static const struct cs_mpi_options os[] = {
		{CS_RGBA16F, 0, 0, false}, {CS_RGBA8, 0, 0, false}, {CS_RGBA32F, 0.01, 0.02, false},
		{CS_RGBA32F, 0, 0, true},  {CS_RGBA8, 0.05, 0.1, false}};
	for (size_t i = 0; i < sizeof os / sizeof *os; i++) {
		against_simulator("2-3-swap", 41, 29, "mixed", 1.0, &os[i], true);
		against_simulator("direct-send", 41, 29, "thin", 0.25, &os[i], false);
	}
	const struct cs_mpi_options o = cs_mpi_options_default();
	against_simulator("radix-k", 50, 40, "full", 0.25, &o, true);
	against_simulator("padded-binary-swap", 50, 40, "opaque", 0.25, &o, false);
}
END_TEST

START_TEST(strided_and_rectangle_images_as_dense)
{
	const int64_t w = 53, h = 37, p = w * h, stride = w + 11;
	cs_schedule *s = plan_ok("2-3-swap", nranks, w, h);
	cs_layers *l = scene_of("full", s, 0.25);
	float *dense = layer_of(l, p);
	/* the active pixels' bounding box */
	int64_t x0 = w, y0 = h, x1 = 0, y1 = 0;
	for (int64_t i = 0; i < p; i++)
		if (dense[4 * i + 3] > 0) {
			const int64_t x = i % w, y = i / w;
			x0 = x < x0 ? x : x0;
			y0 = y < y0 ? y : y0;
			x1 = x + 1 > x1 ? x + 1 : x1;
			y1 = y + 1 > y1 ? y + 1 : y1;
		}
	if (x1 == 0) /* a rank with nothing: an empty rectangle */
		x0 = y0 = x1 = y1 = 0;
	/* outside the pixels given, NaN: read, it would be refused */
	float *wide = malloc((size_t)(stride * h) * 16), *rect = malloc((size_t)p * 16);
	EXPECT_T(wide);
	EXPECT_T(rect);
	for (int64_t i = 0; i < 4 * stride * h; i++)
		wide[i] = NAN;
	for (int64_t i = 0; i < 4 * p; i++)
		rect[i] = NAN;
	for (int64_t y = 0; y < h; y++)
		memcpy(wide + 4 * y * stride, dense + 4 * y * w, (size_t)w * 16);
	for (int64_t y = y0; y < y1; y++)
		memcpy(rect + 4 * (y * w + x0), dense + 4 * (y * w + x0), (size_t)(x1 - x0) * 16);
	struct cs_err err;
	cs_mpi *c;
	EXPECT(cs_mpi_create(MPI_COMM_WORLD, s, NULL, &c, &err) == CS_OK, "%s", err.msg);
	const struct cs_mpi_image a = {.pixels = dense};
	const struct cs_mpi_image b = {.pixels = wide, .stride = stride};
	const struct cs_mpi_image r = {.pixels = rect, .rectangle = true, .x0 = x0, .y0 = y0,
	                               .x1 = x1, .y1 = y1};
	float *copy = malloc((size_t)p * 16);
	EXPECT_T(copy);
	memcpy(copy, dense, (size_t)p * 16);
	float *want = composite(c, &a, p);
	/* the compositor reads the caller's pixels where they lie: never writes them */
	EXPECT(memcmp(copy, dense, (size_t)p * 16) == 0, "the caller's image was written");
	free(copy);
	float *got_b = composite(c, &b, p);
	float *got_r = composite(c, &r, p);
	if (me == 0) {
		EXPECT(memcmp(want, got_b, (size_t)p * 16) == 0, "strided image differs");
		EXPECT(memcmp(want, got_r, (size_t)p * 16) == 0, "active rectangle differs");
	}
	free(want);
	free(got_b);
	free(got_r);
	cs_mpi_free(c);
	free(wide);
	free(rect);
	free(dense);
	cs_layers_free(l);
	cs_schedule_free(s);
}
END_TEST

START_TEST(repeated_calls_reuse_buffers)
{
	const int64_t w = 61, h = 33, p = w * h;
	static const char *const algs[] = {"2-3-swap", "radix-k", "tree", "direct-send"};
	static const struct cs_mpi_options os[] = {
		{CS_RGBA32F, 0, 0, false}, {CS_RGBA8, 0, 0, false}, {CS_RGBA16F, 0.01, 0.02, false}};
	/* the first call too: create reserved the worst case of every scene,
	 * many short runs (thin, sparse) and the opaque cut's chunk flags */
	static const char *const scenes[] = {"mixed", "thin"};
	for (size_t a = 0; a < 4; a++)
		for (size_t f = 0; f < 3; f++) {
			cs_schedule *s = plan_ok(algs[a], nranks, w, h);
			struct cs_err err;
			cs_mpi *c;
			EXPECT(cs_mpi_create(MPI_COMM_WORLD, s, &os[f], &c, &err) == CS_OK, "%s", err.msg);
			const struct cs_mpi_piece *first = NULL;
			const float *first_px = NULL;
			size_t nfirst = 0;
			float *image = calloc((size_t)p * 4, sizeof *image);
			EXPECT_T(image);
			for (int rep = 0; rep < 4; rep++) {
				cs_layers *l = scene_of(scenes[rep % 2], s, rep % 2 ? 0.3 : 1.0);
				float *layer = layer_of(l, p);
				const struct cs_mpi_image im = {.pixels = layer};
				const struct cs_mpi_piece *pc;
				size_t n;
				EXPECT(cs_mpi_composite(c, &im, &pc, &n, &err) == CS_OK, "%s", err.msg);
				EXPECT(cs_mpi_allocations(c) == 0, "%s rep %d: composite allocated %lld times",
				       algs[a], rep, (long long)cs_mpi_allocations(c));
				if (rep == 0) {
					first = pc;
					nfirst = n;
					first_px = n ? pc[0].rgba : NULL;
				}
				EXPECT_T(pc == first);
				EXPECT_T(n == nfirst);
				if (n)
					EXPECT_T(pc[0].rgba == first_px);
				EXPECT(cs_mpi_gather(c, nranks - 1, me == nranks - 1 ? image : NULL, &err) == CS_OK,
				       "%s", err.msg);
				EXPECT(cs_mpi_allocations(c) == 0, "gather allocated");
				free(layer);
				cs_layers_free(l);
			}
			/* the most runs an image can have: every other pixel active, the
			 * same on every rank, so each record makes ceil(r / 2) runs */
			float *comb = calloc((size_t)p * 4, sizeof *comb);
			EXPECT_T(comb);
			for (int64_t i = 0; i < p; i += 2)
				for (int k = 0; k < 4; k++)
					comb[4 * i + k] = 0.25f;
			const struct cs_mpi_image im = {.pixels = comb};
			const struct cs_mpi_piece *pc;
			size_t n;
			EXPECT(cs_mpi_composite(c, &im, &pc, &n, &err) == CS_OK, "%s", err.msg);
			EXPECT(cs_mpi_allocations(c) == 0, "%s, every other pixel: composite allocated %lld times",
			       algs[a], (long long)cs_mpi_allocations(c));
			free(comb);
			cs_mpi_free(c);
			free(image);
			cs_schedule_free(s);
		}
}
END_TEST

/* A failing call: the same status and message on every rank, the one
 * expected, naming the rank that failed. */
static void fails_alike(enum cs_status st, const struct cs_err *err, enum cs_status want,
                        const char *needle)
{
	EXPECT(same_everywhere(st, err), "rank %d: %s (%s)", me, err->msg, cs_status_str(st));
	EXPECT(st == want, "%s: %s, expected %s", err->msg, cs_status_str(st), cs_status_str(want));
	EXPECT(strstr(err->msg, needle), "'%s' does not name '%s'", err->msg, needle);
}

START_TEST(errors_are_collective)
{
	const int64_t w = 32, h = 20, p = w * h;
	struct cs_err err;
	cs_mpi *c = NULL;
	char needle[64];
	/* a schedule for another number of ranks */
	cs_schedule *other = plan_ok("direct-send", nranks + 1, w, h);
	enum cs_status st = cs_mpi_create(MPI_COMM_WORLD, other, NULL, &c, &err);
	fails_alike(st, &err, CS_EINVAL, "the communicator");
	EXPECT_T(c == NULL);
	cs_schedule_free(other);

	cs_schedule *s = plan_ok("2-3-swap", nranks, w, h);
	/* one rank gives another's slice */
	if (nranks > 1) {
		cs_schedule *sl;
		const int32_t r = me == nranks - 1 ? 0 : me;
		EXPECT(cs_schedule_slice(s, r, &sl, &err) == CS_OK, "%s", err.msg);
		st = cs_mpi_create(MPI_COMM_WORLD, sl, NULL, &c, &err);
		snprintf(needle, sizeof needle, "rank %d: given rank 0's slice", nranks - 1);
		fails_alike(st, &err, CS_EINVAL, needle);
		EXPECT_T(c == NULL);
		cs_schedule_free(sl);
	}
	/* bad options, every rank */
	struct cs_mpi_options bad = cs_mpi_options_default();
	bad.blank_alpha = 1.5;
	st = cs_mpi_create(MPI_COMM_WORLD, s, &bad, &c, &err);
	fails_alike(st, &err, CS_EINVAL, "rank 0: skip thresholds");

	EXPECT(cs_mpi_create(MPI_COMM_WORLD, s, NULL, &c, &err) == CS_OK, "%s", err.msg);
	/* a gather before any composite */
	float *image = calloc((size_t)p * 4, sizeof *image);
	EXPECT_T(image);
	st = cs_mpi_gather(c, 0, image, &err);
	fails_alike(st, &err, CS_EINVAL, "rank 0: gather before");

	cs_layers *l = scene_of("mixed", s, 1.0);
	float *layer = layer_of(l, p), *nan_layer = layer_of(l, p);
	nan_layer[4 * 5 + 3] = NAN;
	const struct cs_mpi_piece *pc;
	size_t n;
	/* the last rank has no pixels */
	struct cs_mpi_image im = {.pixels = me == nranks - 1 ? NULL : layer};
	st = cs_mpi_composite(c, &im, &pc, &n, &err);
	snprintf(needle, sizeof needle, "rank %d: no image", nranks - 1);
	fails_alike(st, &err, CS_EINVAL, needle);
	/* a rank in the middle of the communicator has no pixels: every rank
	 * returns its message (issue 29 runs this at N = 37) */
	if (nranks >= 3) {
		const int mid = nranks / 2;
		im = (struct cs_mpi_image){.pixels = me == mid ? NULL : layer};
		st = cs_mpi_composite(c, &im, &pc, &n, &err);
		snprintf(needle, sizeof needle, "rank %d: no image", mid);
		fails_alike(st, &err, CS_EINVAL, needle);
	}
	/* rank 0 has a NaN alpha at pixel (5, 0) */
	im = (struct cs_mpi_image){.pixels = me == 0 ? nan_layer : layer};
	st = cs_mpi_composite(c, &im, &pc, &n, &err);
	fails_alike(st, &err, CS_EINVAL, "rank 0: pixel (5, 0): alpha nan");
	/* the last rank's rectangle leaves the image; another's stride is short */
	im = (struct cs_mpi_image){.pixels = layer};
	if (me == nranks - 1)
		im.rectangle = true, im.x1 = w + 1, im.y1 = 1;
	st = cs_mpi_composite(c, &im, &pc, &n, &err);
	snprintf(needle, sizeof needle, "rank %d: active rectangle", nranks - 1);
	fails_alike(st, &err, CS_EINVAL, needle);
	im = (struct cs_mpi_image){.pixels = layer, .stride = me == 0 ? w - 1 : 0};
	st = cs_mpi_composite(c, &im, &pc, &n, &err);
	fails_alike(st, &err, CS_EINVAL, "rank 0: row stride 31");
	im = (struct cs_mpi_image){.pixels = layer, .format = (enum cs_format)9};
	st = cs_mpi_composite(c, &im, &pc, &n, &err);
	fails_alike(st, &err, CS_EINVAL, "rank 0: unknown image format");
	/* after a failed composite there is nothing to gather */
	st = cs_mpi_gather(c, 0, image, &err);
	fails_alike(st, &err, CS_EINVAL, "gather before");
	/* the compositor still works, and then gathers are checked */
	im = (struct cs_mpi_image){.pixels = layer};
	EXPECT(cs_mpi_composite(c, &im, &pc, &n, &err) == CS_OK, "%s", err.msg);
	st = cs_mpi_gather(c, nranks, image, &err);
	fails_alike(st, &err, CS_EINVAL, "rank 0: gather to rank");
	st = cs_mpi_gather(c, 0, NULL, &err);
	fails_alike(st, &err, CS_EINVAL, "rank 0: the gather's root has no image");
	EXPECT(cs_mpi_gather(c, 0, me == 0 ? image : NULL, &err) == CS_OK, "%s", err.msg);
	cs_mpi_free(c);
	cs_mpi_free(NULL);
	free(image);
	free(layer);
	free(nan_layer);
	cs_layers_free(l);
	cs_schedule_free(s);
}
END_TEST

START_TEST(calibrate_gives_every_rank_the_figures)
{
	struct cs_net net = cs_net_default();
	bool measured;
	struct cs_err err;
	EXPECT(cs_mpi_calibrate(MPI_COMM_WORLD, CS_RGBA32F, &net, &measured, &err) == CS_OK, "%s",
	              err.msg);
	EXPECT_T(measured == (nranks >= 2));
	EXPECT_T(net.blend_rate > 0 && isfinite(net.blend_rate));
	EXPECT_T(net.bandwidth > 0 && net.latency >= 0);
	double v[3] = {net.latency, net.bandwidth, net.blend_rate}, r[3];
	memcpy(r, v, sizeof v);
	MPI_Bcast(r, 3, MPI_DOUBLE, 0, MPI_COMM_WORLD);
	EXPECT_T(memcmp(r, v, sizeof v) == 0);
	/* a record of more sources, local; and the sources and formats it
	 * refuses */
	if (me == 0) {
		const double b4 = cs_mpi_blend_rate(CS_RGBA16F, 4);
		EXPECT_T(b4 > 0 && isfinite(b4));
		EXPECT_T(cs_mpi_blend_rate(CS_RGBA32F, 1) == 0);
		EXPECT_T(cs_mpi_blend_rate(CS_RGBA32F, CS_MPI_BLEND_RATE_MAX_SOURCES + 1) == 0);
		EXPECT_T(cs_mpi_blend_rate((enum cs_format)99, 2) == 0);
	}
}
END_TEST

int main(int argc, char **argv)
{
	MPI_Init(&argc, &argv);
	MPI_Comm_rank(MPI_COMM_WORLD, &me);
	MPI_Comm_size(MPI_COMM_WORLD, &nranks);
	Suite *su = suite_create("mpi-api");
	TCase *tc = tcase_create("api");
	tcase_set_timeout(tc, 0);
	tcase_add_test(tc, every_algorithm_as_the_simulator);
	tcase_add_test(tc, formats_thresholds_and_sparse);
	tcase_add_test(tc, strided_and_rectangle_images_as_dense);
	tcase_add_test(tc, repeated_calls_reuse_buffers);
	tcase_add_test(tc, errors_are_collective);
	tcase_add_test(tc, calibrate_gives_every_rank_the_figures);
	suite_add_tcase(su, tc);
	SRunner *sr = srunner_create(su);
	/* the ranks must stay in one process each, in step */
	srunner_set_fork_status(sr, CK_NOFORK);
	srunner_run_all(sr, me == 0 ? CK_NORMAL : CK_SILENT);
	int failed = srunner_ntests_failed(sr), any = 0;
	srunner_free(sr);
	MPI_Allreduce(&failed, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
	MPI_Finalize();
	(void)argc;
	(void)argv;
	return any ? 1 : 0;
}
