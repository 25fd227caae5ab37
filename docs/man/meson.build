# The manual pages, written at build time from the programs' own --help
# (manpage.py), so that a page cannot drift from what the program says:
# tests/test_cli.c (every_command_has_help) holds each page to the help.
# The fields and presets come from the library, which a program is not
# relinked for (a shared library whose symbols did not change): each page
# depends on it too.
python3 = find_program('python3')
manpage = files('manpage.py')
# The programs run at build time, the sanitizer build's too: Open MPI's
# initialisation leaves blocks LeakSanitizer would fail compsched-mpi's
# --help on (not ours; the tests' mpi_env says the same).
man_env = environment()
man_env.set('ASAN_OPTIONS', 'detect_leaks=0')
man_pages = []
man_pages += custom_target('compsched.1', output : 'compsched.1',
  command : [python3, manpage, 'compsched', compsched_exe, meson.project_version(), '@OUTPUT@'],
  env : man_env, depends : libcompsched, install : true, install_dir : get_option('mandir') / 'man1', install_tag : 'man')
man_pages += custom_target('compsched-platform.5', output : 'compsched-platform.5',
  command : [python3, manpage, 'platform', compsched_exe, meson.project_version(), '@OUTPUT@'],
  env : man_env, depends : libcompsched, install : true, install_dir : get_option('mandir') / 'man5', install_tag : 'man')
if mpi_dep.found()
  man_pages += custom_target('compsched-mpi.1', output : 'compsched-mpi.1',
    command : [python3, manpage, 'compsched-mpi', compsched_mpi_exe, meson.project_version(),
               '@OUTPUT@'],
    env : man_env, depends : libcompsched, install : true, install_dir : get_option('mandir') / 'man1', install_tag : 'man')
endif
