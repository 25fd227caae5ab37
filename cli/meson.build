compsched_exe = executable('compsched', 'compsched.c', 'output.c',
  dependencies : [compsched_dep],
  install : true)
