#!/usr/bin/env bash
# The `here` platform against compsched-mpi (issue 12, item 7): for N = 4,
# 6, 7, 8 and each algorithm of compsched-mpi's bench, the measured
# compositing time (the slowest rank's exchange and blend, no gather, best
# of REPEAT, 1024x768 rgba32f, the ranks oversubscribed on this machine's
# cores) beside `compsched time --platform here`'s free-running makespan
# (the same quantity), and their ratio.  ROUNDS runs of the whole table.
#   bench/here.sh [BUILD_DIR]     (default build-bench, a release build)
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build-bench}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl_vader_single_copy_mechanism=none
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
done
