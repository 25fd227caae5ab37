/* compsched: the schedule model.
 *
 * A schedule says, for N ranks compositing an image of P pixels in scanline
 * order, which rank sends which pixel range to which rank at each stage and
 * which ranks' data each rank blends, in visibility order.  Ranks are
 * 0..N-1 (rank r is the paper's processor r+1); pixel ranges are half-open
 * [begin, end) with 64-bit indices; stages count from 1 as in the paper.
 *
 * Semantics (the validator enforces them):
 *  - before stage 1 every rank holds [0, P) of its own partial image;
 *  - the messages of a stage read what the sender held before the stage;
 *  - a blend record covers [begin, end) with constant sources listed front
 *    to back (the rank itself included when it contributes); after a stage a
 *    rank holds exactly what its blend records produced, and a rank with no
 *    record in a stage keeps what it held;
 *  - `final` is the ownership after the last stage and partitions [0, P).
 *
 * Ownership: a cs_schedule is immutable once made by the planner or the JSON
 * loader; every pointer returned by an accessor points into the schedule and
 * stays valid until cs_schedule_free().  The caller never frees them. */
#ifndef COMPSCHED_SCHEDULE_H
#define COMPSCHED_SCHEDULE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <compsched/status.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Limits: ranks fit comfortably in int32 and pixel indices stay exact in the
 * JSON numbers (IEEE doubles) that every JSON reader uses. */
#define CS_MAX_RANKS  ((int32_t)1 << 20)
#define CS_MAX_PIXELS ((int64_t)1 << 53)

struct cs_range {
	int64_t begin, end;
};

/* Radix-k's rules for factoring N near a target k when no factors are
 * given (planner/radix_k.c says how each reads its source):
 * - CS_K_RULE_MINIGRAPHICS, the default: Sandia miniGraphics'
 *   RadixKBase::generateK: the target when it divides, else the largest
 *   divisor below it, else the smallest one above; N = 9 -> 3, 3; 18 ->
 *   6, 3; 323 -> 17, 19.
 * - CS_K_RULE_ICET: IceT's radixkGetK (src/strategies/radixk.c): the
 *   target when it divides, else the divisor nearest it in [2, 2k), else
 *   the smallest one from 2k up to sqrt of what remains, else all that
 *   remains as one round; N = 9 -> 9; 18 -> 9, 2; 323 -> 323. */
enum cs_k_rule {
	CS_K_RULE_MINIGRAPHICS = 0,
	CS_K_RULE_ICET = 1,
};
#define CS_K_RULE_COUNT 2
/* Factor lists are at most this long (log2 of CS_MAX_RANKS rounds). */
#define CS_RADIX_K_MAX_FACTORS 32

/* How a schedule was made, as its file records it (the "parameters" object
 * of the format, README): the planner fills it, the reader gives back what
 * a file holds (all zero for a file without it).
 *  - radix-k: the factors its rounds used (nk of them, 0 for the other
 *    algorithms), and when a rule chose them, the rule and its target
 *    (k_target 0: the factors were given);
 *  - -a auto (chosen true): what ranked the candidates, `by` "equation 10"
 *    (with the model: latency s, bandwidth and blend rate B/s, bytes per
 *    pixel) or "platform" (its name and the engine, "flow" or "simgrid");
 *    the winner's time in seconds (equation 10's T_comp, or the simulated
 *    makespan), and the runner-up's algorithm ("" when there was none),
 *    factors and time. */
struct cs_parameters {
	size_t nk;
	int32_t k[CS_RADIX_K_MAX_FACTORS];
	int32_t k_target;
	enum cs_k_rule k_rule;
	bool chosen;
	char by[16];
	double latency, bandwidth, blend_rate, bytes_per_pixel;
	char platform[64], engine[16];
	double time;
	char runner_up[32];
	size_t runner_up_nk;
	int32_t runner_up_k[CS_RADIX_K_MAX_FACTORS];
	double runner_up_time;
};

struct cs_message {
	int32_t src, dst;
	int64_t begin, end;
};

struct cs_blend {
	int32_t rank;
	uint32_t nsources;
	int64_t begin, end;
	const int32_t *sources; /* nsources ranks, front to back */
};

/* A group of one stage: its ranks in image-partition assignment order and the
 * piece each entry is responsible for after the stage.  A rank may appear
 * more than once (padded binary swap lets one rank stand in for empty tree
 * slots); an empty range means the entry holds nothing afterwards. */
struct cs_group {
	uint32_t size;
	const int32_t *ranks;
	const struct cs_range *ranges;
};

struct cs_piece {
	int32_t rank;
	int64_t begin, end;
};

/* The compositing tree.  A leaf (stage 0, group -1) is one rank; an internal
 * node names the group, in stages[stage].groups, formed when its children
 * merge.  Leaves read left to right give the visibility order. */
struct cs_tree_node {
	int32_t stage;
	int32_t group;
	int32_t rank;            /* leaves only; -1 for internal nodes */
	uint32_t nchildren;
	const uint32_t *children; /* indices into the node array */
};

