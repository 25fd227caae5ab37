# compsched-mpi, the program (programs/ apart from the libraries, as zstd's
# programs/ from its lib/): public headers, libcompsched-mpi and the CLI
# helper library only.  A file a job (compsched_mpi.h says which).
compsched_mpi_exe = executable('compsched-mpi', 'main.c', 'job.c', 'calibrate.c', 'run.c', 'bench.c', 'trace.c',
  dependencies : [compsched_mpi_dep, cli_helpers_dep, compsched_dep, mpi_dep, m_dep],
  build_rpath : tool_rpath,
  install : true)
