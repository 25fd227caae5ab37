/* The paper's cost model, section 4.1.  nsend/nrecv count distinct partners
 * (equation 5: one latency per send or receive operation, and a rank sends
 * one message per partner even when it ships several ranges); psend/precv
 * and pblend are equations 6 and 7 in pixels; bytes come in only in
 * cs_cost_predict(). */
#include <stdlib.h>
#include <string.h>

#include <compsched/cost.h>

#include "internal.h"

struct cs_cost {
	int32_t nranks, nstages;
	int64_t pixels;
	struct cs_stage_cost *stages;
	struct cs_rank_cost *ranks; /* nstages x nranks */
	struct cs_cost_totals totals;
};

struct cs_net cs_net_default(void)
{
	return (struct cs_net){.latency = 7e-6, .bandwidth = 1.6e9, .blend_rate = 1.2e9,
	                       .bytes_per_pixel = 16.0};
}

enum cs_status cs_cost_create(const cs_schedule *s, cs_cost **out, struct cs_err *err)
{
	*out = NULL;
	const int32_t n = s->nranks, ns = s->nstages;
	cs_cost *c = calloc(1, sizeof *c);
	if (!c)
		return cs__fail(err, CS_ENOMEM, "out of memory computing costs");
	c->nranks = n;
	c->nstages = ns;
	c->pixels = s->pixels;
	c->stages = calloc((size_t)(ns ? ns : 1), sizeof *c->stages);
	c->ranks = calloc((size_t)(ns ? ns : 1) * (size_t)n, sizeof *c->ranks);
	struct cs_rank_cost *sum = calloc((size_t)n, sizeof *sum);
	bool ok = c->stages && c->ranks && sum;
	int64_t *rank_n = calloc((size_t)n, sizeof *rank_n);
	int64_t *rank_p = calloc((size_t)n, sizeof *rank_p);
	ok = ok && rank_n && rank_p;
	for (int32_t st = 1; ok && st <= ns; st++) {
		size_t nm, nb;
		const struct cs_message *m = cs_schedule_messages(s, st, &nm);
		const struct cs_blend *b = cs_schedule_blends(s, st, &nb);
		struct cs_rank_cost *rc = c->ranks + (size_t)(st - 1) * (size_t)n;
		struct cs_stage_cost *sc = &c->stages[st - 1];
		sc->stage = st;
		sc->messages = nm;
		for (size_t i = 0; i < nm; i++) {
			int64_t len = m[i].end - m[i].begin;
			rc[m[i].src].psend += len;
			rc[m[i].dst].precv += len;
			sc->pixels_moved += len;
		}
		for (size_t i = 0; i < nb; i++)
			rc[b[i].rank].pblend += (b[i].end - b[i].begin) * (int64_t)b[i].nsources;
		for (int32_t r = 0; r < n; r++) {
			/* equation 5's operations: one per partner (the rank program) */
			const struct cs_rank_stage p = cs_schedule_rank(s, st, r);
			const int32_t nsend = (int32_t)p.send_partners, nrecv = (int32_t)p.recv_partners;
			rc[r].nsend = nsend;
			rc[r].nrecv = nrecv;
			int32_t partners = nsend > nrecv ? nsend : nrecv;
			int64_t psr = rc[r].psend > rc[r].precv ? rc[r].psend : rc[r].precv;
#define MAXTO(dst, v) if ((v) > (dst)) (dst) = (v)
			MAXTO(sc->max_nsend, nsend);
			MAXTO(sc->max_nrecv, nrecv);
			MAXTO(sc->max_partners, partners);
			MAXTO(sc->max_psend, rc[r].psend);
			MAXTO(sc->max_precv, rc[r].precv);
			MAXTO(sc->max_psendrecv, psr);
			MAXTO(sc->max_pblend, rc[r].pblend);
			rank_n[r] += partners;
			rank_p[r] += psr;
			sum[r].pblend += rc[r].pblend;
		}
		c->totals.nsendrecv += sc->max_partners;
		c->totals.psendrecv += sc->max_psendrecv;
		c->totals.pblend += sc->max_pblend;
		c->totals.pixels_moved += sc->pixels_moved;
		c->totals.messages += nm;
	}
	c->totals.stages = ns;
	for (int32_t r = 0; ok && r < n; r++) {
		MAXTO(c->totals.rank_nsendrecv, rank_n[r]);
		MAXTO(c->totals.rank_psendrecv, rank_p[r]);
		MAXTO(c->totals.rank_pblend, sum[r].pblend);
	}
#undef MAXTO
	free(sum);
	free(rank_n);
	free(rank_p);
	if (!ok) {
		cs_cost_free(c);
		return cs__fail(err, CS_ENOMEM, "out of memory computing costs");
	}
	*out = c;
	return CS_OK;
}

void cs_cost_free(cs_cost *c)
{
	if (!c)
		return;
	free(c->stages);
	free(c->ranks);
	free(c);
}

