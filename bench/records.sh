#!/usr/bin/env bash
# What a stage's blend records cost in the compositor against the kernel
# alone (BENCHMARKS.md, "What a record costs on the bricks", "A record's
# runs"): for ALGO at N ranks on SCENE (1024x768), bench-blend-records'
# times of each stage-1 record with its sources in cache, cold, and with
# only its output range cold, then RUNS runs of compsched-mpi (best of 20
# each, --trace of that repetition: each rank's stage-1 blend time, its
# records' busy time), and per rank the nanoseconds an input pixel took in
# each.  Then each run's entry into the first stage by rank (rank 0's
# clock): how far apart the ranks start.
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
echo "# mpirun --oversubscribe -np $n compsched-mpi -a $alg -p 1024x768 --scene $scene --repeat 20 --trace T, $runs runs"
printf 'run\trank\tin_pixels\tcompositor_blend_us\tns_per_pixel: compositor\thot\tcold\toutput_cold\tstage1_start_us\n'
for i in $(seq 1 "$runs"); do
	mpirun --oversubscribe -np "$n" "$build/programs/mpi/compsched-mpi" -a "$alg" -p 1024x768 \
		--scene "$scene" --repeat 20 --trace "$tmp/t.json" >/dev/null
	# by rank: its stage 1 entry (rank 0's clock) and its stage-1 blends'
	# busy time, microseconds
	python3 -c '
import json, sys
d = json.load(open(sys.argv[1]))
start, busy = {}, {}
for e in d["traceEvents"]:
    if e.get("ph") != "X":
        continue
    if e["name"] == "stage 1":
        start[e["pid"]] = e["ts"]
    elif e["name"] == "blend" and e["args"]["stage"] == 1:
        busy[e["pid"]] = busy.get(e["pid"], 0) + e["args"]["busy_us"]
for r in sorted(start):
    print(r, start[r], busy.get(r, 0))' "$tmp/t.json" >"$tmp/ranks"
	# the kernel's records summed by rank
	awk -F'\t' -v run="$i" '
		FNR == 1 { file++; if (file == 1) next }
		file == 1 { px[$1] += $6; hot[$1] += $8; cold[$1] += $9; out[$1] += $14 }
		file == 2 { split($0, f, " "); r = f[1]; us = f[3]
			printf "%d\t%d\t%d\t%.2f\t%.3f\t%.3f\t%.3f\t%.3f\t%.0f\n", run, r, px[r], us,
				px[r] ? us * 1e3 / px[r] : 0, px[r] ? hot[r] * 1e3 / px[r] : 0,
				px[r] ? cold[r] * 1e3 / px[r] : 0, px[r] ? out[r] * 1e3 / px[r] : 0, f[2] }' \
		"$tmp/kernel.tsv" "$tmp/ranks"
done
