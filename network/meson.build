network_sources = files(
  'platform.c',
  'presets.c',
  'topology.c',
  'flow.c',
  'bound.c',
  'run.c',
  'choose.c',
  'sweep.c',
)
