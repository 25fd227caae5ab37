# Shared by bench/here.sh and bench/here_calibrate.sh (sourced, not run):
# Open MPI's environment for this machine, the header line, one calibrate
# run's figures, and a median for awk.

# As the test suite runs Open MPI here: as root, vader with its
# single-copy mechanism off (no CMA in this VM).
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl_vader_single_copy_mechanism=none

here_header() {
	echo "commit $(git rev-parse --short HEAD); $(nproc) cores; $(lscpu | sed -n 's/^Model name: *//p')"
}

# here_calibrate DIR R PIXELS: `compsched-mpi calibrate` on R ranks, as
# "latency bandwidth blend exchange alltoall exchange_latency copy all" (the
# exchange figures are calibrate's B_exchange, in pairs, B_alltoall and
# l_exchange, a round of the pairs' 8-byte exchange, empty below 2 ranks;
# copy is B_copy, one core's memcpy; all B_blend_all, every rank blending
# at once, summed)
here_calibrate() {
	mpirun --oversubscribe -np "$2" "$1/programs/mpi/compsched-mpi" calibrate -p "$3" | awk '
		/^l_sendrecv/ {l = $2} /^B_sendrecv/ {b = $2} /^B_blend / {x = $2} /^B_exchange/ {e = $2}
		/^B_alltoall/ {y = $2} /^l_exchange/ {z = $2} /^B_copy/ {c = $2}
		/^B_blend_all/ {a = $2}
		END {print l, b, x, e, y, z, c, a}'
}

# here_calibrate_median DIR R PIXELS K: K runs of here_calibrate (default
# 1), each figure the median of its K values (one calibrate run's rates
# spread by up to 2.2 times on this VM, BENCHMARKS.md)
here_calibrate_median() {
	local k=${4:-1} i
	for i in $(seq 1 "$k"); do here_calibrate "$1" "$2" "$3"; done | awk "$HERE_MEDIAN_AWK"'
		{ n++; for (f = 1; f <= NF; f++) v[f, n] = $f; nf = NF }
		END { for (f = 1; f <= nf; f++) { for (i = 1; i <= n; i++) a[i] = v[f, i]
			printf "%s%s", median(a, n), f < nf ? " " : "\n" } }'
}

# median(a, n): of a[1..n], which it sorts; to prepend to an awk program
HERE_MEDIAN_AWK='
	function median(a, n,   i, j, t) {
		for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++)
			if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t }
		return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2 }'
