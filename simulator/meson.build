simulator_sources = files(
  'step.c',
  'layers.c',
  'simulate.c',
  'npy.c',
  'png.c',
)
