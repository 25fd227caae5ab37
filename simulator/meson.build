simulator_sources = files(
  'step.c',
  'layers.c',
  'simulate.c',
  'formats.c',
  'bound.c',
  'npy.c',
  'png.c',
)
