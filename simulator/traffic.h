/* The simulator's side of a traffic (compsched/traffic.h): the layout of
 * links and records a schedule gives, and what a window's pass adds. */
#ifndef CS_SIMULATOR_TRAFFIC_H
#define CS_SIMULATOR_TRAFFIC_H

#include <compsched/traffic.h>

#include "kernel.h"

struct cs_traffic {
	int32_t ranks, stages;
	size_t bpp;
	int32_t *order; /* the schedule's visibility order, NULL when identity */
	struct cs_link_traffic *link;
	/* its links' pixels, every pixel active (each link's own sits in its
	 * bytes from the layout until it is counted or read) */
	int64_t dense;
	size_t nlinks;
	struct cs_blend_traffic *blend;
	size_t nblends;
	size_t *link_off, *blend_off; /* stages + 1 each */
	/* while computing: by message (stage's offset + its position in the
	 * stage's array) its link, and the window (index + 1) whose piece of
	 * it ended in a run reaching the window's end */
	size_t *msg_off, *msg_link;
	uint64_t *open;
	/* by message, the window (index + 1) whose piece of it began with the
	 * run the window before ended with; by stage and rank ((stage - 1) x
	 * ranks + rank), the window (index + 1) whose held runs before the
	 * stage's blends reached its end: a record's runs across a window's
	 * edge are counted once (the simulator's record_runs) */
	uint64_t *cont, *own_open;
	/* by record, beside blend: the runs of its sources in its range
	 * (cs_traffic_blend_runs; -1 read from a file that has none).  Last:
	 * the struct is opaque, but libabigail reads its layout and takes a
	 * member moved for an ABI change */
	int64_t *blend_runs;
};

/* The links and records of s, every count zero. */
enum cs_status cs__traffic_layout(const cs_schedule *s, size_t bpp, bool counting, cs_traffic **out,
                                  struct cs_err *err);

/* Window `win` (0, 1, ...) of [w0, w1) sent message `pos` of `stage` as
 * the `nruns` runs `runs` (window offsets) clipped to [b, e) of the
 * message [mb, me), `active` pixels: a run its piece in the window before
 * ended at the boundary and this one starts at is one run on the wire (the
 * MPI compositor holds whole images, not windows). */
static inline void cs__traffic_piece(cs_traffic *t, int32_t stage, size_t pos, uint64_t win,
                                     int64_t w0, int64_t w1, int64_t b, int64_t e, int64_t mb,
                                     int64_t me, const struct cs_run *runs, size_t nruns,
                                     int64_t active)
{
	const size_t g = t->msg_off[stage - 1] + pos;
	struct cs_link_traffic *L = &t->link[t->msg_link[g]];
	int64_t nr = (int64_t)nruns;
	if (nruns && b == w0 && b > mb && runs[0].b == 0 && t->open[g] == win) {
		nr--;
		t->cont[g] = win + 1;
	}
	if (nruns && e == w1 && e < me && (int64_t)runs[nruns - 1].e == w1 - w0)
		t->open[g] = win + 1;
	L->runs += nr;
	L->pixels += active;
}

/* Every link's bytes from its runs and pixels; the scratch freed. */
void cs__traffic_finish(cs_traffic *t);

#endif
