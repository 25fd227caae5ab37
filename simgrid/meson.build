# The SimGrid engine: the only code that includes SimGrid's headers, a
# module loaded at run time (see engine.c for why it is not linked in).
simgrid_module = shared_module('compsched-simgrid', 'engine.c', 'sg_comm.cpp',
  name_prefix : '',
  include_directories : [inc, include_directories('../core', '../planner', '../network')],
  dependencies : simgrid_dep,
  gnu_symbol_visibility : 'hidden',
  install : true,
  install_dir : get_option('libdir') / 'compsched')
