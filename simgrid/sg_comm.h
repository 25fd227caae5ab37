/* Pausable communications for engine.c (sg_comm.cpp): C++ behind a C face,
 * private to the SimGrid module.  A comm is owned by whoever started it
 * and freed with cs__sg_comm_free() once waited on. */
#ifndef COMPSCHED_SG_COMM_H
#define COMPSCHED_SG_COMM_H

#include <simgrid/forward.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct cs__sg_comm cs__sg_comm;
/* A transfer of `bytes` from one host to another, started now. */
cs__sg_comm *cs__sg_comm_start(sg_host_t from, sg_host_t to, double bytes);
/* Block the calling actor until it has ended. */
void cs__sg_comm_wait(cs__sg_comm *c);
/* Out of the bandwidth sharing from now, and back. */
void cs__sg_comm_suspend(cs__sg_comm *c);
void cs__sg_comm_resume(cs__sg_comm *c);
void cs__sg_comm_free(cs__sg_comm *c);

#ifdef __cplusplus
}
#endif

#endif
