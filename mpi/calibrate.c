/* cs_mpi_calibrate (compsched/mpi.h): the cost model's l_sendrecv and
 * B_sendrecv measured by a ping-pong, B_blend by the compositor's own blend
 * records, so that equation 10 can be evaluated with this machine's rates.
 * The sizes: 8 bytes for the latency (1000 round trips), 4 MiB for the
 * bandwidth (20 round trips, the latency subtracted), two dense sources of
 * 2^20 pixels for the blend (best of 7; cs_mpi_blend_rate, which measures
 * records of more sources alike). */
#include <math.h>
#include <stdlib.h>

#include <compsched/mpi.h>

#include "core.h"
#include "kernel.h"
#include "private.h"

/* n round trips of `bytes` between this rank (0 or 1) and `other` */
static int ping_pong(MPI_Comm comm, int me, char *buf, int bytes, int other, int n)
{
	int rc = MPI_SUCCESS;
	for (int i = 0; i < n && rc == MPI_SUCCESS; i++) {
		if (me == 0) {
			rc = MPI_Send(buf, bytes, MPI_BYTE, other, 7, comm);
			if (rc == MPI_SUCCESS)
				rc = MPI_Recv(buf, bytes, MPI_BYTE, other, 7, comm, MPI_STATUS_IGNORE);
		} else {
			rc = MPI_Recv(buf, bytes, MPI_BYTE, other, 7, comm, MPI_STATUS_IGNORE);
			if (rc == MPI_SUCCESS)
				rc = MPI_Send(buf, bytes, MPI_BYTE, other, 7, comm);
		}
	}
	return rc;
}

double cs_mpi_blend_rate(enum cs_format fmt, uint32_t sources)
{
	if (sources < 2 || sources > CS_MPI_BLEND_RATE_MAX_SOURCES ||
	    (fmt != CS_RGBA32F && fmt != CS_RGBA16F && fmt != CS_RGBA8))
		return 0;
	const size_t n = 1 << 20, bpp = cs_format_bytes(fmt), k = sources;
	uint8_t *in[CS_MPI_BLEND_RATE_MAX_SOURCES] = {0};
	uint8_t *o = malloc(n * bpp);
	float *f = malloc(n * 16);
	bool ok = o && f;
	for (size_t j = 0; j < k && ok; j++)
		ok = (in[j] = malloc(n * bpp)) != NULL;
	struct cs_blend_scratch sc = {0};
	struct cs_runs out = {0};
	const struct cs_run all = {0, (uint32_t)n};
	double best = INFINITY;
	if (ok && cs__blend_scratch_reserve(&sc, k)) {
		for (size_t i = 0; i < n; i++) {
			const float al = (float)(i % 97) / 200.0f;
			f[4 * i] = f[4 * i + 1] = f[4 * i + 2] = al * 0.5f;
			f[4 * i + 3] = al;
		}
		struct cs_source src[CS_MPI_BLEND_RATE_MAX_SOURCES];
		for (size_t j = 0; j < k; j++) {
			cs__encode(fmt, in[j], f, n);
			src[j] = (struct cs_source){&all, 1, in[j], false};
		}
		for (int rep = 0; rep < 7; rep++) {
			struct cs_blend_count cnt = {0, 0};
			out.n = 0;
			const double t0 = MPI_Wtime();
			if (cs__blend(fmt, src, k, 0, (uint32_t)n, o, &out, 2.0f, &sc, &cnt) != CS_OK) {
				best = INFINITY;
				break;
			}
			const double t = MPI_Wtime() - t0;
			best = t < best ? t : best;
		}
	}
	for (size_t j = 0; j < k; j++)
		free(in[j]);
	free(o);
	free(f);
	cs__runs_free(&out);
	cs__blend_scratch_free(&sc);
	return isfinite(best) && best > 0 ? (double)k * (double)n * (double)bpp / best : 0;
}

enum cs_status cs_mpi_calibrate(MPI_Comm comm, enum cs_format format, struct cs_net *net,
                                bool *measured_net, struct cs_err *err)
{
	int me = 0, n = 0;
	MPI_Comm_rank(comm, &me);
	MPI_Comm_size(comm, &n);
	/* every rank runs the same libraries, so every rank returns here alike */
	const enum cs_status abi = cs__mpi_check_abi(me, err);
	if (abi != CS_OK)
		return abi;
	if (format != CS_RGBA32F && format != CS_RGBA16F && format != CS_RGBA8)
		return cs__fail(err, CS_EINVAL, "unknown format %d", (int)format);
	/* [0..2] the figures, [3] a failure: 1 out of memory, 2 an MPI error */
	double v[4] = {net->latency, net->bandwidth, net->blend_rate, 0};
	*measured_net = n >= 2;
	MPI_Barrier(comm);
	if (n >= 2 && me < 2) {
		const int other = 1 - me, iters = 1000, big_iters = 20, big = 4 << 20;
		char *buf = calloc((size_t)big, 1);
		/* both must know whether to start: a missing buffer stops both */
		int ok = buf != NULL, both = 0;
		MPI_Allreduce(&ok, &both, 1, MPI_INT, MPI_MIN, comm);
		double lat = 0, bw = 0;
		int rc = MPI_SUCCESS;
		for (int pass = 0; both && pass < 2 && rc == MPI_SUCCESS; pass++) {
			const int bytes = pass ? big : 8, k = pass ? big_iters : iters;
			rc = ping_pong(comm, me, buf, bytes, other, k / 10 + 2); /* warm up */
			const double t0 = MPI_Wtime();
			if (rc == MPI_SUCCESS)
				rc = ping_pong(comm, me, buf, bytes, other, k);
			const double one_way = (MPI_Wtime() - t0) / (2.0 * k);
			if (pass == 0)
				lat = one_way;
			else
				bw = (double)big / (one_way - lat > 0 ? one_way - lat : one_way);
		}
		free(buf);
		v[0] = lat;
		v[1] = bw;
		v[3] = !both ? 1 : rc != MPI_SUCCESS ? 2 : 0;
	} else if (n >= 2) {
		/* the others join the ranks 0 and 1 allreduce on their own split */
		int ok = 1, both = 0;
		MPI_Allreduce(&ok, &both, 1, MPI_INT, MPI_MIN, comm);
	}
	if (me == 0 && v[3] == 0) {
		v[2] = cs_mpi_blend_rate(format, 2);
		if (v[2] == 0)
			v[3] = 1;
	}
	double worst[4];
	MPI_Allreduce(v + 3, worst + 3, 1, MPI_DOUBLE, MPI_MAX, comm);
	if (worst[3] != 0)
		return worst[3] == 1 ? cs__fail(err, CS_ENOMEM, "calibration: out of memory")
		                     : cs__fail(err, CS_EIO, "calibration: the ping-pong failed");
	MPI_Bcast(v, 3, MPI_DOUBLE, 0, comm);
	if (*measured_net) {
		net->latency = v[0];
		net->bandwidth = v[1];
	}
	net->blend_rate = v[2];
	return CS_OK;
}
