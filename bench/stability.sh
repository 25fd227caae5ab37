#!/usr/bin/env bash
# Numerical stability of compositing orders (docs/stability.md): for each
# stress scene and N, the float32 error against the float64 reference of
# the tree orders (2-3 swap, binary swap, reduced binary swap), direct send
# (one record of N sources, folded as a balanced tree) and float32
# sequential compositing, front to back and back to front.
# Writes bench/results/stability.tsv and a gnuplot plot of max error vs N.
# Usage: bench/stability.sh [BUILD_DIR]   (default build-bench)
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build-bench}
if [ ! -d "$dir" ]; then
	meson setup "$dir" --buildtype=release >/dev/null
fi
meson compile -C "$dir" >/dev/null
cs="$dir/cli/compsched"
out=bench/results
mkdir -p "$out"
tsv="$out/stability.tsv"
size=${SIZE:-64x64}
echo "commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown); image $size, seed 1"
printf 'scene\tN\torder\tdepth\tmax_error\trmse\n' >"$tsv"

field() { sed -n "s/^error of $1 vs float64: max \([^ ]*\).*rmse \([^,]*\),.*/\1\t\2/p"; }

for scene in full thin opaque denormal mixed; do
	for n in 2 4 16 64 256 1000 1024; do
		algs="2-3-swap reduced-binary-swap direct-send"
		[ $((n & (n - 1))) -eq 0 ] && algs="$algs binary-swap"
		for a in $algs; do
			text=$("$cs" simulate -a "$a" -n "$n" -p "$size" --scene "$scene" --sequential)
			d=$(printf '%s\n' "$text" | sed -n 's/^bound: D = \([0-9]*\).*/\1/p')
			printf '%s\t%s\t%s\t%s\t%s\n' "$scene" "$n" "$a" "$d" "$(printf '%s\n' "$text" | field schedule)" >>"$tsv"
			if [ "$a" = direct-send ]; then
				printf '%s\t%s\t%s\t%s\t%s\n' "$scene" "$n" "sequential-f2b" "$((n - 1))" \
					"$(printf '%s\n' "$text" | field 'sequential front-to-back')" >>"$tsv"
				printf '%s\t%s\t%s\t%s\t%s\n' "$scene" "$n" "sequential-b2f" "$((n - 1))" \
					"$(printf '%s\n' "$text" | field 'sequential back-to-front')" >>"$tsv"
			fi
		done
	done
done

echo
echo "| scene | N | 2-3 swap | reduced binary swap | binary swap | direct send | sequential f2b | sequential b2f |"
echo "|---|---|---|---|---|---|---|---|"
awk -F'\t' 'NR > 1 { k = $1 SUBSEP $2; v[k, $3] = $5; if (!(k in seen)) { seen[k] = 1; keys[++nk] = k } }
	END { for (i = 1; i <= nk; i++) { split(keys[i], p, SUBSEP);
		b = v[keys[i], "binary-swap"]; if (b == "") b = "-";
		printf "| %s | %s | %s | %s | %s | %s | %s | %s |\n", p[1], p[2], v[keys[i], "2-3-swap"],
			v[keys[i], "reduced-binary-swap"], b, v[keys[i], "direct-send"], v[keys[i], "sequential-f2b"],
			v[keys[i], "sequential-b2f"] } }' "$tsv"

if command -v gnuplot >/dev/null; then
	for term in "pngcairo size 1000,600" "svg size 1000,600"; do
		ext=${term%% *}; ext=${ext/pngcairo/png}
		gnuplot <<EOF
set terminal $term
set output "$out/stability.$ext"
set multiplot layout 1,2 title "float32 compositing error vs float64, image $size"
set logscale xy
set format y "10^{%L}"
set xlabel "N (layers)"
set ylabel "max abs error"
set key top left
set datafile separator "\t"
do for [sc in "thin full"] {
  set title sc
  plot for [o in "2-3-swap reduced-binary-swap direct-send sequential-f2b sequential-b2f"] \
    "$tsv" using (strcol(1) eq sc && strcol(3) eq o ? \$2 : NaN):(\$5 > 0 ? \$5 : 1e-12) \
    with points pointsize 1.5 title o
}
unset multiplot
EOF
	done
	echo
	echo "plot: $out/stability.png, $out/stability.svg"
fi
