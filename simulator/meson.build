simulator_sources = files(
  'step.c',
  'layers.c',
  'bricks.c',
  'simulate.c',
  'formats.c',
  'bound.c',
  'npy.c',
  'png.c',
)
