network_sources = files(
  'platform.c',
  'presets.c',
  'topology.c',
  'flow.c',
  'bound.c',
  'run.c',
  'programs.c',
  'choose.c',
  'sweep.c',
  'trace.c',
)
