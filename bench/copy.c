/* The memory copy rates the `here` platform's shared-memory fields come
 * from (network/presets.c): memcpy of buffers far larger than the caches,
 * as a message of a composited image is (1024x768 rgba32f: 12 MiB an
 * image), by one core and by every core at once, each on its own buffers.
 *   bench-copy [MIB] [THREADS]   (default 256 MiB a buffer, every core)
 * Prints bytes copied per second: per core alone, and per core and in all
 * with every core copying. */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static double now(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

struct arg {
	size_t bytes;
	int reps;
	double rate; /* best of reps, bytes/s */
	pthread_barrier_t *bar;
};

static void *copier(void *p)
{
	struct arg *a = p;
	char *src = malloc(a->bytes), *dst = malloc(a->bytes);
	if (!src || !dst) {
		a->rate = 0;
		free(src);
		free(dst);
		return NULL;
	}
	memset(src, 1, a->bytes); /* touch every page before timing */
	memset(dst, 2, a->bytes);
	a->rate = 0;
	for (int r = 0; r < a->reps; r++) {
		if (a->bar)
			pthread_barrier_wait(a->bar);
		double t0 = now();
		memcpy(dst, src, a->bytes);
		double dt = now() - t0;
		src[(size_t)r % a->bytes] ^= dst[(size_t)r * 7 % a->bytes]; /* keep the copy */
		if ((double)a->bytes / dt > a->rate)
			a->rate = (double)a->bytes / dt;
	}
	free(src);
	free(dst);
	return NULL;
}

int main(int argc, char **argv)
{
	const size_t mib = argc > 1 ? (size_t)atol(argv[1]) : 256;
	long nc = sysconf(_SC_NPROCESSORS_ONLN);
	int nt = argc > 2 ? atoi(argv[2]) : (int)(nc > 0 ? nc : 1);
	if (mib == 0 || nt < 1 || nt > 256) {
		fprintf(stderr, "usage: bench-copy [MIB] [THREADS]\n");
		return 2;
	}
	struct arg one = {mib << 20, 10, 0, NULL};
	copier(&one);
	pthread_barrier_t bar;
	pthread_barrier_init(&bar, NULL, (unsigned)nt);
	struct arg *as = calloc((size_t)nt, sizeof *as);
	pthread_t *th = calloc((size_t)nt, sizeof *th);
	if (!as || !th)
		return 1;
	for (int i = 0; i < nt; i++) {
		as[i] = (struct arg){mib << 20, 10, 0, &bar};
		pthread_create(&th[i], NULL, copier, &as[i]);
	}
	double all = 0, worst = 1e300;
	for (int i = 0; i < nt; i++) {
		pthread_join(th[i], NULL);
		all += as[i].rate;
		worst = as[i].rate < worst ? as[i].rate : worst;
	}
	printf("memcpy of %zu MiB buffers: one core %.3g B/s; %d cores at once: %.3g B/s each at "
	       "least, %.3g B/s in all\n",
	       mib, one.rate, nt, worst, all);
	free(as);
	free(th);
	pthread_barrier_destroy(&bar);
	return 0;
}
