#!/usr/bin/env bash
# IceT against libcompsched-mpi (bench/icet.c), issue 14 item 4: dense and
# 25%-active 1024x768 rgba32f images at N = 4, 7, 8, best of 5 in two
# alternating rounds, ranks oversubscribed on this machine's cores.
#
#   bench/icet.sh [BUILD_DIR]        (default: build-bench, a release build)
#
# IceT comes from Debian's paraview packages (IceT 2.2.0 inside ParaView
# 5.11): they are downloaded with apt-get download and unpacked into
# $ICET_DIR (default /tmp/compsched-icet), never installed; only IceT's own
# libraries (libvtkIceTCore, libvtkIceTMPI: libc and libmpi) are used.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-bench}
icet=${ICET_DIR:-/tmp/compsched-icet}
if [ ! -f "$icet/x/usr/include/paraview-5.11/vtkicet/src/include/IceT.h" ]; then
	mkdir -p "$icet" && (cd "$icet" && apt-get download paraview paraview-dev >/dev/null 2>&1)
	rm -rf "$icet/x" && mkdir -p "$icet/x"
	for d in "$icet"/paraview*.deb; do dpkg -x "$d" "$icet/x"; done
fi
inc="$icet/x/usr/include/paraview-5.11/vtkicet/src/include"
lib="$icet/x/usr/lib/x86_64-linux-gnu"
cc -std=c17 -O2 -Wall -o "$build/bench/bench-icet" bench/icet.c -Iinclude -I"$inc" \
	$(pkg-config --cflags --libs ompi-c) -L"$build" -L"$build/mpi" -lcompsched-mpi -lcompsched \
	"$lib/libvtkIceTMPI-pv5.11.so.1" "$lib/libvtkIceTCore-pv5.11.so.1" -lm \
	-Wl,-rpath,"$PWD/$build:$PWD/$build/mpi:$lib"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl_vader_single_copy_mechanism=none
echo "commit $(git rev-parse --short HEAD); $(nproc) cores; $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
for active in 1 0.25; do
	for n in 4 7 8; do
		mpirun --oversubscribe -np "$n" "$build/bench/bench-icet" -p 1024x768 --active "$active" \
			--repeat "${REPEAT:-5}" --rounds "${ROUNDS:-2}"
	done
done
