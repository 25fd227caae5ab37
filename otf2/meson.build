# OTF2 traces (Vampir, otf2-print) for --trace NAME.otf2: otf2.c is the
# only file including OTF2; the tools link this helper library when it is
# built and otherwise refuse a .otf2 trace name with one line.
otf2_helpers = static_library('compsched-otf2', 'otf2.c',
  dependencies : [otf2_dep, compsched_dep, m_dep])
otf2_helpers_dep = declare_dependency(link_with : otf2_helpers,
  include_directories : include_directories('.'), compile_args : ['-DCS_HAVE_OTF2'])
