/* compsched: a schedule timed on a modeled network.
 *
 * A platform is a machine: nodes with R ranks each, a topology with
 * deterministic routes (3D torus with dimension-order routing, k-ary n-tree
 * fat tree with destination-mod-k routing, dragonfly with minimal routing,
 * or a crossbar: a non-blocking switch), link and NIC bandwidths, the
 * latency a message pays, the eager/rendezvous threshold, the blend rate,
 * the cores a node's ranks share, and a rank-to-node mapping.
 *
 * cs_time_schedule() runs every rank's part of the schedule as compsched-mpi
 * does (receives posted first, one packed message per partner and stage,
 * a blend record when its last source has arrived, no barrier between
 * stages) on that machine: each message is a flow through its sender's
 * NIC, the route's links and its receiver's NIC, and bandwidth is shared
 * max-min fairly among the flows crossing each resource (progressive
 * filling), recomputed whenever a flow starts or ends.  A NIC works its
 * queue in posting order with at most K messages in flight on each side.
 * The text form of a platform, its fields and the model's choices are
 * described in docs/network.md.
 *
 * Ownership: cs_platform_* constructors hand the caller a new platform,
 * released with cs_platform_free(); cs_time_schedule() hands a new
 * cs_timing, released with cs_timing_free().  Neither keeps the schedule
 * or the platform.  Returned pointers point into the object they came from
 * and live as long as it does. */
#ifndef COMPSCHED_NETWORK_H
#define COMPSCHED_NETWORK_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <compsched/choose.h>
#include <compsched/cost.h>
#include <compsched/schedule.h>
#include <compsched/status.h>
#include <compsched/traffic.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct cs_platform cs_platform;

/* The presets: "xt4", "fat-tree", "dragonfly", "crossbar", "frontier",
 * "aurora", "bgp", "here"; every value is cited in network/presets.c.
 * Index 0..count-1. */
CS_API size_t cs_platform_preset_count(void);
CS_API const char *cs_platform_preset_name(size_t i);
CS_API const char *cs_platform_preset_summary(size_t i);

/* The text form's fields, for help and manual pages (compsched platform
 * --fields, compsched-platform(5)): i in 0..count-1. */
struct cs_platform_field {
	const char *key;    /* "latency"; static */
	char values[96];    /* what it takes: "a number >= 0", "plain or staggered" */
	char fallback[32];  /* its value when a file leaves it out, or "required" */
	const char *what;   /* what it means; static */
};
CS_API size_t cs_platform_field_count(void);
/* false when i is out of range (or out of memory for a default). */
CS_API bool cs_platform_field(size_t i, struct cs_platform_field *out);

/* A preset by name.  CS_EINVAL names the presets when `name` is unknown. */
CS_API enum cs_status cs_platform_preset(const char *name, cs_platform **out, struct cs_err *err);
/* A platform from its text form (lines "key = value", '#' comments; see
 * docs/network.md).  `origin` names the text in messages ("file.txt").
 * Every field is range-checked; errors name the line and the field. */
CS_API enum cs_status cs_platform_parse(const char *text, const char *origin, cs_platform **out,
                                        struct cs_err *err);
/* cs_platform_parse() of a file's contents; a preset name is not a file. */
CS_API enum cs_status cs_platform_load(const char *path, cs_platform **out, struct cs_err *err);
/* A preset name or, when it is not one, a file. */
CS_API enum cs_status cs_platform_open(const char *name_or_path, cs_platform **out,
                                       struct cs_err *err);
/* NULL is accepted. */
CS_API void cs_platform_free(cs_platform *p);

/* Set one field as the text form would ("ranks_per_node", "2"); the same
 * checks apply.  Command-line overrides go through here. */
CS_API enum cs_status cs_platform_set(cs_platform *p, const char *key, const char *value,
                                      struct cs_err *err);
/* The platform in its text form, every field written: parsing the output
 * gives the same platform. */
CS_API enum cs_status cs_platform_write(const cs_platform *p, FILE *f, struct cs_err *err);
/* One field's value as the text form writes it ("1.96e10", "dragonfly 4 2
 * 8", "calls") into the caller's buf of cap bytes, NUL-terminated; a field
 * the text form leaves out (an empty table, a whole machine's torus_block)
 * reads as its default.  CS_EINVAL for a key that is no field, or one of
 * another topology (routing or global_bandwidth off a dragonfly,
 * oversubscription off a fat tree, torus_block off a torus); CS_ELIMIT
 * when cap is too small (err says how large). */
CS_API enum cs_status cs_platform_get(const cs_platform *p, const char *key, char *buf, size_t cap,
                                      struct cs_err *err);
