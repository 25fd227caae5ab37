test_env = environment()
test_env.set('CS_SOURCE_DIR', meson.project_source_root())
test_env.set('COMPSCHED', compsched_exe.full_path())
test_env.set('CK_VERBOSITY', 'normal')
test_env.set('COMPSCHED_MAN', meson.project_build_root() / 'docs' / 'man')
# OTF2 traces: written when the build has OTF2, read back by otf2-print
if otf2_dep.found()
  test_env.set('CS_HAVE_OTF2', '1')
  otf2_print = find_program('otf2-print', required : false)
  if otf2_print.found()
    test_env.set('OTF2_PRINT', otf2_print.full_path())
  endif
endif
if simgrid_dep.found()
  # this build's module, not one an earlier `meson install` left in the
  # prefix (the sanitizer build must not load an uninstrumented one)
  test_env.set('CS_SIMGRID_MODULE', simgrid_module.full_path())
  fake_simgrid = shared_module('fake-simgrid', 'fake_simgrid.c')
  test_env.set('CS_FAKE_SIMGRID_MODULE', fake_simgrid.full_path())
endif

test_deps = [compsched_dep, check_dep, cjson_dep]

# `meson test --setup=valgrind`: every test under memcheck, definite leaks
# and memory errors failing it.  Check runs tests in-process (CK_FORK=no) so
# valgrind sees one process per test; the every-N sweeps take every 64th N.
valgrind = find_program('valgrind', required : false)
if valgrind.found()
  add_test_setup('valgrind',
    exe_wrapper : [valgrind, '--quiet', '--error-exitcode=1', '--leak-check=full',
                   '--errors-for-leak-kinds=definite', '--show-leak-kinds=definite',
                   '--suppressions=' + (meson.current_source_dir() / 'valgrind.supp')],
    env : ['CK_FORK=no', 'CS_SWEEP_STRIDE=64'],
    # SimGrid's C++ runtime, in the child each SimGrid timing forks, is
    # not ours to check; the sanitizer run covers our side of it.  The
    # library's MPI tests are mpirun itself starting the ranks, which the
    # wrapper would put under memcheck instead of them; the sanitizer run
    # covers the ranks
    exclude_suites : ['simgrid', 'mpi-api'],
    timeout_multiplier : 20)
endif

# The planner's algorithm table (planner.c), in its order; the tests split
# by algorithm take their names from here.
algorithms = ['2-3-swap', 'binary-swap', 'reduced-binary-swap', 'padded-binary-swap',
              'direct-send', 'radix-k', 'tree', 'telescoping-binary-swap', '234-swap']

# One file per module.  The planner's every-N sweep is split by algorithm
# and image size so the longest test runs on every core.
exe = executable('test_planner', 'test_planner.c', dependencies : test_deps)
test('planner-api', exe, args : ['api'], env : test_env)
foreach alg : algorithms
  foreach size : ['0', '1', '2']
    test('planner-' + alg + '-' + ['1024x1024', '1000', '7'][size.to_int()], exe,
      args : ['every-n', alg, size], env : test_env, timeout : 1200, is_parallel : true,
      priority : alg == 'direct-send' ? 10 : 0)
  endforeach
endforeach

foreach t : ['two_three_swap', 'binary_swap', 'reduced_binary_swap', 'padded_binary_swap',
             'direct_send', 'radix_k', 'tree', 'telescoping', 'two_three_four_swap', 'choose', 'mutate', 'program', 'validate', 'json', 'cost', 'cli']
  exe = executable('test_' + t, 'test_' + t + '.c', dependencies : test_deps)
  test(t, exe, env : test_env, timeout : 600, is_parallel : true)
endforeach

exe = executable('test_status', 'test_status.c', dependencies : [internal_dep, check_dep])
test('status', exe, env : test_env, timeout : 60, is_parallel : true)

exe = executable('test_kernel', 'test_kernel.c', dependencies : [internal_dep, check_dep])
test('kernel', exe, env : test_env, timeout : 600, is_parallel : true)

exe = executable('test_bricks', 'test_bricks.c', dependencies : [internal_dep, check_dep])
test('bricks', exe, env : test_env, timeout : 600, is_parallel : true)

# SimGrid's route check calls the library's SimGrid plumbing, built only with it
exe = executable('test_network', 'test_network.c', dependencies : [internal_dep, check_dep],
  c_args : simgrid_dep.found() ? ['-DCS_TEST_SIMGRID'] : [])
test('network', exe, env : test_env, timeout : 900, is_parallel : true)
# The flow engine against SimGrid (it says it skips in a build without it).
test('network-simgrid', exe, args : ['simgrid'], env : test_env, timeout : 1200,
  is_parallel : true, suite : 'simgrid')

# with SimGrid built, its trace test runs (and fails if the engine is missing)
exe = executable('test_trace', 'test_trace.c', dependencies : test_deps,
  c_args : simgrid_dep.found() ? ['-DCS_TEST_SIMGRID'] : [])
