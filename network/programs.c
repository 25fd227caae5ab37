/* The rank programs of a timing (run.h): from a schedule's records, the
 * messages (one per source, destination and stage, packed as
 * libcompsched-mpi sends them), each rank's sends in the platform's send
 * order and its receives, the blend records and the messages each waits
 * on, and the gather of the final pieces to rank 0. */
#include <stdlib.h>
#include <string.h>

#include "kernel.h"
#include "run.h"

struct pair {
	int32_t src, dst;
	int64_t begin, end;
};

/* Whether any of rank r's records of stage st writes into [b, e) while
 * the rank's messages are in flight (such a message is packed, kernel.h). */
static bool meets_records(const cs_schedule *s, int32_t st, int32_t r, int64_t b, int64_t e)
{
	size_t nb;
	const struct cs_blend *bl = cs_schedule_blends(s, st, &nb);
	const struct cs_rank_stage rs = cs_schedule_rank(s, st, r);
	for (size_t k = 0; k < rs.nblends; k++)
		if (cs__ranges_meet(b, e, bl[rs.blends[k]].begin, bl[rs.blends[k]].end))
			return true;
	return false;
}

enum cs_status cs__run_build(struct sim *S, struct cs_err *err)
{
	const int32_t n = S->n, ns = S->ns, stages = cs_schedule_stages(S->s);
	const size_t slots = (size_t)ns * (size_t)n + 1;
	/* packed messages of every stage */
	struct pair *pr = NULL;
	size_t cap = 0;
	int64_t total = 0;
	for (int32_t st = 1; st <= stages; st++) {
		size_t nm;
		cs_schedule_messages(S->s, st, &nm);
		total += (int64_t)nm;
	}
	size_t nf;
	const struct cs_piece *fin = cs_schedule_final(S->s, &nf);
	if (S->o.gather)
		total += (int64_t)nf;
	S->m = malloc((size_t)(total ? total : 1) * sizeof *S->m);
	S->out_off = calloc(slots, sizeof *S->out_off);
	S->in_off = calloc(slots, sizeof *S->in_off);
	S->rec_rank_off = calloc(slots, sizeof *S->rec_rank_off);
	if (!S->m || !S->out_off || !S->in_off || !S->rec_rank_off)
		return cs__fail(err, CS_ENOMEM, "out of memory timing %lld messages", (long long)total);
	S->nm = 0;
	/* a traffic's links are these messages, in this order (traffic.c) */
	size_t ntl = 0, tl = 0;
	const struct cs_link_traffic *tlinks = S->o.traffic ? cs_traffic_links(S->o.traffic, &ntl) : NULL;
	for (int32_t st = 1; st <= ns; st++) {
		/* the stage's ranges by (src, dst): the senders' programs in rank
		 * order; the gather (the stage after the last) sends each final
		 * piece to rank 0, bucketed by rank the same way */
		size_t nm = nf;
		const struct cs_message *mm = NULL;
		if (st <= stages)
			mm = cs_schedule_messages(S->s, st, &nm);
		if (nm > cap) {
			struct pair *q = realloc(pr, nm * sizeof *q);
			if (!q) {
				free(pr);
				return cs__fail(err, CS_ENOMEM, "out of memory timing stage %d", (int)st);
			}
			pr = q;
			cap = nm;
		}
		size_t np = 0;
		if (st <= stages) {
			const struct cs_rank_stage r0 = cs_schedule_rank(S->s, st, 0);
			for (size_t i = 0; i < nm; i++) {
				const struct cs_message *x = &mm[r0.sends[i]];
				pr[np++] = (struct pair){x->src, x->dst, x->begin, x->end};
			}
		} else {
			/* the schedule's final pieces by rank; rank 0 keeps its own */
			for (int32_t r = 1; r < n; r++) {
				size_t nr;
				const size_t *at = cs__schedule_final_of(S->s, r, &nr);
				for (size_t i = 0; i < nr; i++)
					pr[np++] = (struct pair){r, 0, fin[at[i]].begin, fin[at[i]].end};
			}
		}
		/* the stages' messages as compsched-mpi sends them: packed on the
		 * sender's core first unless in place (the gather sends its pieces
		 * where they are), when the platform charges the copy */
		const bool packs = S->p->copy_rate > 0 && st <= stages;
		for (size_t i = 0; i < np;) {
			size_t j = i;
			int64_t px = 0, runs = 0;
			bool in_place = true;
			for (; j < np && pr[j].src == pr[i].src && pr[j].dst == pr[i].dst; j++) {
				px += pr[j].end - pr[j].begin;
				/* dense, each range is a run (as the traffic of a dense
				 * scene counts them, test_traffic) */
				runs++;
				in_place = in_place &&
				           (!packs || !meets_records(S->s, st, pr[j].src, pr[j].begin, pr[j].end));
			}
			struct msg *m = &S->m[S->nm++];
			const bool intra = S->node[pr[i].src] == S->node[pr[i].dst];
			double bytes = (double)px * S->bpp;
			if (tlinks && st <= stages) {
				const struct cs_link_traffic *L = tl < ntl ? &tlinks[tl++] : NULL;
				if (!L || L->stage != st || L->src != pr[i].src || L->dst != pr[i].dst) {
					const int32_t a = pr[i].src, b = pr[i].dst;
					free(pr);
					return cs__fail(err, CS_EINVAL,
					                "the traffic is not this schedule's: its link %zu is not "
					                "stage %d's message from %d to %d", tl, (int)st, (int)a, (int)b);
				}
				bytes = (double)L->bytes;
				runs = L->runs;
			}
			*m = (struct msg){.src = pr[i].src, .dst = pr[i].dst, .stage = st, .intra = intra,
			                  .via = -1, .bytes = bytes, .qnext = -1, .rtsnext = -1};
			if (packs && cs__wire_packed(runs, in_place))
				m->pack = bytes;
			m->rendezvous = m->bytes > S->p->eager_limit;
			m->paced = intra && m->rendezvous && S->p->progress_in_calls;
			if (intra) {
				m->latency = S->loop_latency[S->node[m->src]];
			} else {
				int64_t links[CS_NET_MAX_HOPS];
				int h = cs__net_route(S->p, S->nendpoints, S->nic[m->src], S->nic[m->dst], links);
				m->latency = S->p->latency + h * S->p->link_latency;
				m->adaptive = S->p->routing == CS_ROUTE_UGAL && S->p->df_groups > 2 &&
				              cs__net_group(S->p, S->nic[m->src]) !=
				                  cs__net_group(S->p, S->nic[m->dst]);
			}
			S->out_off[(size_t)(st - 1) * (size_t)n + (size_t)m->src + 1]++;
			S->in_off[(size_t)(st - 1) * (size_t)n + (size_t)m->dst + 1]++;
			i = j;
		}
	}
	free(pr);
	if (tlinks && tl != ntl)
		return cs__fail(err, CS_EINVAL, "the traffic is not this schedule's: %zu links, the "
		                "schedule's messages make %zu", ntl, tl);
	for (size_t k = 1; k < slots; k++) {
		S->out_off[k] += S->out_off[k - 1];
		S->in_off[k] += S->in_off[k - 1];
	}
	S->out_idx = malloc((size_t)(S->nm ? S->nm : 1) * sizeof *S->out_idx);
	S->in_idx = malloc((size_t)(S->nm ? S->nm : 1) * sizeof *S->in_idx);
	int64_t *fill = malloc(slots * sizeof *fill);
	if (!S->out_idx || !S->in_idx || !fill) {
		free(fill);
		return cs__fail(err, CS_ENOMEM, "out of memory timing");
	}
	/* messages are by (stage, src, dst): sends fall into place, receives
	 * by source too */
	memcpy(fill, S->out_off, slots * sizeof *fill);
	for (int64_t i = 0; i < S->nm; i++)
		S->out_idx[fill[(size_t)(S->m[i].stage - 1) * (size_t)n + (size_t)S->m[i].src]++] = i;
	memcpy(fill, S->in_off, slots * sizeof *fill);
	for (int64_t i = 0; i < S->nm; i++)
		S->in_idx[fill[(size_t)(S->m[i].stage - 1) * (size_t)n + (size_t)S->m[i].dst]++] = i;
	free(fill);
	/* the staggered order: destinations rank+1, rank+2, ... mod N, i.e.
	 * the plain list rotated to start after the rank */
	enum cs_send_order order = S->o.order != CS_ORDER_PLATFORM ? S->o.order : S->p->order;
	if (order == CS_ORDER_STAGGERED) {
		int64_t *tmp = NULL;
		size_t tcap = 0;
		for (size_t k = 0; k + 1 < slots; k++) {
			int64_t a = S->out_off[k], b = S->out_off[k + 1];
			if (b - a < 2)
				continue;
			int32_t r = (int32_t)(k % (size_t)n);
			int64_t split = a;
			while (split < b && S->m[S->out_idx[split]].dst < r)
				split++;
			if ((size_t)(b - a) > tcap) {
				int64_t *q = realloc(tmp, (size_t)(b - a) * sizeof *q);
				if (!q) {
					free(tmp);
					return cs__fail(err, CS_ENOMEM, "out of memory timing");
				}
				tmp = q;
				tcap = (size_t)(b - a);
			}
			size_t w = 0;
			for (int64_t i = split; i < b; i++)
				tmp[w++] = S->out_idx[i];
			for (int64_t i = a; i < split; i++)
				tmp[w++] = S->out_idx[i];
			memcpy(S->out_idx + a, tmp, w * sizeof *tmp);
		}
		free(tmp);
	}
	/* blend records by rank and begin */
	int64_t nrec = 0;
	for (int32_t st = 1; st <= stages; st++) {
		size_t nb;
		cs_schedule_blends(S->s, st, &nb);
		nrec += (int64_t)nb;
	}
	S->rec = malloc((size_t)(nrec ? nrec : 1) * sizeof *S->rec);
	S->missing = calloc((size_t)(nrec ? nrec : 1), sizeof *S->missing);
	S->wait_off = calloc((size_t)S->nm + 1, sizeof *S->wait_off);
	if (!S->rec || !S->missing || !S->wait_off)
		return cs__fail(err, CS_ENOMEM, "out of memory timing");
	size_t ntb = 0;
	const struct cs_blend_traffic *tb = S->o.traffic ? cs_traffic_blends(S->o.traffic, &ntb) : NULL;
	if (tb && ntb != (size_t)nrec)
		return cs__fail(err, CS_EINVAL, "the traffic is not this schedule's: %zu blend records, "
		                "the schedule has %lld", ntb, (long long)nrec);
	const int64_t *truns = tb ? cs_traffic_blend_runs(S->o.traffic, &ntb) : NULL;
	if (tb && (!(S->rec_px = malloc((size_t)(nrec ? nrec : 1) * sizeof *S->rec_px)) ||
	           !(S->rec_runs = malloc((size_t)(nrec ? nrec : 1) * sizeof *S->rec_runs))))
		return cs__fail(err, CS_ENOMEM, "out of memory timing");
	int64_t g = 0;
	for (int32_t st = 1; st <= stages; st++) {
		/* by rank and begin: the blend programs */
		size_t nb;
		const struct cs_blend *b = cs_schedule_blends(S->s, st, &nb);
		const struct cs_rank_stage r0 = cs_schedule_rank(S->s, st, 0);
		for (size_t i = 0; i < nb; i++) {
			S->rec[g + (int64_t)i] = &b[r0.blends[i]];
			if (tb) {
				/* the traffic's records are in the stage's array order */
				const struct cs_blend_traffic *x = &tb[g + (int64_t)r0.blends[i]];
				const struct cs_blend *y = &b[r0.blends[i]];
				if (x->stage != st || x->rank != y->rank || x->begin != y->begin || x->end != y->end)
					return cs__fail(err, CS_EINVAL,
					                "the traffic is not this schedule's: its blend record %lld "
					                "is not stage %d's of rank %d at [%lld, %lld)",
					                (long long)(g + (int64_t)r0.blends[i] + 1), (int)st, (int)y->rank,
					                (long long)y->begin, (long long)y->end);
				S->rec_px[g + (int64_t)i] = x->pixels;
				S->rec_runs[g + (int64_t)i] = truns[g + (int64_t)r0.blends[i]];
			}
			S->rec_rank_off[(size_t)(st - 1) * (size_t)n + (size_t)b[r0.blends[i]].rank + 1]++;
		}
		g += (int64_t)nb;
	}
	for (size_t k = 1; k < slots; k++)
		S->rec_rank_off[k] += S->rec_rank_off[k - 1];
	/* each record waits for the messages of its remote sources: two passes,
	 * count then fill */
	for (int pass = 0; pass < 2; pass++) {
		int64_t *pos = NULL;
		if (pass == 1) {
			for (int64_t i = 0; i < S->nm; i++)
				S->wait_off[i + 1] += S->wait_off[i];
			S->wait_rec = malloc((size_t)(S->wait_off[S->nm] ? S->wait_off[S->nm] : 1) *
			                     sizeof *S->wait_rec);
			pos = malloc((size_t)(S->nm ? S->nm : 1) * sizeof *pos);
			if (!S->wait_rec || !pos) {
				free(pos);
				return cs__fail(err, CS_ENOMEM, "out of memory timing");
			}
			memcpy(pos, S->wait_off, (size_t)S->nm * sizeof *pos);
		}
		for (int32_t st = 1; st <= stages; st++)
			for (int32_t r = 0; r < n; r++) {
				const size_t k = (size_t)(st - 1) * (size_t)n + (size_t)r;
				for (int64_t gi = S->rec_rank_off[k]; gi < S->rec_rank_off[k + 1]; gi++) {
					const struct cs_blend *b = S->rec[gi];
					for (uint32_t j = 0; j < b->nsources; j++) {
						int32_t q = b->sources[j];
						if (q == r)
							continue;
						/* the receive from q: receives are by source */
						int64_t lo = S->in_off[k], hi = S->in_off[k + 1];
						while (lo < hi) {
							int64_t mid = lo + (hi - lo) / 2;
							if (S->m[S->in_idx[mid]].src < q)
								lo = mid + 1;
							else
								hi = mid;
						}
						if (lo == S->in_off[k + 1] || S->m[S->in_idx[lo]].src != q)
							continue; /* held, not received: nothing to wait for */
						int64_t mi = S->in_idx[lo];
						if (pass == 0) {
							S->wait_off[mi + 1]++;
							S->missing[gi]++;
						} else {
							S->wait_rec[pos[mi]++] = gi;
						}
					}
				}
			}
		free(pos);
	}
	return CS_OK;
}
