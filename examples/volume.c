/* A sort-last volume renderer that composites with libcompsched-mpi, as a
 * renderer links IceT: each rank ray-casts its slab of a procedural volume
 * into a premultiplied RGBA image, hands it to cs_mpi_composite() with the
 * rectangle its slab can cover, and rank 0 gathers the composite and writes
 * it as a PNG.  Built outside the tree against the installed library:
 *
 *   cc -std=c17 volume.c $(pkg-config --cflags --libs compsched-mpi) -lm -o volume
 *   mpirun -np 4 ./volume -a 2-3-swap -p 256x256 -o volume.png [--layers DIR]
 *
 * --layers DIR also writes each rank's partial image as DIR/RANK.npy, so
 * that `compsched simulate -a 2-3-swap -n 4 -p 256x256 --images DIR --png
 * sim.png` composites the same images in one process; the two PNGs are the
 * same bytes (.ci/run checks it).
 *
 * The scene: density = a sum of Gaussian blobs inside the unit sphere of
 * the cube [-1, 1]^3, viewed orthographically along +z.  Rank r owns the
 * slab z in [-1 + 2r/N, -1 + 2(r+1)/N), so rank 0 is in front and the
 * visibility order is the rank order, the planner's default.  A ray
 * integrates front to back with a fixed step, emission-absorption with a
 * colour ramp, all in premultiplied alpha. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <compsched/compsched.h>
#include <compsched/diagram.h>
#include <compsched/mpi.h>

static int me, nranks;

static const double blobs[][5] = {
	/* x, y, z, radius, weight */
	{-0.35, -0.2, -0.3, 0.35, 1.0},
	{0.3, 0.25, 0.1, 0.3, 0.8},
	{0.05, -0.35, 0.45, 0.25, 1.2},
	{-0.2, 0.4, 0.35, 0.2, 0.9},
};

static double density(double x, double y, double z)
{
	if (x * x + y * y + z * z > 1)
		return 0;
	double d = 0;
	for (size_t i = 0; i < sizeof blobs / sizeof *blobs; i++) {
		const double dx = x - blobs[i][0], dy = y - blobs[i][1], dz = z - blobs[i][2];
		const double r = blobs[i][3];
		d += blobs[i][4] * exp(-(dx * dx + dy * dy + dz * dz) / (r * r));
	}
	return d;
}

/* The transfer function: density to premultiplied colour and opacity of
 * one step of length dt. */
static void classify(double d, double dt, double out[4])
{
	const double a = 1 - exp(-4.0 * d * dt);
	const double t = d > 1 ? 1 : d;
	out[0] = a * (0.2 + 0.8 * t);
	out[1] = a * (0.3 + 0.5 * (1 - fabs(2 * t - 1)));
	out[2] = a * (1.0 - 0.8 * t);
	out[3] = a;
}

/* Ray-cast this rank's slab into rgba (width x height, row 0 at y = -1),
 * writing only the rectangle the slab's part of the sphere projects to,
 * which it returns. */
static void render(float *rgba, int64_t w, int64_t h, struct cs_mpi_image *im)
{
	const double z0 = -1 + 2.0 * me / nranks, z1 = -1 + 2.0 * (me + 1) / nranks;
	const int steps = 256 / nranks + 1;
	const double dt = (z1 - z0) / steps;
	/* the sphere's widest cross-section inside [z0, z1) */
	const double zc = z0 > 0 ? z0 : z1 < 0 ? z1 : 0;
	const double rr = sqrt(fmax(0, 1 - zc * zc));
	int64_t x0 = (int64_t)floor((-rr + 1) / 2 * (double)w), x1 = (int64_t)ceil((rr + 1) / 2 * (double)w);
	int64_t y0 = (int64_t)floor((-rr + 1) / 2 * (double)h), y1 = (int64_t)ceil((rr + 1) / 2 * (double)h);
	x0 = x0 < 0 ? 0 : x0;
	y0 = y0 < 0 ? 0 : y0;
	x1 = x1 > w ? w : x1;
	y1 = y1 > h ? h : y1;
	for (int64_t py = y0; py < y1; py++)
		for (int64_t px = x0; px < x1; px++) {
			const double x = -1 + 2 * ((double)px + 0.5) / (double)w;
			const double y = -1 + 2 * ((double)py + 0.5) / (double)h;
			double acc[4] = {0, 0, 0, 0};
			for (int k = 0; k < steps && acc[3] < 0.999; k++) {
				double s[4];
				classify(density(x, y, z0 + (k + 0.5) * dt), dt, s);
				for (int c = 0; c < 4; c++)
					acc[c] += (1 - acc[3]) * s[c];
			}
			float *o = rgba + 4 * (py * w + px);
			for (int c = 0; c < 4; c++)
				o[c] = (float)acc[c];
		}
	*im = (struct cs_mpi_image){.format = CS_RGBA32F, .pixels = rgba, .rectangle = true,
	                            .x0 = x0, .y0 = y0, .x1 = x1, .y1 = y1};
}

