#!/usr/bin/env bash
# Simulator benchmarks for BENCHMARKS.md (figures, never pass/fail):
#  1. blend kernel throughput against memcpy of the same bytes, same run;
#  2. run time against error: pixel format x skip threshold x scene, as a
#     TSV (bench/results/time-error.tsv) and a gnuplot plot (.png, .svg);
#  3. sparse scaling: compositing time at 10% active pixels over dense;
#  4. N = 1024 at 1024x1024 (and 4096x4096) with the full scene: wall time
#     and peak memory.
# Times are compositing only (exchange + blend + gather, as the report's
# "compositing" line), best of REPEAT runs on one core.
# Usage: bench/simulator.sh [BUILD_DIR]   (default build-bench, a release build)
# Needs gnuplot (apt-get install gnuplot-nox) and GNU time.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build-bench}
repeat=${REPEAT:-3}
big=${BIG:-1} # 0 skips the 4096x4096 run (about two minutes)
if [ ! -d "$dir" ]; then
	meson setup "$dir" --buildtype=release >/dev/null
fi
meson compile -C "$dir" >/dev/null
cs="$dir/cli/compsched"
out=bench/results
mkdir -p "$out"

echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB"
echo "compiler: $(cc --version | head -1); build: $dir (release)"
echo "commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
echo

# sim ARGS...: best compositing time of $repeat runs, and the last run's
# max error, rmse and sent MiB; prints "time max rmse sent_mib"
sim() {
	local best="" line
	for _ in $(seq "$repeat"); do
		line=$(taskset -c 0 "$cs" simulate "$@")
		local t
		t=$(printf '%s\n' "$line" | sed -n 's/^time: compositing \([0-9.]*\) s.*/\1/p')
		if [ -z "$best" ] || awk "BEGIN{exit !($t < $best)}"; then best=$t; fi
	done
	local maxe rmse sent
	maxe=$(printf '%s\n' "$line" | sed -n 's/^error of schedule vs float64: max \([^ ]*\).*/\1/p')
	rmse=$(printf '%s\n' "$line" | sed -n 's/^error of schedule.*rmse \([^,]*\),.*/\1/p')
	sent=$(printf '%s\n' "$line" | awk '$1 ~ /^[0-9]+$/ && NF == 12 {s += $3} END {printf "%.2f", s}')
	echo "$best $maxe $rmse $sent"
}

echo "## 1. blend kernel (over of float32 RGBA) vs memcpy of the same input bytes"
echo "pixels	over_Mpx_s	copy_Mpx_s	ratio"
for n in 4096 65536 4194304; do
	taskset -c 0 "$dir/bench/bench-blend-kernel" "$n" | awk -F'\t' '{v[$1]=$2} END {print v["pixels"] "\t" v["over_Mpx_s"] "\t" v["copy_Mpx_s"] "\t" v["ratio"]}'
done
echo

echo "## 2. run time against error: N = 64, 1024x1024"
tsv="$out/time-error.tsv"
printf 'algorithm\tscene\tformat\tthreshold\tseconds\tmax_error\trmse\tsent_MiB\n' >"$tsv"
for alg in 2-3-swap direct-send; do
	for scene in full bricks; do
		for fmt in rgba32f rgba16f rgba8; do
			for th in exact blank=1e-3 blank=1e-2 blank=1e-1 opaque=1e-3 opaque=1e-2 opaque=1e-1; do
				args=(-a "$alg" -n 64 -p 1024x1024 --scene "$scene" --format "$fmt")
				case $th in
				blank=*) args+=(--blank-alpha "${th#blank=}") ;;
				opaque=*) args+=(--opaque-alpha "${th#opaque=}") ;;
				esac
				read -r t e r s < <(sim "${args[@]}")
				printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$alg" "$scene" "$fmt" "$th" "$t" "$e" \
					"$r" "$s" >>"$tsv"
			done
		done
	done
done
column -t -s $'\t' "$tsv"
if command -v gnuplot >/dev/null; then
	for term in "pngcairo size 900,560" "svg size 900,560"; do
		ext=${term%% *}; ext=${ext/pngcairo/png}
		gnuplot <<EOF
set terminal $term
set output "$out/time-error.$ext"
set title "compsched simulate, N = 64, 1024x1024: compositing time vs max error"
set xlabel "compositing time (s)"
set ylabel "max abs error vs float64"
set logscale y
set format y "10^{%L}"
set key outside right
set datafile separator "\t"
set logscale x
plot for [a in "2-3-swap direct-send"] for [sc in "full bricks"] for [f in "rgba32f rgba16f rgba8"] \
  "$tsv" using (strcol(1) eq a && strcol(2) eq sc && strcol(3) eq f ? \$5 : NaN):(\$6 > 0 ? \$6 : 1e-12) \
  with points pointsize 1.5 title a." ".sc." ".f
EOF
	done
	echo "plot: $out/time-error.png, $out/time-error.svg"
fi
echo

echo "## 3. sparse scaling: full scene, 2-3 swap, N = 64, 2048x2048"
read -r td _ _ sd < <(sim -a 2-3-swap -n 64 -p 2048x2048 --coverage 1)
read -r ts _ _ ss < <(sim -a 2-3-swap -n 64 -p 2048x2048 --coverage 0.1)
read -r tb _ _ sb < <(sim -a 2-3-swap -n 64 -p 2048x2048 --coverage 0.1 --dense)
echo "coverage 1:           ${td} s, ${sd} MiB sent"
echo "coverage 0.1:         ${ts} s, ${ss} MiB sent"
echo "coverage 0.1 --dense: ${tb} s, ${sb} MiB sent"
awk "BEGIN{printf \"sparse 10%% / dense: %.3f (goal <= 0.15)\n\", $ts / $td}"
echo

echo "## 4. N = 1024, full scene, 2-3 swap"
sizes="1024x1024"
[ "$big" = 1 ] && sizes="$sizes 4096x4096"
for p in $sizes; do
	res=$( { /usr/bin/time -f 'wall %e s, peak %M KiB' taskset -c 0 "$cs" simulate -a 2-3-swap \
		-n 1024 -p "$p" | grep -E '^(windows|time|error of schedule)'; } 2>&1)
	echo "$p:"
	printf '%s\n' "$res" | sed 's/^/  /'
done
