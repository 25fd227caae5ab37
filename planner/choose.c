/* cs_plan_auto(): the algorithm a user would pick from the paper's cost
 * model.  Section 4.1's T_comp (equation 10) is the yardstick because it
 * is what the paper compares algorithms by; it has no contention term, so
 * on a congested network it favours direct send more than measurements do
 * (REPRODUCTION.md, Figure 6), and --explain shows every candidate so the
 * user can see how close the others came.
 *
 * Radix-k's factors are the free parameter: we try both rules' lists
 * (miniGraphics' and IceT's, radix_k.c) for every target 2..64 (both
 * projects expose the same knob as a target k), which covers one round per
 * prime power and the usual 4, 8, 16, 32 choices without enumerating every
 * factorisation; a list both rules give is one candidate. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <compsched/choose.h>

#include "internal.h"

static bool same_factors(const struct cs_candidate *a, const int32_t *k, size_t nk)
{
	return a->nk == nk && memcmp(a->k, k, nk * sizeof *k) == 0;
}

/* Messages the schedule would hold, from the algorithm's own bound
 * (cs_plan_size(): direct send's and radix-k's are exact, the log-depth
 * algorithms' stay near N log N). */
static int64_t estimate(const char *alg, int32_t n, const int32_t *k, size_t nk)
{
	struct cs_plan_params p = {.algorithm = alg, .ranks = n, .width = 1, .height = 1,
	                           .k = nk ? k : NULL, .nk = nk};
	struct cs_plan_size z;
	return cs_plan_size(&p, &z, NULL) == CS_OK ? z.messages : INT64_MAX;
}

/* One more candidate, unless the algorithm is there with these factors
 * already (radix-k's lists repeat across targets and rules) or the list is
 * full. */
static void add_candidate(struct cs_choice *w, const char *name, int32_t n, const int32_t *k,
                          size_t nk)
{
	for (size_t j = 0; j < w->count; j++)
		if (w->c[j].algorithm == name && same_factors(&w->c[j], k, nk))
			return;
	if (w->count == CS_CHOOSE_MAX)
		return;
	struct cs_candidate *c = &w->c[w->count++];
	memset(c, 0, sizeof *c);
	c->algorithm = name;
	if (nk)
		memcpy(c->k, k, nk * sizeof *k);
	c->nk = nk;
	c->messages = estimate(name, n, k, nk);
	c->skipped = c->messages > CS_CHOOSE_MESSAGE_LIMIT;
}

static size_t candidates(int32_t n, struct cs_choice *w)
{
	w->count = 0;
	w->by_simulation = false;
	for (size_t i = 0; i < cs_algorithm_count(); i++) {
		const char *name = cs_algorithm_name(i);
		if (cs_algorithm_supports(name, n, NULL) != CS_OK)
			continue;
		if (strcmp(name, "radix-k") != 0) {
			add_candidate(w, name, n, NULL, 0);
			continue;
		}
		/* by target, then rule: the order ties are broken in */
		for (int32_t target = 2; target <= 64; target++)
			for (int rule = 0; rule < CS_K_RULE_COUNT; rule++) {
				int32_t k[CS_RADIX_K_MAX_FACTORS];
				const size_t nk = cs_radix_k_factors(n, target, (enum cs_k_rule)rule, k);
				add_candidate(w, name, n, k, nk);
			}
	}
	return w->count;
}

static struct cs_plan_params params_of(const struct cs_plan_params *params,
                                       const struct cs_candidate *c)
{
	struct cs_plan_params p = *params;
	p.algorithm = c->algorithm;
	p.k = c->nk ? c->k : NULL;
	p.nk = c->nk;
	p.k_target = 0;
	return p;
}

