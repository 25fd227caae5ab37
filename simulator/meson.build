simulator_sources = files(
  'layers.c',
  'bricks.c',
  'simulate.c',
  'bound.c',
  'npy.c',
)
