compsched_exe = executable('compsched', 'compsched.c', 'simulate.c', 'diagram.c', 'output.c',
  dependencies : [compsched_dep],
  install : true)
