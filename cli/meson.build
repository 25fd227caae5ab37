# The helpers both programs share (cli.h, output.h): one static library,
# so that no program compiles another's files.  Public headers only.
cli_helpers = static_library('compsched-cli', 'common.c', 'output.c', 'scene.c', 'gnuplot.c', 'gantt.c', 'trace.c',
  dependencies : [otf2_helpers_dep, compsched_dep, m_dep])
cli_helpers_dep = declare_dependency(link_with : cli_helpers, dependencies : otf2_helpers_dep,
  include_directories : include_directories('.'))

compsched_exe = executable('compsched', 'compsched.c', 'plan.c', 'validate.c', 'cost.c', 'sweep.c', 'simulate.c', 'diagram.c', 'reproduce.c', 'reproduce_net.c', 'compare.c', 'time.c', 'traffic.c',
  dependencies : [cli_helpers_dep, compsched_diagram_dep, compsched_dep, m_dep, dependency('threads')],
  build_rpath : tool_rpath,
  install : true)