static int usage(void)
{
	if (me == 0)
		fprintf(stderr, "usage: mpirun -np N volume [-a ALGO] [-p WxH] [-o OUT.png] [--layers DIR]\n");
	return 2;
}

/* This rank's image as an .npy, blank (zero) outside its rectangle. */
static int write_layer(const char *dir, const struct cs_mpi_image *im, int64_t w, int64_t h)
{
	float *full = calloc((size_t)(w * h) * 4, sizeof *full);
	char path[4096];
	snprintf(path, sizeof path, "%s/%d.npy", dir, me);
	FILE *f = full ? fopen(path, "wb") : NULL;
	if (!f) {
		fprintf(stderr, "volume: rank %d: cannot write %s: %s\n", me, path, strerror(errno));
		free(full);
		return 1;
	}
	const float *src = im->pixels;
	for (int64_t y = im->y0; y < im->y1; y++)
		memcpy(full + 4 * (y * w + im->x0), src + 4 * (y * w + im->x0), (size_t)(im->x1 - im->x0) * 16);
	struct cs_err err;
	const int rc = cs_npy_write(f, full, w, h, &err) != CS_OK;
	fclose(f);
	free(full);
	return rc;
}

int main(int argc, char **argv)
{
	MPI_Init(&argc, &argv);
	MPI_Comm_rank(MPI_COMM_WORLD, &me);
	MPI_Comm_size(MPI_COMM_WORLD, &nranks);
	const char *alg = "2-3-swap", *out = NULL, *layers = NULL;
	long long w = 256, h = 256;
	for (int i = 1; i < argc; i++) {
		if (i + 1 < argc && strcmp(argv[i], "-a") == 0)
			alg = argv[++i];
		else if (i + 1 < argc && strcmp(argv[i], "-o") == 0)
			out = argv[++i];
		else if (i + 1 < argc && strcmp(argv[i], "--layers") == 0)
			layers = argv[++i];
		else if (i + 1 < argc && strcmp(argv[i], "-p") == 0 &&
		         sscanf(argv[++i], "%lldx%lld", &w, &h) == 2 && w > 0 && h > 0)
			continue;
		else {
			MPI_Finalize();
			return usage();
		}
	}
	/* Every rank plans the same schedule (planning is deterministic); a
	 * large job would plan on one rank and scatter the slices instead. */
	struct cs_err err;
	cs_schedule *s = NULL;
	cs_mpi *c = NULL;
	const struct cs_plan_params p = {.algorithm = alg, .ranks = nranks, .width = w, .height = h};
	if (cs_plan(&p, &s, &err) != CS_OK) {
		/* every rank fails alike here */
		if (me == 0)
			fprintf(stderr, "volume: %s\n", err.msg);
		MPI_Finalize();
		return 2;
	}
	enum cs_status st = cs_mpi_create(MPI_COMM_WORLD, s, NULL, &c, &err);
	cs_schedule_free(s);
	if (st != CS_OK) {
		if (me == 0)
			fprintf(stderr, "volume: %s\n", err.msg);
		MPI_Finalize();
		return 2;
	}
	/* outside its rectangle the buffer stays uninitialised: never read */
	float *rgba = malloc((size_t)(w * h) * 16);
	float *image = me == 0 ? malloc((size_t)(w * h) * 16) : NULL;
	if (!rgba || (me == 0 && !image))
		MPI_Abort(MPI_COMM_WORLD, 1);
	struct cs_mpi_image im;
	const double t0 = MPI_Wtime();
	render(rgba, w, h, &im);
	/* slabs take unequal times: wait here so that the compositing time
	 * is not the slowest renderer's */
	MPI_Barrier(MPI_COMM_WORLD);
	const double t1 = MPI_Wtime();
	const struct cs_mpi_piece *pieces;
	size_t npieces;
	if (cs_mpi_composite(c, &im, &pieces, &npieces, &err) != CS_OK ||
	    cs_mpi_gather(c, 0, image, &err) != CS_OK) {
		if (me == 0)
			fprintf(stderr, "volume: %s\n", err.msg);
		MPI_Abort(MPI_COMM_WORLD, 2);
	}
	const double t2 = MPI_Wtime();
	int rc = layers ? write_layer(layers, &im, w, h) : 0;
	if (me == 0) {
		if (image && out) {
			FILE *f = fopen(out, "wb");
			if (!f || cs_png_write(f, image, w, h, &err) != CS_OK) {
				fprintf(stderr, "volume: cannot write %s\n", out);
				rc = 1;
			}
			if (f)
				fclose(f);
		}
		printf("%s, %d ranks, %lldx%lld: rendering %.3f s, compositing %.3f s (rank 0)\n", alg,
		       nranks, w, h, t1 - t0, t2 - t1);
	}
	int any = 0;
	MPI_Allreduce(&rc, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
	cs_mpi_free(c);
	free(rgba);
	free(image);
	MPI_Finalize();
	return any;
}
