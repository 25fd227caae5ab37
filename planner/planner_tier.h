/* What the planner offers the layers above it (the simulator, the network
 * model) beyond its public headers: streamed plans, -a auto with another
 * yardstick, a schedule's hash, equation 10's check, the final pieces by
 * rank.  Not installed; the schedule's struct stays the planner's own
 * (internal.h). */
#ifndef COMPSCHED_PLANNER_TIER_H
#define COMPSCHED_PLANNER_TIER_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <compsched/planner.h>
#include <compsched/schedule.h>

#include "core.h"

/* cs_plan_auto() with another yardstick: score() sets c->simulated from
 * the candidate's schedule (network/choose.c times it on a platform), and
 * the candidates rank by it; equation 10 is still filled in. */
struct cs_candidate;
struct cs_choice;
struct cs_net;
typedef enum cs_status (*cs__score_fn)(void *ctx, const cs_schedule *s,
                                       struct cs_candidate *c, struct cs_err *err);
/* A lower bound on score's .simulated for the candidate p would plan,
 * without its schedule, into *bound. */
typedef enum cs_status (*cs__bound_fn)(void *ctx, const struct cs_plan_params *p, double *bound,
                                       struct cs_err *err);
/* With bound (not NULL): candidates bounded first, then timed from the
 * lowest bound up; those above the best time found are pruned, those above
 * CS_CHOOSE_TIME_LIMIT messages left untimed, and a candidate whose
 * schedule is one already timed (a power of two makes binary swap of five
 * algorithms) takes that one's time. */
enum cs_status cs__plan_auto_scored(const struct cs_plan_params *params, const struct cs_net *net,
                                    cs__score_fn score, cs__bound_fn bound, void *ctx,
                                    struct cs_choice *why, cs_schedule **out,
                                    struct cs_err *err);
/* The records of a whole schedule (stages, messages, blends, final
 * pieces) hashed (FNV-1a): equal hashes are, short of a 64-bit collision,
 * equal schedules. */
uint64_t cs__schedule_hash(const cs_schedule *s);

/* Equation 10's parameters: a latency >= 0, the rates and sizes positive
 * (NaN fails every comparison, so it is refused too); cost.c. */
struct cs_net;
enum cs_status cs__check_net(const struct cs_net *net, struct cs_err *err);

/* How the schedule was made, to be completed by the layer that chose it
 * (network/choose.c records the platform and the engine). */
struct cs_parameters *cs__schedule_parameters_edit(cs_schedule *s);

/* The final pieces of `rank` in a whole schedule: *count positions into
 * cs_schedule_final()'s array, in begin order (the index program.c builds
 * with the rank programs); NULL and 0 for a slice or an out-of-range rank. */
const size_t *cs__schedule_final_of(const cs_schedule *s, int32_t rank, size_t *count);

/* Where a streamed plan's messages and blends go, one at a time, instead
 * of into the schedule: for what needs only to see each record once (the
 * network model's lower bound, network/bound.c), at sizes whose schedule
 * would not fit (direct send's N^2 messages at N = 65536 are 100 GB). */
struct cs__plan_sink {
	void *ctx;
	void (*message)(void *ctx, int32_t stage, int32_t src, int32_t dst, int64_t begin, int64_t end);
	void (*blend)(void *ctx, int32_t stage, int32_t rank, int64_t begin, int64_t end,
	              uint32_t nsources);
	/* A whole direct-send round (cs__direct_send_round's arguments) at
	 * once, which a sink can take in O(k) where its k^2 messages would
	 * cost k^2; NULL: the round comes as its messages and blends. */
	void (*round)(void *ctx, int32_t stage, uint32_t k, const int32_t *owner,
	              const struct cs_range *parts, const int32_t *layers);
};
/* cs_plan() with the records streamed: the schedule returned (the caller
 * frees it) holds the header, its stage count, the groups, the tree and
 * the final pieces, and no messages, blends or rank programs.  Records come
 * in the algorithm's own order, uncanonicalized: a message's range may come
 * in several records, as the validator allows. */
enum cs_status cs__plan_stream(const struct cs_plan_params *p, const struct cs__plan_sink *sink,
                               cs_schedule **out, struct cs_err *err);

/* floor(log2 n) for n >= 1. */
static inline int32_t cs__log2_floor(int64_t n)
{
	int32_t k = 0;
	while (n > 1) {
		n >>= 1;
		k++;
	}
	return k;
}

/* ceil(log2 n) for n >= 1: the depth of a binary tree over n leaves. */
static inline int32_t cs__log2_ceil(int64_t n)
{
	return cs__log2_floor(n) + ((n & (n - 1)) != 0);
}

#endif
