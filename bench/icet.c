/* IceT against libcompsched-mpi on the same images, in one MPI job (issue
 * 14, item 4; bench/icet.sh builds and runs it).  Every rank holds a
 * width x height premultiplied RGBA float32 image: compsched's `full` scene
 * (every pixel active, random colours), or with --active F only a centred
 * rectangle of fraction F of the image active, the same on every rank (the
 * rest blank), which both libraries are told as the valid viewport.
 * Visibility order = rank order for both.
 *
 * IceT: one tile of the whole image, ordered blending, ICET_COLLECT_IMAGES
 * off (each rank keeps its piece, as compsched leaves it), its other
 * settings at their defaults (image interlacing on); the time is
 * icetCompositeImage's.  compsched: cs_mpi_composite (taking in the image,
 * the exchange and blends), no gather.  Also MPI_Reduce_scatter with a
 * non-commutative over operator.  Each is the slowest rank's time of a
 * composite, best of R; the rounds alternate the libraries, so that the
 * machine's drift falls on both.  A check first: IceT's collected image
 * against compsched's gathered one (they associate the blends differently,
 * so they agree to rounding, not bit for bit). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <IceT.h>
#include <IceTMPI.h>
#include <compsched/compsched.h>
#include <compsched/mpi.h>

static int me, nranks;

static double slowest(double t)
{
	double m;
	MPI_Allreduce(&t, &m, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
	return m;
}

/* the same operator as compsched-mpi bench's: in is in front */
static void over_op(void *in, void *inout, int *len, MPI_Datatype *dt)
{
	(void)dt;
	cs_over((float *)inout, (const float *)in, (const float *)inout, (size_t)*len);
}

struct icet_strategy {
	const char *name;
	IceTEnum id;
};

static const struct icet_strategy icet_strategies[] = {
	{"bswap", ICET_SINGLE_IMAGE_STRATEGY_BSWAP},
	{"radixk", ICET_SINGLE_IMAGE_STRATEGY_RADIXK},
	{"tree", ICET_SINGLE_IMAGE_STRATEGY_TREE},
	{"bswap-folding", ICET_SINGLE_IMAGE_STRATEGY_BSWAP_FOLDING},
	{"radixkr", ICET_SINGLE_IMAGE_STRATEGY_RADIXKR},
};
#define NICET (sizeof icet_strategies / sizeof *icet_strategies)

static const char *const cs_algorithms[] = {"2-3-swap", "binary-swap", "reduced-binary-swap",
	"radix-k", "direct-send", "234-swap", "telescoping-binary-swap"};
#define NCS (sizeof cs_algorithms / sizeof *cs_algorithms)

