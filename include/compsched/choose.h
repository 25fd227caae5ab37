/* compsched: choosing an algorithm, "-a auto" (planner/choose.c; the
 * platform-timed variant, cs_plan_auto_on(), is in network.h).
 *
 * Ownership: the params and net structs stay the caller's; *out is a new
 * schedule the caller frees with cs_schedule_free(); `why` is the caller's
 * storage (a struct cs_choice is some 30 KiB: keep it off small stacks). */
#ifndef COMPSCHED_CHOOSE_H
#define COMPSCHED_CHOOSE_H

#include <stdbool.h>

#include <compsched/cost.h>
#include <compsched/planner.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Choosing an algorithm ("-a auto"): plan every algorithm that takes N,
 * radix-k once per distinct factor list its two rules (planner.h, enum
 * cs_k_rule) give for targets 2..64, and keep the one with the lowest
 * T_comp of equation 10 under net; ties go to the earlier candidate (the
 * algorithm table's order, radix-k by target, then rule).  Candidates
 * whose schedule would hold more than CS_CHOOSE_MESSAGE_LIMIT messages (direct send and radix-k with large
 * rounds at big N) are listed as skipped instead of planned.
 *
 * params->algorithm is ignored; its k and nk are too.  On success *out is a
 * new schedule the caller frees with cs_schedule_free().  `why`, when not
 * NULL, is the caller's and receives every candidate, fastest first, then
 * (on a platform) the untimed and pruned ones by their bound, the skipped
 * ones last. */
#define CS_CHOOSE_MAX 96
#define CS_CHOOSE_MESSAGE_LIMIT ((int64_t)1 << 24)
/* On a platform (cs_plan_auto_on), candidates of more messages than this
 * are not timed by the flow engine but given their lower bound (untimed),
 * and a candidate whose lower bound is above the best time found is not
 * timed at all (pruned): the engine's cost at 65536 ranks (BENCHMARKS.md)
 * would otherwise be minutes a candidate. */
#define CS_CHOOSE_TIME_LIMIT ((int64_t)1 << 22)

struct cs_candidate {
	const char *algorithm;  /* static name from the algorithm table */
	int32_t k[CS_RADIX_K_MAX_FACTORS]; /* radix-k's factors, nk of them (0 otherwise) */
	size_t nk;
	bool skipped;           /* too many messages to plan: see messages */
	int64_t messages;       /* planned, or the estimate for a skipped one */
	int32_t stages;
	int64_t nsendrecv, psendrecv, pblend, pixels_moved; /* equation 9, pixels */
	struct cs_prediction predicted;
	double simulated;       /* seconds on a modeled network (cs_plan_auto_on), else 0 */
	/* cs_plan_auto_on only: the lower bound on .simulated (cs_time_bound_plan),
	 * and why a candidate has no .simulated: its bound above the best
	 * time found (pruned: not planned either, so no equation 10), or more
	 * than CS_CHOOSE_TIME_LIMIT messages or a timing that reached the
	 * options' max_visits (untimed: planned, not timed) */
	double bound;
	bool pruned, untimed;
};
struct cs_choice {
	bool by_simulation;     /* ranked by .simulated (cs_plan_auto_on), not equation 10 */
	size_t count;
	struct cs_candidate c[CS_CHOOSE_MAX];
};

CS_API enum cs_status cs_plan_auto(const struct cs_plan_params *params, const struct cs_net *net,
                                   struct cs_choice *why, cs_schedule **out, struct cs_err *err);

#ifdef __cplusplus
}
#endif
#endif
