#!/usr/bin/env bash
# At-scale benchmarks for BENCHMARKS.md (issue 25; figures, never pass/fail):
#  engine     the flow engine's time and peak memory against N (1K, 4K,
#             16K, 64K on `frontier`; 256K on frontier-256, the frontier
#             preset with 256 groups, written by this script) for 2-3 swap,
#             binary swap and radix-k, free running, 2048^2;
#  engine65   every log-depth algorithm at N = 65536 and 65535 on
#             frontier, free and lockstep (UNSHARED=B: on frontier with
#             unshared_bytes = B, docs/network.md's approximation);
#  lockcheck  the same algorithms in lockstep at N = 4095, 4096, 8191,
#             8192, 16383 and 16384 (radix-k not at 8191 and 16383, its one
#             wide round's N^2 messages) on frontier, exact and with
#             unshared_bytes = UNSHARED (default 8192): the approximation's
#             error where the exact engine finishes;
#  simulator  `compsched simulate` of 2-3 swap and radix-k on the bricks
#             scene at 2048^2, N = 1K to 64K: wall time and peak RSS, with
#             OLD_BUILD's compsched beside it when given (the before);
#  choose     -a auto and compare at N = 65536 on frontier;
#  traffic    `compsched traffic` (the traffic pass) against `compsched
#             simulate` of the same schedule and scene (bricks, 2048^2) at
#             N = 1024 and 65536, 2-3 swap and radix-k (OLD_BUILD's
#             beside each when given);
#  dense      `compsched simulate` where every pixel is active (the full
#             scene, N = 1024, 1024^2), 2-3 swap, binary swap and radix-k,
#             with OLD_BUILD's beside when given;
#  ranking    REPRODUCTION.md's "What changes with scale": compare of every
#             algorithm on frontier and bgp, N = 2^10..2^16 and each one's
#             neighbours (N - 1, N + 1), at 2048^2 and 4096^2, dense, timed
#             on the platform, one compare a rank count: bench/results/
#             scale-PLATFORM-SIZE.tsv, .png (time over the fastest against
#             N, by gnuplot), -winners.tsv: per N the winner, the runner-up and
#             the winner's binding term (PLATFORMS, SIDES and RANKS, lists
#             separated by spaces, spaces and commas, choose fewer);
#             SCENE=NAME (bricks, ...) times what each schedule sends for
#             that scene instead (compare --scene NAME; issue 26):
#             bench/results/scale-PLATFORM-SIZE-NAME.*; SUMMARY_ONLY=1
#             redraws the plot and the winners from the rows there; ALGS
#             (a list) compares those algorithms only; SET=KEY=VALUE
#             passes --set KEY=VALUE to compare (files -KEY-VALUE); VISITS
#             the engine's budget for each timing (compare --max-visits;
#             default 0, none: REPRODUCTION.md's rows were timed whole, but
#             frontier's N = 2049 at 2048^2, ranked at compare's own 2^30)
# Each command runs once, pinned to one core (CORE, default 0), for at most
# LIMIT seconds (default 600), its wall time and maximum RSS from GNU time.
# Output: TSV lines on stdout, the commands with them.
# Usage: bench/scale.sh [engine|engine65|lockcheck|simulator|choose|traffic|dense|ranking|all] [BUILD_DIR] [OLD_BUILD_DIR]
#   BUILD_DIR default build-bench (a release build, made if missing)
# Needs GNU time (apt-get install time).
set -euo pipefail
cd "$(dirname "$0")/.."
what=${1:-all}
dir=${2:-build-bench}
old=${3:-}
if [ ! -d "$dir" ]; then
	meson setup "$dir" --buildtype=release -Dtests=disabled >/dev/null
fi
meson compile -C "$dir" >/dev/null
cs="$dir/cli/compsched"
bn="$dir/bench/bench-network"
px=2048x2048
npx=$((2048 * 2048))

echo "# machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB"
echo "# compiler: $(cc --version | head -1); build: $dir ($(meson introspect "$dir" --buildoptions | python3 -c 'import json,sys; print([o["value"] for o in json.load(sys.stdin) if o["name"]=="buildtype"][0])'))"
echo "# commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"

