planner_sources = files(
  'util.c',
  'schedule.c',
  'planner.c',
  'validate.c',
  'json.c',
  'cost.c',
  'two_three_swap.c',
  'binary_swap.c',
  'reduced_binary_swap.c',
  'padded_binary_swap.c',
  'direct_send.c',
)
