#!/usr/bin/env bash
# What a one-round stage's blend records cost in the compositor against the
# kernel alone (BENCHMARKS.md, "What a record costs on the bricks"): for
# ALGO at N ranks on SCENE (1024x768), bench-blend-records' per record
# times with the sources in cache and cold, then RUNS runs of compsched-mpi
# (best of 20 each, --report: each rank's blend time, which for a schedule
# of one stage is its one record's), and per rank the nanoseconds an input
# pixel took in each.  Then each run's entry into the first stage by rank
# (--trace, rank 0's clock): how far apart the ranks start.
#   bench/records.sh [ALGO [N [SCENE [RUNS [BUILD_DIR]]]]]
#   (defaults radix-k 4 bricks 3 build-bench)
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/here_lib.sh
alg=${1:-radix-k} n=${2:-4} scene=${3:-bricks} runs=${4:-3} build=${5:-build-bench}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
here_header
echo "# $build/bench/bench-blend-records $alg $n 1024x768 $scene 30"
"$build/bench/bench-blend-records" "$alg" "$n" 1024x768 "$scene" 30 | tee "$tmp/kernel.tsv"
echo "# mpirun --oversubscribe -np $n compsched-mpi -a $alg -p 1024x768 --scene $scene --repeat 20 --report R --trace T, $runs runs"
printf 'run\trank\tin_pixels\tcompositor_blend_us\tns_per_pixel: compositor\thot\tcold\tstage1_start_us\n'
for i in $(seq 1 "$runs"); do
	mpirun --oversubscribe -np "$n" "$build/programs/mpi/compsched-mpi" -a "$alg" -p 1024x768 \
		--scene "$scene" --repeat 20 --report "$tmp/r.tsv" --trace "$tmp/t.json" >/dev/null
	# the trace's stage 1 entries, rank 0's clock, microseconds
	python3 -c '
import json, sys
d = json.load(open(sys.argv[1]))
for e in d["traceEvents"]:
    if e.get("name") == "stage 1" and e.get("ph") == "X":
        print(e["pid"], e["ts"])' "$tmp/t.json" >"$tmp/starts"
	awk -F'\t' -v run="$i" -v starts="$tmp/starts" '
		BEGIN { while ((getline l < starts) > 0) { split(l, f, " "); st[f[1]] = f[2] } }
		FNR == 1 { file++; next }
		file == 1 { px[$1] = $6; hot[$1] = $8; cold[$1] = $9 }
		file == 2 { r = $1; us = $3 * 1e6
			printf "%d\t%d\t%d\t%.2f\t%.3f\t%.3f\t%.3f\t%.0f\n", run, r, px[r], us,
				px[r] ? us * 1e3 / px[r] : 0, px[r] ? hot[r] * 1e3 / px[r] : 0,
				px[r] ? cold[r] * 1e3 / px[r] : 0, st[r] }' "$tmp/kernel.tsv" "$tmp/r.tsv"
done
