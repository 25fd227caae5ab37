# The example renderer, built in the tree too (so -Werror and the sanitizers
# see it, and tests/test_mpi.c runs it); .ci/run builds it again from the
# installed files alone, with pkg-config, as a user would.
example_volume = executable('volume', 'volume.c',
  dependencies : [compsched_mpi_dep, compsched_diagram_dep, compsched_dep, mpi_dep, m_dep])
