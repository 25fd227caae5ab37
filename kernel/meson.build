# The compositing kernel: pixel formats and their conversions, the over
# step, run-length spans, the active-pixel rule, packing a message and
# executing one blend record.  Below the simulator, the MPI library and the
# network model, which all call it; it knows no windows, ranks or stages.
kernel_sources = files(
  'formats.c',
  'kernel.c',
)