static enum cs_status evaluate(const struct cs_plan_params *params, const struct cs_net *net,
                               struct cs_candidate *c, cs_schedule **s, struct cs_err *err)
{
	const struct cs_plan_params p = params_of(params, c);
	enum cs_status st = cs_plan(&p, s, err);
	if (st != CS_OK)
		return st;
	cs_cost *cost;
	if ((st = cs_cost_create(*s, &cost, err)) == CS_OK) {
		st = cs_cost_predict(cost, net, &c->predicted, err);
		const struct cs_cost_totals *t = cs_cost_totals(cost);
		c->messages = (int64_t)t->messages;
		c->stages = t->stages;
		c->nsendrecv = t->nsendrecv;
		c->psendrecv = t->psendrecv;
		c->pblend = t->pblend;
		c->pixels_moved = t->pixels_moved;
		cs_cost_free(cost);
	}
	if (st != CS_OK) {
		cs_schedule_free(*s);
		*s = NULL;
	}
	return st;
}

/* The ranking: timed candidates by their time (equation 10's, or the
 * platform's), then the untimed and pruned ones by their bound, the
 * skipped last; a stable sort keeps the table's order among ties. */
static int rank_class(const struct cs_candidate *c)
{
	return c->skipped ? 2 : c->pruned || c->untimed ? 1 : 0;
}

static bool before(const struct cs_candidate *a, const struct cs_candidate *b, bool simulated)
{
	const int ca = rank_class(a), cb = rank_class(b);
	if (ca != cb)
		return ca < cb;
	if (ca == 1)
		return a->bound < b->bound;
	if (ca == 2)
		return false;
	if (simulated)
		return a->simulated < b->simulated;
	return a->predicted.t_comp < b->predicted.t_comp;
}

/* What chose the winner goes into its file (README, format, "parameters"):
 * the yardstick, the model, the winner's and the runner-up's times. */
static void record(cs_schedule *best, const struct cs_net *net, bool simulated,
                   const struct cs_choice *w)
{
	struct cs_parameters *p = &best->params;
	p->chosen = true;
	/* nothing timed: the least lower bound chose (cs__plan_auto_scored) */
	const bool by_bound = simulated && w->c[0].untimed;
	snprintf(p->by, sizeof p->by, "%s",
	         by_bound ? "lower bound" : simulated ? "platform" : "equation 10");
	p->latency = net->latency;
	p->bandwidth = net->bandwidth;
	p->blend_rate = net->blend_rate;
	p->bytes_per_pixel = net->bytes_per_pixel;
	p->time = by_bound ? w->c[0].bound : simulated ? w->c[0].simulated : w->c[0].predicted.t_comp;
	if (w->count > 1 && rank_class(&w->c[1]) == 0) {
		const struct cs_candidate *c = &w->c[1];
		snprintf(p->runner_up, sizeof p->runner_up, "%s", c->algorithm);
		p->runner_up_nk = c->nk;
		memcpy(p->runner_up_k, c->k, c->nk * sizeof *c->k);
		p->runner_up_time = simulated ? c->simulated : c->predicted.t_comp;
	}
}

enum cs_status cs_plan_auto(const struct cs_plan_params *params, const struct cs_net *net,
                            struct cs_choice *why, cs_schedule **out, struct cs_err *err)
{
	return cs__plan_auto_scored(params, net, NULL, NULL, NULL, why, out, err);
}

