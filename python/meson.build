# The Python package (python/compsched), pure Python over the installed
# libcompsched.so through ctypes: installed where this Python looks for
# packages under the prefix (Debian: /usr/local/lib/python3.X/dist-packages
# for /usr/local; PREFIX/lib/python3.X/site-packages for a private prefix,
# which PYTHONPATH must name, as LD_LIBRARY_PATH names its libraries).
# The interpreter is the one Meson runs under (Debian's python3).
py = import('python').find_installation(required : false)
if py.found()
  pkg_files = files('compsched/__init__.py', 'compsched/_lib.py')
  conf = configuration_data()
  conf.set('VERSION', meson.project_version())
  if get_option('wheel')
    # pip install . (pyproject.toml, meson-python): the package goes where
    # the wheel's purelib is, and meson-python bundles the shared libraries
    # of {libdir} in .compsched.mesonpy.libs beside it; _lib.py takes a
    # relative path from the package's own directory.
    conf.set('LIBDIR', '../.compsched.mesonpy.libs')
    conf.set('SUFFIX', '.so')
    py.install_sources(pkg_files, subdir : 'compsched', pure : true)
    pydir = py.get_install_dir(subdir : 'compsched', pure : true)
  else
    pydir = run_command(py, '-c', '''
import sys, sysconfig
prefix = sys.argv[1]
if prefix == "/usr/local" and "posix_local" in sysconfig.get_scheme_names():
    print(sysconfig.get_path("purelib", "posix_local", vars={"base": "/usr"}))
else:
    print(sysconfig.get_path("purelib", "posix_prefix", vars={"base": prefix}))
''', get_option('prefix'), check : true).stdout().strip() / 'compsched'
    conf.set('LIBDIR', get_option('prefix') / get_option('libdir'))
    conf.set('SUFFIX', '.so.0')
    install_data(pkg_files, install_dir : pydir, install_tag : 'python-runtime')
  endif
  configure_file(input : 'compsched/_config.py.in', output : '_config.py', configuration : conf,
    install_dir : pydir, install_tag : 'python-runtime')
endif