CS_API const char *cs_platform_name(const cs_platform *p);
/* Equation 10's parameters on this platform: l_sendrecv = latency (no
 * hops), B_sendrecv = the smaller NIC direction, B_blend = blend_rate. */
CS_API struct cs_net cs_platform_equation_net(const cs_platform *p, double bytes_per_pixel);
/* "torus 8x8x8, 2 ranks per node, linear" into buf. */
CS_API void cs_platform_describe(const cs_platform *p, char *buf, size_t cap);
/* Nodes the topology has (for the crossbar: as many as the ranks need). */
CS_API int64_t cs_platform_nodes(const cs_platform *p, int32_t nranks);

/* The order in which a rank posts its sends of a stage.  PLAIN is a loop
 * over destinations in rank order, which makes every sender of an
 * all-to-all start on the same receiver; STAGGERED starts at the rank after
 * the sender (destination = rank + k mod N, k = 1, 2, ...). */
enum cs_send_order {
	CS_ORDER_PLATFORM = 0, /* what the platform says */
	CS_ORDER_PLAIN,
	CS_ORDER_STAGGERED,
};

/* What times the flows.  FLOW is the built-in max-min engine (network/);
 * SIMGRID times the same rank programs with SimGrid's flow and CPU models
 * (CM02, no cross traffic, no TCP window) on the same machine written as
 * SimGrid's platform, when the library was built with it: the independent
 * reference, slower (see docs/network.md for its times).  SimGrid can be
 * initialised once per process, so each SIMGRID timing runs in a child
 * process (fork) that loads the module compsched-simgrid.so (installed in
 * LIBDIR/compsched/, or $CS_SIMGRID_MODULE) and writes a temporary platform
 * file under $TMPDIR; the caller sees only the result. */
enum cs_engine {
	CS_ENGINE_FLOW = 0,
	CS_ENGINE_SIMGRID,
};
/* Whether this build has the engine. */
CS_API bool cs_engine_available(enum cs_engine e);

struct cs_time_options {
	double bytes_per_pixel;  /* 16 (RGBA float32) when 0 */
	bool lockstep;           /* every rank starts stage i when all finished i-1 */
	bool gather;             /* add the gather of the final pieces to rank 0 */
	enum cs_send_order order;
	enum cs_engine engine;   /* CS_EDEPENDENCY when the build lacks it */
	bool messages;           /* keep each message's times (cs_timing_messages) */
	/* What the schedule sends for a scene (compsched/traffic.h, the
	 * caller's, read during the call only): each message at its bytes on
	 * the wire and each blend at the pixels that entered it, in the
	 * traffic's format (bytes_per_pixel 0 takes it; another is refused).
	 * NULL: every pixel active, no header (the schedule's dense size). */
	const cs_traffic *traffic;
	/* Or, without a traffic, the images each schedule's traffic is counted
	 * on (cs_traffic_compute with the simulator's options sim, NULL: the
	 * defaults) by every call that times or bounds a schedule: for the
	 * calls that plan several (cs_sweep_row, cs_plan_auto_on), where one
	 * traffic cannot serve.  The caller's, used during the call only.  A
	 * streamed plan's bound (cs_time_bound_plan) has no schedule to count
	 * and refuses them. */
	cs_layers *layers;
	const struct cs_sim_options *sim;
	/* The flow engine's budget: a timing that has refilled this many
	 * flows in its max-min updates (cs_timing_visits counts them) stops
	 * with CS_ESTOPPED, and cs_sweep_row() and -a auto then keep the
	 * schedule's bound alone.  The engine's cost is not its messages but
	 * how far each end reaches: radix-k at N = 2049 on frontier (one round
	 * of 1.4 million flows coupled through a group's global links) ran
	 * past 40 minutes where 2-3 swap at 65536 takes seconds.  0: no limit
	 * (CS_TIME_VISITS_LIMIT is the tools' default); SimGrid ignores it. */
	int64_t max_visits;
};

/* The tools' budget for the flow engine (compsched time, compare and sweep,
 * where --force lifts it, and -a auto): 2^30 flow visits, 49 s to 13
 * minutes at the 1.4e6 to 2.2e7 visits a second measured here, four times
 * what radix-k at N = 262144 takes on a 256-group frontier (BENCHMARKS.md,
 * "A budget of flow visits"). */
#define CS_TIME_VISITS_LIMIT ((int64_t)1 << 30)

/* Per stage and rank: absolute times in seconds from the start. */
struct cs_rank_time {
	double start;       /* entered the stage (posted its receives) */
	double send_end;    /* its last send completed (start when none) */
	double recv_end;    /* its last receive arrived (start when none) */
	double blend_start, blend_end; /* first and last blend record (start when none) */
	double blend_busy;  /* seconds spent blending */
	double end;         /* left the stage */
};

