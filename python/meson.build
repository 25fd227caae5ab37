# The Python package (python/compsched), pure Python over the installed
# libcompsched.so through ctypes: installed where this Python looks for
# packages under the prefix (Debian: /usr/local/lib/python3.X/dist-packages
# for /usr/local; PREFIX/lib/python3.X/site-packages for a private prefix,
# which PYTHONPATH must name, as LD_LIBRARY_PATH names its libraries).
# The interpreter is the one Meson runs under (Debian's python3).
py = import('python').find_installation(required : false)
if py.found()
  pydir = run_command(py, '-c', '''
import sys, sysconfig
prefix = sys.argv[1]
if prefix == "/usr/local" and "posix_local" in sysconfig.get_scheme_names():
    print(sysconfig.get_path("purelib", "posix_local", vars={"base": "/usr"}))
else:
    print(sysconfig.get_path("purelib", "posix_prefix", vars={"base": prefix}))
''', get_option('prefix'), check : true).stdout().strip()
  install_data('compsched/__init__.py', 'compsched/_lib.py', install_dir : pydir / 'compsched')
  conf = configuration_data()
  conf.set('LIBRARY', get_option('prefix') / get_option('libdir') / 'libcompsched.so.0')
  conf.set('VERSION', meson.project_version())
  configure_file(input : 'compsched/_config.py.in', output : '_config.py', configuration : conf,
    install_dir : pydir / 'compsched')
endif
