#!/usr/bin/env bash
# The `here` platform's figures (network/presets.c): `compsched-mpi
# calibrate` under mpirun -np R for R = 2..8, ROUNDS times each; per R the
# ping-pong latency and bandwidth (ranks 0 and 1, the others waiting), the
# blend rate, and the aggregate rate of all R ranks exchanging in pairs
# (B_exchange, the loopback_by_ranks entry: half a PIXELS image each way,
# default 1024x768 rgba32f) and of all R ranks sending to all others at
# once (B_alltoall, the same bytes per rank), and a round of the pairs'
# exchange of 8 bytes (l_exchange, the loopback_latency_by_ranks entry)
# and one core's copy (B_copy, copy_rate) and every rank blending at once
# (B_blend_all, summed), then the median of each.
#   bench/here_calibrate.sh [BUILD_DIR]     (default build-bench)
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/here_lib.sh
dir=${1:-build-bench}
here_header
printf 'R\tround\tlatency_s\tbandwidth_Bps\tblend_Bps\texchange_Bps\talltoall_Bps\texchange_latency_s\tcopy_Bps\tblend_all_Bps\n'
out=$(mktemp)
trap 'rm -f "$out"' EXIT
for r in ${RS:-2 3 4 5 6 7 8}; do
	for round in $(seq 1 "${ROUNDS:-3}"); do
		here_calibrate "$dir" "$r" "${PIXELS:-1024x768}" |
			awk -v r="$r" -v k="$round" '{printf "%d\t%d\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n", r, k, $1, $2, $3, $4, $5, $6, $7, $8}'
	done
done | tee "$out"
echo "medians:"
sort -k1,1n "$out" | awk -F'\t' "$HERE_MEDIAN_AWK"'
	function flush() { if (n) printf "R=%d latency %.3g bandwidth %.3g blend %.3g exchange %.3g alltoall %.3g exchange_latency %.3g copy %.3g blend_all %.3g\n",
		cur, median(L, n), median(B, n), median(X, n), median(E, n), median(Y, n), median(Z, n), median(C, n), median(A, n); n = 0 }
	$1 != cur { flush(); cur = $1 }
	{ n++; L[n] = $3; B[n] = $4; X[n] = $5; E[n] = $6; Y[n] = $7; Z[n] = $8; C[n] = $9; A[n] = $10 }
	END { flush() }'