int32_t cs_cost_ranks(const cs_cost *c) { return c->nranks; }
int64_t cs_cost_pixels(const cs_cost *c) { return c->pixels; }
const struct cs_cost_totals *cs_cost_totals(const cs_cost *c) { return &c->totals; }

const struct cs_stage_cost *cs_cost_stage(const cs_cost *c, int32_t stage)
{
	return stage >= 1 && stage <= c->nstages ? &c->stages[stage - 1] : NULL;
}

const struct cs_rank_cost *cs_cost_stage_ranks(const cs_cost *c, int32_t stage)
{
	return stage >= 1 && stage <= c->nstages ? c->ranks + (size_t)(stage - 1) * (size_t)c->nranks
	                                         : NULL;
}

/* Equation 8 for one rank and stage: max(send, receive) + blend. */
static double rank_stage_time(const struct cs_rank_cost *rc, const struct cs_net *net)
{
	const double bpp = net->bytes_per_pixel;
	double send = net->latency * rc->nsend + (double)rc->psend * bpp / net->bandwidth;
	double recv = net->latency * rc->nrecv + (double)rc->precv * bpp / net->bandwidth;
	return (send > recv ? send : recv) + (double)rc->pblend * bpp / net->blend_rate;
}

double cs_cost_rank_time(const cs_cost *c, int32_t rank, const struct cs_net *net)
{
	if (rank < 0 || rank >= c->nranks)
		return 0;
	double t = 0;
	for (int32_t st = 0; st < c->nstages; st++)
		t += rank_stage_time(&c->ranks[(size_t)st * (size_t)c->nranks + (size_t)rank], net);
	return t;
}

enum cs_status cs__check_net(const struct cs_net *net, struct cs_err *err)
{
	if (!(net->latency >= 0) || !(net->bandwidth > 0) || !(net->blend_rate > 0) ||
	    !(net->bytes_per_pixel > 0))
		return cs__fail(err, CS_EINVAL,
		                "network parameters need latency >= 0 and positive bandwidth, blend "
		                "rate and bytes per pixel");
	return CS_OK;
}

enum cs_status cs_cost_predict(const cs_cost *c, const struct cs_net *net, struct cs_prediction *out,
                               struct cs_err *err)
{
	const enum cs_status st = cs__check_net(net, err);
	if (st != CS_OK)
		return st;
	const double bpp = net->bytes_per_pixel;
	/* equation 10 */
	out->t_latency = net->latency * (double)c->totals.nsendrecv;
	out->t_transfer = (double)c->totals.psendrecv * bpp / net->bandwidth;
	out->t_blend = (double)c->totals.pblend * bpp / net->blend_rate;
	out->t_comp = out->t_latency + out->t_transfer + out->t_blend;
	/* equation 8, first line, per rank; the slowest rank sets the time */
	double worst = 0;
	for (int32_t r = 0; r < c->nranks; r++) {
		const double t = cs_cost_rank_time(c, r, net);
		if (t > worst)
			worst = t;
	}
	out->t_comp_rank = worst;
	return CS_OK;
}

double cs_cost_stage_time(const cs_cost *c, int32_t stage, const struct cs_net *net)
{
	const struct cs_rank_cost *rc = cs_cost_stage_ranks(c, stage);
	double worst = 0;
	for (int32_t r = 0; rc && r < c->nranks; r++) {
		double t = rank_stage_time(&rc[r], net);
		worst = t > worst ? t : worst;
	}
	return worst;
}

void cs_sweep_stats_add(struct cs_sweep_stats *u, const cs_cost *c)
{
	const struct cs_cost_totals *t = &c->totals;
	const double p = (double)c->pixels;
	const int32_t n = c->nranks;
	for (int32_t i = 0; i < t->stages; i++) {
		int32_t mp = c->stages[i].max_partners;
		u->partner_hist[mp >= 5 ? 5 : mp < 0 ? 0 : mp]++;
		u->stages++;
	}
	if (t->stages == 0)
		return;
	const int32_t clog = cs__log2_ceil(n), flog = cs__log2_floor(n);
	const double psr = (double)t->psendrecv / p, pb = (double)t->pblend / p;
	if (u->count == 0 || psr > u->psr_max) {
		u->psr_max = psr;
		u->psr_at = n;
	}
	if (u->count == 0 || pb > u->pb_max) {
		u->pb_max = pb;
		u->pb_at = n;
	}
	if (u->count == 0 || t->nsendrecv > u->nsr_max) {
		u->nsr_max = t->nsendrecv;
		u->nsr_max_at = n;
	}
	u->psr_sum += psr;
	u->pb_sum += pb;
	u->nsr_ceil_sum += (double)t->nsendrecv / clog;
	u->nsr_floor_sum += (double)t->nsendrecv / flog;
	u->count++;
}
