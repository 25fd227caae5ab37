simulator_sources = files(
  'layers.c',
  'bricks.c',
  'simulate.c',
  'traffic.c',
  'bound.c',
  'npy.c',
)
