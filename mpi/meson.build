# libcompsched-mpi (compsched/mpi.h): the compositor a renderer links.  On
# libcompsched.so: its API, and the compositing kernel (kernel/kernel.h)
# through the private tier (core/core.h), whose revision cs_mpi_create
# checks; no copy of libcompsched inside.  It exports the cs_mpi_
# functions only.
libcompsched_mpi = library('compsched-mpi', 'compositor.c', 'calibrate.c',
  include_directories : include_directories('../core', '../kernel'),
  dependencies : [compsched_dep, mpi_dep, m_dep],
  gnu_symbol_visibility : 'hidden',
  c_args : ['-DCS_BUILDING_MPI_LIBRARY'],
  kwargs : so_version,
  install : true)
install_headers('../include/compsched/mpi.h', subdir : 'compsched')
compsched_mpi_dep = declare_dependency(link_with : libcompsched_mpi, include_directories : inc,
  dependencies : [compsched_dep, mpi_dep])

pkg.generate(libcompsched_mpi,
  name : 'compsched-mpi',
  description : 'compsched schedules composited on MPI ranks: the library a renderer links',
  requires : ['compsched', 'ompi-c'],
  libraries_private : [m_dep])
