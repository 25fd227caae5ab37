#!/usr/bin/env bash
# How a blend record folds its sources, against time (BENCHMARKS.md, "Run
# time against error", the one-round schedules; issue 29): for direct send,
# radix-k, 2-3 swap and tree at N = 1024 on the thin, mixed and full
# scenes, the largest error against float64 and the compositing time (best
# of REPEAT runs on one core), for this build and, given a second build
# directory, for that one beside it (before and after a change).
# Usage: bench/fold.sh [BUILD_DIR [BEFORE_BUILD_DIR]]
#   SIZES="64x64 256x256" N=1024 REPEAT=5
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build-bench}
before=${2:-}
repeat=${REPEAT:-5}
n=${N:-1024}
sizes=${SIZES:-64x64 256x256}
if [ ! -d "$dir" ]; then
	meson setup "$dir" --buildtype=release >/dev/null
fi
meson compile -C "$dir" >/dev/null

echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores"
echo "commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown); after: $dir${before:+; before: $before}"
echo

# run CS ARGS...: "seconds max_error D" (best compositing time)
run() {
	local cs=$1 best="" text t
	shift
	for _ in $(seq "$repeat"); do
		text=$(taskset -c 0 "$cs" simulate "$@")
		t=$(printf '%s\n' "$text" | sed -n 's/^time: compositing \([0-9.]*\) s.*/\1/p')
		if [ -z "$best" ] || awk "BEGIN{exit !($t < $best)}"; then best=$t; fi
	done
	printf '%s %s %s\n' "$best" \
		"$(printf '%s\n' "$text" | sed -n 's/^error of schedule vs float64: max \([^ ]*\).*/\1/p')" \
		"$(printf '%s\n' "$text" | sed -n 's/^bound: D = \([0-9]*\).*/\1/p')"
}

if [ -n "$before" ]; then
	echo "| image | scene | algorithm | max error before | after | D before | after | s before | after | time after/before |"
	echo "|---|---|---|---|---|---|---|---|---|---|"
else
	echo "| image | scene | algorithm | max error | D | s |"
	echo "|---|---|---|---|---|---|"
fi
for size in $sizes; do
	for scene in thin mixed full; do
		for alg in direct-send radix-k 2-3-swap tree; do
			args=(-a "$alg" -n "$n" -p "$size" --scene "$scene")
			read -r ta ea da < <(run "$dir/cli/compsched" "${args[@]}")
			if [ -n "$before" ]; then
				read -r tb eb db < <(run "$before/cli/compsched" "${args[@]}")
				printf '| %s | %s | %s | %s | %s | %s | %s | %s | %s | %.2f |\n' "$size" "$scene" "$alg" \
					"$eb" "$ea" "$db" "$da" "$tb" "$ta" "$(awk "BEGIN{print $ta / $tb}")"
			else
				printf '| %s | %s | %s | %s | %s | %s |\n' "$size" "$scene" "$alg" "$ea" "$da" "$ta"
			fi
		done
	done
done

# Sparse records (few active sources at a pixel) must not get slower: the
# bricks scene, blend time alone (the report's "blend"), records of many
# sources.
echo
if [ -n "$before" ]; then
	echo "| bricks, 2048x2048 | algorithm | blend s before | after | after/before |"
	echo "|---|---|---|---|---|"
else
	echo "| bricks, 2048x2048 | algorithm | blend s |"
	echo "|---|---|---|"
fi
# blend CS ARGS...: best blend time
blend() {
	local cs=$1 best="" t
	shift
	for _ in $(seq "$repeat"); do
		t=$(taskset -c 0 "$cs" simulate "$@" | sed -n 's/^time: .*blend \([0-9.]*\)).*/\1/p')
		if [ -z "$best" ] || awk "BEGIN{exit !($t < $best)}"; then best=$t; fi
	done
	echo "$best"
}
for nn in 256 1024; do
	for alg in direct-send radix-k 234-swap; do
		args=(-a "$alg" -n "$nn" -p 2048x2048 --scene bricks)
		ta=$(blend "$dir/cli/compsched" "${args[@]}")
		if [ -n "$before" ]; then
			tb=$(blend "$before/cli/compsched" "${args[@]}")
			printf '| N = %s | %s | %s | %s | %.2f |\n' "$nn" "$alg" "$tb" "$ta" "$(awk "BEGIN{print $ta / $tb}")"
		else
			printf '| N = %s | %s | %s |\n' "$nn" "$alg" "$ta"
		fi
	done
done
