/* The flow engine's run of rank programs (run.c) as its parts share it:
 * the state of one timing, the building of the rank programs from a
 * schedule (programs.c) and the SimGrid driver (sg_run.c).  Private to
 * network/. */
#ifndef COMPSCHED_NET_RUN_H
#define COMPSCHED_NET_RUN_H

#include "net.h"

enum { E_ENTER, E_POSTED, E_RTS, E_CTS, E_LAT, E_CPU, E_UNSHARED };
enum { J_POST, J_RECV, J_BLEND };

struct event {
	double t;
	int64_t seq;
	int kind;
	int64_t a;
};

struct msg {
	int32_t src, dst, stage;
	bool rendezvous, arrived, intra;
	bool adaptive;   /* routing = ugal between groups: its route picked at the NIC */
	bool paced;      /* loopback_progress = calls or both: a rendezvous message inside a
	                  * node, whose flow moves only while its sender (both: and its
	                  * receiver) is inside MPI */
	int32_t via;     /* the intermediate group it was routed through, -1: the topology's route */
	double bytes, latency; /* latency: of its route (the minimal one for an adaptive message's
	                        * rendezvous requests) */
	double pack;     /* bytes its sender copies before posting it (0: sent in place) */
	int64_t qnext;   /* NIC queue (tx or rx wait) link, -1 */
	int64_t rtsnext; /* receiver's pending requests, -1 */
};

struct job {
	int kind;
	int64_t id;
	int64_t next;
};

struct rankstate {
	int32_t stage;    /* current stage, 1-based; stages+1 when finished */
	bool entered;
	int64_t sends, recvs, blends; /* outstanding in the current stage */
	bool cpu_busy;
	bool outside;         /* its core blends or packs: outside MPI (loopback_progress = calls) */
	int32_t npaced;       /* its paced messages whose flows run */
	int32_t npaced_in;    /* those it receives (loopback_progress = both) */
	int64_t jhead, jtail; /* CPU job queue */
	int64_t rts;          /* pending rendezvous requests for later stages */
};

struct cs_timing {
	int32_t nranks, nstages;
	bool gather; /* the last stage is the gather */
	double makespan;
	struct cs_stage_time *stages;
	struct cs_rank_time *ranks; /* nstages x nranks */
	int64_t flows, recomputes, unshared, visits;
	struct cs_message_time *msgs; /* nmsgs when asked for (cs_time_options.messages) */
	int64_t nmsgs;
	/* for resource names */
	cs_platform *platform;
	struct cs__net_layout lay;
};

struct sim {
	const cs_schedule *s;
	const cs_platform *p;
	struct cs_time_options o;
	double bpp;
	int32_t n, ns; /* ranks; stages timed (with the gather) */
	int32_t *node; /* by rank: its node */
	int32_t *nic;  /* by rank: its NIC, an endpoint of the topology */
	int64_t nnodes, nendpoints, nres, link0;
	struct cs__net_layout lay;
	bool *shared_cpu; /* by node */
	double *loop_latency; /* by node: a message's latency inside it */
	int32_t *routed;  /* by link: adaptive messages routed over it whose flows have not started */
	cs_flownet *fn;
	int64_t *fid; /* by message, with loopback_progress = calls: its running paced flow, or -1 */
	struct cs__engine eng; /* what times the flows: fn's, or SimGrid's */
	double *capacity;      /* nres */
	/* nres, with loopback_alltoall_by_ranks (else NULL): the capacity of
	 * resource r follows rule[r] by its flows where ruled[r] */
	struct cs__load_rule *rule;
	bool *ruled;
	/* messages, by stage then source then send order */
	struct msg *m;
	int64_t nm;
	int64_t *out_off;  /* (ns * n + 1): a rank's sends of a stage, in send order */
	int64_t *out_idx;
	int64_t *in_off;   /* (ns * n + 1): a rank's receives, by source */
	int64_t *in_idx;
	/* blend records: global id = rec_off[stage-1] + k, per rank by begin */
	const struct cs_blend **rec;
	int64_t *rec_px; /* by record: the pixels entering it (a traffic's), or NULL: dense */
	int64_t *rec_runs; /* by record with rec_px: its sources' runs in its range (-1: unknown) */
	int64_t *rec_rank_off; /* (ns * n + 1) */
	int32_t *missing;
	int64_t *wait_off, *wait_rec; /* records waiting on each message */
	/* NICs */
	int32_t *tx_busy, *rx_busy;
	int64_t *txq_head, *txq_tail, *rxq_head, *rxq_tail;
	/* ranks */
	struct rankstate *rs;
	struct cs__vec jobvec; /* the job pool, struct job, with a free list */
	int64_t jfree;
	int32_t *done_count; /* by stage: ranks that left it */
	/* events */
	struct cs__vec events; /* a binary heap of struct event */
	struct cs__vec ended;  /* struct ended: the flows ending now */
	int64_t seq;
	double now;
	double *res_bytes; /* ns x nres */
	cs_timing *t;
	bool oom;
	bool stopped; /* at the flow engine's budget (max_visits) */
};

/* The messages, their NIC queues and the blend records' waits of S's
 * schedule (programs.c); CS_ENOMEM or CS_OK. */
enum cs_status cs__run_build(struct sim *S, struct cs_err *err);
/* The events until every rank has left its last stage, the flows timed by
 * e (run.c). */
void cs__run_loop(struct sim *S, const struct cs__engine *e);
/* The resources a message from endpoint a to endpoint b crosses (its NICs
 * and route) into res; their count (run.c). */
int cs__run_nic_resources(const struct sim *S, int64_t a, int64_t b, int64_t *res);
#ifdef CS_HAVE_SIMGRID
/* The run under SimGrid, in a child process (sg_run.c). */
enum cs_status cs__run_simgrid(struct sim *S, struct cs_err *err);
#endif

#endif
