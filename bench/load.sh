#!/usr/bin/env bash
# Loading a big schedule file for BENCHMARKS.md ("Big files"): `compsched
# validate` of the 2-3 swap N = 65535 plan (277 MB of JSON) against
# `compsched cost` planning the same schedule in memory, the yardstick of
# how fast the machine runs at that moment (this shared machine's speed
# drifts by a third and more over an hour).  Each build given is timed in
# turn within every round, so builds compare under the same conditions:
# wall time on one core (taskset -c 0), best and median of REPEAT rounds,
# peak resident memory (GNU time).
# Usage: bench/load.sh [BUILD_DIR...]   (default build-bench, a release build)
set -euo pipefail
cd "$(dirname "$0")/.."
repeat=${REPEAT:-5}
dirs=("$@")
[ ${#dirs[@]} -gt 0 ] || dirs=(build-bench)
for d in "${dirs[@]}"; do
	[ -d "$d" ] || meson setup "$d" --buildtype=release >/dev/null
	meson compile -C "$d" >/dev/null
done
command -v /usr/bin/time >/dev/null || { echo "needs GNU time: apt-get install time" >&2; exit 1; }

echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB"
echo "commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
file=/tmp/compsched-load-65535.json
"${dirs[0]}/cli/compsched" plan -a 2-3-swap -n 65535 -p 1024x1024 -o "$file"
echo "file: 2-3-swap N=65535, $(stat -c %s "$file") bytes"
echo

declare -A times mem
for _ in $(seq "$repeat"); do
	for d in "${dirs[@]}"; do
		for what in validate cost; do
			if [ $what = validate ]; then
				set -- "$d/cli/compsched" validate "$file"
			else
				set -- "$d/cli/compsched" cost -a 2-3-swap -n 65535 -p 1024x1024
			fi
			out=$( { /usr/bin/time -f '%e %M' taskset -c 0 "$@" >/dev/null; } 2>&1 | tail -1)
			times[$d $what]="${times[$d $what]:-} ${out% *}"
			m=${out#* }
			[ "$m" -gt "${mem[$d $what]:-0}" ] && mem[$d $what]=$m
		done
	done
done
for d in "${dirs[@]}"; do
	for what in validate cost; do
		sorted=$(printf '%s\n' ${times[$d $what]} | sort -n)
		printf '%-24s %-9s best %6.2f s  median %6.2f s  peak %7.1f MiB  (all: %s)\n' "$d" "$what" \
			"$(echo "$sorted" | head -1)" "$(echo "$sorted" | sed -n "$(( (repeat + 1) / 2 ))p")" \
			"$(echo "${mem[$d $what]} / 1024" | bc -l)" "$(echo ${times[$d $what]})"
	done
done
rm -f "$file"
