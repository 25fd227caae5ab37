install_headers('compsched.h', 'status.h', 'schedule.h', 'planner.h', 'json.h', 'cost.h', 'choose.h', 'simulate.h', 'traffic.h', 'image.h', 'diagram.h', 'network.h', 'layout.h',
  subdir : 'compsched')
