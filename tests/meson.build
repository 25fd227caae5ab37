test_env = environment()
test_env.set('CS_SOURCE_DIR', meson.project_source_root())
test_env.set('COMPSCHED', compsched_exe.full_path())
test_env.set('CK_VERBOSITY', 'normal')

foreach t : ['planner', 'two_three_swap', 'binary_swap', 'reduced_binary_swap',
    'padded_binary_swap', 'direct_send', 'validate', 'json', 'cost', 'cli']
  exe = executable('test_' + t, 'test_' + t + '.c',
    dependencies : [compsched_dep, check_dep, cjson_dep])
  test(t, exe, env : test_env, timeout : 1200, is_parallel : true)
endforeach
