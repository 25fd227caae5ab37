project('compsched', 'c',
  version : '0.1.0',
  license : 'MIT',
  meson_version : '>= 1.0.0',
  default_options : [
    'c_std=c17',
    'warning_level=3',
    'buildtype=debugoptimized',
    'default_library=both',
  ])

cc = meson.get_compiler('c')
add_project_arguments(cc.get_supported_arguments([
    '-Wshadow', '-Wconversion', '-Wsign-conversion', '-Wstrict-prototypes',
    '-Wmissing-prototypes', '-Wformat=2', '-Wundef', '-D_POSIX_C_SOURCE=200809L',
  ]), language : 'c')
# The version the private tier's check names (core/core.h).
add_project_arguments('-DCS_VERSION="@0@"'.format(meson.project_version()), language : 'c')

# libFuzzer: everything built with coverage hooks, the harnesses linked
# with the fuzzer's main (tests/fuzz).
if get_option('fuzz').enabled()
  if cc.get_id() != 'clang'
    error('-Dfuzz=enabled needs clang (CC=clang meson setup ...)')
  endif
  add_project_arguments('-fsanitize=fuzzer-no-link', language : 'c')
endif

m_dep = cc.find_library('m', required : false)
# cJSON for the tests only: the library writes and reads JSON itself.
cjson_dep = dependency('libcjson', required : get_option('tests'))
png_dep = dependency('libpng')
cgraph_dep = dependency('libcgraph')
gvc_dep = dependency('libgvc')
check_dep = dependency('check', required : get_option('tests'))
mpi_dep = dependency('mpi', language : 'c', required : get_option('mpi'))
simgrid_dep = dependency('simgrid', version : '>= 3.32', required : get_option('simgrid'))
otf2_dep = dependency('otf2', required : get_option('otf2'))

inc = include_directories('include')
subdir('include/compsched')
subdir('core')
subdir('planner')
subdir('kernel')
subdir('simulator')
subdir('network')
lib_sources = [core_sources, planner_sources, kernel_sources, simulator_sources, network_sources]
lib_deps = [m_dep]
# The exported functions (the API and the private tier) are not meant to be
# interposed inside the library: calls among them bind locally and may be
# inlined, as they could when the private tier was hidden.
lib_args = ['-DCS_BUILDING_LIBRARY'] + cc.get_supported_arguments('-fno-semantic-interposition')
# The SimGrid module has one C++ file (simgrid/sg_comm.cpp: SimGrid's C API
# cannot pause a communication).
if simgrid_dep.found() and not add_languages('cpp', native : false, required : get_option('simgrid'))
  simgrid_dep = disabler()
endif
if simgrid_dep.found()
  # A module the library loads when asked for SimGrid, never a link
  # dependency: libsimgrid defines SMPI's MPI_* symbols (simgrid/engine.c).
  subdir('simgrid')
  lib_sources += files('network/sg.c', 'network/sg_run.c')
  lib_deps += cc.find_library('dl', required : false)
  lib_args += ['-DCS_HAVE_SIMGRID',
    '-DCS_SIMGRID_MODULE_INSTALLED="@0@"'.format(get_option('prefix') / get_option('libdir') / 'compsched' / 'compsched-simgrid.so'),
    '-DCS_SIMGRID_MODULE_BUILD="@0@"'.format(meson.project_build_root() / 'simgrid' / 'compsched-simgrid.so')]
endif

# Shared libraries carry the project's version (libcompsched.so.0 ->
# .so.0.1.0), except in a wheel: a wheel holds no symbolic links, so
# meson-python would bundle the .so.0.1.0 alone and the programs' NEEDED
# .so.0 would be missing; there the libraries are plain libNAME.so.
# The soname (soversion) names the ABI, apart from the project's version:
# abi/ holds each library's by soname and abi/check fails on any change but
# an addition until soversion moves (README, "ABI").
so_version = get_option('wheel') ? {} : {'version' : meson.project_version(), 'soversion' : '0'}
# The tools of a wheel land in the environment's bin, its libraries in
# purelib/.compsched.mesonpy.libs; meson-python takes the programs from the
# build tree, so the path between the two goes in as their build RPATH.
tool_rpath = ''
if get_option('wheel')
  tool_rpath = '$ORIGIN' / run_command(import('python').find_installation(), '-c',
    'import os, sysconfig; print(os.path.relpath(sysconfig.get_path("purelib"), sysconfig.get_path("scripts")))',
    check : true).stdout().strip() / '.compsched.mesonpy.libs'
endif

# libc and libm only: Graphviz and libpng are libcompsched-diagram's.  The
# version script sorts the exports into the API and the private tier.
version_script = meson.current_source_dir() / 'libcompsched.map'
libcompsched = library('compsched', lib_sources,
  include_directories : [inc, include_directories('core', 'planner', 'kernel', 'network')],
  dependencies : lib_deps,
  gnu_symbol_visibility : 'hidden',
  c_args : lib_args,
  link_args : ['-Wl,--version-script=' + version_script],
  link_depends : version_script,
  kwargs : so_version,
  install : true)

compsched_dep = declare_dependency(link_with : libcompsched, include_directories : inc)
# Tests of library-internal modules link the static library, where hidden
# symbols are still visible.
internal_dep = declare_dependency(link_with : libcompsched.get_static_lib(),
  include_directories : [inc, include_directories('core', 'planner', 'kernel', 'simulator', 'network')],
  dependencies : lib_deps)

pkg = import('pkgconfig')
pkg.generate(libcompsched,
  name : 'compsched',
  description : 'Image compositing schedules for sort-last parallel rendering',
  subdirs : [],
  libraries_private : [m_dep])

subdir('diagram')
otf2_helpers_dep = declare_dependency()
if otf2_dep.found()
  subdir('otf2')
endif
subdir('cli')
subdir('python')
if mpi_dep.found()
  subdir('mpi')
  subdir('programs/mpi')
  subdir('examples')
endif
# not in a wheel: meson-python has no place for {mandir}
if not get_option('wheel')
  subdir('docs/man')
endif
if check_dep.found()
  subdir('tests')
endif
if get_option('fuzz').enabled()
  subdir('tests/fuzz')
endif
subdir('bench')
