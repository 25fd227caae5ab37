# libFuzzer harnesses (-Dfuzz=enabled, clang): the seed corpora are the
# folders beside them.  .ci/run runs each for 60 s.
foreach h : ['schedule', 'npy', 'platform']
  executable('fuzz-' + h, 'fuzz_' + h + '.c',
    dependencies : [compsched_dep],
    link_args : ['-fsanitize=fuzzer'])
endforeach
