#!/usr/bin/env bash
# The MPI executor against MPI_Reduce_scatter (BENCHMARKS.md): for each N,
# one mpirun of `compsched-mpi bench`, which calibrates the model on the
# spot, then times 2-3 swap, binary swap (powers of two), radix-k and direct
# send and MPI_Reduce_scatter with a non-commutative over operator on the
# same images (full scene, 1024x768 rgba32f; COVERAGE=0.25 for one shared
# rectangle of a quarter of the image active), best of REPEAT each.
# Usage: bench/mpi.sh [BUILD_DIR]   (default build-bench, a release build)
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build-bench}
repeat=${REPEAT:-5}
if [ ! -d "$dir" ]; then
	meson setup "$dir" --buildtype=release >/dev/null
fi
meson compile -C "$dir" >/dev/null
exe="$dir/programs/mpi/compsched-mpi"
[ -x "$exe" ] || { echo "no $exe: install libopenmpi-dev openmpi-bin and reconfigure" >&2; exit 1; }
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl_vader_single_copy_mechanism=none

echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB"
echo "mpi: $(mpirun --version | head -1); commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
for n in ${NS:-4 6 7 8}; do
	echo
	mpirun --oversubscribe -np "$n" "$exe" bench -p 1024x768 --repeat "$repeat" \
		--coverage "${COVERAGE:-1}"
done
