#!/usr/bin/env bash
# unshared_bytes against the exact flow engine (BENCHMARKS.md, "Messages
# too small to share"; figures, never pass/fail): for each algorithm,
# platform and N on the bricks scene at SIDE^2 (2048), the traffic computed once
# (`compsched traffic`), then `compsched time --traffic --single` free
# running, exact (unshared_bytes = 0) and with unshared_bytes = $LIMIT:
# wall time, peak RSS, the makespan (the latest rank end of --report, 9
# digits) and the relative difference.  A run past $TIMEOUT seconds is
# stopped and printed as such.
# Usage: bench/unshared.sh [BUILD_DIR]   (default build-bench, a release build)
#   ALGS, PLATS, NS, SIDE: what to run; LIMIT (64), TIMEOUT (600), CORE (0)
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build-bench}
limit=${LIMIT:-64}
timeout=${TIMEOUT:-600}
core=${CORE:-0}
algs=${ALGS:-"2-3-swap radix-k"}
plats=${PLATS:-"frontier bgp"}
ns=${NS:-"1024 4096 16384"}
side=${SIDE:-2048}
if [ ! -d "$dir" ]; then
	meson setup "$dir" --buildtype=release >/dev/null
fi
meson compile -C "$dir" >/dev/null
cs="$dir/cli/compsched"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB"
echo "commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown); build: $dir; core $core; bricks at ${side}^2"
echo
# one timing: prints "seconds MiB makespan" or "stopped - -"
run() {
	local unshared=$1 tsv=$2
	shift 2
	if ! timeout "$timeout" /usr/bin/time -f "%e %M" -o "$tmp/time" taskset -c "$core" \
		"$cs" time "$@" --single --set unshared_bytes="$unshared" --report "$tmp/rep" >/dev/null; then
		echo "stopped - -"
		return
	fi
	local m
	m=$(awk -F'\t' 'NR > 1 && $9 > m { m = $9 } END { printf "%.9g", m }' "$tmp/rep")
	awk -v m="$m" '{ printf "%.2f %.0f %s\n", $1, $2 / 1024, m }' "$tmp/time"
}
printf '| algorithm | platform | N | messages | at most %s B | exact | unshared_bytes = %s | difference |\n' "$limit" "$limit"
echo "|---|---|---|---|---|---|---|---|"
for alg in $algs; do
	for n in $ns; do
		"$cs" traffic -a "$alg" -n "$n" -p "${side}x$side" --scene bricks -o "$tmp/t.tsv" >/dev/null
		counts=$(awk -F'\t' -v l="$limit" '$1 == "link" { n++; s += $9 <= l } END { print n, s }' "$tmp/t.tsv")
		for plat in $plats; do
			read -r te me xe < <(run 0 "$tmp/t.tsv" -a "$alg" -n "$n" -p "${side}x$side" --platform "$plat" --traffic "$tmp/t.tsv")
			read -r tu mu xu < <(run "$limit" "$tmp/t.tsv" -a "$alg" -n "$n" -p "${side}x$side" --platform "$plat" --traffic "$tmp/t.tsv")
			diff=$(awk -v a="$xe" -v b="$xu" 'BEGIN { if (a == "-" || b == "-") print "-"; else printf "%+.1e", (b - a) / a }')
			read -r nm ns_ <<<"$counts"
			cell() { if [ "$1" = stopped ]; then echo "stopped at $timeout s"; else echo "$1 s, $2 MiB, $3 s"; fi; }
			printf '| %s | %s | %s | %s | %s | %s | %s | %s |\n' "$alg" "$plat" "$n" "$nm" "$ns_" \
				"$(cell "$te" "$me" "$xe")" "$(cell "$tu" "$mu" "$xu")" "$diff"
		done
	done
done