/* A resource's load in one stage: the bytes that crossed it, and the
 * fraction of its capacity over the stage's span that they used. */
struct cs_resource_load {
	int64_t id;         /* -1 when the stage moved nothing */
	double bytes;
	double utilisation;
};

struct cs_stage_time {
	int32_t stage;      /* 1..stages; stages + 1 is the gather when asked */
	double start, end;  /* first rank in, last rank out */
	double exchange;    /* max over ranks of (last send or receive - start) */
	double blend;       /* max over ranks of blend_busy */
	double slowest;     /* max over ranks of end - start */
	struct cs_resource_load link, nic; /* the busiest of each kind */
};

/* One message as the engine timed it: all of a stage's ranges from src to
 * dst travel as one message (as compsched-mpi sends them).  Absolute times
 * in seconds from the start. */
struct cs_message_time {
	int32_t stage;      /* 1..stages; stages + 1 is the gather */
	int32_t src, dst;
	double bytes;
	double posted;      /* the sender posted it (after its send overhead) */
	double start;       /* its data began to move (after latency, and the
	                     * rendezvous handshake when it is one) */
	double end;         /* its last byte arrived */
	double usable;      /* the receiver had it: in its stage, after its
	                     * receive overhead */
};

typedef struct cs_timing cs_timing;

/* Time a valid schedule (cs_schedule_validate() first: the engine trusts
 * it) on a platform.  CS_EINVAL when the platform cannot hold N ranks (a
 * torus with fewer than ceil(N / R) nodes, a mapping file of another
 * length). */
CS_API enum cs_status cs_time_schedule(const cs_schedule *s, const cs_platform *p,
                                       const struct cs_time_options *o, cs_timing **out,
                                       struct cs_err *err);
CS_API void cs_timing_free(cs_timing *t);

CS_API double cs_timing_makespan(const cs_timing *t);
/* Stages timed: the schedule's, plus one for the gather when asked. */
CS_API int32_t cs_timing_stages(const cs_timing *t);
CS_API const struct cs_stage_time *cs_timing_stage(const cs_timing *t, int32_t stage);
/* The N records of one stage; NULL outside 1..cs_timing_stages(). */
CS_API const struct cs_rank_time *cs_timing_ranks(const cs_timing *t, int32_t stage);
/* The messages, stage by stage, by source, then in the send order, when
 * cs_time_options.messages was set (else NULL, *count 0). */
CS_API const struct cs_message_time *cs_timing_messages(const cs_timing *t, int64_t *count);
/* The timing as a trace in the trace-event JSON format that Perfetto
 * (ui.perfetto.dev) and chrome://tracing open: a process per rank, its
 * threads the stages, sends, receive waits and blends (the intervals of
 * cs_rank_time), each message a flow arrow from its posting to when the
 * receiver had it (timed with cs_time_options.messages; without, no
 * arrows), and per stage the busiest link's and NIC's utilisation as
 * counters.  `title` names the run in the trace's metadata.  CS_EIO when
 * the stream fails. */
CS_API enum cs_status cs_timing_write_trace(const cs_timing *t, const char *title, FILE *f,
                                            struct cs_err *err);
/* A timeline to write as a trace, whoever made it: the model
 * (cs_timing_write_trace builds one) or compsched-mpi's measured run. */
struct cs_trace {
	const char *title;   /* the run, in the trace's metadata (or NULL) */
	const char *source;  /* what modeled or measured it (or NULL) */
	int32_t ranks, stages; /* stages: records per rank, the gather included */
	bool gather;         /* the last of them is the gather */
	const struct cs_rank_time *times; /* stages x ranks, stage-major, seconds */
	const struct cs_message_time *messages; /* nmessages of them, or NULL */
	int64_t nmessages;
	const double *clock_offset, *clock_error; /* per rank, seconds, or NULL */
	/* per rank: its host's CLOCK_REALTIME minus the clock its times were
	 * taken on, read when the offset was measured, or NULL.  Ranks of one
	 * host share CLOCK_REALTIME, so there clock_offset[r] - (ref[0] -
	 * ref[r]) is the offset's own error. */
	const double *clock_reference;
	double makespan;
};
/* The trace of cs_timing_write_trace without the model's counters.
 * CS_EINVAL names a message outside the ranks or stages; the caller's
 * arrays are only read. */
CS_API enum cs_status cs_trace_write(const struct cs_trace *t, FILE *f, struct cs_err *err);
/* Engine statistics: flows (messages and shared-core blends), the times
 * the max-min allocation was recomputed, and the messages the platform's
 * unshared_bytes kept out of the sharing (no flow; docs/network.md). */