# run LABEL CMD...: one run pinned to core $CORE (default 0); prints LABEL, wall s, MiB, and
# the command's last line
run() {
	local label=$1
	shift
	local log
	log=$(mktemp)
	# LIMIT seconds at most (default 600): a run stopped there prints
	# "(exit 124)", its time a lower bound
	/usr/bin/time -f '%e %M' -o "$log.t" timeout "${LIMIT:-600}" taskset -c "${CORE:-0}" "$@" >"$log" 2>&1 ||
		echo "(exit $?)" >>"$log"
	# the last line: GNU time puts "Command exited with non-zero status"
	# before it when the command failed
	read -r wall kib < <(tail -1 "$log.t")
	printf '%s\t%s\t%.0f\t%s\t%s\n' "$label" "$wall" "$((kib / 1024))" "$(tail -1 "$log")" "$*"
	rm -f "$log" "$log.t"
}

if [ "$what" = engine ] || [ "$what" = all ]; then
	# 262144 ranks: frontier's machine with 256 groups of 32 routers of 16
	# NICs (131072 NICs, 32768 nodes of 8 ranks); every other value the
	# preset's
	big=$(mktemp --suffix=.platform)
	"$cs" platform frontier | sed 's/^name = .*/name = frontier-256/; s/^topology = .*/topology = dragonfly 256 32 16/' >"$big"
	echo "## engine: free running, $px, one cs_time_schedule (planning excluded)"
	printf 'run\twall_s\tpeak_MiB\tbench-network\tcommand\n'
	for alg in 2-3-swap binary-swap radix-k; do
		for n in 1024 4096 16384 65536; do
			run "$alg N=$n frontier" "$bn" "$alg" "$n" "$npx" frontier
		done
		run "$alg N=262144 frontier-256" "$bn" "$alg" 262144 "$npx" "$big"
	done
	rm -f "$big"
fi

# unshared_platform B: frontier with unshared_bytes = B, as a file (its path)
unshared_platform() {
	local f
	f=$(mktemp --suffix=.platform)
	"$cs" platform frontier | sed "s/^unshared_bytes = .*/unshared_bytes = $1/" >"$f"
	grep -q "^unshared_bytes = $1\$" "$f"
	echo "$f"
}

if [ "$what" = engine65 ] || [ "$what" = all ]; then
	plat=frontier
	[ -n "${UNSHARED:-}" ] && plat=$(unshared_platform "$UNSHARED")
	echo "## engine: every log-depth algorithm at 65536 and 65535 on frontier${UNSHARED:+ (unshared_bytes = $UNSHARED)}, free and lockstep"
	for alg in 2-3-swap binary-swap reduced-binary-swap padded-binary-swap telescoping-binary-swap \
		234-swap tree radix-k; do
		for n in 65536 65535; do
			# radix-k at 65535 factors as 5 x 3 x 17 x 257: 18 million
			# messages, bounded only (compsched time says so)
			if [ "$alg" = radix-k ] && [ "$n" = 65535 ]; then
				run "$alg N=$n frontier bound" "$cs" time -a "$alg" -n "$n" -p "$px" --platform "$plat"
				continue
			fi
			for mode in free lockstep; do
				flag=()
				[ "$mode" = lockstep ] && flag=(--lockstep)
				run "$alg N=$n frontier $mode" "$bn" "${flag[@]}" "$alg" "$n" "$npx" "$plat"
			done
		done
	done
	[ "$plat" = frontier ] || rm -f "$plat"
fi

