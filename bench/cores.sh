#!/usr/bin/env bash
# Whether this VM's two cores compute independently, sampled over time
# (BENCHMARKS.md, "Two kinds of round"): every INTERVAL seconds (default
# 20), calibrate's ping-pong latency on 2 ranks (its l_sendrecv) and the
# blend kernel's rate (bench-blend-kernel PIXELS: pixels a second), one
# process alone and then two at once, for two sizes: 4096 pixels (its
# three arrays, 192 KiB, in a core's own caches) and 262144 (12 MiB, a
# last-level cache's size); `together` is the two processes' rates summed
# over the one alone's (2 for two cores that share nothing).
#   bench/cores.sh [BUILD_DIR]     (default build-bench; SAMPLES=60)
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/here_lib.sh
dir=${1:-build-bench}
rate() { "$dir/bench/bench-blend-kernel" "$1" | awk '$1 == "over_Mpx_s" {print $2}'; }
# pair PIXELS: "alone a+b together"
pair() {
	local alone a b
	alone=$(rate "$1")
	a=$(mktemp) b=$(mktemp)
	rate "$1" > "$a" &
	rate "$1" > "$b"
	wait
	awk -v x="$(cat "$a")" -v y="$(cat "$b")" -v z="$alone" 'BEGIN {printf "%s\t%s+%s\t%.2f", z, x, y, (x + y) / z}'
	rm -f "$a" "$b"
}
here_header
printf 'utc\tlatency_s\talone_4k_Mpx_s\ttwo_4k_Mpx_s\ttogether_4k\talone_256k_Mpx_s\ttwo_256k_Mpx_s\ttogether_256k\n'
for i in $(seq 1 "${SAMPLES:-60}"); do
	lat=$(mpirun --oversubscribe -np 2 "$dir/programs/mpi/compsched-mpi" calibrate | awk '/^l_sendrecv/ {print $2}')
	printf '%s\t%s\t%s\t%s\n' "$(date -u +%H:%M:%S)" "$lat" "$(pair 4096)" "$(pair 262144)"
	[ "$i" -lt "${SAMPLES:-60}" ] && sleep "${INTERVAL:-20}"
done
