/* Radix-k: Peterka, Goodell, Ross, Shen and Thakur, "A configurable
 * algorithm for parallel image-compositing applications", SC09.
 *
 * N = k1 x k2 x ... x kr.  Write a rank's depth position t in mixed radix,
 * t = d1 + k1 (d2 + k2 (d3 + ...)).  In round i the ranks that differ only
 * in digit d_i (k_i of them, holding the same piece of k_i depth-adjacent
 * blocks) form a group: they split their piece into k_i parts, the member
 * with d_i = j receives part j from the other k_i - 1 and blends all k_i in
 * depth order (direct send within the group).  Binary swap is k = 2,2,...,2
 * and direct send is k = N; both come out byte for byte (tested).
 *
 * Details we chose:
 *  - pieces are global, like binary swap's: after round i a rank owns piece
 *    q of K_i = k1...k_i equal pieces of [0, P), where q is t's first i
 *    digits reversed (q_i = q_{i-1} k_i + d_i); the parts of one piece nest
 *    exactly in the next round's split;
 *  - a schedule group (and tree node) is a block of K_i depth-consecutive
 *    ranks, listed in piece order; the k_i-member exchanges are inside it;
 *  - the factors, when none are given, come from a target k (default 8 in
 *    both projects) by one of two rules, read from their code:
 *    miniGraphics' RadixKBase::generateK (RadixK/Base/RadixKBase.cpp), the
 *    default, and IceT's radixkGetK (src/strategies/radixk.c), whose
 *    target is ICET_MAGIC_K (default 8, IceTConfig.h).  The default is
 *    miniGraphics': its rounds stay at or below the target unless a prime
 *    above it forces one (323 = 17 x 19 is two rounds, where IceT's rule
 *    makes one direct-send round of 323), and it is the rule every figure
 *    in BENCHMARKS.md and REPRODUCTION.md was planned with.  IceT also
 *    stops splitting the image after ICET_MAX_IMAGE_SPLIT (512) pieces;
 *    our radix-k always splits, so that detail is not reproduced. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "algorithm.h"

/* generateK: the target if it divides; else the largest divisor below it;
 * else the smallest above it (a prime factor). */
static size_t factors_minigraphics(int32_t n, int32_t target, int32_t *k)
{
	size_t nk = 0;
	while (n > 1) {
		int32_t f = 1;
		for (int32_t d = target < n ? target : n; d >= 2; d--)
			if (n % d == 0) {
				f = d;
				break;
			}
		if (f == 1)
			for (f = target + 1; n % f != 0; f++)
				;
		k[nk++] = f;
		n /= f;
	}
	return nk;
}

/* radixkGetK: the target if it divides; else the divisor nearest it in
 * [2, 2 target), trying target, target - 1, target + 1, target - 2, ...
 * (its BEGIN_PIVOT_FOR); else the smallest divisor in [2 target,
 * floor(sqrt(rest))) (the bound strict, as there); else the rest as one
 * round. */
static size_t factors_icet(int32_t n, int32_t target, int32_t *k)
{
	size_t nk = 0;
	while (n > 1) {
		int32_t f = 0;
		for (int32_t d = 0; d < target && !f; d++) {
			if (target - d >= 2 && n % (target - d) == 0)
				f = target - d;
			else if (d > 0 && n % (target + d) == 0)
				f = target + d;
		}
		const int32_t root = (int32_t)floor(sqrt((double)n));
		for (int32_t d = 2 * target; !f && d < root; d++)
			if (n % d == 0)
				f = d;
		if (!f)
			f = n;
		k[nk++] = f;
		n /= f;
	}
	return nk;
}

size_t cs_radix_k_factors(int32_t n, int32_t target, enum cs_k_rule rule,
                          int32_t k[CS_RADIX_K_MAX_FACTORS])
{
	if (n < 1 || n > CS_MAX_RANKS || target < 2 || target > CS_MAX_RANKS)
		return 0;
	switch (rule) {
	case CS_K_RULE_MINIGRAPHICS: return factors_minigraphics(n, target, k);
	case CS_K_RULE_ICET: return factors_icet(n, target, k);
	}
	return 0;
}

static const char *const rule_names[CS_K_RULE_COUNT] = {"minigraphics", "icet"};

const char *cs_k_rule_name(enum cs_k_rule rule)
{
	return (unsigned)rule < CS_K_RULE_COUNT ? rule_names[rule] : NULL;
}

enum cs_status cs_k_rule_from_name(const char *name, enum cs_k_rule *rule, struct cs_err *err)
{
	for (int i = 0; i < CS_K_RULE_COUNT; i++)
		if (strcmp(name, rule_names[i]) == 0) {
			*rule = (enum cs_k_rule)i;
			return CS_OK;
		}
	return cs__fail(err, CS_EINVAL, "'%s' is not a radix-k rule: minigraphics or icet", name);
}