if [ "$what" = lockcheck ] || [ "$what" = all ]; then
	u=${UNSHARED:-8192}
	plat=$(unshared_platform "$u")
	echo "## engine: lockstep on frontier, exact and with unshared_bytes = $u"
	for alg in 2-3-swap binary-swap reduced-binary-swap padded-binary-swap telescoping-binary-swap \
		234-swap tree radix-k; do
		for n in 4095 4096 8191 8192 16383 16384; do
			"$cs" plan -a "$alg" -n "$n" -p 64 -o /dev/null >/dev/null 2>&1 || continue
			# radix-k at the prime 8191 is one 8191-way round (67 million
			# messages, 18 GiB), at 16383 a 127-way one: not these runs
			if [ "$alg" = radix-k ] && { [ "$n" = 8191 ] || [ "$n" = 16383 ]; }; then
				continue
			fi
			run "$alg N=$n lockstep exact" "$bn" --lockstep "$alg" "$n" "$npx" frontier
			run "$alg N=$n lockstep unshared=$u" "$bn" --lockstep "$alg" "$n" "$npx" "$plat"
		done
	done
	rm -f "$plat"
fi

if [ "$what" = simulator ] || [ "$what" = all ]; then
	echo "## simulator: bricks scene, $px, exact (the report's last lines)"
	printf 'run\twall_s\tpeak_MiB\ttime line\tcommand\n'
	for alg in 2-3-swap radix-k; do
		for n in 1024 4096 16384 65536; do
			run "$alg N=$n" "$cs" simulate -a "$alg" -n "$n" -p "$px" --scene bricks
			if [ -n "$old" ]; then
				run "$alg N=$n before" "$old/cli/compsched" simulate -a "$alg" -n "$n" -p "$px" --scene bricks
			fi
		done
	done
fi

if [ "$what" = choose ] || [ "$what" = all ]; then
	echo "## choosing at N = 65536 on frontier, $px"
	printf 'run\twall_s\tpeak_MiB\tlast line\tcommand\n'
	# the choice alone (`time -a auto` then times the chosen schedule in
	# lockstep too)
	run "auto" "$cs" plan -a auto -n 65536 -p "$px" --platform frontier --explain -o /dev/null
	run "compare" "$cs" compare -n 65536 -p "$px" --platform frontier
	run "sweep" "$cs" sweep -a 2-3-swap,binary-swap,radix-k -n 65535..65536 -p "$px" --platform frontier
fi

if [ "$what" = traffic ] || [ "$what" = all ]; then
	echo "## the traffic pass against the simulator: bricks, $px"
	printf 'run\twall_s\tpeak_MiB\tlast line\tcommand\n'
	for alg in 2-3-swap radix-k; do
		for n in 1024 65536; do
			run "$alg N=$n traffic" "$cs" traffic -a "$alg" -n "$n" -p "$px" --scene bricks -o /dev/null
			run "$alg N=$n simulate" "$cs" simulate -a "$alg" -n "$n" -p "$px" --scene bricks
			if [ -n "$old" ]; then
				run "$alg N=$n traffic before" "$old/cli/compsched" traffic -a "$alg" -n "$n" -p "$px" \
					--scene bricks -o /dev/null
				run "$alg N=$n simulate before" "$old/cli/compsched" simulate -a "$alg" -n "$n" -p "$px" \
					--scene bricks
			fi
		done
	done
fi

if [ "$what" = dense ] || [ "$what" = all ]; then
	echo "## the simulator where every pixel is active: full scene, 1024x1024"
	printf 'run\twall_s\tpeak_MiB\ttime line\tcommand\n'
	for alg in 2-3-swap binary-swap radix-k; do
		run "$alg N=1024 full" "$cs" simulate -a "$alg" -n 1024 -p 1024x1024 --scene full
		if [ -n "$old" ]; then
			run "$alg N=1024 full before" "$old/cli/compsched" simulate -a "$alg" -n 1024 -p 1024x1024 \
				--scene full
		fi
	done
fi

