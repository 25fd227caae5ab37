# libcompsched-diagram (compsched/diagram.h): Graphviz diagrams of a
# schedule and PNG pictures, apart from libcompsched so that compositing
# loads neither Graphviz nor libpng.  On libcompsched.so: its API, and
# cs__fail from the private tier (core/core.h).
libcompsched_diagram = library('compsched-diagram', 'graphviz.c', 'png.c',
  include_directories : [inc, include_directories('../core')],
  dependencies : [compsched_dep, png_dep, cgraph_dep, gvc_dep],
  gnu_symbol_visibility : 'hidden',
  c_args : ['-DCS_BUILDING_LIBRARY'],
  kwargs : so_version,
  install : true)
compsched_diagram_dep = declare_dependency(link_with : libcompsched_diagram,
  include_directories : inc, dependencies : compsched_dep)

pkg.generate(libcompsched_diagram,
  name : 'compsched-diagram',
  description : 'compsched pictures: Graphviz diagrams of schedules, PNG images',
  requires : ['compsched'],
  requires_private : ['libcgraph', 'libgvc', 'libpng'])
