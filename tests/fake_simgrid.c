/* A SimGrid module as another compsched built it (for test_network's
 * simgrid_module_interface): the entries the library looks up, and an
 * interface stamp that is not this build's.  A library that called it
 * would take its cs_simgrid_run for one with today's arguments. */
#include <stdint.h>

__attribute__((visibility("default"))) uint64_t cs_simgrid_interface(void);
__attribute__((visibility("default"))) int cs_simgrid_run(void);

uint64_t cs_simgrid_interface(void) { return 0; }
int cs_simgrid_run(void) { return -1; }
