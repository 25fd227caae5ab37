#!/usr/bin/env bash
# The `here` platform's figures (network/presets.c): `compsched-mpi
# calibrate` under mpirun -np R for R = 2..8, ROUNDS times each; per R the
# ping-pong latency and bandwidth (ranks 0 and 1, the others waiting), the
# blend rate, and the aggregate rate of all R ranks exchanging in pairs
# (B_exchange, the loopback_by_ranks entry: half a PIXELS image each way,
# default 1024x768 rgba32f), then the median of each.
#   bench/here_calibrate.sh [BUILD_DIR]     (default build-bench)
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build-bench}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl_vader_single_copy_mechanism=none
echo "commit $(git rev-parse --short HEAD); $(nproc) cores; $(lscpu | sed -n 's/^Model name: *//p')"
printf 'R\tround\tlatency_s\tbandwidth_Bps\tblend_Bps\texchange_Bps\n'
out=$(mktemp)
trap 'rm -f "$out"' EXIT
for r in ${RS:-2 3 4 5 6 7 8}; do
	for round in $(seq 1 "${ROUNDS:-3}"); do
		mpirun --oversubscribe -np "$r" "$dir/mpi/compsched-mpi" calibrate -p "${PIXELS:-1024x768}" | awk -v r="$r" -v k="$round" '
			/^l_sendrecv/ {l = $2} /^B_sendrecv/ {b = $2} /^B_blend/ {x = $2} /^B_exchange/ {e = $2}
			END {printf "%d\t%d\t%s\t%s\t%s\t%s\n", r, k, l, b, x, e}'
	done
done | tee "$out"
echo "medians:"
sort -k1,1n "$out" | awk -F'\t' '
	function med(a, n,   i, j, t) { for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++)
		if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t } return a[int((n + 1) / 2)] }
	function flush() { if (n) printf "R=%d latency %.3g bandwidth %.3g blend %.3g exchange %.3g\n",
		cur, med(L, n), med(B, n), med(X, n), med(E, n); n = 0 }
	$1 != cur { flush(); cur = $1 }
	{ n++; L[n] = $3; B[n] = $4; X[n] = $5; E[n] = $6 }
	END { flush() }'