typedef struct cs_schedule cs_schedule;

/* NULL is accepted. */
CS_API void cs_schedule_free(cs_schedule *schedule);

CS_API const char *cs_schedule_algorithm(const cs_schedule *s);
CS_API int32_t cs_schedule_ranks(const cs_schedule *s);
CS_API int64_t cs_schedule_width(const cs_schedule *s);
CS_API int64_t cs_schedule_height(const cs_schedule *s);
CS_API int64_t cs_schedule_pixels(const cs_schedule *s);
/* The visibility order, front to back: N ranks; NULL for a slice. */
CS_API const int32_t *cs_schedule_order(const cs_schedule *s);
CS_API int32_t cs_schedule_stages(const cs_schedule *s);
/* How it was made (struct cs_parameters above); never NULL. */
CS_API const struct cs_parameters *cs_schedule_parameters(const cs_schedule *s);

/* Per-stage records, stage in 1..cs_schedule_stages(); *count receives the
 * number of records.  An out-of-range stage gives NULL and *count = 0. */
CS_API const struct cs_group *cs_schedule_groups(const cs_schedule *s, int32_t stage, size_t *count);
CS_API const struct cs_message *cs_schedule_messages(const cs_schedule *s, int32_t stage, size_t *count);
CS_API const struct cs_blend *cs_schedule_blends(const cs_schedule *s, int32_t stage, size_t *count);

CS_API const struct cs_piece *cs_schedule_final(const cs_schedule *s, size_t *count);
CS_API const struct cs_tree_node *cs_schedule_tree(const cs_schedule *s, size_t *count, uint32_t *root);

/* One rank's program for one stage: where its records are.  Each list holds
 * positions in that stage's cs_schedule_messages() (sends, receives) or
 * cs_schedule_blends() (blends) array; the schedule owns them, and they
 * stay valid until cs_schedule_free().  Sends are ordered by destination,
 * then begin; receives by source, then begin; blends by begin.  The lists
 * of ranks 0..N-1 lie one after another in memory, so rank 0's `sends`
 * pointer also starts the whole stage's messages in (src, dst, begin)
 * order, and its `recvs` pointer in (dst, src, begin) order (N lists,
 * summing to the stage's message count when every rank is in range).
 * Records whose ranks are out of range are in no list (validation reports
 * them).  send_partners and recv_partners count the distinct destinations
 * and sources: the messages the rank posts and awaits when it packs one
 * message per partner, as the executors do. */
struct cs_rank_stage {
	const size_t *sends, *recvs, *blends;
	size_t nsends, nrecvs, nblends;
	uint32_t send_partners, recv_partners;
};

/* Rank `rank`'s part of stage `stage` (1..cs_schedule_stages()); all zero
 * and NULL for an out-of-range stage or rank.  O(1). */
CS_API struct cs_rank_stage cs_schedule_rank(const cs_schedule *s, int32_t stage, int32_t rank);

/* Slices.  cs_schedule_slice() makes rank `rank`'s part of a whole schedule
 * as a new schedule (*out, the caller frees it with cs_schedule_free()):
 * the header, the rank's depth in the visibility order, per stage the
 * messages it sends or receives (in the whole schedule's order), its blend
 * records, its own entries of each group it is in (one group record of
 * those entries: the rank and its piece), and its final pieces; no tree (count 0)
 * and no order (cs_schedule_order() gives NULL).  Every accessor works on
 * it; cs_schedule_rank() knows the slice's own rank only (others get an
 * empty program).  CS_EINVAL for a rank out of range or a slice of a slice.
 * A slice of a log-depth schedule holds O(stages) records whatever N. */
CS_API enum cs_status cs_schedule_slice(const cs_schedule *s, int32_t rank, cs_schedule **out,
                                        struct cs_err *err);
/* The rank a slice is of; -1 for a whole schedule. */
CS_API int32_t cs_schedule_slice_rank(const cs_schedule *s);
/* Rank `rank`'s position in the visibility order (0 = front); -1 for a rank
 * out of range, or another rank than a slice's own.  O(N) on a whole
 * schedule, O(1) on a slice. */
CS_API int32_t cs_schedule_depth(const cs_schedule *s, int32_t rank);

/* Check every rule of the model above: field ranges, messages that read data
 * the sender holds, blends whose sources' data has arrived and whose sources
 * are depth-adjacent layers in front-to-back order, groups that agree with
 * the data each rank holds, a tree whose leaves are the visibility order and
 * whose nodes name every group once, and a final list that partitions
 * [0, P) into fully composited pieces.  On failure err->msg names the field
 * by its JSON path, e.g. "stages[2].messages[17].end: 1048577 > pixels".
 * A slice is checked for what it shows alone: its records' ranges and
 * types, and that each is its rank's; the rules across ranks were checked
 * on the whole schedule where it was planned. */
CS_API enum cs_status cs_schedule_validate(const cs_schedule *s, struct cs_err *err);

#ifdef __cplusplus
}
#endif
#endif