static double icet_once(const float *rgba, const IceTInt *viewport)
{
	const IceTDouble ident[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
	const IceTFloat bg[4] = {0, 0, 0, 0};
	MPI_Barrier(MPI_COMM_WORLD);
	const double t0 = MPI_Wtime();
	icetCompositeImage(rgba, NULL, viewport, ident, ident, bg);
	return slowest(MPI_Wtime() - t0);
}

static double cs_once(cs_mpi *c, const struct cs_mpi_image *im)
{
	const struct cs_mpi_piece *p;
	size_t n;
	struct cs_err err;
	MPI_Barrier(MPI_COMM_WORLD);
	const double t0 = MPI_Wtime();
	if (cs_mpi_composite(c, im, &p, &n, &err) != CS_OK) {
		fprintf(stderr, "bench-icet: %s\n", err.msg);
		MPI_Abort(MPI_COMM_WORLD, 1);
	}
	return slowest(MPI_Wtime() - t0);
}

int main(int argc, char **argv)
{
	MPI_Init(&argc, &argv);
	MPI_Comm_rank(MPI_COMM_WORLD, &me);
	MPI_Comm_size(MPI_COMM_WORLD, &nranks);
	long long w = 1024, h = 768;
	double active = 1;
	int repeat = 5, rounds = 2;
	for (int i = 1; i + 1 < argc; i += 2) {
		if (strcmp(argv[i], "-p") == 0)
			sscanf(argv[i + 1], "%lldx%lld", &w, &h);
		else if (strcmp(argv[i], "--active") == 0)
			active = atof(argv[i + 1]);
		else if (strcmp(argv[i], "--repeat") == 0)
			repeat = atoi(argv[i + 1]);
		else if (strcmp(argv[i], "--rounds") == 0)
			rounds = atoi(argv[i + 1]);
	}
	const int64_t p = w * h;
	struct cs_err err;
	/* the images: compsched's full scene, blank outside the rectangle */
	struct cs_scene_params sp = {"full", nranks, w, h, 1, 1.0, NULL};
	cs_layers *l;
	float *rgba = malloc((size_t)p * 16);
	if (!rgba || cs_layers_scene(&sp, &l, &err) != CS_OK || cs_layers_read(l, me, 0, p, rgba, &err) != CS_OK)
		MPI_Abort(MPI_COMM_WORLD, 1);
	cs_layers_free(l);
	const double side = sqrt(active);
	const int64_t rw = (int64_t)llround(side * (double)w), rh = (int64_t)llround(side * (double)h);
	const int64_t x0 = (w - rw) / 2, y0 = (h - rh) / 2;
	for (int64_t y = 0; y < h; y++)
		for (int64_t x = 0; x < w; x++)
			if (x < x0 || x >= x0 + rw || y < y0 || y >= y0 + rh)
				memset(rgba + 4 * (y * w + x), 0, 16);
	const IceTInt viewport[4] = {(IceTInt)x0, (IceTInt)y0, (IceTInt)rw, (IceTInt)rh};
	const struct cs_mpi_image im = {.pixels = rgba, .rectangle = active < 1, .x0 = x0, .y0 = y0,
	                                .x1 = x0 + rw, .y1 = y0 + rh};

	IceTCommunicator comm = icetCreateMPICommunicator(MPI_COMM_WORLD);
	IceTContext ctx = icetCreateContext(comm);
	icetResetTiles();
	icetAddTile(0, 0, (IceTInt)w, (IceTInt)h, 0);
	icetSetColorFormat(ICET_IMAGE_COLOR_RGBA_FLOAT);
	icetSetDepthFormat(ICET_IMAGE_DEPTH_NONE);
	icetCompositeMode(ICET_COMPOSITE_MODE_BLEND);
	icetEnable(ICET_ORDERED_COMPOSITE);
	IceTInt *order = malloc((size_t)nranks * sizeof *order);
	for (int i = 0; i < nranks; i++)
		order[i] = i;
	icetCompositeOrder(order);
	icetStrategy(ICET_STRATEGY_SEQUENTIAL);

	/* compositors, one per algorithm that takes N */
	cs_mpi *cs[NCS] = {0};
	for (size_t a = 0; a < NCS; a++) {
		if (cs_algorithm_supports(cs_algorithms[a], nranks, NULL) != CS_OK)
			continue;
		cs_schedule *s;
		struct cs_plan_params pp = {.algorithm = cs_algorithms[a], .ranks = nranks, .width = w,
		                            .height = h};
		if (cs_plan(&pp, &s, &err) != CS_OK || cs_mpi_create(MPI_COMM_WORLD, s, NULL, &cs[a], &err) != CS_OK)
			MPI_Abort(MPI_COMM_WORLD, 1);
		cs_schedule_free(s);
	}

	/* the check: IceT's collected image against compsched's gathered one */
	icetSingleImageStrategy(ICET_SINGLE_IMAGE_STRATEGY_AUTOMATIC);
	icetEnable(ICET_COLLECT_IMAGES);
	const IceTDouble ident[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
	const IceTFloat bg[4] = {0, 0, 0, 0};
	IceTImage ref = icetCompositeImage(rgba, NULL, viewport, ident, ident, bg);
	float *mine = me == 0 ? calloc((size_t)p * 4, sizeof *mine) : NULL;
	cs_once(cs[0], &im);
	struct cs_err e2;
	if (cs_mpi_gather(cs[0], 0, mine, &e2) != CS_OK)
		MPI_Abort(MPI_COMM_WORLD, 1);
	if (me == 0) {
		const float *icet = icetImageGetColorcf(ref);
		double d = 0, sum = 0;
		int64_t differ = 0;
		for (int64_t i = 0; i < 4 * p; i++) {
			d = fmax(d, fabs((double)icet[i] - (double)mine[i]));
			differ += icet[i] != mine[i];
			sum += mine[i];
		}
		printf("check: IceT's image against compsched's 2-3 swap: max |diff| %.3g, %lld of %lld "
		       "values differ (mean value %.4f)\n",
		       d, (long long)differ, (long long)(4 * p), sum / (double)(4 * p));
	}
	free(mine);
	icetDisable(ICET_COLLECT_IMAGES);

	/* MPI_Reduce_scatter's pieces: equal cuts */
	MPI_Datatype px;
	MPI_Type_contiguous(4, MPI_FLOAT, &px);
	MPI_Type_commit(&px);
	MPI_Op op;
	MPI_Op_create(over_op, 0, &op);
	int *counts = malloc((size_t)nranks * sizeof *counts);
	float *piece = malloc((size_t)(p / nranks + 1) * 16);
	for (int i = 0; i < nranks; i++)
		counts[i] = (int)(p * (i + 1) / nranks - p * i / nranks);

	double best_icet[NICET], best_cs[NCS], best_rs = INFINITY;
	for (size_t k = 0; k < NICET; k++)
		best_icet[k] = INFINITY;
	for (size_t a = 0; a < NCS; a++)
		best_cs[a] = INFINITY;
	for (int r = 0; r < rounds; r++) {
		for (size_t k = 0; k < NICET; k++) {
			icetSingleImageStrategy(icet_strategies[k].id);
			for (int i = 0; i < repeat; i++)
				best_icet[k] = fmin(best_icet[k], icet_once(rgba, viewport));
		}
		for (size_t a = 0; a < NCS; a++)
			for (int i = 0; cs[a] && i < repeat; i++)
				best_cs[a] = fmin(best_cs[a], cs_once(cs[a], &im));
		for (int i = 0; i < repeat; i++) {
			MPI_Barrier(MPI_COMM_WORLD);
			const double t0 = MPI_Wtime();
			MPI_Reduce_scatter(rgba, piece, counts, px, op, MPI_COMM_WORLD);
			best_rs = fmin(best_rs, slowest(MPI_Wtime() - t0));
		}
	}
	if (me == 0) {
		printf("N = %d, %lldx%lld rgba32f, %.0f%% active (%s), best of %d in %d rounds, seconds\n",
		       nranks, w, h, 100 * (double)(rw * rh) / (double)p,
		       active < 1 ? "one shared rectangle" : "dense", repeat, rounds);
		printf("%-28s %10.6f\n", "MPI_Reduce_scatter", best_rs);
		for (size_t k = 0; k < NICET; k++)
			printf("icet %-23s %10.6f\n", icet_strategies[k].name, best_icet[k]);
		for (size_t a = 0; a < NCS; a++)
			if (cs[a])
				printf("compsched %-18s %10.6f\n", cs_algorithms[a], best_cs[a]);
	}
	for (size_t a = 0; a < NCS; a++)
		cs_mpi_free(cs[a]);
	MPI_Op_free(&op);
	MPI_Type_free(&px);
	free(counts);
	free(piece);
	free(order);
	free(rgba);
	icetDestroyContext(ctx);
	icetDestroyMPICommunicator(comm);
	MPI_Finalize();
	return 0;
}
