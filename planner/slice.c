/* Slices: rank r's part of a schedule, a schedule object of its own.
 *
 * A slice keeps the header (algorithm, N, the image), the rank's depth in
 * the visibility order (not the whole order: N numbers), every stage's
 * messages that the rank sends or receives, its blend records, its own
 * entries of the groups it is in (a group says what piece the rank is
 * responsible for; the other entries are its partners', and 2-3 swap's
 * last group holds all N), and its final pieces; no tree (O(N) nodes, used
 * by no executor).  So a slice of a
 * log-depth schedule is O(stages) records, whatever N: what a rank of a
 * 64K-rank job can hold, where the whole 2-3 swap schedule is 212 MiB.
 *
 * A slice is validated for what it can show alone (record ranges and
 * types, that every record is the rank's); the rules that span ranks
 * (data held, coverage, groups against holdings) were checked on the whole
 * schedule it was cut from. */
#include <stdlib.h>
#include <string.h>

#include "internal.h"

cs_schedule *cs__slice_new(const char *algorithm, int32_t nranks, int64_t width, int64_t height,
                           int32_t rank, int32_t depth)
{
	cs_schedule *s = cs__schedule_blank();
	if (s && !cs__set_header(s, algorithm, nranks, width, height, NULL, rank, depth)) {
		cs_schedule_free(s);
		return NULL;
	}
	return s;
}

enum cs_status cs_schedule_slice(const cs_schedule *s, int32_t rank, cs_schedule **out,
                                 struct cs_err *err)
{
	*out = NULL;
	if (s->slice >= 0)
		return cs__fail(err, CS_EINVAL, "the schedule is already rank %d's slice", (int)s->slice);
	if (rank < 0 || rank >= s->nranks)
		return cs__fail(err, CS_EINVAL, "rank %d is not in 0..%d", (int)rank, (int)s->nranks - 1);
	cs_schedule *t = cs__slice_new(s->algorithm, s->nranks, s->width, s->height, rank,
	                               cs_schedule_depth(s, rank));
	if (!t)
		return cs__fail(err, CS_ENOMEM, "out of memory slicing rank %d", (int)rank);
	t->params = s->params; /* how the whole was made */
	cs__set_stages(t, s->nstages);
	for (int32_t st = 1; st <= s->nstages && !t->oom; st++) {
		size_t ng, nm, nb;
		const struct cs_group *g = cs_schedule_groups(s, st, &ng);
		(void)ng;
		const struct cs_message *m = cs_schedule_messages(s, st, &nm);
		const struct cs_blend *b = cs_schedule_blends(s, st, &nb);
		/* the rank's own entries of each group it is in (a padded binary
		 * swap rank may stand in twice): 2-3 swap's last group holds all
		 * N, so the entries come from the rank program's group index */
		const struct cs_stage_program *pg = &s->stages[st - 1].prog;
		const uint64_t *ge = pg->gent + pg->goff[rank];
		const size_t nge = pg->goff[rank + 1] - pg->goff[rank];
		int32_t *rk = malloc((nge ? nge : 1) * sizeof *rk);
		struct cs_range *rg = malloc((nge ? nge : 1) * sizeof *rg);
		if (!rk || !rg) {
			free(rk);
			free(rg);
			cs_schedule_free(t);
			return cs__fail(err, CS_ENOMEM, "out of memory slicing rank %d", (int)rank);
		}
		for (size_t q = 0; q < nge; q++) {
			rk[q] = rank;
			rg[q] = g[ge[q] >> 32].ranges[(uint32_t)ge[q]];
		}
		for (size_t i = 0, e; i < nge; i = e) { /* one record a group */
			for (e = i; e < nge && ge[e] >> 32 == ge[i] >> 32; e++)
				;
			cs__add_group(t, st, (uint32_t)(e - i), rk + i, rg + i);
		}
		free(rk);
		free(rg);
		/* the rank program: its sends, then its receives, each in the
		 * whole schedule's order, which keeps a canonical schedule's
		 * slice canonical */
		const struct cs_rank_stage p = cs_schedule_rank(s, st, rank);
		size_t i = 0, j = 0;
		while (i < p.nsends || j < p.nrecvs) {
			/* merge by position: the slice lists its messages in the
			 * order of the whole schedule */
			size_t k = j >= p.nrecvs || (i < p.nsends && p.sends[i] < p.recvs[j]) ? p.sends[i++]
			                                                                       : p.recvs[j++];
			cs__add_message(t, st, m[k].src, m[k].dst, m[k].begin, m[k].end);
		}
		for (size_t k = 0; k < p.nblends; k++) {
			const struct cs_blend *x = &b[p.blends[k]];
			cs__add_blend(t, st, x->rank, x->begin, x->end, x->nsources, x->sources);
		}
	}
	size_t nf;
	const struct cs_piece *f = cs_schedule_final(s, &nf);
	for (size_t i = s->foff[rank]; i < s->foff[rank + 1]; i++)
		cs__add_final(t, rank, f[s->fat[i]].begin, f[s->fat[i]].end);
	enum cs_status st = cs__finish(t, err);
	if (st != CS_OK) {
		cs_schedule_free(t);
		return st;
	}
	*out = t;
	return CS_OK;
}

int32_t cs_schedule_slice_rank(const cs_schedule *s) { return s->slice; }

int32_t cs_schedule_depth(const cs_schedule *s, int32_t rank)
{
	if (rank < 0 || rank >= s->nranks)
		return -1;
	if (s->slice >= 0)
		return rank == s->slice ? s->depth : -1;
	for (int32_t d = 0; d < s->nranks; d++)
		if (s->order[d] == rank)
			return d;
	return -1;
}