enum cs_status cs__plan_auto_scored(const struct cs_plan_params *params, const struct cs_net *net,
                                    cs__score_fn score, cs__bound_fn bound, void *ctx,
                                    struct cs_choice *why, cs_schedule **out,
                                    struct cs_err *err)
{
	*out = NULL;
	enum cs_status st = cs_algorithm_supports("2-3-swap", params->ranks, err);
	if (st != CS_OK)
		return st;
	struct cs_choice *w = why ? why : malloc(sizeof *w);
	size_t *order = malloc(CS_CHOOSE_MAX * sizeof *order);
	uint64_t *hash = malloc(CS_CHOOSE_MAX * sizeof *hash);
	size_t *timed = malloc(CS_CHOOSE_MAX * sizeof *timed); /* in the order timed */
	if (!w || !order || !hash || !timed) {
		if (!why)
			free(w);
		free(order);
		free(hash);
		free(timed);
		return cs__fail(err, CS_ENOMEM, "out of memory");
	}
	candidates(params->ranks, w);
	w->by_simulation = score != NULL;
	/* With bounds: every candidate's first, then the timings from the
	 * lowest bound up, so that the best time found early prunes the rest;
	 * a bound is a few percent of a timing (no events, and no schedule
	 * kept). */
	for (size_t i = 0; i < w->count; i++)
		order[i] = i;
	for (size_t i = 0; bound && i < w->count && st == CS_OK; i++) {
		if (w->c[i].skipped)
			continue;
		const struct cs_plan_params p = params_of(params, &w->c[i]);
		st = bound(ctx, &p, &w->c[i].bound, err);
	}
	for (size_t i = 1; bound && i < w->count; i++) {
		const size_t x = order[i];
		size_t j = i;
		for (; j > 0 && w->c[x].bound < w->c[order[j - 1]].bound; j--)
			order[j] = order[j - 1];
		order[j] = x;
	}
	cs_schedule *best = NULL;
	size_t best_i = 0, ntimed = 0;
	for (size_t oi = 0; oi < w->count && st == CS_OK; oi++) {
		struct cs_candidate *c = &w->c[order[oi]];
		if (c->skipped)
			continue;
		/* its time is at least its bound: above the best, it cannot win
		 * (a tie could, by the table's order, so only strictly above) */
		if (bound && best && c->bound > w->c[best_i].simulated) {
			c->pruned = true;
			continue;
		}
		cs_schedule *s;
		if ((st = evaluate(params, net, c, &s, err)) != CS_OK)
			break;
		if (bound && c->messages > CS_CHOOSE_TIME_LIMIT) {
			c->untimed = true;
			cs_schedule_free(s);
			continue;
		}
		bool again = false;
		if (bound) {
			hash[order[oi]] = cs__schedule_hash(s);
			for (size_t j = 0; j < ntimed && !again; j++)
				if (hash[timed[j]] == hash[order[oi]]) {
					c->simulated = w->c[timed[j]].simulated;
					again = true;
				}
		}
		if (score && !again && (st = score(ctx, s, c, err)) != CS_OK) {
			cs_schedule_free(s);
			break;
		}
		if (c->untimed) {
			/* the scorer could not time it (the flow engine's budget) */
			cs_schedule_free(s);
			continue;
		}
		if (bound)
			timed[ntimed++] = order[oi];
		/* the winner: the least time, the table's order on a tie */
		if (!best || before(c, &w->c[best_i], score != NULL) ||
		    (!before(&w->c[best_i], c, score != NULL) && order[oi] < best_i)) {
			cs_schedule_free(best);
			best = s;
			best_i = order[oi];
		} else {
			cs_schedule_free(s);
		}
	}
	/* With bounds and nothing timed (every candidate too large for the
	 * engine or stopped at its budget): the least bound, said so in the
	 * file's "by", rather than no answer. */
	if (st == CS_OK && !best && bound) {
		size_t least = w->count;
		for (size_t i = 0; i < w->count; i++)
			if (w->c[i].untimed && (least == w->count || w->c[i].bound < w->c[least].bound))
				least = i;
		if (least < w->count && (st = evaluate(params, net, &w->c[least], &best, err)) == CS_OK)
			best_i = least;
	}
	if (st == CS_OK && !best)
		st = cs__fail(err, CS_ELIMIT, "no algorithm can plan %d ranks within %lld messages",
		              (int)params->ranks, (long long)CS_CHOOSE_MESSAGE_LIMIT);
	if (st == CS_OK) {
		/* fastest first, stably: ties keep the table's order */
		for (size_t i = 1; i < w->count; i++) {
			struct cs_candidate x = w->c[i];
			size_t j = i;
			for (; j > 0 && before(&x, &w->c[j - 1], score != NULL); j--)
				w->c[j] = w->c[j - 1];
			w->c[j] = x;
		}
		record(best, net, score != NULL, w);
		*out = best;
	} else {
		cs_schedule_free(best);
	}
	free(order);
	free(hash);
	free(timed);
	if (!why)
		free(w);
	return st;
}
