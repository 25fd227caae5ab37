/* Equation 8 with MPI's two protocols (cost.h, cs_predict_protocol()):
 * one packed message per partner and stage, a rendezvous handshake on top
 * of the latency above the eager limit, the slowest rank's max(send,
 * receive) as the stage's exchange and its largest blend as its blend
 * time.  What equation 10, which charges every message the same latency,
 * cannot tell apart. */
#include <stdlib.h>
#include <string.h>

#include <compsched/cost.h>

#include "internal.h"

enum cs_status cs_predict_protocol(const cs_schedule *s, const struct cs_net *net,
                                   double eager_limit, double rendezvous_extra,
                                   struct cs_protocol_time *out, struct cs_err *err)
{
	const enum cs_status bad_net = cs__check_net(net, err);
	if (bad_net != CS_OK)
		return bad_net;
	if (!(rendezvous_extra >= 0))
		return cs__fail(err, CS_EINVAL, "the rendezvous extra time needs to be >= 0");
	const int32_t n = cs_schedule_ranks(s);
	const double bpp = net->bytes_per_pixel;
	double *snd = malloc((size_t)n * sizeof *snd), *rcv = malloc((size_t)n * sizeof *rcv);
	int64_t *blend = malloc((size_t)n * sizeof *blend);
	enum cs_status st = CS_OK;
	*out = (struct cs_protocol_time){0, 0, 0};
	if (!snd || !rcv || !blend) {
		st = cs__fail(err, CS_ENOMEM, "out of memory");
		goto done;
	}
	for (int32_t stage = 1; stage <= cs_schedule_stages(s); stage++) {
		size_t nm, nb;
		const struct cs_message *m = cs_schedule_messages(s, stage, &nm);
		const struct cs_blend *b = cs_schedule_blends(s, stage, &nb);
		for (int32_t r = 0; r < n; r++) {
			snd[r] = rcv[r] = 0;
			blend[r] = 0;
		}
		/* one packed message per partner: the rank's sends, by destination */
		for (int32_t r = 0; r < n; r++) {
			const struct cs_rank_stage p = cs_schedule_rank(s, stage, r);
			for (size_t i = 0; i < p.nsends;) {
				size_t j = i;
				int64_t px = 0;
				for (; j < p.nsends && m[p.sends[j]].dst == m[p.sends[i]].dst; j++)
					px += m[p.sends[j]].end - m[p.sends[j]].begin;
				double bytes = (double)px * bpp;
				double t = net->latency +
				           (eager_limit > 0 && bytes > eager_limit ? rendezvous_extra : 0) +
				           bytes / net->bandwidth;
				snd[r] += t;
				rcv[m[p.sends[i]].dst] += t;
				i = j;
			}
		}
		for (size_t i = 0; i < nb; i++)
			blend[b[i].rank] += (b[i].end - b[i].begin) * (int64_t)b[i].nsources;
		double x = 0;
		int64_t bl = 0;
		for (int32_t r = 0; r < n; r++) {
			double t = snd[r] > rcv[r] ? snd[r] : rcv[r];
			x = t > x ? t : x;
			bl = blend[r] > bl ? blend[r] : bl;
		}
		out->t_exchange += x;
		out->t_blend += (double)bl * bpp / net->blend_rate;
	}
	out->t_total = out->t_exchange + out->t_blend;
done:
	free(snd);
	free(rcv);
	free(blend);
	return st;
}
