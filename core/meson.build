# The core: the error helper, the containers, reading a stream whole, and
# the private tier's marks (core.h).  Below every other layer.
core_sources = files(
  'status.c',
  'util.c',
  'layout.c',
)
