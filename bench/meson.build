# Benchmarks are programs and scripts, never pass/fail tests.
executable('bench-blend-kernel', 'blend_kernel.c', dependencies : [internal_dep])
executable('bench-blend-sources', 'blend_sources.c', dependencies : [internal_dep])
executable('bench-blend-records', 'blend_records.c', dependencies : [internal_dep])
executable('bench-network', 'network.c', dependencies : [compsched_dep])
executable('bench-copy', 'copy.c', dependencies : [dependency('threads')])
executable('bench-program', 'program.c', dependencies : [compsched_dep])
if mpi_dep.found()
  executable('bench-mpi-progress', 'mpi_progress.c', dependencies : [mpi_dep])
  executable('bench-mpi-compute', 'mpi_compute.c', dependencies : [mpi_dep])
endif
