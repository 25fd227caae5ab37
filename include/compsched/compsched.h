/* compsched: compositing schedules as data.  The umbrella header of
 * libcompsched; a program built with `pkg-config --cflags --libs compsched`
 * includes this.  The project's other libraries have their own headers and
 * .pc files: compsched/diagram.h (compsched-diagram: Graphviz diagrams and
 * PNG) and compsched/mpi.h (compsched-mpi). */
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
#include <compsched/traffic.h>
#include <compsched/network.h>
#include <compsched/layout.h>

#define COMPSCHED_VERSION "0.1.0"

#endif
