/* The one thing engine.c needs of SimGrid that its C API (3.32) lacks: a
 * communication that can be paused.  sg_actor_suspend() of an actor blocked
 * in sg_host_sendto() leaves its transfer running (tried here: the rank
 * programs' paused flows ended as if never paused), while s4u's Activity::suspend() takes the transfer's action out of the
 * max-min sharing until Activity::resume().  So a message's flow is an s4u
 * Comm started here and held by its handle, waited on by the flow's actor;
 * the rest of the module stays C. */
#include <cstdint>

#include <simgrid/s4u/Comm.hpp>
#include <simgrid/s4u/Host.hpp>

#include "sg_comm.h"

struct cs__sg_comm {
	simgrid::s4u::CommPtr c;
};

cs__sg_comm *cs__sg_comm_start(sg_host_t from, sg_host_t to, double bytes)
{
	/* the byte count as sg_host_sendto() converts it */
	return new cs__sg_comm{simgrid::s4u::Comm::sendto_async(from, to, static_cast<uint64_t>(bytes))};
}

void cs__sg_comm_wait(cs__sg_comm *c) { c->c->wait(); }

void cs__sg_comm_suspend(cs__sg_comm *c) { c->c->suspend(); }

void cs__sg_comm_resume(cs__sg_comm *c) { c->c->resume(); }

void cs__sg_comm_free(cs__sg_comm *c) { delete c; }