CS_API int64_t cs_timing_flows(const cs_timing *t);
CS_API int64_t cs_timing_recomputes(const cs_timing *t);
/* Flows refilled in those recomputations, summed (the engine's work;
 * cs_time_options' max_visits bounds it); 0 with SimGrid. */
CS_API int64_t cs_timing_visits(const cs_timing *t);
CS_API int64_t cs_timing_unshared(const cs_timing *t);
/* A resource's name ("link (1,2,0)+x", "nic-out 17", ...) into buf. */
CS_API void cs_timing_resource_name(const cs_timing *t, int64_t id, char *buf, size_t cap);

/* A lower bound on the makespan cs_time_schedule() would give under o
 * (free running or lockstep, the gather), from the schedule's bytes alone
 * (network/bound.c says which terms and why each holds): the busiest NIC,
 * loopback, node's cores, or cut of the topology (every byte leaving a
 * dragonfly group, a torus half, a fat-tree subtree crosses one of its
 * links) at its capacity, and the slowest rank's stages one after another.
 * Costs a pass over the schedule, none of the engine's events. */
struct cs_time_bound {
	double makespan;   /* the bound, seconds: the larger of the two below */
	double ranks;      /* the ranks' stages (lockstep: the stages' slowest, summed) */
	double resource;   /* the busiest resource or cut */
	char binding[160]; /* the term that gives makespan, in words */
	int64_t messages;  /* messages the flow engine would time (records, when streamed) */
	bool streamed;     /* from cs_time_bound_plan(): no schedule was kept */
};
CS_API enum cs_status cs_time_bound(const cs_schedule *s, const cs_platform *p,
                                    const struct cs_time_options *o, struct cs_time_bound *out,
                                    struct cs_err *err);
/* The same without planning the schedule whole: the planner's records
 * streamed through the bound one at a time, for a schedule too large to
 * hold (direct send at N = 65536: 4.3e9 messages).  Terms that need a
 * message's exact count (latencies per NIC slot, per-message CPU time) are
 * left out, so it is a bound still, no tighter. */
CS_API enum cs_status cs_time_bound_plan(const struct cs_plan_params *params, const cs_platform *p,
                                         const struct cs_time_options *o,
                                         struct cs_time_bound *out, struct cs_err *err);

/* One row of a sweep, measured once for every tool that prints one
 * (`compsched sweep`, `compsched compare`, Python's sweep()): params
 * planned, costed (section 4.1's totals, each stage's largest partner
 * count) and predicted by equation 10 under net.  A plan the planner
 * estimates at more than CS_CHOOSE_MESSAGE_LIMIT messages is not made
 * (planned false; messages is the estimate).  With a platform (p not
 * NULL): the lower bound (from the schedule, or its records streamed when
 * it was not planned; bounded false when there is none: on images, o->
 * layers, an unplanned schedule has no traffic to bound, and the dense
 * bound would not bound a sparse time) and, when `time` is set and the schedule has at most
 * CS_CHOOSE_TIME_LIMIT messages, the engine's makespan under o (timed; a
 * timing that reaches o->max_visits is not an error: stopped, untimed).
 * With cost not NULL a planned row's cost is handed back (the caller frees
 * it; NULL otherwise), for cs_sweep_stats_add(). */
#define CS_SWEEP_MAX_STAGES 64
struct cs_sweep_row {
	bool planned, timed, bounded;
	int64_t messages;                /* the schedule's, or the planner's estimate */
	struct cs_cost_totals totals;    /* planned rows */
	int32_t max_partners[CS_SWEEP_MAX_STAGES]; /* stage i + 1's largest partner count */
	struct cs_prediction predicted;  /* equation 10; planned rows */
	double t_sim;                    /* the engine's makespan, or -1 */
	struct cs_time_bound bound;      /* on a platform; zero without */
	bool stopped; /* the timing reached o->max_visits: not timed, its bound stands */
};
CS_API enum cs_status cs_sweep_row(const struct cs_plan_params *params, const struct cs_net *net,
                                   const cs_platform *p, const struct cs_time_options *o,
                                   bool time, struct cs_sweep_row *row, cs_cost **cost,
                                   struct cs_err *err);

/* -a auto on a modeled machine: cs_plan_auto()'s candidates (equation 10
 * filled in under net), each timed with cs_time_schedule() on the platform
 * under o, and ranked by the simulated makespan (.simulated); why->
 * by_simulation is set.  Direct send and radix-k with large rounds at big N
 * take seconds each to time (docs/network.md gives the engine's speed). */
CS_API enum cs_status cs_plan_auto_on(const struct cs_plan_params *params, const struct cs_net *net,
                                      const cs_platform *platform,
                                      const struct cs_time_options *o, struct cs_choice *why,
                                      cs_schedule **out, struct cs_err *err);

#ifdef __cplusplus
}
#endif
#endif
