/* compsched: the planner, one algorithm per file behind one interface.
 *
 * Ownership: cs_plan() hands the caller a new schedule in *out, to be
 * released with cs_schedule_free().  The params struct and the order array
 * it points to stay the caller's and are copied. */
#ifndef COMPSCHED_PLANNER_H
#define COMPSCHED_PLANNER_H

#include <compsched/schedule.h>

#ifdef __cplusplus
extern "C" {
#endif

struct cs_plan_params {
	const char *algorithm;  /* a name from cs_algorithm_name() */
	int32_t ranks;          /* N, 1..CS_MAX_RANKS */
	int64_t width, height;  /* P = width x height, 1..CS_MAX_PIXELS */
	const int32_t *order;   /* visibility order front to back, N ranks; NULL: 0..N-1 */
	/* radix-k only: the factors k1 x k2 x ... = N, one per round (nk of
	 * them); nk = 0 factors N near k_target (0: 8, both projects' default)
	 * by k_rule. */
	const int32_t *k;
	size_t nk;
	int32_t k_target;
	enum cs_k_rule k_rule;
};

/* Radix-k's factors of n (1..CS_MAX_RANKS) near `target` (>= 2) by `rule`
 * into k; returns their count (0 for n = 1, where IceT runs one round of
 * k = 1 and we run none; 0 too for a bad argument). */
CS_API size_t cs_radix_k_factors(int32_t n, int32_t target, enum cs_k_rule rule,
                                 int32_t k[CS_RADIX_K_MAX_FACTORS]);
/* "minigraphics" or "icet" (a static string; NULL for no rule), and back
 * (CS_EINVAL naming the two for another name). */
CS_API const char *cs_k_rule_name(enum cs_k_rule rule);
CS_API enum cs_status cs_k_rule_from_name(const char *name, enum cs_k_rule *rule,
                                          struct cs_err *err);

CS_API enum cs_status cs_plan(const struct cs_plan_params *params, cs_schedule **out,
                              struct cs_err *err);

/* An upper bound of what cs_plan() would build, without planning it:
 * messages, blend sources and bytes of memory (the records, the canonical
 * sort's copies, groups and tree).  For refusing a plan that would not fit
 * up front (the CLI's COMPSCHED_MAX_MEMORY).  CS_EINVAL or CS_EUNSUPPORTED
 * as cs_algorithm_supports(). */
struct cs_plan_size {
	int64_t messages, blend_sources, bytes;
};
CS_API enum cs_status cs_plan_size(const struct cs_plan_params *params, struct cs_plan_size *out,
                                   struct cs_err *err);

/* The algorithms, for listing: index 0..cs_algorithm_count()-1.  Names and
 * summaries are static strings. */
CS_API size_t cs_algorithm_count(void);
CS_API const char *cs_algorithm_name(size_t index);
CS_API const char *cs_algorithm_summary(size_t index);

/* CS_OK when `name` can plan N ranks; CS_EINVAL for an unknown name (the
 * known ones in err->msg) or N < 1, CS_ELIMIT for N > CS_MAX_RANKS,
 * CS_EUNSUPPORTED (with the alternatives in err->msg) when the algorithm
 * cannot take this N. */
CS_API enum cs_status cs_algorithm_supports(const char *name, int32_t ranks, struct cs_err *err);

#ifdef __cplusplus
}
#endif
#endif