static enum cs_status plan(cs_schedule *s, const struct cs_plan_params *params, struct cs_err *err)
{
	const int32_t n = s->nranks;
	const int64_t p = s->pixels;
	int32_t kbuf[CS_RADIX_K_MAX_FACTORS];
	const int32_t *k = params->k;
	size_t nk = params->nk;
	if (nk == 0) {
		int32_t target = params->k_target ? params->k_target : 8;
		if (target < 2)
			return cs__fail(err, CS_EINVAL, "radix-k target k %d: need at least 2", (int)target);
		if (!cs_k_rule_name(params->k_rule))
			return cs__fail(err, CS_EINVAL, "radix-k rule %d: minigraphics (0) or icet (1)",
			                (int)params->k_rule);
		nk = cs_radix_k_factors(n, target, params->k_rule, kbuf);
		k = kbuf;
		s->params.k_target = target;
		s->params.k_rule = params->k_rule;
	} else {
		int64_t prod = 1;
		for (size_t i = 0; i < nk; i++) {
			if (k[i] < 2)
				return cs__fail(err, CS_EINVAL, "radix-k factor k%zu = %d: factors must be >= 2",
				                i + 1, (int)k[i]);
			prod *= k[i];
			if (prod > n)
				break;
		}
		if (prod != n)
			return cs__fail(err, CS_EINVAL, "radix-k factors multiply to %s%lld, not N = %d",
			                prod > n ? "more than " : "", (long long)prod, (int)n);
		if (nk > CS_RADIX_K_MAX_FACTORS) /* cannot be: each factor is >= 2 */
			return cs__fail(err, CS_EINVAL, "radix-k: more than %d factors",
			                CS_RADIX_K_MAX_FACTORS);
	}
	/* the file records the factors (README, format, "parameters") */
	s->params.nk = nk;
	memcpy(s->params.k, k, nk * sizeof *k);
	uint32_t *node = malloc((size_t)n * sizeof *node);
	int32_t *ranks = malloc((size_t)n * sizeof *ranks), *src = malloc((size_t)n * sizeof *src);
	int64_t *pos = malloc((size_t)n * sizeof *pos); /* piece order -> position in block */
	struct cs_range *ranges = malloc((size_t)n * sizeof *ranges);
	if (!node || !ranks || !src || !pos || !ranges) {
		free(node);
		free(ranks);
		free(src);
		free(pos);
		free(ranges);
		return cs__fail(err, CS_ENOMEM, "out of memory planning %d ranks", (int)n);
	}
	for (int32_t t = 0; t < n; t++)
		node[t] = cs__add_leaf(s, s->order[t]);
	cs__set_stages(s, (int32_t)nk);
	/* pos[q] for the current block size: position whose reversed digits
	 * are q; built round by round (q_i = q_{i-1} k_i + d_i) */
	pos[0] = 0;
	int64_t kb = 1; /* K_{i-1} */
	for (size_t i = 0; i < nk; i++) {
		const int32_t stage = (int32_t)i + 1, ki = k[i];
		const int64_t K = kb * ki;
		/* extend pos: q = q' ki + j  ->  position pos'[q'] + kb j */
		for (int64_t qq = kb - 1; qq >= 0; qq--)
			for (int32_t j = ki - 1; j >= 0; j--)
				pos[qq * ki + j] = pos[qq] + kb * j;
		int32_t group = 0;
		for (int64_t start = 0; start < n; start += K, group++) {
			for (int64_t q = 0; q < K; q++) {
				ranks[q] = s->order[start + pos[q]];
				ranges[q] = cs__piece(q, K, p);
			}
			cs__add_group(s, stage, (uint32_t)K, ranks, ranges);
			uint32_t kids[64];
			uint32_t *kid = ki <= 64 ? kids : malloc((size_t)ki * sizeof *kid);
			if (!kid) {
				s->oom = true;
				break;
			}
			for (int32_t j = 0; j < ki; j++)
				kid[j] = node[(start + kb * j) / kb];
			node[start / K] = cs__add_node(s, stage, group, (uint32_t)ki, kid);
			if (kid != kids)
				free(kid);
			/* the exchanges: for each old piece q' of the block, its ki
			 * holders at positions pos'[q'] + kb j, front to back, do a
			 * direct send of its ki parts (as miniGraphics' RadixK calls
			 * DirectSend on each subgroup) */
			for (int64_t qq = 0; qq < kb; qq++) {
				const int64_t base = start + pos[qq * ki]; /* j = 0 */
				for (int32_t j = 0; j < ki; j++) {
					src[j] = s->order[base + kb * j];
					ranges[j] = cs__piece(qq * ki + j, K, p);
				}
				cs__direct_send_round(s, stage, (uint32_t)ki, src, ranges, src);
			}
		}
		kb = K;
	}
	for (int64_t q = 0; q < n; q++) {
		const struct cs_range piece = cs__piece(q, n, p);
		if (piece.begin < piece.end)
			cs__add_final(s, s->order[pos[q]], piece.begin, piece.end);
	}
	free(node);
	free(ranks);
	free(src);
	free(pos);
	free(ranges);
	return CS_OK;
}

static void bound(int32_t n, const struct cs_plan_params *p, int64_t *messages, int64_t *sources)
{
	int32_t kbuf[CS_RADIX_K_MAX_FACTORS];
	const int32_t *k = p->k;
	size_t nk = p->nk;
	if (nk == 0) {
		nk = cs_radix_k_factors(n, p->k_target >= 2 ? p->k_target : 8,
		                        cs_k_rule_name(p->k_rule) ? p->k_rule : CS_K_RULE_MINIGRAPHICS,
		                        kbuf);
		k = kbuf;
	}
	int64_t m = 0, src = 0;
	for (size_t i = 0; i < nk; i++) {
		m += k[i] - 1;
		src += k[i];
	}
	*messages = (int64_t)n * m;
	*sources = (int64_t)n * src;
}

const struct cs_algorithm cs_algo_radix_k = {
	.name = "radix-k",
	.summary = "radix-k (Peterka et al. 2009): rounds of direct send in groups of k_i, N = k1 x k2 x ...",
	.supports = NULL,
	.plan = plan,
	.bound = bound,
};
