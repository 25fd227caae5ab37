#!/usr/bin/env bash
# What a blend record's runs cost beyond its bytes (a platform's
# blend_run_cost, BENCHMARKS.md "A record's runs"): bench-blend-records on
# every stage-1 record of ALGS at NS ranks on SCENE (1024x768), each timed
# with its sources in cache and with only its output range cold (the held
# image compsched-mpi writes a record into, last touched a composite ago),
# then the least-squares fit through the origin of the difference against
# the record's runs (its sources' runs in its range, the traffic's blend
# runs), and against runs and pixels together for comparison.
#   bench/record_runs.sh [BUILD_DIR [SCENE]]   (defaults build-bench bricks)
#   ALGS="..." NS="..." REPEATS=30
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/here_lib.sh
build=${1:-build-bench} scene=${2:-bricks}
tmp=$(mktemp)
trap 'rm -f "$tmp"' EXIT
here_header
echo "# $build/bench/bench-blend-records ALG N 1024x768 $scene ${REPEATS:-30}"
printf 'algorithm\tN\trank\tsources\truns\tin_pixels\thot_us\tout_cold_us\n'
for alg in ${ALGS:-2-3-swap binary-swap radix-k direct-send}; do
	for n in ${NS:-4 6 7 8}; do
		# binary swap: powers of two
		[ "$alg" = binary-swap ] && [ $((n & (n - 1))) -ne 0 ] && continue
		"$build/bench/bench-blend-records" "$alg" "$n" 1024x768 "$scene" "${REPEATS:-30}" |
			awk -F'\t' -v a="$alg" -v n="$n" 'NR > 1 && $5 > 0 {
				printf "%s\t%d\t%d\t%d\t%d\t%d\t%s\t%s\n", a, n, $1, $2, $5, $6, $8, $14 }'
	done
done | tee "$tmp"
awk -F'\t' '{ x = $5; p = $6; y = $8 - $7
	sxx += x * x; sxy += x * y; spp += p * p; sxp += x * p; spy += p * y
	yy[NR] = y; xx[NR] = x; pp[NR] = p; my += y }
END {
	c = sxy / sxx; d = sxx * spp - sxp * sxp
	a = (sxy * spp - spy * sxp) / d; b = (sxx * spy - sxp * sxy) / d
	my /= NR
	for (i = 1; i <= NR; i++) {
		e1 += (yy[i] - c * xx[i]) ^ 2; e2 += (yy[i] - a * xx[i] - b * pp[i]) ^ 2
		t += (yy[i] - my) ^ 2 }
	printf "%d records: output cold minus in cache = %.1f ns a run (R^2 %.2f); = %.1f ns a run + %.3f ns a pixel (R^2 %.2f)\n",
		NR, c * 1e3, 1 - e1 / t, a * 1e3, b * 1e3, 1 - e2 / t }' "$tmp"
