#!/usr/bin/env bash
# The `here` platform against compsched-mpi (issue 12, item 7): for N = 4,
# 6, 7, 8 and each algorithm of compsched-mpi's bench, the measured
# compositing time (the slowest rank's exchange and blend, no gather, best
# of REPEAT, 1024x768 rgba32f, the ranks oversubscribed on this machine's
# cores) beside `compsched time --platform here`'s free-running makespan
# (the same quantity), and their ratio.  ROUNDS runs of the whole table,
# then per row the range and median of the measured times, the simulated
# one and simulated / median (BENCHMARKS.md's table).
#   bench/here.sh [BUILD_DIR]          (default build-bench, a release build)
#   bench/here.sh --summary FILE       the summary of a saved run's output
set -euo pipefail
cd "$(dirname "$0")/.."
summary() {
	awk -F'\t' 'NF == 6 && $1 ~ /^[0-9]+$/ {
		k = $2 "\t" $3; if (!(k in n)) keys[++nk] = k
		v[k, ++n[k]] = $4; sim[k] = $5 }
	END {
		print "| N | algorithm | measured | median | here, simulated | simulated / median | simulated / runs |"
		print "|---|---|---|---|---|---|---|"
		within = 0
		for (i = 1; i <= nk; i++) {
			k = keys[i]; m = n[k]
			for (a = 1; a <= m; a++) x[a] = v[k, a]
			for (a = 1; a <= m; a++) for (b = a + 1; b <= m; b++) if (x[b] < x[a]) { t = x[a]; x[a] = x[b]; x[b] = t }
			med = m % 2 ? x[(m + 1) / 2] : (x[m / 2] + x[m / 2 + 1]) / 2
			split(k, f, "\t"); r = sim[k] / med
			within += r >= 0.7 && r <= 1.3
			printf "| %d | `%s` | %.2f-%.2f ms | %.2f ms | %.2f ms | %.2f | %.2f-%.2f |\n", f[1], f[2],
				x[1] * 1e3, x[m] * 1e3, med * 1e3, sim[k] * 1e3, r, sim[k] / x[m], sim[k] / x[1]
		}
		printf "%d of %d rows within 30%% of the median\n", within, nk }' "$1"
}
if [ "${1:-}" = --summary ]; then
	summary "$2"
	exit
fi
dir=${1:-build-bench}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl_vader_single_copy_mechanism=none
out=$(mktemp)
trap 'rm -f "$out"' EXIT
echo "commit $(git rev-parse --short HEAD); $(nproc) cores; $(lscpu | sed -n 's/^Model name: *//p')"
printf 'round\tN\talgorithm\tmeasured_s\there_s\tratio\n'
for round in $(seq 1 "${ROUNDS:-3}"); do
	for n in ${NS:-4 6 7 8}; do
		mpirun --oversubscribe -np "$n" "$dir/mpi/compsched-mpi" bench -p 1024x768 \
			--repeat "${REPEAT:-5}" | awk '$1 ~ /^(2-3-swap|binary-swap|radix-k|direct-send)$/ &&
			$2 ~ /^[0-9.]+$/ {print $1, $2}' |
		while read -r alg measured; do
			sim=$("$dir/cli/compsched" time -a "$alg" -n "$n" -p 1024x768 --platform here |
				sed -n 's/^makespan: free running \([0-9.e+-]*\) s.*/\1/p')
			awk -v r="$round" -v n="$n" -v a="$alg" -v m="$measured" -v s="$sim" \
				'BEGIN {printf "%d\t%d\t%s\t%.6f\t%.6f\t%.2f\n", r, n, a, m, s, s / m}'
		done
	done
done | tee "$out"
summary "$out"
