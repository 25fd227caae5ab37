network_sources = files(
  'platform.c',
  'presets.c',
  'topology.c',
  'flow.c',
  'run.c',
  'choose.c',
)