test('trace', exe, env : test_env, timeout : 600, is_parallel : true)

exe = executable('test_traffic', 'test_traffic.c', dependencies : test_deps)
test('traffic', exe, env : test_env, timeout : 900, is_parallel : true)

# The rebuilt engine against the old one's table (tests/network/golden.tsv).
exe = executable('test_network_golden', 'test_network_golden.c', dependencies : test_deps)
test('network-golden', exe, env : test_env, timeout : 3000, is_parallel : true)

exe = executable('test_simulate', 'test_simulate.c', dependencies : test_deps)
test('simulate', exe, env : test_env, timeout : 1200, is_parallel : true)
foreach alg : algorithms
  foreach size : ['small', 'large', 'edges', 'every']
    test('simulate-' + alg + '-' + size, exe, args : [alg, size], env : test_env,
      timeout : 1200, is_parallel : true, priority : alg == 'direct-send' ? 5 : 0)
  endforeach
endforeach

# What each installed library exports and needs (nm, readelf).
libraries_env = test_env
libraries_env.set('LIBCOMPSCHED', libcompsched.get_shared_lib().full_path())
libraries_env.set('LIBCOMPSCHED_DIAGRAM', libcompsched_diagram.get_shared_lib().full_path())
libraries = ['compsched', 'diagram']
if simgrid_dep.found()
  libraries += 'simgrid'
endif
if mpi_dep.found()
  libraries_env.set('LIBCOMPSCHED_MPI', libcompsched_mpi.get_shared_lib().full_path())
  libraries += 'mpi'
endif
exe = executable('test_libraries', 'test_libraries.c', dependencies : test_deps)
foreach l : libraries
  test('libraries-' + l, exe, args : [l], env : libraries_env, timeout : 60, is_parallel : true)
endforeach

exe = executable('test_layers', 'test_layers.c', dependencies : test_deps + [compsched_diagram_dep])
test('layers', exe, env : test_env, timeout : 600, is_parallel : true)

exe = executable('test_diagram', 'test_diagram.c', dependencies : test_deps + [compsched_diagram_dep, cgraph_dep])
test('diagram', exe, env : test_env, timeout : 600, is_parallel : true)

# compsched-mpi under mpirun (Open MPI; root needs its two opt-in variables,
# and containers usually forbid the cross-memory attach of its shared-memory
# transport, so that is switched off).
mpirun = find_program('mpirun', required : false)
if mpi_dep.found() and mpirun.found()
  mpi_env = test_env
  mpi_env.set('MPIRUN', mpirun.full_path())
  mpi_env.set('COMPSCHED_MPI', compsched_mpi_exe.full_path())
  mpi_env.set('EXAMPLE_VOLUME', example_volume.full_path())
  # another revision's cs__private_abi, preloaded to drive the mismatch
  abi_skew = shared_module('abi-skew', 'abi_skew.c',
    link_args : ['-Wl,--version-script=' + meson.current_source_dir() / 'abi_skew.map'],
    link_depends : 'abi_skew.map')
  mpi_env.set('ABI_SKEW', abi_skew.full_path())
  mpi_env.set('OMPI_ALLOW_RUN_AS_ROOT', '1')
  mpi_env.set('OMPI_ALLOW_RUN_AS_ROOT_CONFIRM', '1')
  mpi_env.set('OMPI_MCA_btl_vader_single_copy_mechanism', 'none')
  mpi_env.set('OMPI_MCA_rmaps_base_oversubscribe', '1')
  # Under AddressSanitizer, Open MPI's dlopen'ed components leave blocks that
  # LeakSanitizer reports with unknown or wrong frames (no frame pointers),
  # so no suppression can name them: leak checking is off for these tests
  # only; memory errors and undefined behaviour still abort them.
  mpi_env.set('ASAN_OPTIONS', 'detect_leaks=0:abort_on_error=1')
  # libcompsched-mpi's API: the suite runs on every rank of one mpirun, at
  # each N the issue asks for; --timeout ends ranks left waiting by a
  # failure on another.
  exe = executable('test_mpi_api', 'test_mpi_api.c', dependencies : test_deps + [compsched_mpi_dep])
  # (37: a failure in the middle of a larger communicator, oversubscribed)
  foreach n : [1, 2, 3, 4, 5, 7, 8, 37]
    test('mpi-api-@0@'.format(n), mpirun,
      args : ['--timeout', '1000', '-np', n.to_string(), exe],
      env : mpi_env, timeout : 1200, is_parallel : false, suite : ['mpi', 'mpi-api'])
  endforeach
  exe = executable('test_mpi', 'test_mpi.c', dependencies : test_deps,
    include_directories : include_directories('../core'))
  foreach alg : algorithms + ['variants']
    test('mpi-' + alg, exe, args : [alg], env : mpi_env, timeout : 1200, is_parallel : false,
      suite : 'mpi')
  endforeach
endif
