/* compsched: the paper's cost model (section 4.1, equations 1-10).
 *
 * Per stage i and rank r: nsend and nrecv (distinct partners), psend and
 * precv (pixels), pblend (pixels entering the rank's blends: the sum over
 * its blend records of length x number of sources).  Aggregates follow
 * equation 9, taking at each stage the maximum over ranks (section 4.4's
 * worst case) and summing over stages.
 *
 * Ownership: cs_cost_create() hands the caller a new cs_cost, released with
 * cs_cost_free(); it does not keep the schedule.  Returned pointers point
 * into the cs_cost. */
#ifndef COMPSCHED_COST_H
#define COMPSCHED_COST_H

#include <stdbool.h>

#include <compsched/planner.h>
#include <compsched/schedule.h>

#ifdef __cplusplus
extern "C" {
#endif

struct cs_rank_cost {
	int32_t nsend, nrecv;
	int64_t psend, precv, pblend;
};

struct cs_stage_cost {
	int32_t stage;
	size_t messages;
	int32_t max_nsend, max_nrecv;
	int32_t max_partners;   /* max over ranks of max(nsend, nrecv) */
	int64_t max_psend, max_precv;
	int64_t max_psendrecv;  /* max over ranks of max(psend, precv) */
	int64_t max_pblend;
	int64_t pixels_moved;   /* sum over messages: traffic on the network */
};

struct cs_cost_totals {
	int32_t stages;
	/* Equation 9: per-stage maxima summed over stages. */
	int64_t nsendrecv, psendrecv, pblend;
	/* The busiest single rank: max over ranks of that rank's own sums. */
	int64_t rank_nsendrecv, rank_psendrecv, rank_pblend;
	int64_t pixels_moved;
	size_t messages;
};

/* Machine parameters of equation 10.  Bytes per pixel turn pixel counts
 * into bytes; bandwidths are in bytes per second. */
struct cs_net {
	double latency;          /* l_sendrecv, seconds per send or receive */
	double bandwidth;        /* B_sendrecv, bytes per second */
	double blend_rate;       /* B_blend, bytes of input pixels blended per second */
	double bytes_per_pixel;  /* 16 for RGBA float32 */
};

/* Defaults resembling the paper's Cray XT4 (SeaStar2, 2.6 GHz Opteron):
 * 7 us per message, 1.6 GB/s, 1.2 GB/s of blend input, 16 bytes/pixel. */
CS_API struct cs_net cs_net_default(void);

struct cs_prediction {
	double t_latency, t_transfer, t_blend;
	double t_comp;      /* equation 10: the upper bound from the aggregates */
	double t_comp_rank; /* equation 8's first line: the slowest rank's sum of
	                       per-stage max(send, receive) plus blend time */
};

typedef struct cs_cost cs_cost;

CS_API enum cs_status cs_cost_create(const cs_schedule *s, cs_cost **out, struct cs_err *err);
CS_API void cs_cost_free(cs_cost *cost);

CS_API int32_t cs_cost_ranks(const cs_cost *c);
CS_API int64_t cs_cost_pixels(const cs_cost *c);
CS_API const struct cs_cost_totals *cs_cost_totals(const cs_cost *c);
/* stage in 1..totals->stages; NULL outside. */
CS_API const struct cs_stage_cost *cs_cost_stage(const cs_cost *c, int32_t stage);
/* The N per-rank records of one stage; NULL outside. */
CS_API const struct cs_rank_cost *cs_cost_stage_ranks(const cs_cost *c, int32_t stage);

CS_API enum cs_status cs_cost_predict(const cs_cost *c, const struct cs_net *net,
                                      struct cs_prediction *out, struct cs_err *err);

/* Equation 8 for one stage: the largest over ranks of max(send, receive)
 * plus blend time; 0 outside 1..stages.  net is not checked: pass one that
 * cs_cost_predict() accepted. */
CS_API double cs_cost_stage_time(const cs_cost *c, int32_t stage, const struct cs_net *net);
/* Equation 8 for one rank, summed over stages (its own records only: on a
 * slice, exact for the slice's rank); 0 for a rank outside 0..N-1.  net as
 * for cs_cost_stage_time(). */
CS_API double cs_cost_rank_time(const cs_cost *c, int32_t rank, const struct cs_net *net);

/* Section 5's and Figure 7's statistics of one algorithm over many N:
 * zero-initialise, add each schedule's cost, then read the fields (means
 * are sums / count). */
struct cs_sweep_stats {
	int32_t count;                 /* schedules with at least one stage */
	double psr_max, psr_sum;       /* Psendrecv in P (equation 9) */
	double pb_max, pb_sum;         /* Pblend in P */
	int32_t psr_at, pb_at;         /* N of the maxima */
	int64_t nsr_max;               /* Nsendrecv */
	int32_t nsr_max_at;
	double nsr_ceil_sum, nsr_floor_sum; /* Nsendrecv / ceil(log2 N), / floor(log2 N) */
	int64_t partner_hist[6];       /* per-stage maxima of partners 1..4; [5]: 5 or more */
	int64_t stages;
};
CS_API void cs_sweep_stats_add(struct cs_sweep_stats *st, const cs_cost *c);

/* Equation 8 with MPI's two protocols: a message (all ranges one rank sends
 * another in a stage, packed) of at most eager_limit bytes costs
 * net->latency, a larger one net->latency + rendezvous_extra (the
 * request-to-send handshake).  Per stage, the slowest rank's max(send,
 * receive) time is the exchange and the largest blend the blend time;
 * stages add up.  eager_limit <= 0 treats every message as eager. */
struct cs_protocol_time {
	double t_exchange, t_blend, t_total;
};
CS_API enum cs_status cs_predict_protocol(const cs_schedule *s, const struct cs_net *net,
                                          double eager_limit, double rendezvous_extra,
                                          struct cs_protocol_time *out, struct cs_err *err);

#ifdef __cplusplus
}
#endif
#endif
