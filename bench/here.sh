#!/usr/bin/env bash
# The `here` platform against compsched-mpi (issue 12, item 7): for N = 4,
# 6, 7, 8 and each algorithm of compsched-mpi's bench, the measured
# compositing time (the slowest rank's exchange and blend, no gather, best
# of REPEAT, default 20, 1024x768 rgba32f, the ranks oversubscribed on this
# machine's cores) beside `compsched time`'s free-running makespan (the
# same quantity) twice.  (Best of 5 is not this machine's time: on the
# bricks at N = 7 and 8 it gave up to 2.3 times the least best of 50, most
# for the algorithm run after 2-3 swap, where best of 20 came within 23%
# of it; bench/results/here-repeat-2026-12-22.txt.)  The model:
#  - on `--platform here` as shipped (network/presets.c, calibrated once);
#  - on `here` with the fields that preset took from calibrate measured
#    again in the same round, just before the row's measurement: latency,
#    loopback_latency, blend_rate and copy_rate from calibrate on 2 ranks (once per
#    round), loopback_by_ranks', loopback_alltoall_by_ranks' and
#    loopback_latency_by_ranks' entries N from calibrate on N ranks (its
#    B_exchange, B_alltoall and l_exchange; once per round and N), each
#    figure the median of CALIBRATIONS calibrate runs (default 3; one
#    run's rates spread by up to 2.2 times).  This
#    machine is a shared VM whose rates drift between sessions and runs
#    (BENCHMARKS.md); the second column compares the model with the
#    machine as it is when measured.
# SCENE (and COVERAGE) run both on that scene instead of the full one:
# compsched-mpi sends its runs of active pixels, and `compsched time
# --scene` times each message at those bytes (issue 26, item 3).
# SET="KEY=VALUE ..." passes --set KEY=VALUE to both model runs, after the
# same-round calibration's (the model with fields changed: SET="
# loopback_per_rank=no loopback_latency_by_ranks=" is the one before both).
# ALGS="a,b,..." measures those algorithms (compsched-mpi bench -a; default
# 2-3-swap,binary-swap,radix-k,direct-send).
# ROUNDS runs of the whole table, then per row the range and median of the
# measured times, the simulated ones and simulated / median (BENCHMARKS.md's
# table), and the count of rows within 30%.
#   bench/here.sh [BUILD_DIR]          (default build-bench, a release build)
#   bench/here.sh --summary FILE...    the summary of saved runs' output, their
#                                      rounds pooled
#   bench/here.sh --model FILE [BUILD_DIR]
#                                      both model columns computed again by
#                                      the current code (and SET) against a
#                                      saved run's measurements and its
#                                      rounds' calibrations (its `#` lines),
#                                      nothing measured: a model change
#                                      judged on the same runs, without the
#                                      spread between runs
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/here_lib.sh
summary() {
	awk -F'\t' "$HERE_MEDIAN_AWK"'
	NF == 8 && $1 ~ /^[0-9]+$/ {
		k = $2 "\t" $3; if (!(k in n)) keys[++nk] = k
		m = ++n[k]; v[k, m] = $4; sim[k] = $5; cal[k, m] = $7; cr[k, m] = $7 / $4 }
	END {
		print "| N | algorithm | measured | median | `here` | / median | same-round calibration | / measured, per round: median | range |"
		print "|---|---|---|---|---|---|---|---|---|"
		for (i = 1; i <= nk; i++) {
			k = keys[i]; m = n[k]
			for (a = 1; a <= m; a++) { x[a] = v[k, a]; c[a] = cal[k, a]; q[a] = cr[k, a] }
			med = median(x, m); rc = median(q, m); median(c, m) # sorted: c[1] and c[m] the range
			split(k, f, "\t"); r = sim[k] / med
			within += r >= 0.7 && r <= 1.3; cwithin += rc >= 0.7 && rc <= 1.3
			printf "| %d | `%s` | %.2f-%.2f ms | %.2f ms | %.2f ms | %.2f | %.2f-%.2f ms | %.2f | %.2f-%.2f |\n",
				f[1], f[2], x[1] * 1e3, x[m] * 1e3, med * 1e3, sim[k] * 1e3, r, c[1] * 1e3, c[m] * 1e3,
				rc, q[1], q[m]
		}
		printf "within 30%% of the median: %d of %d rows on `here`, %d of %d with the same-round calibration\n",
			within, nk, cwithin, nk }' "$@"
}
if [ "${1:-}" = --summary ]; then
	shift
	summary "$@"
	exit
fi
saved=
if [ "${1:-}" = --model ]; then
	saved=${2:?bench/here.sh --model FILE [BUILD_DIR]}
	shift 2
	# the scene the saved run measured (its `# scene` line)
	read -r _ _ SCENE COVERAGE < <(grep -m1 '^# scene ' "$saved" || echo "# scene '' 1")
	[ "$SCENE" = "''" ] && SCENE=
	grep -q '^# round ' "$saved" || { echo "$saved: no '# round' calibration lines (a run before c705e58)" >&2; exit 2; }