if [ "$what" = ranking ] || [ "$what" = all ]; then
	mkdir -p bench/results
	list=${RANKS:-}
	if [ -z "$list" ]; then
		for e in 10 11 12 13 14 15 16; do
			list="$list,$(((1 << e) - 1)),$((1 << e)),$(((1 << e) + 1))"
		done
		list=${list#,}
	fi
	for pf in ${PLATFORMS:-frontier bgp}; do
		for side in ${SIDES:-2048 4096}; do
			base=bench/results/scale-$pf-$side${SCENE:+-$SCENE}${SET:+-${SET/=/-}}
			echo "## ranking on $pf at ${side}^2: $base.tsv, $base.png"
			# one compare a rank count, so that a count stopped at LIMIT
			# leaves the others' rows (it is listed as stopped);
			# SUMMARY_ONLY=1 redraws the plot and the winners from the
			# rows already there (runs of several RANKS put together)
			todo=${list//,/ }
			if [ -n "${SUMMARY_ONLY:-}" ]; then todo=""; else rm -f "$base.tsv"; fi
			for n in $todo; do
				part=$(mktemp)
				line=$(run "compare $pf $side N=$n" "$cs" compare -n "$n" -p "${side}x$side" \
					--platform "$pf" ${SCENE:+--scene "$SCENE"} ${ALGS:+-a "$ALGS"} ${SET:+--set "$SET"} \
				--max-visits "${VISITS:-0}" --format tsv -o "$part")
				echo "$line"
				if [ -s "$part" ]; then
					if [ -s "$base.tsv" ]; then tail -n +2 "$part" >>"$base.tsv"; else cat "$part" >"$base.tsv"; fi
				fi
				rm -f "$part"
			done
			# the plot: each algorithm's time over the fastest of its N
			# (timed rows only), against N
			awk -F'\t' 'NR > 1 && $10 != "-" { n[NR] = $1; a[NR] = $2; t[NR] = $10
				if (!(($1) in b) || $10 + 0 < b[$1] + 0) b[$1] = $10 }
				END { for (i in n) printf "%s\t%s\t%.6g\n", n[i], a[i], t[i] / b[n[i]] }' \
				"$base.tsv" | sort -k2,2 -k1,1n >"$base.ratio"
			algs=$(cut -f2 "$base.ratio" | sort -u | tr '\n' ' ')
			gnuplot <<-GP
				set terminal pngcairo size 1000,600
				set output '$base.png'
				set title "$pf, ${side}x$side, ${SCENE:-dense}${SET:+, $SET}: modeled time over the fastest at each N" noenhanced
				set logscale x 2
				set xlabel 'N (ranks)'
				set ylabel 'time / fastest'
				set key outside right
				set datafile separator '\t'
				algs = "$algs"
				plot for [a in algs] '$base.ratio' using 1:(strcol(2) eq a ? \$3 : NaN) with points pointsize 1.5 title a
			GP
			rm -f "$base.ratio"
			# per N: the fastest by the engine's time (compare's `*`), how
			# many others tie with it (at a power of two five algorithms
			# make binary swap's schedule), the fastest slower one, and the
			# rows not timed whose bound is below the fastest time (they
			# might be faster)
			awk -F'\t' 'NR > 1 {
				if (!(($1) in seen)) { seen[$1] = 1; order[++k] = $1 }
				m = ++cnt[$1]; alg[$1, m] = $2; t[$1, m] = $10; lo[$1, m] = $11
				if ($12 == 1) { bt[$1] = $10; ba[$1] = $2; bb[$1] = $13 }
			} END {
				printf "N\twinner\ttime_s\ttied\trunner_up\tratio\twinner_binding\tbounded_below_it\n"
				for (i = 1; i <= k; i++) {
					n = order[i]; tie = 0; ru = ""; rt = ""; u = ""
					for (j = 1; j <= cnt[n]; j++) {
						if (t[n, j] == "-") { if (lo[n, j] != "-" && lo[n, j] + 0 < bt[n] + 0) u = u " " alg[n, j] "(" lo[n, j] ")"; continue }
						if (alg[n, j] == ba[n]) continue
						if (t[n, j] + 0 == bt[n] + 0) { tie++; continue }
						if (rt == "" || t[n, j] + 0 < rt + 0) { rt = t[n, j]; ru = alg[n, j] }
					}
					printf "%s\t%s\t%.6g\t%d\t%s\t%s\t%s\t%s\n", n, ba[n], bt[n], tie, ru == "" ? "-" : ru,
						rt == "" ? "-" : sprintf("%.3f", rt / bt[n]), bb[n], u == "" ? "-" : substr(u, 2)
				}
			}' "$base.tsv" | tee "$base-winners.tsv"
		done
	done
fi
