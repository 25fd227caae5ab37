compsched_exe = executable('compsched', 'compsched.c', 'common.c', 'simulate.c', 'diagram.c', 'reproduce.c', 'reproduce_net.c', 'compare.c', 'time.c', 'gnuplot.c', 'output.c',
  dependencies : [compsched_dep, m_dep, dependency('threads')],
  install : true)