fi
dir=${1:-build-bench}
px=1024x768
scene=()
[ -n "${SCENE:-}" ] && scene=(--scene "$SCENE" --coverage "${COVERAGE:-1}")
model=()
for kv in ${SET:-}; do model+=(--set "$kv"); done
out=$(mktemp)
trap 'rm -f "$out"' EXIT
here_header
[ -n "$saved" ] && echo "# the model against $saved's measurements"
[ -n "${SET:-}" ] && echo "# SET=$SET (--set on both model runs)"
echo "# scene ${SCENE:-''} ${COVERAGE:-1}"
printf 'round\tN\talgorithm\tmeasured_s\there_s\tratio\tcalibrated_s\tratio\n'
simulate() { # ALG N [--set K=V ...]: the free-running makespan in seconds
	"$dir/cli/compsched" time -a "$1" -n "$2" -p $px --platform here "${scene[@]}" "${@:3}" "${model[@]}" |
		sed -n 's/^makespan: free running \([0-9.e+-]*\) s.*/\1/p'
}
# row ROUND N ALG MEASURED: the table's row, the model on the round's
# calibration (lat blend copy xchg a2a xlat, set by the caller)
row() {
	local sim cal
	sim=$(simulate "$3" "$2")
	cal=$(simulate "$3" "$2" --set "latency=$lat" --set "loopback_latency=$lat" \
		--set "blend_rate=$blend" --set "copy_rate=$copy" --set "loopback_by_ranks=$2:$xchg" \
		--set "loopback_alltoall_by_ranks=$2:$a2a" --set "loopback_latency_by_ranks=$2:$xlat")
	awk -v r="$1" -v n="$2" -v a="$3" -v m="$4" -v s="$sim" -v c="$cal" \
		'BEGIN {printf "%d\t%d\t%s\t%.6f\t%.6f\t%.2f\t%.6f\t%.2f\n", r, n, a, m, s, s / m, c, c / m}'
}
if [ -n "$saved" ]; then
	# each `# round` line holds the calibration of the rows after it
	while IFS= read -r line; do
		case $line in
		'# round '*)
			echo "$line"
			for kv in ${line#*: }; do
				v=${kv#*=}
				case $kv in
				latency=*) lat=$v ;; blend_rate=*) blend=$v ;; copy_rate=*) copy=$v ;;
				loopback_by_ranks=*) xchg=${v#*:} ;; loopback_alltoall_by_ranks=*) a2a=${v#*:} ;;
				loopback_latency_by_ranks=*) xlat=${v#*:} ;;
				esac
			done ;;
		[0-9]*)
			IFS=$'\t' read -r r n alg measured _ <<<"$line"
			row "$r" "$n" "$alg" "$measured" ;;
		esac
	done < <(sed -n '/^# round /p; /^[0-9][0-9]*	/p' "$saved") | tee "$out"
	summary "$out"
	exit
fi
for round in $(seq 1 "${ROUNDS:-3}"); do
	read -r lat _ blend _ _ _ copy all < <(here_calibrate_median "$dir" 2 $px "${CALIBRATIONS:-3}")
	for n in ${NS:-4 6 7 8}; do
		read -r _ _ _ xchg a2a xlat _ < <(here_calibrate_median "$dir" "$n" $px "${CALIBRATIONS:-3}")
		# the calibration the row's model takes, so that a later model can
		# be run against the same measurements (the summary skips it);
		# then B_blend_all on 2 ranks, which no field takes (the two
		# cores computing at once: BENCHMARKS.md, "Two kinds of round")
		printf '# round %d, N = %d: latency=%s blend_rate=%s copy_rate=%s loopback_by_ranks=%d:%s loopback_alltoall_by_ranks=%d:%s loopback_latency_by_ranks=%d:%s B_blend_all=%s\n' \
			"$round" "$n" "$lat" "$blend" "$copy" "$n" "$xchg" "$n" "$a2a" "$n" "$xlat" "$all"
		mpirun --oversubscribe -np "$n" "$dir/programs/mpi/compsched-mpi" bench -p $px \
			"${scene[@]}" --repeat "${REPEAT:-20}" ${ALGS:+-a "$ALGS"} |
			awk -v algs="${ALGS:-2-3-swap,binary-swap,radix-k,direct-send}" '
				BEGIN { n = split(algs, a, ","); for (i = 1; i <= n; i++) want[a[i]] = 1 }
				($1 in want) && $2 ~ /^[0-9.]+$/ {print $1, $2}' |
		while read -r alg measured; do row "$round" "$n" "$alg" "$measured"; done
	done
done | tee "$out"
summary "$out"
