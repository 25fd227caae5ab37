/* compsched: compositing schedules as data.  The umbrella header; a program
 * built with `pkg-config --cflags --libs compsched` includes this. */
#ifndef COMPSCHED_H
#define COMPSCHED_H

#include <compsched/status.h>
#include <compsched/schedule.h>
#include <compsched/planner.h>
#include <compsched/json.h>
#include <compsched/cost.h>
#include <compsched/choose.h>
#include <compsched/simulate.h>
#include <compsched/image.h>
#include <compsched/diagram.h>
#include <compsched/network.h>

#define COMPSCHED_VERSION "0.1.0"

#endif
