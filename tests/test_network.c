/* The network model (network/): the flow engine on cases worked by hand,
 * routes, platforms and their checks, and schedules on the crossbar
 * against equation 8.  Links the static library for the engine's internal
 * interface (net.h). */
#define _GNU_SOURCE /* dladdr */
#include <dlfcn.h>
#include <math.h>
#include <unistd.h>

#include "common.h"
#include "net.h"

static bool close_rel(double a, double b, double tol)
{
	return fabs(a - b) <= tol * fmax(fabs(a), fabs(b)) || (a == 0 && b == 0);
}

#define REQUIRE_CLOSE(a, b, tol)                                                             \
	REQUIRE(close_rel((a), (b), (tol)), "%s:%d: %s = %.17g, %s = %.17g", __FILE__, __LINE__, \
	        #a, (double)(a), #b, (double)(b))

/* Run the engine until every flow has ended; ends[tag] gets each flow's end. */
static void drain(cs_flownet *f, double *ends, int nflows)
{
	double now = 0;
	int left = nflows;
	while (left > 0) {
		ck_assert(cs__fn_update(f, now));
		now = cs__fn_next(f);
		ck_assert(isfinite(now));
		int64_t tag, id;
		while (cs__fn_pop(f, now * (1 + 1e-12), &tag, &id)) {
			ends[tag] = now;
			cs__fn_release(f, id);
			left--;
		}
	}
}

START_TEST(two_flows_share_a_link)
{
	/* resources: 0 = the shared link, 1 and 2 = private links */
	const double cap[3] = {1e9, 1e9, 1e9};
	cs_flownet *f = cs__fn_new(3, cap, 4);
	ck_assert_ptr_nonnull(f);
	const int64_t ra[2] = {0, 1}, rb[2] = {0, 2}, one[1] = {1};
	double ends[2];
	/* one flow alone: 1e6 bytes at 1e9 B/s */
	ck_assert_int_ge(cs__fn_add(f, 0, one, 1, 1e6, INFINITY, 0), 0);
	drain(f, ends, 1);
	const double alone = ends[0];
	ck_assert(alone == 1e-3);
	cs__fn_free(f);
	f = cs__fn_new(3, cap, 4);
	ck_assert_int_ge(cs__fn_add(f, 0, ra, 2, 1e6, INFINITY, 0), 0);
	ck_assert_int_ge(cs__fn_add(f, 0, rb, 2, 1e6, INFINITY, 1), 0);
	drain(f, ends, 2);
	/* sharing link 0: each at half the rate, twice the time */
	ck_assert(ends[0] == 2 * alone && ends[1] == 2 * alone);
	cs__fn_free(f);
	/* disjoint links: neither slows the other */
	f = cs__fn_new(3, cap, 4);
	const int64_t r1[1] = {1}, r2[1] = {2};
	ck_assert_int_ge(cs__fn_add(f, 0, r1, 1, 1e6, INFINITY, 0), 0);
	ck_assert_int_ge(cs__fn_add(f, 0, r2, 1, 1e6, INFINITY, 1), 0);
	drain(f, ends, 2);
	ck_assert(ends[0] == alone && ends[1] == alone);
	cs__fn_free(f);
}
END_TEST

START_TEST(max_min_by_hand)
{
	/* Links A (capacity 1) and B (capacity 2); flow 0 crosses both, flow
	 * 1 only A, flow 2 only B.  A saturates first: flows 0 and 1 at 1/2;
	 * flow 2 takes the rest of B, 3/2.  When flow 1 ends, A holds flow 0
	 * alone (share 1) and B shares 1 and 1: both run at 1. */
	const double cap[2] = {1, 2};
	cs_flownet *f = cs__fn_new(2, cap, 4);
	const int64_t r0[2] = {0, 1}, r1[1] = {0}, r2[1] = {1};
	ck_assert_int_ge(cs__fn_add(f, 0, r0, 2, 2.0, INFINITY, 0), 0);
	ck_assert_int_ge(cs__fn_add(f, 0, r1, 1, 0.5, INFINITY, 1), 0);
	ck_assert_int_ge(cs__fn_add(f, 0, r2, 1, 3.0, INFINITY, 2), 0);
	double ends[3];
	drain(f, ends, 3);
	/* flow 1: 0.5 at rate 1/2 -> t = 1.  Then flow 0 has 1.5 left at rate 1
	 * (A alone caps it at 1; B shares 1 and 1), flow 2 has 3 - 1.5 = 1.5
	 * left at rate 1: both end at t = 2.5. */
	REQUIRE_CLOSE(ends[1], 1.0, 1e-15);
	REQUIRE_CLOSE(ends[0], 2.5, 1e-15);
	REQUIRE_CLOSE(ends[2], 2.5, 1e-15);
	cs__fn_free(f);
	/* a capped flow (a CPU job: at most one core of two) beside two
	 * uncapped ones on the same two-core resource: 1 for the capped, 1/2
	 * each for the others */
	const double two[1] = {2};
	f = cs__fn_new(1, two, 4);
	const int64_t c0[1] = {0};
	ck_assert_int_ge(cs__fn_add(f, 0, c0, 1, 1.0, 1.0, 0), 0);
	ck_assert_int_ge(cs__fn_add(f, 0, c0, 1, 1.0, INFINITY, 1), 0);
	ck_assert_int_ge(cs__fn_add(f, 0, c0, 1, 1.0, INFINITY, 2), 0);
	drain(f, ends, 3);
	/* all three at 2/3 (the cap does not bind): t = 1.5 */
	REQUIRE_CLOSE(ends[0], 1.5, 1e-15);
	REQUIRE_CLOSE(ends[1], 1.5, 1e-15);
	cs__fn_free(f);
}
END_TEST

START_TEST(suspend_by_hand)
{
	/* Two flows of 1 on one resource of capacity 1: 1/2 each.  Flow 0
	 * suspended at t = 1 (1/2 left each): flow 1 alone at 1 ends at 1.5;
	 * flow 0 resumed at 2 ends at 2.5, its half left kept. */
	const double cap[1] = {1};
	cs_flownet *f = cs__fn_new(1, cap, 1);
	const int64_t r[1] = {0};
	const int64_t a = cs__fn_add(f, 0, r, 1, 1.0, INFINITY, 0);
	ck_assert_int_ge(cs__fn_add(f, 0, r, 1, 1.0, INFINITY, 1), 0);
	ck_assert(cs__fn_update(f, 0));
	REQUIRE_CLOSE(cs__fn_next(f), 2.0, 1e-15);
	cs__fn_suspend(f, 1.0, a);
	cs__fn_suspend(f, 1.0, a); /* a no-op the second time */
	ck_assert_int_eq(cs__fn_flows_on(f, 0), 1);
	ck_assert(cs__fn_update(f, 1.0));
	REQUIRE_CLOSE(cs__fn_next(f), 1.5, 1e-15);
	int64_t tag, id;
	ck_assert(cs__fn_pop(f, 1.5, &tag, &id));
	ck_assert_int_eq(tag, 1);
	cs__fn_release(f, id);
	ck_assert(cs__fn_update(f, 1.5));
	ck_assert(!isfinite(cs__fn_next(f))); /* nothing runs */
	ck_assert(cs__fn_resume(f, 2.0, a));
	ck_assert(cs__fn_resume(f, 2.0, a));
	ck_assert(cs__fn_update(f, 2.0));
	REQUIRE_CLOSE(cs__fn_next(f), 2.5, 1e-15);
	ck_assert(cs__fn_pop(f, 2.5, &tag, &id));
	ck_assert_int_eq(tag, 0);
	cs__fn_release(f, id);
	cs__fn_free(f);
	/* suspended before its first update, and resumed at once: as if never
	 * suspended */
	f = cs__fn_new(1, cap, 1);
	const int64_t b = cs__fn_add(f, 0, r, 1, 1.0, INFINITY, 0);
	cs__fn_suspend(f, 0, b);
	ck_assert(cs__fn_update(f, 0));
	ck_assert(!isfinite(cs__fn_next(f)));
	ck_assert(cs__fn_resume(f, 0, b));
	ck_assert(cs__fn_update(f, 0));
	REQUIRE_CLOSE(cs__fn_next(f), 1.0, 1e-15);
	cs__fn_free(f);
}
END_TEST

/* Max-min rates from scratch by progressive filling over every flow: the
 * definition the engine's local updates must reproduce.  A resource with a
 * load rule (rule non-NULL, ruled[r]) has its capacity at the flows on it. */
static void max_min_scratch(int nres, const double *cap, int nfl, const int64_t (*path)[4],
                            const int *len, const double *fcap, const struct cs__load_rule *rule,
                            const bool *ruled, double *rate)
{
	bool *frozen = calloc((size_t)nfl, 1);
	double *rem = malloc((size_t)nres * sizeof *rem);
	int *cnt = malloc((size_t)nres * sizeof *cnt);
	ck_assert(frozen && rem && cnt);
	memcpy(rem, cap, (size_t)nres * sizeof *rem);
	for (int r = 0; rule && r < nres; r++) {
		int64_t on = 0;
		for (int i = 0; i < nfl; i++)
			for (int k = 0; k < len[i]; k++)
				on += path[i][k] == r;
		if (ruled[r])
			rem[r] = cs__load_capacity(&rule[r], on);
	}
	for (int left = nfl; left > 0;) {
		for (int r = 0; r < nres; r++)
			cnt[r] = 0;
		for (int i = 0; i < nfl; i++)
			if (!frozen[i])
				for (int k = 0; k < len[i]; k++)
					cnt[path[i][k]]++;
		double s = INFINITY;
		int at = -1;
		for (int r = 0; r < nres; r++)
			if (cnt[r] && rem[r] / cnt[r] < s) {
				s = rem[r] / cnt[r];
				at = r;
			}
		int capped = -1;
		for (int i = 0; i < nfl; i++)
			if (!frozen[i] && fcap[i] <= s && (capped < 0 || fcap[i] < fcap[capped]))
				capped = i;
		for (int i = 0; i < nfl; i++) {
			bool on = false;
			if (capped >= 0)
				on = i == capped;
			else
				for (int k = 0; k < len[i]; k++)
					on = on || path[i][k] == at;
			if (frozen[i] || !on)
				continue;
			rate[i] = capped >= 0 ? fcap[i] : s;
			frozen[i] = true;
			left--;
			for (int k = 0; k < len[i]; k++)
				rem[path[i][k]] -= rate[i];
		}
	}
	free(frozen);
	free(rem);
	free(cnt);
}

/* Random machines of a few resources and flows starting and ending at
 * random: after every update, every running flow's rate is the one a
 * filling of all flows from scratch gives.  Few resources, so that flows
 * share them in every pattern the local updates must get right (chains of
 * saturated resources, caps, shares that tie). */
START_TEST(local_updates_are_max_min)
{
	uint64_t seed;
#define RND() (seed = seed * 6364136223846793005ULL + 1442695040888963407ULL, (seed >> 33))
	enum { MAXRES = 40, NFL = 400 };
	/* the same machines twice: with the whole component taken in once an
	 * update holds most flows (the engine's default), and never, so that
	 * the local repair's checks and refillings are all exercised too; then
	 * both again with half the resources under load rules (a
	 * capacity that rises or falls with the flows on it, as
	 * loopback_alltoall_by_ranks makes a loopback's) */
	for (int mode = 0; mode < 4; mode++) {
		seed = 12345;
		struct cs__load_rule rule[MAXRES];
		bool ruled[MAXRES] = {false};
		int64_t wholes = 0, fillings = 0, recomputes = 0;
		for (int trial = 0; trial < 90; trial++) {
			/* 6 resources: every flow meets every other; 40: chains */
			const int NRES = trial % 3 == 0 ? 6 : trial % 3 == 1 ? 12 : 40;
			double cap[MAXRES];
			for (int r = 0; r < NRES; r++)
				cap[r] = 1.0 + (double)(RND() % 4); /* equal capacities make ties */
			cs_flownet *f = cs__fn_new(NRES, cap, 4);
			ck_assert_ptr_nonnull(f);
			if (mode % 2 == 1)
				cs__fn_set_whole(f, 2);
			for (int r = 0; r < NRES; r++) {
				ruled[r] = mode >= 2 && r % 2 == 0;
				if (!ruled[r])
					continue;
				/* from 1-2 flows to 3-5, to between a quarter and four times
				 * the capacity (steep enough that a capacity which falls
				 * where no flow is bottlenecked wrongs the others) */
				const double to = cap[r] * (0.25 + 0.75 * (double)(RND() % 6));
				rule[r] = (struct cs__load_rule){.n_lo = 1 + (double)(RND() % 2),
				                                 .n_hi = 3 + (double)(RND() % 3),
				                                 .c_lo = cap[r], .c_hi = to};
				ck_assert(cs__fn_set_rule(f, r, &rule[r]));
			}
			int64_t path[NFL][4], id[NFL];
			int len[NFL];
			double fcap[NFL], rate[NFL], want[NFL];
			bool live[NFL] = {false};
			int nlive = 0, next = 0;
			double now = 0;
			while (next < NFL || nlive > 0) {
				/* start a few flows now, or none */
				int starts = next < NFL ? (int)(RND() % 4) : 0;
				for (int k = 0; k < starts && next < NFL; k++, next++) {
					len[next] = 1 + (int)(RND() % 4);
					for (int j = 0; j < len[next]; j++) {
						int64_t r;
						bool dup;
						do { /* a path crosses a resource once */
							r = (int64_t)(RND() % (uint64_t)NRES);
							dup = false;
							for (int q = 0; q < j; q++)
								dup = dup || path[next][q] == r;
						} while (dup);
						path[next][j] = r;
					}
					fcap[next] = RND() % 5 == 0 ? 0.25 * (double)(1 + RND() % 4) : INFINITY;
					id[next] = cs__fn_add(f, now, path[next], len[next], 0.5 + (double)(RND() % 8),
					                      fcap[next], next);
					ck_assert_int_ge(id[next], 0);
					live[next] = true;
					nlive++;
				}
				ck_assert(cs__fn_update(f, now));
				/* the running flows, against the filling from scratch */
				int64_t map[NFL], m = 0;
				int64_t mp[NFL][4];
				int ml[NFL];
				double mc[NFL];
				for (int i = 0; i < next; i++)
					if (live[i]) {
						map[m] = i;
						memcpy(mp[m], path[i], sizeof mp[m]);
						ml[m] = len[i];
						mc[m] = fcap[i];
						m++;
					}
				max_min_scratch(NRES, cap, (int)m, (const int64_t(*)[4])mp, ml, mc,
				                mode >= 2 ? rule : NULL, ruled, want);
				for (int64_t i = 0; i < m; i++) {
					rate[i] = cs__fn_rate(f, id[map[i]]);
					REQUIRE(close_rel(rate[i], want[i], 1e-9),
					        "trial %d t=%g flow %lld: rate %.17g, from scratch %.17g", trial, now,
					        (long long)map[i], rate[i], want[i]);
				}
				/* then to the next end, or a little way when flows start next */
				double tn = cs__fn_next(f);
				if (next < NFL && RND() % 2)
					tn = fmin(tn, now + 0.05 * (double)(1 + RND() % 10));
				if (!isfinite(tn))
					continue;
				now = tn;
				int64_t tag, fid;
				while (cs__fn_pop(f, now * (1 + 1e-12), &tag, &fid)) {
					live[tag] = false;
					nlive--;
					cs__fn_release(f, fid);
				}
			}
			int64_t w, fl;
			cs__fn_counts(f, &w, &fl);
			wholes += w;
			fillings += fl;
			recomputes += cs__fn_recomputes(f);
			cs__fn_free(f);
		}
		if (mode % 2 == 0) {
			REQUIRE(wholes > 0, "no update took its whole component in");
		} else {
			ck_assert_int_eq(wholes, 0);
			REQUIRE(fillings > recomputes, "no filling was restarted (%lld fillings, %lld updates)",
			        (long long)fillings, (long long)recomputes);
		}
	}
#undef RND
}
END_TEST

START_TEST(routes)
{
	cs_platform *p = preset_ok("xt4");
	set_ok(p, "topology", "torus 4x3x2");
	int64_t l[CS_NET_MAX_HOPS];
	const int64_t M = 24;
	/* (0,0,0) -> (2,1,1): x the + way on a tie (2 of 4), then y, then z */
	int64_t b = 2 + 4 * (1 + 3 * 1);
	ck_assert_int_eq(cs__net_route(p, M, 0, b, l), 4);
	ck_assert_int_eq(l[0], 0 * 6 + 0);       /* (0,0,0) +x */
	ck_assert_int_eq(l[1], 1 * 6 + 0);       /* (1,0,0) +x */
	ck_assert_int_eq(l[2], 2 * 6 + 2);       /* (2,0,0) +y */
	ck_assert_int_eq(l[3], (2 + 4) * 6 + 4); /* (2,1,0) +z */
	/* (3,0,0) -> (0,0,0): one hop the + way round the ring */
	ck_assert_int_eq(cs__net_route(p, M, 3, 0, l), 1);
	ck_assert_int_eq(l[0], 3 * 6 + 0);
	/* (1,0,0) -> (0,0,0): one hop the - way */
	ck_assert_int_eq(cs__net_route(p, M, 1, 0, l), 1);
	ck_assert_int_eq(l[0], 1 * 6 + 1);
	/* a 4-ary 2-tree (16 nodes): same leaf switch, no links; else up one
	 * level through port (destination digit 0) and down */
	set_ok(p, "topology", "fat-tree 4 2");
	ck_assert_int_eq(cs__net_route(p, 16, 0, 3, l), 0);
	ck_assert_int_eq(cs__net_route(p, 16, 1, 6, l), 2);
	/* up: level 1 switch 0, port 6 % 4 = 2 -> id (0 * 4 + 0) * 4 + 2 */
	ck_assert_int_eq(l[0], 2);
	/* down: level 1 switch 1 (nodes 4..7) through its up-port 2, in the
	 * down half (16 links up) */
	ck_assert_int_eq(l[1], 16 + 1 * 4 + 2);
	/* every pair of a 3-level tree: up and down the same number of levels */
	set_ok(p, "topology", "fat-tree 3 3");
	for (int64_t a = 0; a < 27; a++)
		for (int64_t c = 0; c < 27; c++) {
			if (a == c)
				continue;
			int h = cs__net_route(p, 27, a, c, l);
			int want = a / 3 == c / 3 ? 0 : a / 9 == c / 9 ? 2 : 4;
			REQUIRE_I(h, ==, want);
			for (int i = 0; i < h; i++)
				REQUIRE_T(l[i] >= 0 && l[i] < cs__net_links(p, 27));
		}
	/* dragonfly 3 groups of 2 routers with 2 nodes: at most local, global,
	 * local */
	set_ok(p, "topology", "dragonfly 3 2 2");
	set_ok(p, "global_bandwidth", "1e9");
	for (int64_t a = 0; a < 12; a++)
		for (int64_t c = 0; c < 12; c++) {
			if (a == c)
				continue;
			int h = cs__net_route(p, 12, a, c, l);
			REQUIRE_T(h >= 0 && h <= 3);
			if (a / 4 != c / 4) {
				int globals = 0;
				for (int i = 0; i < h; i++)
					globals += l[i] >= 3 * 2 * 2;
				REQUIRE_I(globals, ==, 1);
			}
		}
	cs_platform_free(p);
}
END_TEST

/* Equation 8 under the platform's own rates, for the schedule. */
static struct cs_prediction eq8(const cs_schedule *s, const cs_platform *p)
{
	cs_cost *c;
	ck_assert_int_eq(cs_cost_create(s, &c, NULL), CS_OK);
	struct cs_net net = cs_platform_equation_net(p, 16);
	struct cs_prediction pr;
	ck_assert_int_eq(cs_cost_predict(c, &net, &pr, NULL), CS_OK);
	cs_cost_free(c);
	return pr;
}

static cs_timing *timed(const cs_schedule *s, const cs_platform *p, bool lockstep)
{
	struct cs_err err;
	cs_timing *t;
	struct cs_time_options o = {.lockstep = lockstep};
	REQUIRE(cs_time_schedule(s, p, &o, &t, &err) == CS_OK, "%s N=%d: %s",
	        cs_schedule_algorithm(s), (int)cs_schedule_ranks(s), err.msg);
	return t;
}

static void crossbar_equals_eq8(const char *alg, int32_t n, int64_t pixels)
{
	cs_platform *p = preset_ok("crossbar");
	cs_schedule *s = plan_ok(alg, n, pixels, 1);
	cs_timing *lock = timed(s, p, true), *run = timed(s, p, false);
	const struct cs_prediction pr = eq8(s, p);
	REQUIRE(close_rel(cs_timing_makespan(lock), pr.t_comp_rank, 1e-9),
	        "%s N=%d: lockstep %.17g, equation 8 %.17g", alg, (int)n, cs_timing_makespan(lock),
	        pr.t_comp_rank);
	/* one record per rank and stage that needs all its receives: free
	 * running cannot overlap anything either */
	REQUIRE(close_rel(cs_timing_makespan(run), pr.t_comp_rank, 1e-9),
	        "%s N=%d: free %.17g, equation 8 %.17g", alg, (int)n, cs_timing_makespan(run),
	        pr.t_comp_rank);
	/* lockstep: the sum of each stage's slowest rank */
	double sum = 0;
	for (int32_t i = 1; i <= cs_timing_stages(lock); i++)
		sum += cs_timing_stage(lock, i)->slowest;
	REQUIRE_CLOSE(sum, cs_timing_makespan(lock), 1e-12);
	cs_timing_free(lock);
	cs_timing_free(run);
	cs_schedule_free(s);
	cs_platform_free(p);
}

START_TEST(crossbar_binary_swap)
{
	for (int32_t n = 1; n <= 1024; n *= 2)
		crossbar_equals_eq8("binary-swap", n, 1024 * 1024);
}
END_TEST

START_TEST(crossbar_direct_send)
{
	/* P = 1000 N: N divides P, every message the same size */
	for (int32_t n = 1; n <= 64; n++)
		crossbar_equals_eq8("direct-send", n, 1000 * (int64_t)n);
	static const int32_t sample[] = {100, 127, 128, 255, 256, 300};
	for (size_t i = 0; i < sizeof sample / sizeof sample[0]; i++)
		crossbar_equals_eq8("direct-send", sample[i], 1000 * (int64_t)sample[i]);
}
END_TEST

/* Every algorithm on the crossbar: a rank's stage lasts at least its serial
 * sends, its serial receives (one at a time on each side) and its blends,
 * so the free run is at least the slowest rank's sum over stages of
 * max(send, receive, blend), and the lockstep run at least the sum of the
 * stages' maxima of it.  (Lockstep is not always the slower: a rank
 * running ahead can take a receiver's one slot from a message of the
 * stage before.  Equation 8 adds the blend to the exchange; a rank
 * whose blend records wait for different messages overlaps them, so it
 * can finish before equation 8 says: 2-3 swap does.) */
START_TEST(crossbar_lower_bound)
{
	cs_platform *p = preset_ok("crossbar");
	const struct cs_net net = cs_platform_equation_net(p, 16);
	for (size_t a = 0; a < cs_algorithm_count(); a++) {
		const char *alg = cs_algorithm_name(a);
		const int32_t step = sweep_stride();
		for (int32_t n = 1; n <= 64; n += step) {
			struct cs_plan_params pp = {.algorithm = alg, .ranks = n, .width = 640,
				.height = 480};
			cs_schedule *s;
			if (cs_plan(&pp, &s, NULL) != CS_OK)
				continue;
			cs_cost *c;
			ck_assert_int_eq(cs_cost_create(s, &c, NULL), CS_OK);
			double lock_lb = 0, *rank_lb = calloc((size_t)n, sizeof *rank_lb);
			for (int32_t st = 1; st <= cs_schedule_stages(s); st++) {
				const struct cs_rank_cost *rc = cs_cost_stage_ranks(c, st);
				double worst = 0;
				for (int32_t r = 0; r < n; r++) {
					double snd = net.latency * rc[r].nsend + (double)rc[r].psend * 16 / net.bandwidth;
					double rcv = net.latency * rc[r].nrecv + (double)rc[r].precv * 16 / net.bandwidth;
					double bl = (double)rc[r].pblend * 16 / net.blend_rate;
					double x = fmax(fmax(snd, rcv), bl);
					rank_lb[r] += x;
					worst = fmax(worst, x);
				}
				lock_lb += worst;
			}
			double free_lb = 0;
			for (int32_t r = 0; r < n; r++)
				free_lb = fmax(free_lb, rank_lb[r]);
			cs_timing *lock = timed(s, p, true), *run = timed(s, p, false);
			REQUIRE(cs_timing_makespan(run) >= free_lb * (1 - 1e-9), "%s N=%d: free %.9g < %.9g",
			        alg, (int)n, cs_timing_makespan(run), free_lb);
			REQUIRE(cs_timing_makespan(lock) >= lock_lb * (1 - 1e-9),
			        "%s N=%d: lockstep %.9g < %.9g", alg, (int)n, cs_timing_makespan(lock), lock_lb);
			free(rank_lb);
			cs_timing_free(lock);
			cs_timing_free(run);
			cs_cost_free(c);
			cs_schedule_free(s);
		}
	}
	cs_platform_free(p);
}
END_TEST

START_TEST(ring_by_hand)
{
	/* Direct send, N = 4, one pixel (16 B) to each other rank, on a ring of
	 * 4 nodes (torus 4x1x1) whose NICs, latencies and blends cost nothing:
	 * distance 2 goes the + way, so each +x link carries 3 flows (i->i+1,
	 * i->i+2, i-1->i+1) and each -x link 1 (i->i-1).  The + flows run at
	 * B/3 and end at 48 / B; the - flows at B end at 16 / B. */
	struct cs_err err;
	cs_platform *p;
	const char *text = "topology = torus 4x1x1\nlink_bandwidth = 1e9\n"
	                   "injection_bandwidth = 1e18\nejection_bandwidth = 1e18\n"
	                   "loopback_bandwidth = 1e9\nlatency = 0\nlink_latency = 0\n"
	                   "blend_rate = 1e18\neager_limit = 1e18\n";
	ck_assert_msg(cs_platform_parse(text, "ring", &p, &err) == CS_OK, "%s", err.msg);
	cs_schedule *s = plan_ok("direct-send", 4, 4, 1);
	cs_timing *t = timed(s, p, false);
	const struct cs_rank_time *r = cs_timing_ranks(t, 1);
	for (int i = 0; i < 4; i++) {
		REQUIRE_CLOSE(r[i].send_end, 48e-9, 1e-12);
		REQUIRE_CLOSE(r[i].recv_end, 48e-9, 1e-12);
	}
	const struct cs_stage_time *x = cs_timing_stage(t, 1);
	/* each +x link carried 3 x 16 bytes */
	ck_assert(x->link.bytes == 48);
	cs_timing_free(t);
	cs_schedule_free(s);
	cs_platform_free(p);
}
END_TEST

START_TEST(torus_by_hand)
{
	/* Binary swap N = 2 on a torus 3x3x1, ranks on nodes (0,0) and (1,1)
	 * (mapping file slots 0 and 4): each message crosses +x then +y one
	 * way, -x then -y the other (dimension order), two hops of 1 us on
	 * top of the 5 us latency; NIC-bound at 1e9 B/s. */
	char path[] = "/tmp/cs-map-XXXXXX";
	int fd = mkstemp(path);
	ck_assert_int_ge(fd, 0);
	ck_assert_int_eq(write(fd, "0 4\n", 4), 4);
	close(fd);
	struct cs_err err;
	cs_platform *p;
	char text[512];
	snprintf(text, sizeof text,
	         "topology = torus 3x3x1\nlink_bandwidth = 2e9\ninjection_bandwidth = 1e9\n"
	         "ejection_bandwidth = 1e9\nloopback_bandwidth = 1e9\nlatency = 5e-6\n"
	         "link_latency = 1e-6\nblend_rate = 1e9\neager_limit = 1e18\n"
	         "mapping = file:%s\n", path);
	ck_assert_msg(cs_platform_parse(text, "torus", &p, &err) == CS_OK, "%s", err.msg);
	cs_schedule *s = plan_ok("binary-swap", 2, 1000, 1);
	cs_timing *t = timed(s, p, false);
	/* 500 pixels x 16 B each way = 8000 B: 7 us + 8 us; blend 1000 px x 2 x
	 * 16 B / 1e9 = 16 us */
	const struct cs_rank_time *r = cs_timing_ranks(t, 1);
	for (int i = 0; i < 2; i++) {
		REQUIRE_CLOSE(r[i].recv_end, 15e-6, 1e-12);
		REQUIRE_CLOSE(r[i].end, 31e-6, 1e-12);
	}
	char name[128];
	cs_timing_resource_name(t, cs_timing_stage(t, 1)->link.id, name, sizeof name);
	ck_assert_msg(strncmp(name, "link (", 6) == 0, "%s", name);
	cs_timing_free(t);
	cs_schedule_free(s);
	cs_platform_free(p);
	unlink(path);
}
END_TEST

START_TEST(nic_shared_by_two_ranks)
{
	/* Binary swap N = 4 on the crossbar with no NIC queue limit: stage 1
	 * pairs (0,1) and (2,3).  Round-robin over two nodes puts ranks 0 and 2
	 * on node 0, 1 and 3 on node 1: both pairs cross the same two NICs,
	 * each flow at half the rate. */
	cs_schedule *s = plan_ok("binary-swap", 4, 1 << 20, 1);
	double exch[2];
	for (int shared = 0; shared < 2; shared++) {
		cs_platform *p = preset_ok("crossbar");
		set_ok(p, "tx_inflight", "0");
		set_ok(p, "rx_inflight", "0");
		set_ok(p, "latency", "0");
		if (shared) {
			set_ok(p, "ranks_per_node", "2");
			set_ok(p, "cores_per_node", "2");
			set_ok(p, "mapping", "round-robin");
		}
		cs_timing *t = timed(s, p, true);
		exch[shared] = cs_timing_stage(t, 1)->exchange;
		cs_timing_free(t);
		cs_platform_free(p);
	}
	/* (1 << 19) pixels x 16 B at 1.6e9 B/s, then at 0.8e9 */
	REQUIRE_CLOSE(exch[0], (double)(1 << 19) * 16 / 1.6e9, 1e-12);
	REQUIRE_CLOSE(exch[1], 2 * exch[0], 1e-12);
	cs_schedule_free(s);
}
END_TEST

/* Several NICs a node.  Binary swap's stage 1 pairs ranks (0,1), (2,3)...;
 * with round-robin mapping over two nodes, ranks 0 and 2 sit on node 0 and
 * 1 and 3 on node 1, so both pairs cross between the same two nodes.  One
 * NIC a node: the two flows share it (half the rate).  Two NICs, round
 * robin by local rank: rank 0 (local 0) on NIC 0 and rank 2 (local 1) on
 * NIC 1 of node 0, the same on node 1: the pairs do not share.  Four ranks
 * a node on two NICs (N = 8): two flows on each NIC, pairwise sharing. */
START_TEST(nics_per_node)
{
	struct {
		int32_t n, rpn, nics;
		const char *binding;
		double factor; /* exchange over the lone flow's */
	} cases[] = {
		{4, 2, 1, NULL, 2}, {4, 2, 2, NULL, 1}, {4, 2, 2, "1 0", 1}, {4, 2, 2, "0 0", 2},
		{8, 4, 2, NULL, 2}, {8, 4, 4, NULL, 1}, {8, 4, 2, "0 1 1 0", 2}, {8, 4, 4, "3 2 1 0", 1},
	};
	for (size_t c = 0; c < sizeof cases / sizeof *cases; c++) {
		cs_schedule *s = plan_ok("binary-swap", cases[c].n, 1 << 20, 1);
		cs_platform *p = preset_ok("crossbar");
		set_ok(p, "tx_inflight", "0");
		set_ok(p, "rx_inflight", "0");
		set_ok(p, "latency", "0");
		char v[16];
		snprintf(v, sizeof v, "%d", (int)cases[c].rpn);
		set_ok(p, "ranks_per_node", v);
		set_ok(p, "cores_per_node", v);
		snprintf(v, sizeof v, "%d", (int)cases[c].nics);
		set_ok(p, "nics_per_node", v);
		if (cases[c].binding)
			set_ok(p, "nic_binding", cases[c].binding);
		set_ok(p, "mapping", "round-robin");
		cs_timing *t = timed(s, p, true);
		/* stage 1 moves half of each rank's image to its partner */
		const double lone = (double)(1 << 19) * 16 / 1.6e9;
		REQUIRE(close_rel(cs_timing_stage(t, 1)->exchange, cases[c].factor * lone, 1e-12),
		        "case %zu (N %d, %d ranks and %d NICs a node, binding %s): exchange %.17g, want "
		        "%g x %.17g", c, (int)cases[c].n, (int)cases[c].rpn, (int)cases[c].nics,
		        cases[c].binding ? cases[c].binding : "round-robin", cs_timing_stage(t, 1)->exchange,
		        cases[c].factor, lone);
		/* the busiest NIC is named by its endpoint */
		char name[96];
		cs_timing_resource_name(t, cs_timing_stage(t, 1)->nic.id, name, sizeof name);
		ck_assert_msg(strncmp(name, "nic-", 4) == 0, "%s", name);
		cs_timing_free(t);
		cs_platform_free(p);
		cs_schedule_free(s);
	}
	/* bad NIC fields are refused, the platform unchanged */
	struct cs_err err;
	cs_platform *p = preset_ok("xt4"); /* 2 ranks a node */
	static const struct {
		const char *key, *value, *want;
	} bad[] = {
		{"nics_per_node", "0", "nics_per_node: '0'"},
		{"nics_per_node", "3", "nics_per_node: 3 NICs for 2 ranks per node"},
		{"nic_binding", "0", "nic_binding: 1 entries for 2 ranks per node"},
		{"nic_binding", "0 0 0", "nic_binding: 3 entries for 2 ranks per node"},
		{"nic_binding", "0 2", "nic_binding: entry 2: NIC 2 of a node with 2"},
		{"nic_binding", "0 -1", "nic_binding: entry 2: expected round-robin"},
		{"nic_binding", "", "nic_binding: empty"},
		{"ranks_per_node", "1", "nics_per_node: 2 NICs for 1 ranks per node"},
	};
	set_ok(p, "nics_per_node", "2");
	set_ok(p, "nic_binding", "1 0");
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
		ck_assert_int_eq(cs_platform_set(p, bad[i].key, bad[i].value, &err), CS_EINVAL);
		ck_assert_msg(strstr(err.msg, bad[i].want), "%s: %s", bad[i].want, err.msg);
	}
	char *text = NULL;
	size_t len;
	FILE *f = open_memstream(&text, &len);
	ck_assert_int_eq(cs_platform_write(p, f, NULL), CS_OK);
	fclose(f);
	ck_assert_msg(strstr(text, "\nranks_per_node = 2\n") && strstr(text, "\nnics_per_node = 2\n") &&
	              strstr(text, "\nnic_binding = 1 0\n"), "%s", text);
	free(text);
	cs_platform_free(p);
	/* in a file, the line's origin named */
	cs_platform *q;
	ck_assert_int_eq(cs_platform_parse("topology = crossbar\nlink_bandwidth = 1\n"
	                                   "injection_bandwidth = 1\nejection_bandwidth = 1\n"
	                                   "loopback_bandwidth = 1\nlatency = 0\nblend_rate = 1\n"
	                                   "eager_limit = 0\nranks_per_node = 4\nnics_per_node = 2\n"
	                                   "nic_binding = 0 1 2 0\n", "f.txt", &q, &err), CS_EINVAL);
	ck_assert_msg(strstr(err.msg, "f.txt: nic_binding: entry 3: NIC 2 of a node with 2"), "%s",
	              err.msg);
}
END_TEST

/* Dragonfly routing: Valiant's routes go through a third group (two global
 * links); UGAL takes them when the minimal global link is loaded and the
 * minimal route when it is not. */
START_TEST(dragonfly_routing)
{
	cs_platform *p = preset_ok("dragonfly");
	set_ok(p, "topology", "dragonfly 5 2 4"); /* 5 groups of 2 routers of 4 NICs */
	set_ok(p, "ranks_per_node", "1");
	int64_t l[CS_NET_MAX_HOPS], g[CS_NET_MAX_HOPS];
	const int64_t E = 5 * 2 * 4;
	for (int64_t a = 0; a < E; a++)
		for (int64_t b = 0; b < E; b++) {
			if (cs__net_group(p, a) == cs__net_group(p, b))
				continue;
			const int64_t v = cs__net_valiant_group(p, a, b);
			REQUIRE(v >= 0 && v < 5 && v != cs__net_group(p, a) && v != cs__net_group(p, b),
			        "%lld -> %lld: via group %lld", (long long)a, (long long)b, (long long)v);
			const int n = cs__net_route_via(p, a, b, v, l);
			REQUIRE_I(cs__net_global_links(p, l, n, g), ==, 2);
			REQUIRE(n >= 2 && n <= 5, "%lld -> %lld via %lld: %d links", (long long)a,
			        (long long)b, (long long)v, n);
			REQUIRE_I(cs__net_global_links(p, l, cs__net_route(p, E, a, b, l), g), ==, 1);
		}
	/* every one of group 0's 8 ranks sends to its twin in group 1 (binary
	 * swap's last stage at N = 16, ranks 8 apart): minimal, the 8 flows
	 * share the one global link 0 -> 1; UGAL spreads them over the other
	 * groups, each route taking two global links; Valiant too */
	set_ok(p, "global_bandwidth", "1e9");
	set_ok(p, "latency", "0");
	set_ok(p, "link_latency", "0");
	cs_schedule *s = plan_ok("binary-swap", 16, 1 << 20, 1);
	double t[3];
	static const char *const routing[] = {"minimal", "valiant", "ugal"};
	for (int k = 0; k < 3; k++) {
		set_ok(p, "routing", routing[k]);
		cs_timing *x = timed(s, p, true);
		t[k] = cs_timing_stage(x, 4)->exchange;
		cs_timing_free(x);
	}
	/* minimal: 8 x (1 << 20) / 16 pixels x 16 B over one 1e9 B/s link */
	REQUIRE_CLOSE(t[0], 8.0 * (1 << 16) * 16 / 1e9, 1e-9);
	REQUIRE(t[1] < 0.7 * t[0] && t[2] < 0.6 * t[0], "stage 4: minimal %g s, valiant %g, ugal %g",
	        t[0], t[1], t[2]);
	/* one message alone: UGAL keeps the minimal route (what it costs) */
	cs_schedule_free(s);
	s = plan_ok("binary-swap", 2, 1 << 20, 1);
	set_ok(p, "topology", "dragonfly 5 1 1"); /* ranks 0 and 1 in groups 0 and 1 */
	double one[2];
	for (int k = 0; k < 2; k++) {
		set_ok(p, "routing", k ? "ugal" : "minimal");
		cs_timing *x = timed(s, p, true);
		one[k] = cs_timing_makespan(x);
		cs_timing_free(x);
	}
	REQUIRE_CLOSE(one[1], one[0], 1e-12);
	cs_schedule_free(s);
	/* routing is a dragonfly's; SimGrid cannot follow UGAL */
	struct cs_err err;
	cs_timing *x;
	s = plan_ok("binary-swap", 2, 64, 1);
	struct cs_time_options o = {.engine = CS_ENGINE_SIMGRID};
	if (cs_engine_available(CS_ENGINE_SIMGRID)) {
		ck_assert_int_eq(cs_time_schedule(s, p, &o, &x, &err), CS_EINVAL);
		ck_assert_msg(strstr(err.msg, "routing = ugal"), "%s", err.msg);
	}
	cs_schedule_free(s);
	cs_platform_free(p);
	p = preset_ok("xt4");
	ck_assert_int_eq(cs_platform_set(p, "routing", "ugal", &err), CS_EINVAL);
	ck_assert_msg(strstr(err.msg, "routing: ugal is a dragonfly's"), "%s", err.msg);
	ck_assert_int_eq(cs_platform_set(p, "routing", "random", &err), CS_EINVAL);
	ck_assert_msg(strstr(err.msg, "routing: 'random': expected minimal, valiant or ugal"), "%s",
	              err.msg);
	cs_platform_free(p);
}
END_TEST

/* A torus of blocks (Blue Gene's midplanes): a job gets the fewest that
 * hold it, in the most cubic box, its own torus. */
START_TEST(torus_blocks)
{
	cs_platform *p = preset_ok("bgp"); /* 40x32x32 of 8x8x8 blocks, 4 ranks a node */
	static const struct {
		int32_t ranks, x, y, z;
	} cases[] = {
		{1, 8, 8, 8},       {2048, 8, 8, 8},    {2049, 16, 8, 8},    {4096, 16, 8, 8},
		{8192, 16, 16, 8},  {16384, 16, 16, 16}, {65536, 32, 32, 16}, {131072, 32, 32, 32},
		{163840, 40, 32, 32},
	};
	for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
		const cs_platform q = cs__net_job_platform(p, cases[i].ranks);
		REQUIRE(q.torus[0] == cases[i].x && q.torus[1] == cases[i].y && q.torus[2] == cases[i].z,
		        "%d ranks: a %dx%dx%d block, want %dx%dx%d", (int)cases[i].ranks,
		        (int)q.torus[0], (int)q.torus[1], (int)q.torus[2], (int)cases[i].x,
		        (int)cases[i].y, (int)cases[i].z);
		REQUIRE_I(cs_platform_nodes(p, cases[i].ranks), ==,
		          (int64_t)cases[i].x * cases[i].y * cases[i].z);
	}
	/* beyond the machine */
	struct cs_err err;
	cs_schedule *s = plan_ok("tree", 163841, 1, 1);
	cs_timing *t;
	ck_assert_int_eq(cs_time_schedule(s, p, NULL, &t, &err), CS_EINVAL);
	ck_assert_msg(strstr(err.msg, "163841 ranks at 4 per node need 40961 nodes; the topology has "
	                              "40960"), "%s", err.msg);
	cs_schedule_free(s);
	ck_assert_int_eq(cs_platform_set(p, "torus_block", "8x8x7", &err), CS_EINVAL);
	ck_assert_msg(strstr(err.msg, "torus_block: 8x8x7 does not tile the topology"), "%s", err.msg);
	ck_assert_int_eq(cs_platform_set(p, "torus_block", "8x8", &err), CS_EINVAL);
	ck_assert_msg(strstr(err.msg, "torus_block: '8x8'"), "%s", err.msg);
	cs_platform_free(p);
}
END_TEST

/* The lower bound is one: never above the engine's makespan, free running
 * or in lockstep, with or without the gather, for every algorithm on
 * every kind of machine; and the bound from the records streamed (no
 * schedule kept) is never above the one from the schedule. */
START_TEST(bounds)
{
	static const char *const platforms[] = {"xt4", "fat-tree", "dragonfly", "frontier", "bgp",
	                                        "crossbar", "here"};
	static const int32_t ns[] = {1, 2, 3, 5, 7, 8, 12, 16, 31, 32, 61, 64, 100};
	struct cs_err err;
	double tightest = 0;
	for (size_t pi = 0; pi < sizeof platforms / sizeof *platforms; pi++) {
		cs_platform *p = preset_ok(platforms[pi]);
		for (size_t ai = 0; ai < cs_algorithm_count(); ai++)
			for (size_t ni = 0; ni < sizeof ns / sizeof *ns; ni++) {
				/* sampled, the last N always (a stride past the table's
				 * length would leave N = 1 alone, which sends nothing) */
				if (ni % (size_t)sweep_stride() && ni + 1 < sizeof ns / sizeof *ns)
					continue;
				const char *alg = cs_algorithm_name(ai);
				if (cs_algorithm_supports(alg, ns[ni], NULL) != CS_OK)
					continue;
				struct cs_plan_params pp = {.algorithm = alg, .ranks = ns[ni], .width = 256,
				                            .height = 256};
				cs_schedule *s = plan_ok(alg, ns[ni], 256, 256);
				for (int mode = 0; mode < 3; mode++) {
					struct cs_time_options o = {.lockstep = mode == 1, .gather = mode == 2};
					cs_timing *t;
					struct cs_time_bound b, bs;
					ck_assert_int_eq(cs_time_schedule(s, p, &o, &t, &err), CS_OK);
					ck_assert_int_eq(cs_time_bound(s, p, &o, &b, &err), CS_OK);
					ck_assert_int_eq(cs_time_bound_plan(&pp, p, &o, &bs, &err), CS_OK);
					const double m = cs_timing_makespan(t);
					REQUIRE(b.makespan <= m * (1 + 1e-9),
					        "%s N=%d on %s mode %d: bound %.9g s (%s) above the engine's %.9g",
					        alg, (int)ns[ni], platforms[pi], mode, b.makespan, b.binding, m);
					REQUIRE(bs.makespan <= b.makespan * (1 + 1e-9),
					        "%s N=%d on %s mode %d: streamed bound %.9g s (%s) above %.9g (%s)",
					        alg, (int)ns[ni], platforms[pi], mode, bs.makespan, bs.binding,
					        b.makespan, b.binding);
					REQUIRE(bs.streamed && !b.streamed, "streamed flags");
					if (ns[ni] > 1) {
						REQUIRE(b.makespan > 0, "%s N=%d: a zero bound", alg, (int)ns[ni]);
						tightest = fmax(tightest, b.makespan / m);
					}
					cs_timing_free(t);
				}
				cs_schedule_free(s);
			}
		cs_platform_free(p);
	}
	/* where one resource binds, the bound is nearly the engine's time:
	 * direct send at N = 100 on Blue Gene/P's torus, one link carrying the
	 * bytes of the ranks behind it at its rate (0.966 today) */
	{
		cs_platform *bg = preset_ok("bgp");
		cs_schedule *s = plan_ok("direct-send", 100, 256, 256);
		cs_timing *t;
		struct cs_time_bound b;
		ck_assert_int_eq(cs_time_schedule(s, bg, NULL, &t, &err), CS_OK);
		ck_assert_int_eq(cs_time_bound(s, bg, NULL, &b, &err), CS_OK);
		const double ratio = b.makespan / cs_timing_makespan(t);
		REQUIRE(ratio > 0.95 && ratio <= 1 + 1e-9,
		        "direct send N=100 on bgp: the bound is %.3f of the engine's time", ratio);
		cs_timing_free(t);
		cs_schedule_free(s);
		cs_platform_free(bg);
	}
	REQUIRE(tightest <= 1 + 1e-9, "the tightest bound is %.3f of the engine's time", tightest);
	/* streamed, direct send's N^2 messages come as one round: N = 65536
	 * without its 4.3e9 messages' schedule, in a moment */
	cs_platform *p = preset_ok("frontier");
	struct cs_plan_params pp = {.algorithm = "direct-send", .ranks = 65536, .width = 2048,
	                            .height = 2048};
	struct cs_time_bound b;
	ck_assert_int_eq(cs_time_bound_plan(&pp, p, NULL, &b, &err), CS_OK);
	REQUIRE_I(b.messages, ==, (int64_t)65536 * 65535);
	/* each group sends 1024 ranks x 63/64 of the image out, over 73 x 4
	 * global links of 25 GB/s */
	const double out = 1024.0 * (2048.0 * 2048 * 16) * (65536 - 1024) / 65536;
	REQUIRE(b.makespan >= out / (73 * 4 * 25e9) * (1 - 1e-9),
	        "direct send at 65536: bound %.6g s (%s), the cut alone %.6g", b.makespan, b.binding,
	        out / (73 * 4 * 25e9));
	cs_platform_free(p);
}
END_TEST

/* One-round schedules, whose N^2 messages the engine cannot time at scale
 * and which get the bound instead (item 3 of the scale issue): direct send
 * and radix-k with a single round of N, at N = 257 and 1024 on two kinds
 * of machine (2048 is a benchmark's: 40 s of the engine on the fat tree), the bound from the schedule and the one streamed from the
 * planner are never above the engine's time, and the bound is no looser
 * than a fixed share of it (the test's floor, 0.25: what the bound leaves
 * out is the engine's queueing, not its bytes). */
START_TEST(one_round_bounds)
{
	static const char *const platforms[] = {"fat-tree", "frontier"};
	static const int32_t ns[] = {257, 1024};
	struct cs_err err;
	for (size_t pi = 0; pi < 2; pi++) {
		cs_platform *p = preset_ok(platforms[pi]);
		for (size_t ni = 0; ni < 2; ni += (size_t)sweep_stride())
			for (int alg = 0; alg < 2; alg++) {
				int32_t k[1] = {ns[ni]};
				struct cs_plan_params pp = {.algorithm = alg ? "radix-k" : "direct-send",
				                            .ranks = ns[ni], .width = 256, .height = 256,
				                            .k = alg ? k : NULL, .nk = alg ? 1u : 0u};
				cs_schedule *s;
				ck_assert_int_eq(cs_plan(&pp, &s, &err), CS_OK);
				cs_timing *t;
				struct cs_time_bound b, bs;
				ck_assert_int_eq(cs_time_schedule(s, p, NULL, &t, &err), CS_OK);
				ck_assert_int_eq(cs_time_bound(s, p, NULL, &b, &err), CS_OK);
				ck_assert_int_eq(cs_time_bound_plan(&pp, p, NULL, &bs, &err), CS_OK);
				const double m = cs_timing_makespan(t);
				REQUIRE(b.makespan <= m * (1 + 1e-9) && bs.makespan <= b.makespan * (1 + 1e-9),
				        "%s N=%d on %s: bounds %.9g (%s), streamed %.9g, engine %.9g", pp.algorithm,
				        (int)ns[ni], platforms[pi], b.makespan, b.binding, bs.makespan, m);
				REQUIRE(b.makespan >= 0.25 * m && bs.makespan >= 0.25 * m,
				        "%s N=%d on %s: bound %.9g, streamed %.9g, only that of the engine's %.9g",
				        pp.algorithm, (int)ns[ni], platforms[pi], b.makespan, bs.makespan, m);
				REQUIRE_I(b.messages, ==, (int64_t)ns[ni] * (ns[ni] - 1));
				cs_timing_free(t);
				cs_schedule_free(s);
			}
		cs_platform_free(p);
	}
}
END_TEST

/* -a auto on a platform prunes the candidates whose lower bound is above
 * the best time found and times a schedule met twice once: it chooses what
 * timing every candidate chooses, on three kinds of machine. */
START_TEST(auto_pruning_keeps_the_choice)
{
	static const char *const platforms[] = {"xt4", "fat-tree", "bgp"};
	static const int32_t ns[] = {7, 61, 255, 512};
	struct cs_choice *a = malloc(sizeof *a), *b = malloc(sizeof *b);
	ck_assert(a && b);
	struct cs_err err;
	const struct cs_net net = cs_net_default();
	size_t pruned = 0;
	for (size_t pi = 0; pi < sizeof platforms / sizeof *platforms; pi++) {
		cs_platform *p = preset_ok(platforms[pi]);
		for (size_t ni = 0; ni < sizeof ns / sizeof *ns; ni += (size_t)sweep_stride()) {
			struct cs_plan_params pp = {.ranks = ns[ni], .width = 512, .height = 512};
			cs_schedule *sa, *sb;
			ck_assert_int_eq(cs__plan_auto_on(&pp, &net, p, NULL, true, a, &sa, &err), CS_OK);
			ck_assert_int_eq(cs__plan_auto_on(&pp, &net, p, NULL, false, b, &sb, &err), CS_OK);
			REQUIRE(strcmp(a->c[0].algorithm, b->c[0].algorithm) == 0 && a->c[0].nk == b->c[0].nk &&
			            memcmp(a->c[0].k, b->c[0].k, a->c[0].nk * sizeof *a->c[0].k) == 0,
			        "N=%d on %s: pruned search chose %s (%.9g s), the full one %s (%.9g s)",
			        (int)ns[ni], platforms[pi], a->c[0].algorithm, a->c[0].simulated,
			        b->c[0].algorithm, b->c[0].simulated);
			REQUIRE(a->c[0].simulated == b->c[0].simulated, "N=%d on %s: %.17g against %.17g",
			        (int)ns[ni], platforms[pi], a->c[0].simulated, b->c[0].simulated);
			/* every pruned candidate's bound is above the choice, and its
			 * time in the full search at least its bound */
			for (size_t i = 0; i < a->count; i++) {
				const struct cs_candidate *c = &a->c[i];
				if (!c->pruned)
					continue;
				pruned++;
				REQUIRE(c->bound > a->c[0].simulated, "%s pruned at %g s", c->algorithm, c->bound);
				for (size_t j = 0; j < b->count; j++)
					if (strcmp(b->c[j].algorithm, c->algorithm) == 0 && b->c[j].nk == c->nk &&
					    memcmp(b->c[j].k, c->k, c->nk * sizeof *c->k) == 0)
						REQUIRE(b->c[j].simulated >= c->bound * (1 - 1e-9),
						        "%s N=%d on %s: timed %.9g s under its bound %.9g", c->algorithm,
						        (int)ns[ni], platforms[pi], b->c[j].simulated, c->bound);
			}
			cs_schedule_free(sa);
			cs_schedule_free(sb);
		}
		cs_platform_free(p);
	}
	/* the pruning is not idle: some candidates were not timed */
	REQUIRE(pruned > 0 || sweep_stride() > 1, "nothing pruned");
	free(a);
	free(b);
}
END_TEST

START_TEST(cores_shared_by_ranks)
{
	/* Binary swap N = 4 with every rank on one node and messages free: the
	 * time is the blending.  Four ranks blend at once in every stage; on
	 * four cores each runs at full speed, on two at half. */
	cs_schedule *s = plan_ok("binary-swap", 4, 1 << 16, 1);
	double t[2];
	for (int k = 0; k < 2; k++) {
		cs_platform *p = preset_ok("crossbar");
		set_ok(p, "ranks_per_node", "4");
		set_ok(p, "cores_per_node", k ? "2" : "4");
		set_ok(p, "loopback_bandwidth", "1e18");
		set_ok(p, "loopback_latency", "0");
		cs_timing *x = timed(s, p, false);
		t[k] = cs_timing_makespan(x);
		cs_timing_free(x);
		cs_platform_free(p);
	}
	/* stage i blends 2^16 / 2^i pixels x 2 sources x 16 B at 1.2e9 B/s;
	 * before it the four messages of 2^16 / 2^i x 16 B share the loopback */
	const double blend = (32768.0 + 16384.0) * 2 * 16 / 1.2e9;
	const double copy = 4 * (32768.0 + 16384.0) * 16 / 1e18;
	REQUIRE_CLOSE(t[0], blend + copy, 1e-12);
	REQUIRE_CLOSE(t[1], 2 * blend + copy, 1e-12);
	cs_schedule_free(s);
}
END_TEST

START_TEST(deterministic)
{
	cs_platform *p = preset_ok("xt4");
	cs_schedule *s = plan_ok("2-3-swap", 100, 1024, 1024);
	cs_timing *a = timed(s, p, false), *b = timed(s, p, false);
	ck_assert(cs_timing_makespan(a) == cs_timing_makespan(b));
	for (int32_t st = 1; st <= cs_timing_stages(a); st++)
		ck_assert(memcmp(cs_timing_ranks(a, st), cs_timing_ranks(b, st),
		                 100 * sizeof(struct cs_rank_time)) == 0);
	cs_timing_free(a);
	cs_timing_free(b);
	cs_schedule_free(s);
	cs_platform_free(p);
}
END_TEST

/* The engine's budget (max_visits): a timing stops with CS_ESTOPPED once its
 * updates have refilled more flows than that, a budget it stays within
 * changes nothing, and a sweep row past it keeps its bound, untimed. */
START_TEST(engine_budget)
{
	cs_platform *p = preset_ok("dragonfly");
	cs_schedule *s = plan_ok("radix-k", 64, 4096, 1);
	struct cs_err err;
	cs_timing *t;
	struct cs_time_options o = {0};
	ck_assert_int_eq(cs_time_schedule(s, p, &o, &t, &err), CS_OK);
	const int64_t v = cs_timing_visits(t);
	const double ms = cs_timing_makespan(t);
	REQUIRE(v > 64, "%lld visits", (long long)v);
	cs_timing_free(t);
	/* exactly its visits: within the budget, the same to the bit */
	o.max_visits = v;
	ck_assert_int_eq(cs_time_schedule(s, p, &o, &t, &err), CS_OK);
	ck_assert(cs_timing_makespan(t) == ms);
	ck_assert_int_eq(cs_timing_visits(t), v);
	cs_timing_free(t);
	o.max_visits = v / 2;
	t = NULL;
	ck_assert_int_eq(cs_time_schedule(s, p, &o, &t, &err), CS_ESTOPPED);
	ck_assert_ptr_null(t);
	REQUIRE(strstr(err.msg, "budget") != NULL, "%s", err.msg);
	/* a sweep row: stopped, untimed, its bound kept */
	const struct cs_net net = cs_net_default();
	const struct cs_plan_params pp = {.algorithm = "radix-k", .ranks = 64, .width = 4096, .height = 1};
	struct cs_sweep_row row;
	ck_assert_int_eq(cs_sweep_row(&pp, &net, p, &o, true, &row, NULL, &err), CS_OK);
	ck_assert(row.stopped && !row.timed && row.bounded && row.planned);
	ck_assert(row.bound.makespan > 0 && row.bound.makespan <= ms);
	o.max_visits = 0;
	ck_assert_int_eq(cs_sweep_row(&pp, &net, p, &o, true, &row, NULL, &err), CS_OK);
	ck_assert(!row.stopped && row.timed && row.t_sim == ms);
	cs_schedule_free(s);
	cs_platform_free(p);
}
END_TEST

/* A rank posts its stage's sends before it blends anything, data that
 * landed before it entered the stage included (compsched-mpi's order,
 * mpi/compositor.c's run_stage): with a send overhead o and nothing packed,
 * each message is posted at its sender's stage start plus o for it and for
 * each send before it in the send order, whatever the rank has to blend.
 * Slow blends make ranks enter stages late, after their partners' data. */
START_TEST(posts_before_blends)
{
	cs_platform *p = preset_ok("crossbar");
	const double o = 1e-6;
	set_ok(p, "send_overhead", "1e-6");
	set_ok(p, "blend_rate", "1e8");
	set_ok(p, "send_order", "plain");
	int64_t early = 0;
	for (int32_t n = 5; n <= 12; n++) {
		cs_schedule *s = plan_ok("2-3-swap", n, 4096, 1);
		struct cs_err err;
		cs_timing *t;
		const struct cs_time_options to = {.messages = true};
		ck_assert_int_eq(cs_time_schedule(s, p, &to, &t, &err), CS_OK);
		int64_t nm;
		const struct cs_message_time *m = cs_timing_messages(t, &nm);
		for (int64_t i = 0; i < nm; i++) {
			if (m[i].stage > cs_schedule_stages(s))
				continue;
			const struct cs_rank_time *rs = cs_timing_ranks(t, m[i].stage);
			/* the plain order: destinations in rank order */
			int64_t before = 0;
			for (int64_t j = 0; j < nm; j++)
				before += m[j].stage == m[i].stage && m[j].src == m[i].src && m[j].dst < m[i].dst;
			const double want = rs[m[i].src].start + (double)(before + 1) * o;
			REQUIRE(close_rel(m[i].posted, want, 1e-12), "N=%d stage %d %d->%d: posted %.12g, want %.12g",
			        (int)n, (int)m[i].stage, (int)m[i].src, (int)m[i].dst, m[i].posted, want);
			/* its receiver had it before it entered the stage, and has
			 * sends of its own there */
			if (m[i].end < rs[m[i].dst].start)
				for (int64_t j = 0; j < nm; j++)
					if (m[j].stage == m[i].stage && m[j].src == m[i].dst) {
						early++;
						break;
					}
		}
		cs_timing_free(t);
		cs_schedule_free(s);
	}
	REQUIRE(early > 0, "no rank had data before its stage: the case tests nothing");
	cs_platform_free(p);
}
END_TEST

/* A new temporary file at path (a mkstemp template), open for writing. */
static FILE *open_tmp(char *path)
{
	const int fd = mkstemp(path);
	ck_assert_int_ge(fd, 0);
	FILE *f = fdopen(fd, "w");
	ck_assert_ptr_nonnull(f);
	return f;
}

/* Schedule s on `here` with loopback_progress `progress`, timed with the
 * traffic file at path (which it removes), its messages' times kept. */
static cs_timing *here_timing(const cs_schedule *s, const char *path, const char *progress,
                              enum cs_engine engine)
{
	cs_traffic *tr = NULL;
	struct cs_err err;
	ck_assert_msg(cs_traffic_read(s, path, &tr, &err) == CS_OK, "%s", err.msg);
	unlink(path);
	cs_platform *p = preset_ok("here");
	set_ok(p, "loopback_progress", progress);
	const struct cs_time_options o = {.engine = engine, .messages = true, .traffic = tr};
	cs_timing *t = NULL;
	ck_assert_msg(cs_time_schedule(s, p, &o, &t, &err) == CS_OK, "%s", err.msg);
	cs_platform_free(p);
	cs_traffic_free(tr);
	return t;
}

/* Binary swap of two ranks on `here` with unequal halves (a traffic file):
 * rank 0 sends 6.3 MB, rank 1 1 MB.  Rank 0's receive lands first and it
 * blends while its own send is out; with loopback_progress = calls that
 * send stops for exactly the blend, since nothing else is in flight then. */
static cs_timing *unequal_pair(const char *progress, enum cs_engine engine)
{
	cs_schedule *s = plan_ok("binary-swap", 2, 1024, 768);
	char path[] = "/tmp/cs-progress-XXXXXX";
	FILE *f = open_tmp(path);
	fprintf(f, "# compsched traffic 1\n"
	           "# ranks 2, stages 1, links 2, blends 2, bytes_per_pixel 16\n"
	           "kind\tstage\trank\tpeer\tbegin\tend\truns\tpixels\tbytes\n"
	           "link\t1\t0\t1\t393216\t786432\t1\t393216\t6291472\n"
	           "link\t1\t1\t0\t0\t393216\t1\t62500\t1000016\n"
	           "blend\t1\t0\t-1\t0\t393216\t-1\t455716\t7291456\n"
	           "blend\t1\t1\t-1\t393216\t786432\t-1\t786432\t12582912\n");
	ck_assert_int_eq(fclose(f), 0);
	cs_timing *t = here_timing(s, path, progress, engine);
	cs_schedule_free(s);
	return t;
}

/* The large message's end under calls, against under async. */
static void unequal_pair_ends(enum cs_engine engine, double *async_end, double *calls_end,
                              double *blend)
{
	cs_timing *t[2] = {unequal_pair("async", engine), unequal_pair("calls", engine)};
	for (int k = 0; k < 2; k++) {
		int64_t nm;
		const struct cs_message_time *m = cs_timing_messages(t[k], &nm);
		ck_assert_int_eq(nm, 2);
		const struct cs_message_time *big = m[0].src == 0 ? &m[0] : &m[1];
		const struct cs_message_time *small = m[0].src == 0 ? &m[1] : &m[0];
		ck_assert_double_eq(big->bytes, 6291472);
		ck_assert(small->end < big->end);
		*(k ? calls_end : async_end) = big->end;
		if (k)
			*blend = cs_timing_ranks(t[k], 1)[0].blend_busy;
		cs_timing_free(t[k]);
	}
}

START_TEST(progress_in_calls)
{
	double async_end, calls_end, blend;
	unequal_pair_ends(CS_ENGINE_FLOW, &async_end, &calls_end, &blend);
	/* rank 0's record: 455716 pixels x 16 bytes at here's blend_rate */
	REQUIRE_CLOSE(blend, 455716.0 * 16 / 2.94e10, 1e-12);
	REQUIRE_CLOSE(calls_end - async_end, blend, 1e-9);
}
END_TEST

/* A field's text form after setting it to `value` (NULL: as it is). */
static void field_is(cs_platform *p, const char *key, const char *value, const char *want)
{
	struct cs_err err;
	char v[32];
	if (value)
		set_ok(p, key, value);
	ck_assert_int_eq(cs_platform_get(p, key, v, sizeof v, &err), CS_OK);
	ck_assert_str_eq(v, want);
}

/* 2-3 swap of five ranks on `here`, every link blank (its 8-byte count)
 * but the two stage-2 messages to rank 0: 80,000 pixels from rank 2 and
 * 10,000 from rank 3, each the only source of one of rank 0's records
 * there.  The small one lands first and rank 0 blends its record while the
 * large one is in flight, alone: with loopback_progress = both it stops
 * for exactly that blend, with calls (its sender does not compute) not at
 * all.  The large message's end and rank 0's first record's cost. */
static void receiver_blends(const char *progress, enum cs_engine engine, double *end, double *blend)
{
	cs_schedule *s = plan_ok("2-3-swap", 5, 60000, 10);
	char path[] = "/tmp/cs-receiver-XXXXXX";
	FILE *f = open_tmp(path);
	fprintf(f, "# compsched traffic 1\n"
	           "# ranks 5, stages 2, links 16, blends 13, bytes_per_pixel 16\n"
	           "kind\tstage\trank\tpeer\tbegin\tend\truns\tpixels\tbytes\n");
	for (int32_t st = 1; st <= 2; st++) {
		size_t nm;
		const struct cs_message *m = cs_schedule_messages(s, st, &nm);
		const struct cs_rank_stage r0 = cs_schedule_rank(s, st, 0);
		for (size_t i = 0; i < nm; i++) {
			const struct cs_message *x = &m[r0.sends[i]];
			const int64_t px = st == 2 && x->dst == 0 ? (x->src == 2 ? 80000 : 10000) : 0;
			fprintf(f, "link\t%d\t%d\t%d\t%lld\t%lld\t%d\t%lld\t%lld\n", (int)st, (int)x->src,
			        (int)x->dst, (long long)x->begin, (long long)x->end, px > 0, (long long)px,
			        (long long)(8 + (px > 0) * 8 + px * 16));
		}
	}
	for (int32_t st = 1; st <= 2; st++) {
		size_t nb;
		const struct cs_blend *b = cs_schedule_blends(s, st, &nb);
		for (size_t i = 0; i < nb; i++) {
			const int64_t px = st == 2 && b[i].rank == 0 ? (b[i].sources[1] == 2 ? 80000 : 10000) : 0;
			fprintf(f, "blend\t%d\t%d\t-1\t%lld\t%lld\t%d\t%lld\t%lld\n", (int)st, (int)b[i].rank,
			        (long long)b[i].begin, (long long)b[i].end, px > 0, (long long)px,
			        (long long)(px * 16));
		}
	}
	ck_assert_int_eq(fclose(f), 0);
	cs_timing *t = here_timing(s, path, progress, engine);
	int64_t nm;
	const struct cs_message_time *m = cs_timing_messages(t, &nm);
	const struct cs_message_time *big = NULL, *small = NULL;
	for (int64_t i = 0; i < nm; i++)
		if (m[i].stage == 2 && m[i].dst == 0 && m[i].src == 2)
			big = &m[i];
		else if (m[i].stage == 2 && m[i].dst == 0 && m[i].src == 3)
			small = &m[i];
	ck_assert(big && small && small->end < big->end);
	*end = big->end;
	struct cs_err err;
	char v[32];
	cs_platform *p = preset_ok("here");
	ck_assert_int_eq(cs_platform_get(p, "blend_rate", v, sizeof v, &err), CS_OK);
	const double rate = strtod(v, NULL);
	ck_assert_int_eq(cs_platform_get(p, "blend_run_cost", v, sizeof v, &err), CS_OK);
	*blend = 10000.0 * 16 / rate + strtod(v, NULL);
	cs_timing_free(t);
	cs_platform_free(p);
	cs_schedule_free(s);
}

START_TEST(progress_both)
{
	double calls, both, blend, b2;
	receiver_blends("calls", CS_ENGINE_FLOW, &calls, &blend);
	receiver_blends("both", CS_ENGINE_FLOW, &both, &b2);
	REQUIRE(blend > 0, "no blend while the large message is in flight");
	REQUIRE_CLOSE(both - calls, blend, 1e-9);
	/* the text form */
	cs_platform *p = preset_ok("xt4");
	field_is(p, "loopback_progress", NULL, "async");
	field_is(p, "loopback_progress", "both", "both");
	field_is(p, "loopback_progress", "calls", "calls");
	cs_platform_free(p);
}
END_TEST

/* blend_run_cost: a record costs that much more a run of its sources in
 * its range, dense (each source one run: k) and on a scene's traffic (its
 * count, cs_traffic_blend_runs), in the engine and in the bound alike. */
START_TEST(blend_run_cost)
{
	struct cs_err err;
	for (int pass = 0; pass < 2; pass++) {
		cs_schedule *s = plan_ok(pass ? "2-3-swap" : "direct-send", pass ? 7 : 4, 64, 48);
		const int32_t n = cs_schedule_ranks(s), ns = cs_schedule_stages(s);
		struct cs_scene_params sp = {"bricks", n, 64, 48, 1, 1.0, cs_schedule_order(s)};
		cs_layers *L = NULL;
		cs_traffic *tr = NULL;
		ck_assert_msg(cs_layers_scene(&sp, &L, &err) == CS_OK, "%s", err.msg);
		ck_assert_msg(cs_traffic_compute(s, L, NULL, &tr, &err) == CS_OK, "%s", err.msg);
		size_t nb, nr;
		const struct cs_blend_traffic *bt = cs_traffic_blends(tr, &nb);
		const int64_t *runs = cs_traffic_blend_runs(tr, &nr);
		ck_assert_uint_eq(nb, nr);
		for (int scene = 0; scene < 2; scene++) {
			double busy[2][64], bound[2];
			for (int c = 0; c < 2; c++) {
				cs_platform *p = preset_ok("crossbar");
				set_ok(p, "blend_run_cost", c ? "1e-6" : "0");
				const struct cs_time_options o = {.traffic = scene ? tr : NULL};
				cs_timing *t = NULL;
				ck_assert_msg(cs_time_schedule(s, p, &o, &t, &err) == CS_OK, "%s", err.msg);
				for (int32_t st = 1, i = 0; st <= ns; st++)
					for (int32_t r = 0; r < n; r++)
						busy[c][i++] = cs_timing_ranks(t, st)[r].blend_busy;
				struct cs_time_bound bd;
				ck_assert_msg(cs_time_bound(s, p, &o, &bd, &err) == CS_OK, "%s", err.msg);
				bound[c] = bd.ranks;
				ck_assert(bd.makespan <= cs_timing_makespan(t) * (1 + 1e-12));
				cs_timing_free(t);
				cs_platform_free(p);
			}
			double want[64] = {0};
			for (int32_t st = 1, g = 0; st <= ns; st++) {
				size_t k;
				const struct cs_blend *b = cs_schedule_blends(s, st, &k);
				for (size_t i = 0; i < k; i++, g++) {
					ck_assert(bt[g].stage == st && bt[g].rank == b[i].rank);
					want[(st - 1) * n + b[i].rank] +=
						1e-6 * (double)(scene ? runs[g] : (int64_t)b[i].nsources);
				}
			}
			for (int32_t i = 0; i < ns * n; i++)
				REQUIRE_CLOSE(busy[1][i] - busy[0][i], want[i], 1e-9);
			REQUIRE(bound[1] > bound[0], "%s, scene %d: the ranks' bound %g, without the runs %g",
			        cs_schedule_algorithm(s), scene, bound[1], bound[0]);
		}
		cs_traffic_free(tr);
		cs_layers_free(L);
		cs_schedule_free(s);
	}
}
END_TEST

/* blend_cost = joins: a record of k sources costs 2 (k - 1) / k of its
 * input bytes at blend_rate for k > 2 and exactly its input bytes for two
 * (net.h's cs__blend_seconds), dense and on a scene's traffic alike; input
 * is the default, and the two give the same timing where no record has
 * more than two sources. */
static void blend_busy(const cs_schedule *s, const char *cost, const cs_traffic *tr, double *busy)
{
	cs_platform *p = preset_ok("crossbar");
	set_ok(p, "blend_cost", cost);
	struct cs_err err;
	const struct cs_time_options o = {.traffic = tr};
	cs_timing *t = NULL;
	ck_assert_msg(cs_time_schedule(s, p, &o, &t, &err) == CS_OK, "%s", err.msg);
	for (int32_t st = 1, i = 0; st <= cs_timing_stages(t); st++)
		for (int32_t r = 0; r < cs_schedule_ranks(s); r++)
			busy[i++] = cs_timing_ranks(t, st)[r].blend_busy;
	busy[cs_timing_stages(t) * cs_schedule_ranks(s)] = cs_timing_makespan(t);
	cs_timing_free(t);
	cs_platform_free(p);
}

START_TEST(blend_cost_joins)
{
	static const struct {
		const char *alg;
		int32_t n;
		double factor;
	} cases[] = {{"direct-send", 4, 1.5}, {"direct-send", 3, 4.0 / 3}, {"direct-send", 8, 1.75},
	             {"binary-swap", 4, 1}, {"binary-swap", 8, 1}};
	for (size_t c = 0; c < sizeof cases / sizeof *cases; c++) {
		cs_schedule *s = plan_ok(cases[c].alg, cases[c].n, 4000, 1);
		const int32_t m = cs_schedule_stages(s) * cases[c].n;
		double in[64], joins[64];
		blend_busy(s, "input", NULL, in);
		blend_busy(s, "joins", NULL, joins);
		for (int32_t i = 0; i < m; i++)
			REQUIRE_CLOSE(joins[i], in[i] * cases[c].factor, 1e-15);
		if (cases[c].factor == 1)
			ck_assert_double_eq(joins[m], in[m]); /* bit for bit */
		else
			REQUIRE(joins[m] > in[m], "%s N=%d: makespan %g, input %g", cases[c].alg,
			        (int)cases[c].n, joins[m], in[m]);
		cs_schedule_free(s);
	}
	/* on a sparse scene's traffic: each record at its entering pixels */
	struct cs_err err;
	cs_schedule *s = plan_ok("direct-send", 4, 64, 48);
	struct cs_scene_params sp = {"bricks", 4, 64, 48, 1, 1.0, cs_schedule_order(s)};
	cs_layers *L = NULL;
	cs_traffic *tr = NULL;
	ck_assert_msg(cs_layers_scene(&sp, &L, &err) == CS_OK, "%s", err.msg);
	ck_assert_msg(cs_traffic_compute(s, L, NULL, &tr, &err) == CS_OK, "%s", err.msg);
	double in[8], joins[8];
	blend_busy(s, "input", tr, in);
	blend_busy(s, "joins", tr, joins);
	size_t nb;
	const struct cs_blend_traffic *bt = cs_traffic_blends(tr, &nb);
	ck_assert_uint_eq(nb, 4);
	for (size_t i = 0; i < nb; i++) {
		REQUIRE_CLOSE(in[bt[i].rank], (double)bt[i].pixels * 16 / 1.2e9, 1e-15);
		REQUIRE_CLOSE(joins[bt[i].rank], in[bt[i].rank] * 1.5, 1e-15);
	}
	cs_traffic_free(tr);
	cs_layers_free(L);
	cs_schedule_free(s);
	/* the text form */
	cs_platform *p = preset_ok("here");
	field_is(p, "blend_cost", NULL, "joins");
	field_is(p, "blend_cost", "input", "input");
	cs_platform_free(p);
}
END_TEST

START_TEST(plain_order_converges)
{
	/* Direct send on the crossbar, N = 16: the staggered order is
	 * equation 8's time; the plain order makes every sender start on rank
	 * 0, and with one message received at a time the senders queue. */
	cs_schedule *s = plan_ok("direct-send", 16, 16000, 1);
	cs_platform *p = preset_ok("crossbar");
	cs_timing *stag = timed(s, p, false);
	set_ok(p, "send_order", "plain");
	cs_timing *plain = timed(s, p, false);
	REQUIRE_CLOSE(cs_timing_makespan(stag), eq8(s, p).t_comp_rank, 1e-9);
	REQUIRE(cs_timing_makespan(plain) > 1.5 * cs_timing_makespan(stag), "plain %g, staggered %g",
	        cs_timing_makespan(plain), cs_timing_makespan(stag));
	cs_timing_free(stag);
	cs_timing_free(plain);
	cs_schedule_free(s);
	cs_platform_free(p);
}
END_TEST

START_TEST(rendezvous)
{
	/* One message above the eager limit costs two more latencies (the
	 * request and the answer) than below it */
	cs_schedule *s = plan_ok("binary-swap", 2, 1000, 1);
	cs_platform *p = preset_ok("crossbar");
	cs_timing *eager = timed(s, p, false);
	set_ok(p, "eager_limit", "100");
	cs_timing *rndv = timed(s, p, false);
	REQUIRE_CLOSE(cs_timing_makespan(rndv) - cs_timing_makespan(eager), 2 * 7e-6, 1e-9);
	cs_timing_free(eager);
	cs_timing_free(rndv);
	cs_schedule_free(s);
	cs_platform_free(p);
}
END_TEST

/* A node of `ranks` ranks on as many cores, its loopback 2e9 B/s with no
 * latency, blends free: messages inside it alone take time. */
static cs_platform *one_node(const char *ranks)
{
	cs_platform *p = preset_ok("crossbar");
	set_ok(p, "ranks_per_node", ranks);
	set_ok(p, "cores_per_node", ranks);
	set_ok(p, "loopback_bandwidth", "2e9");
	set_ok(p, "loopback_latency", "0");
	set_ok(p, "blend_rate", "1e18");
	return p;
}

START_TEST(loopback_by_ranks)
{
	/* Direct send with every rank on one node and blends free: stage 1 is
	 * N (N - 1) messages of P / N pixels sharing the node's loopback,
	 * whose rate is the table's at the node's rank count (docs/network.md):
	 * an entry, linear between two, the last beyond, loopback_bandwidth
	 * below the first.  loopback_latency_by_ranks the same way, and the
	 * messages all start after that latency (loopback_latency below the
	 * first entry). */
	static const struct {
		int32_t n;
		const char *table, *lat_table;
		double rate, lat;
	} cases[] = {
		{2, "2:1e9 4:4e8", "2:1e-5 4:4e-5", 1e9, 1e-5},
		{4, "2:1e9 4:4e8", "2:1e-5 4:4e-5", 4e8, 4e-5},
		{3, "2:1e9 4:4e8", "2:1e-5 4:4e-5", 7e8, 2.5e-5},
		{6, "2:1e9 4:4e8", "2:1e-5 4:4e-5", 4e8, 4e-5},
		{2, "4:4e8", "4:4e-5", 2e9, 2e-6},
		{3, "", "", 2e9, 2e-6},
		{3, "2:1e9,3:5e8", "2:1e-5,3:5e-5", 5e8, 5e-5},
	};
	const int64_t P = 3 * 4 * 1024;
	for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
		cs_platform *p = one_node("8");
		set_ok(p, "loopback_by_ranks", cases[i].table);
		cs_schedule *s = plan_ok("direct-send", cases[i].n, P, 1);
		cs_timing *t = timed(s, p, false);
		const double bytes = (double)cases[i].n * (cases[i].n - 1) * (double)(P / cases[i].n) * 16;
		REQUIRE_CLOSE(cs_timing_stage(t, 1)->exchange, bytes / cases[i].rate, 1e-9);
		cs_timing_free(t);
		set_ok(p, "loopback_latency", "2e-6");
		set_ok(p, "loopback_latency_by_ranks", cases[i].lat_table);
		t = timed(s, p, false);
		REQUIRE_CLOSE(cs_timing_stage(t, 1)->exchange, cases[i].lat + bytes / cases[i].rate, 1e-9);
		cs_timing_free(t);
		cs_schedule_free(s);
		cs_platform_free(p);
	}
}
END_TEST

START_TEST(loopback_alltoall_by_ranks)
{
	/* Four ranks on one node, loopback_by_ranks 4e8 B/s at 4 ranks and
	 * loopback_alltoall_by_ranks 6e8, blends free.  Direct send's one stage
	 * is all to all, 12 flows (R (R - 1)): the loopback at 6e8.  Binary
	 * swap's stages are pairs, 4 flows (R): 4e8.  The tree's stage 1 has two
	 * (below R): 4e8 too.  With loopback_per_rank a rank's part follows its
	 * own flows, 2 (pairs) to 6 (2 (R - 1)): direct send's 6 a rank share
	 * 2 x 6e8 / 4 as the 12 share the loopback, the same time. */
	const int64_t P = 4096;
	for (int per_rank = 0; per_rank < 2; per_rank++) {
		cs_platform *p = one_node("4");
		set_ok(p, "loopback_by_ranks", "4:4e8");
		set_ok(p, "loopback_per_rank", per_rank ? "yes" : "no");
		static const struct {
			const char *alg;
			int32_t stage;
			double bytes, rate;
		} cases[] = {
			{"direct-send", 1, 12 * 1024 * 16, 6e8},
			{"binary-swap", 1, 4 * 2048 * 16, 4e8},
			{"binary-swap", 2, 4 * 1024 * 16, 4e8},
			{"tree", 1, 2 * 4096 * 16, 4e8},
		};
		for (int with = 0; with < 2; with++) {
			set_ok(p, "loopback_alltoall_by_ranks", with ? "4:6e8" : "");
			for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
				cs_schedule *s = plan_ok(cases[i].alg, 4, P, 1);
				for (int lock = 0; lock < 2; lock++) {
					cs_timing *t = timed(s, p, lock);
					const double rate = with ? cases[i].rate : 4e8;
					REQUIRE_CLOSE(cs_timing_stage(t, cases[i].stage)->exchange,
					              cases[i].bytes / rate, 1e-12);
					struct cs_err err;
					struct cs_time_options o = {.lockstep = lock};
					struct cs_time_bound bd;
					REQUIRE(cs_time_bound(s, p, &o, &bd, &err) == CS_OK, "%s", err.msg);
					ck_assert(bd.makespan <= cs_timing_makespan(t) * (1 + 1e-12));
					cs_timing_free(t);
				}
				cs_schedule_free(s);
			}
		}
		cs_platform_free(p);
	}
}
END_TEST

START_TEST(loopback_per_rank)
{
	/* Four ranks on one node of a 2e9 B/s loopback, messages and blends
	 * otherwise free; with loopback_per_rank a rank's messages inside the
	 * node also share its part, 2 x 2e9 / 4 = 1e9 B/s (docs/network.md).
	 * The tree at N = 4 sends 1 -> 0 and 3 -> 2 in stage 1, 2 -> 0 alone
	 * in stage 2, each message the whole image: two messages at once take
	 * half the loopback each, as much as their ranks' part, so stage 1 is
	 * the same either way; the lone one of stage 2 had the whole loopback
	 * and now has its ranks' part, half of it: twice as long.  Direct send is
	 * symmetric (each rank 3 out, 3 in): the ranks' parts bind where the
	 * loopback did, and nothing changes. */
	const int64_t P = 4096;
	const double b = (double)P * 16;
	for (int per_rank = 0; per_rank < 2; per_rank++) {
		cs_platform *p = one_node("4");
		set_ok(p, "loopback_per_rank", per_rank ? "yes" : "no");
		cs_schedule *s = plan_ok("tree", 4, P, 1);
		for (int lock = 0; lock < 2; lock++) {
			cs_timing *t = timed(s, p, lock);
			REQUIRE_CLOSE(cs_timing_stage(t, 1)->exchange, b / 1e9, 1e-12);
			REQUIRE_CLOSE(cs_timing_stage(t, 2)->exchange, per_rank ? b / 1e9 : b / 2e9, 1e-12);
			/* the bound holds and, with the ranks' parts, is their copies */
			struct cs_err err;
			struct cs_time_options o = {.lockstep = lock};
			struct cs_time_bound bd;
			REQUIRE(cs_time_bound(s, p, &o, &bd, &err) == CS_OK, "%s", err.msg);
			ck_assert(bd.makespan <= cs_timing_makespan(t) * (1 + 1e-12));
			if (per_rank && !lock)
				REQUIRE(strstr(bd.binding, "rank 0's copies") != NULL, "binding: %s", bd.binding);
			cs_timing_free(t);
		}
		cs_schedule_free(s);
		s = plan_ok("direct-send", 4, P, 1);
		cs_timing *t = timed(s, p, false);
		REQUIRE_CLOSE(cs_timing_stage(t, 1)->exchange, 12 * (b / 4) / 2e9, 1e-12);
		cs_timing_free(t);
		cs_schedule_free(s);
		cs_platform_free(p);
	}
}
END_TEST

/* The platform's text form (cs_platform_write), malloc'd. */
static char *platform_text(const cs_platform *p)
{
	char *text = NULL;
	size_t n;
	FILE *f = open_memstream(&text, &n);
	ck_assert_ptr_nonnull(f);
	ck_assert_int_eq(cs_platform_write(p, f, NULL), CS_OK);
	ck_assert_int_eq(fclose(f), 0);
	return text;
}

START_TEST(platforms)
{
	struct cs_err err;
	cs_platform *p, *q;
	/* the field list (compsched platform --fields, the manual page) names
	 * every key the parser takes and no other: a listed key with a bad
	 * value is refused for its value, an unlisted one as unknown */
	p = preset_ok("frontier");
	struct cs_platform_field pf_field;
	size_t nf = 0;
	for (; cs_platform_field(nf, &pf_field); nf++) {
		ck_assert(pf_field.key && pf_field.what && pf_field.values[0] && pf_field.fallback[0]);
		if (strcmp(pf_field.key, "name") == 0)
			continue; /* any word is a name */
		ck_assert_int_eq(cs_platform_set(p, pf_field.key, "?", &err), CS_EINVAL);
		ck_assert_msg(!strstr(err.msg, "unknown field"), "%s: %s", pf_field.key, err.msg);
	}
	ck_assert_uint_eq(nf, cs_platform_field_count());
	ck_assert_int_eq(cs_platform_set(p, "link_speed", "1", &err), CS_EINVAL);
	ck_assert_ptr_nonnull(strstr(err.msg, "unknown field"));
	cs_platform_free(p);
	/* every field of every preset reads back (cs_platform_get) as a value
	 * that, set again, leaves the platform's text as it was; or it is
	 * another topology's */
	for (size_t i = 0; i < cs_platform_preset_count(); i++) {
		p = preset_ok(cs_platform_preset_name(i));
		char *a = platform_text(p);
		size_t got = 0;
		for (size_t k = 0; cs_platform_field(k, &pf_field); k++) {
			char v[4096];
			const enum cs_status st = cs_platform_get(p, pf_field.key, v, sizeof v, &err);
			if (st == CS_EINVAL) {
				ck_assert_msg(strstr(err.msg, "does not apply to this platform's topology"), "%s",
				              err.msg);
				continue;
			}
			ck_assert_msg(st == CS_OK, "%s: %s", pf_field.key, err.msg);
			ck_assert_msg(cs_platform_set(p, pf_field.key, v, &err) == CS_OK,
			              "%s %s = '%s': %s", cs_platform_preset_name(i), pf_field.key, v, err.msg);
			got++;
		}
		ck_assert_uint_ge(got, nf - 5);
		char *b = platform_text(p);
		ck_assert_str_eq(a, b);
		free(a);
		free(b);
		cs_platform_free(p);
	}
	char v[80];
	p = preset_ok("here");
	ck_assert_int_eq(cs_platform_get(p, "loopback_progress", v, sizeof v, &err), CS_OK);
	ck_assert_str_eq(v, "both");
	ck_assert_int_eq(cs_platform_get(p, "blend_run_cost", v, sizeof v, &err), CS_OK);
	ck_assert_str_eq(v, "4.8e-08");
	ck_assert_int_eq(cs_platform_get(p, "topology", v, sizeof v, &err), CS_OK);
	ck_assert_str_eq(v, "crossbar");
	ck_assert_int_eq(cs_platform_get(p, "unshared_bytes", v, sizeof v, &err), CS_OK);
	ck_assert_str_eq(v, "0");
	ck_assert_int_eq(cs_platform_get(p, "torus_block", v, sizeof v, &err), CS_EINVAL);
	ck_assert_int_eq(cs_platform_get(p, "link_speed", v, sizeof v, &err), CS_EINVAL);
	ck_assert_ptr_nonnull(strstr(err.msg, "'link_speed': unknown field"));
	ck_assert_int_eq(cs_platform_get(p, "loopback_progress", v, 4, &err), CS_ELIMIT);
	ck_assert_ptr_nonnull(strstr(err.msg, "takes 5 bytes, the buffer 4"));
	cs_platform_free(p);
	p = preset_ok("xt4");
	ck_assert_int_eq(cs_platform_get(p, "torus_block", v, sizeof v, &err), CS_OK);
	ck_assert_str_eq(v, "none");
	ck_assert_int_eq(cs_platform_get(p, "loopback_by_ranks", v, sizeof v, &err), CS_OK);
	ck_assert_str_eq(v, "none");
	cs_platform_free(p);
	/* every preset writes a text that parses back to the same text */
	for (size_t i = 0; i < cs_platform_preset_count(); i++) {
		p = preset_ok(cs_platform_preset_name(i));
		char *a = platform_text(p);
		ck_assert_msg(cs_platform_parse(a, "written", &q, &err) == CS_OK, "%s", err.msg);
		char *b = platform_text(q);
		ck_assert_str_eq(a, b);
		free(a);
		free(b);
		cs_platform_free(p);
		cs_platform_free(q);
	}
	/* bad input names the field */
	static const struct {
		const char *key, *value, *want;
	} bad[] = {
		{"link_bandwidth", "-1", "link_bandwidth: '-1'"},
		{"injection_bandwidth", "0", "injection_bandwidth: '0'"},
		{"ranks_per_node", "0", "ranks_per_node: '0'"},
		{"latency", "nan", "latency: 'nan'"},
		{"topology", "torus 0x2x2", "topology: 'torus 0x2x2'"},
		{"topology", "ring 4", "topology: 'ring 4'"},
		{"mapping", "random:x", "mapping: 'random:x'"},
		{"send_order", "random", "send_order: 'random'"},
		{"colour", "blue", "'colour': unknown field"},
		{"loopback_per_rank", "maybe", "loopback_per_rank: 'maybe': expected yes or no"},
		{"loopback_progress", "yes", "loopback_progress: 'yes': expected async, calls or both"},
		{"blend_run_cost", "-1e-9", "blend_run_cost: '-1e-9' is not a number >= 0"},
		{"blend_cost", "overs", "blend_cost: 'overs': expected input or joins"},
		{"loopback_latency_by_ranks", "2:2", "loopback_latency_by_ranks: entry 1: the latency"},
		{"loopback_latency_by_ranks", "2:-1e-6", "loopback_latency_by_ranks: entry 1: the latency"},
		{"loopback_latency_by_ranks", "1:1e-6", "loopback_latency_by_ranks: entry 1: expected RANKS:SECONDS"},
		{"loopback_latency_by_ranks", "4:1e-6 3:1e-6", "loopback_latency_by_ranks: entry 2: 3 ranks after 4"},
		{"loopback_by_ranks", "1:1e9", "loopback_by_ranks: entry 1: expected RANKS:BYTES_PER_S"},
		{"loopback_by_ranks", "2:1e9 x", "loopback_by_ranks: entry 2: expected RANKS"},
		{"loopback_by_ranks", "4:1e9 2:1e9", "loopback_by_ranks: entry 2: 2 ranks after 4"},
		{"loopback_by_ranks", "2:-1", "loopback_by_ranks: entry 1: the bandwidth"},
		{"loopback_by_ranks", "2:1e9x", "loopback_by_ranks: entry 1: the bandwidth"},
		{"loopback_by_ranks", "2:", "loopback_by_ranks: entry 1: the bandwidth"},
	};
	p = preset_ok("xt4");
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
		ck_assert_int_eq(cs_platform_set(p, bad[i].key, bad[i].value, &err), CS_EINVAL);
		ck_assert_msg(strstr(err.msg, bad[i].want), "%s: %s", bad[i].want, err.msg);
	}
	ck_assert_int_eq(cs_platform_preset("xt5", &q, &err), CS_EINVAL);
	ck_assert_ptr_nonnull(strstr(err.msg, "unknown platform 'xt5'"));
	/* a file: the line and the missing field */
	ck_assert_int_eq(cs_platform_parse("topology = crossbar\nlatency = -2\n", "f.txt", &q, &err),
	                 CS_EINVAL);
	ck_assert_msg(strstr(err.msg, "f.txt:2: latency"), "%s", err.msg);
	ck_assert_int_eq(cs_platform_parse("topology = crossbar\n", "f.txt", &q, &err), CS_EINVAL);
	ck_assert_msg(strstr(err.msg, "link_bandwidth: missing"), "%s", err.msg);
	ck_assert_int_eq(cs_platform_parse("just words\n", "f.txt", &q, &err), CS_EINVAL);
	ck_assert_msg(strstr(err.msg, "f.txt:1: expected 'key = value'"), "%s", err.msg);
	/* a field given twice, whatever the spacing: both lines named */
	ck_assert_int_eq(cs_platform_parse("topology = crossbar\nlink_bandwidth = 1\n# x\n"
	                                   "latency=0\n  link_bandwidth=2  \nblend_rate = 1\n",
	                                   "f.txt", &q, &err),
	                 CS_EINVAL);
	ck_assert_ptr_null(q);
	ck_assert_str_eq(err.msg, "f.txt:5: link_bandwidth: given twice, on lines 2 and 5");
	/* a preset's own text, each field once, with an override after it */
	ck_assert_int_eq(cs_platform_preset("xt4", &q, &err), CS_OK);
	ck_assert_int_eq(cs_platform_set(q, "link_bandwidth", "3e9", &err), CS_OK);
	cs_platform_free(q);
	/* a torus too small for N / R nodes */
	cs_schedule *s = plan_ok("binary-swap", 2048, 64, 64);
	cs_timing *t;
	ck_assert_int_eq(cs_time_schedule(s, p, NULL, &t, &err), CS_EINVAL);
	ck_assert_msg(strstr(err.msg, "need 1024 nodes; the topology has 512"), "%s", err.msg);
	cs_schedule_free(s);
	/* a mapping file that is not a permutation */
	char path[] = "/tmp/cs-map-XXXXXX";
	int fd = mkstemp(path);
	ck_assert_int_eq(write(fd, "0 1 1 3\n", 8), 8);
	close(fd);
	snprintf(v, sizeof v, "file:%s", path);
	set_ok(p, "mapping", v);
	s = plan_ok("binary-swap", 4, 64, 64);
	ck_assert_int_eq(cs_time_schedule(s, p, NULL, &t, &err), CS_EINVAL);
	ck_assert_msg(strstr(err.msg, "rank 2: slot 1 repeated"), "%s", err.msg);
	cs_schedule_free(s);
	s = plan_ok("binary-swap", 8, 64, 64);
	ck_assert_int_eq(cs_time_schedule(s, p, NULL, &t, &err), CS_EINVAL);
	ck_assert_msg(strstr(err.msg, "4 entries for 8 ranks"), "%s", err.msg);
	cs_schedule_free(s);
	unlink(path);
	cs_platform_free(p);
}
END_TEST

/* Item 4 of the network issue: SimGrid times the same rank programs with
 * its own max-min solver and CPU model on the same machine.  For every
 * algorithm at a sample of N <= 64 on the torus (xt4) and the fat tree,
 * the gather included, within 5%: in lockstep each stage's span (first
 * rank in to last rank out), exchange and blend; free running each stage's
 * end and blend (its span and exchange there inherit the spread of the
 * ranks' ends in the stage before, which the ends add up); the makespans.
 * On `here` (ranks sharing the cores) too.  A few microseconds of slack
 * absorb the order in which flows ending at one instant are seen. */
/* A preset with some fields set ("key=value" each), for agree(). */
static cs_platform *preset_with(const char *name, const char *const *sets)
{
	cs_platform *p = preset_ok(name);
	for (size_t i = 0; sets && sets[i]; i++) {
		char kv[128];
		snprintf(kv, sizeof kv, "%s", sets[i]);
		char *eq = strchr(kv, '=');
		ck_assert_ptr_nonnull(eq);
		*eq = 0;
		set_ok(p, kv, eq + 1);
	}
	return p;
}

/* Frontier's node (four NICs, eight ranks bound in pairs) on a dragonfly
 * small enough for SimGrid's platform: 4 groups of 2 routers of 8 NICs,
 * 4 nodes a group; minimal and Valiant routes (SimGrid's routes are per
 * pair of hosts, so not UGAL's). */
static const char *const frontier_small[] = {"topology=dragonfly 4 2 8", "routing=minimal", NULL};
static const char *const frontier_valiant[] = {"topology=dragonfly 4 2 8", "routing=valiant", NULL};

static void agree_with(const char *alg, int32_t n, const char *platform, const char *const *sets,
                       bool lockstep);

static void agree(const char *alg, int32_t n, const char *platform, bool lockstep)
{
	agree_with(alg, n, platform, NULL, lockstep);
}

static void agree_with(const char *alg, int32_t n, const char *platform, const char *const *sets,
                       bool lockstep)
{
	if (cs_algorithm_supports(alg, n, NULL) != CS_OK)
		return;
	struct cs_err err;
	cs_platform *p = preset_with(platform, sets);
	cs_schedule *s = plan_ok(alg, n, 512, 512);
	struct cs_time_options o = {.lockstep = lockstep, .gather = true};
	cs_timing *a = NULL, *b = NULL;
	ck_assert_int_eq(cs_time_schedule(s, p, &o, &a, &err), CS_OK);
	o.engine = CS_ENGINE_SIMGRID;
	ck_assert_msg(cs_time_schedule(s, p, &o, &b, &err) == CS_OK, "%s", err.msg);
	ck_assert_int_eq(cs_timing_stages(a), cs_timing_stages(b));
	ck_assert_int_eq(cs_timing_flows(a), cs_timing_flows(b));
	const double slack = 5e-6;
#define AGREE(x, y, what, st)                                                                 \
	ck_assert_msg(fabs((x) - (y)) <= 0.05 * fmax(x, y) + slack,                              \
	              "%s N=%d on %s%s, stage %d, %s: flow %.9g s, SimGrid %.9g s", alg, (int)n, \
	              platform, lockstep ? " lockstep" : "", (int)(st), what, x, y)
	for (int32_t st = 1; st <= cs_timing_stages(a); st++) {
		const struct cs_stage_time *x = cs_timing_stage(a, st), *y = cs_timing_stage(b, st);
		/* free running, a stage's span and exchange inherit the spread
		 * of the ranks' ends in the stage before; its end is what they
		 * add up to */
		if (lockstep) {
			AGREE(x->end - x->start, y->end - y->start, "span", st);
			AGREE(x->exchange, y->exchange, "exchange", st);
		} else {
			AGREE(x->end, y->end, "end", st);
		}
		AGREE(x->blend, y->blend, "blend", st);
	}
	AGREE(cs_timing_makespan(a), cs_timing_makespan(b), "makespan", 0);
#undef AGREE
	cs_timing_free(a);
	cs_timing_free(b);
	cs_schedule_free(s);
	cs_platform_free(p);
}

/* The names in the first column of docs/network.md's table after the line
 * `head` (backticked, several to a cell: "`a`, `b`"), into names[]; their
 * count. */
static size_t doc_table(const char *text, const char *head, char names[][48], size_t max)
{
	const char *t = strstr(text, head);
	REQUIRE(t != NULL, "docs/network.md has no table headed '%s'", head);
	t = strchr(t, '\n') + 1;
	t = strchr(t, '\n') + 1; /* past |---| */
	size_t n = 0;
	while (*t == '|') {
		const char *end = strchr(t + 1, '|');
		for (const char *c = t + 1; c < end; c++) {
			if (*c != '`')
				continue;
			const char *close = strchr(c + 1, '`');
			REQUIRE(n < max && close - c - 1 < 48, "table '%s': too many names", head);
			memcpy(names[n], c + 1, (size_t)(close - c - 1));
			names[n][close - c - 1] = '\0';
			n++;
			c = close;
		}
		t = strchr(t, '\n');
		if (!t)
			break;
		t++;
	}
	return n;
}

static bool listed(char names[][48], size_t n, const char *key)
{
	for (size_t i = 0; i < n; i++)
		if (strcmp(names[i], key) == 0)
			return true;
	return false;
}

/* docs/network.md's tables of the text form's fields and of the presets
 * name exactly the library's (cs_platform_field, cs_platform_preset_name). */
START_TEST(docs_list_every_field_and_preset)
{
	char path[1024];
	snprintf(path, sizeof path, "%s/docs/network.md", source_dir());
	FILE *f = fopen(path, "r");
	REQUIRE(f != NULL, "%s: cannot open", path);
	static char text[1 << 18];
	const size_t len = fread(text, 1, sizeof text - 1, f);
	fclose(f);
	text[len] = '\0';
	static char names[128][48];
	size_t n = doc_table(text, "| field | meaning | default |", names, 128);
	for (size_t i = 0; i < cs_platform_field_count(); i++) {
		struct cs_platform_field pf;
		ck_assert(cs_platform_field(i, &pf));
		REQUIRE(listed(names, n, pf.key), "docs/network.md's field table leaves out '%s'", pf.key);
	}
	for (size_t i = 0; i < n; i++) {
		bool known = false;
		for (size_t j = 0; j < cs_platform_field_count() && !known; j++) {
			struct cs_platform_field pf;
			ck_assert(cs_platform_field(j, &pf));
			known = strcmp(pf.key, names[i]) == 0;
		}
		REQUIRE(known, "docs/network.md's field table lists '%s', no field of the text form",
		        names[i]);
	}
	n = doc_table(text, "| preset | machine |", names, 128);
	REQUIRE_I(n, ==, cs_platform_preset_count());
	for (size_t i = 0; i < cs_platform_preset_count(); i++)
		REQUIRE(listed(names, n, cs_platform_preset_name(i)),
		        "docs/network.md's preset table leaves out '%s'", cs_platform_preset_name(i));
}
END_TEST

START_TEST(simgrid_agrees)
{
	static const int32_t ns[] = {1, 2, 3, 5, 7, 8, 12, 16, 24, 31, 32, 48, 61, 64};
	/* sampled runs (the sanitizers: SimGrid on threads) take N = 1, 12, 48 */
	const size_t step = (size_t)sweep_stride() > 1 ? 5 : 1;
	for (size_t ai = 0; ai < cs_algorithm_count(); ai++)
		for (size_t i = 0; i < sizeof ns / sizeof *ns; i += step) {
			const char *alg = cs_algorithm_name(ai);
			agree(alg, ns[i], "xt4", false);
			agree(alg, ns[i], "fat-tree", false);
			if (i % 4 == 0) {
				agree(alg, ns[i], "xt4", true);
				agree(alg, ns[i], "fat-tree", true);
				agree(alg, ns[i], "here", false);
			}
			if (i % 4 == 3) {
				/* several NICs a node: hosts per NIC, routes between NICs */
				agree_with(alg, ns[i], "frontier", frontier_small, false);
				agree_with(alg, ns[i], "frontier", frontier_valiant, true);
			}
		}
}
END_TEST

/* SimGrid pauses the transfer as the flow engine pauses the flow. */
START_TEST(simgrid_pauses)
{
	double a0, c0, b0, a1, c1, b1;
	unequal_pair_ends(CS_ENGINE_FLOW, &a0, &c0, &b0);
	unequal_pair_ends(CS_ENGINE_SIMGRID, &a1, &c1, &b1);
	REQUIRE_CLOSE(a1, a0, 1e-9);
	REQUIRE_CLOSE(c1, c0, 1e-9);
	REQUIRE_CLOSE(c1 - a1, b1, 1e-6);
	/* and the receiver's side: the same pause under SimGrid */
	double r_calls, r_both, r_blend;
	receiver_blends("calls", CS_ENGINE_SIMGRID, &r_calls, &r_blend);
	receiver_blends("both", CS_ENGINE_SIMGRID, &r_both, &r_blend);
	REQUIRE_CLOSE(r_both - r_calls, r_blend, 1e-6);
	/* and every schedule on `here` paced, at the ranks where messages
	 * pause (the flows' shares change at each pause and resume) */
	static const char *const calls[] = {"loopback_progress=calls", NULL};
	static const char *const both[] = {"loopback_progress=both", NULL};
	const int32_t step = sweep_stride() > 1 ? 3 : 1;
	for (size_t ai = 0; ai < cs_algorithm_count(); ai++)
		for (int32_t n = 2; n <= 8; n += step) {
			agree_with(cs_algorithm_name(ai), n, "here", calls, false);
			agree_with(cs_algorithm_name(ai), n, "here", both, false);
		}
}
END_TEST

#ifdef CS_TEST_SIMGRID
/* The routes against SimGrid's own clusters: every ordered pair of nodes
 * of SimGrid's TORUS takes a route as long as network/topology.c's
 * dimension-order route and, where no ring is crossed half way round (a
 * tie), through the same nodes; SimGrid's
 * FAT_TREE routes are as long as ours plus the two node links (our routes
 * start and end at the switches; the NICs are resources of their own). */
static void torus_step(const int32_t *d, int64_t link, int64_t *from, int64_t *to)
{
	int64_t n = link / 6, dir = link % 6, c[3] = {n % d[0], n / d[0] % d[1], n / d[0] / d[1]};
	*from = n;
	const int64_t k = dir / 2;
	c[k] = (c[k] + (dir % 2 ? d[k] - 1 : 1)) % d[k];
	*to = c[0] + d[0] * (c[1] + d[1] * c[2]);
}

static void routes_agree(const char *topology, const int32_t *dims)
{
	cs_platform *p = preset_ok("xt4");
	set_ok(p, "topology", topology);
	set_ok(p, "ranks_per_node", "1");
	const int64_t M = cs_platform_nodes(p, 1);
	const int maxhops = 32;
	int32_t *hops = calloc((size_t)(M * M), sizeof *hops);
	int64_t *path = dims ? calloc((size_t)(M * M * maxhops), sizeof *path) : NULL;
	ck_assert(hops && (!dims || path));
	struct cs_err err;
	ck_assert_msg(cs__sg_cluster_routes(p, M, maxhops, hops, path, &err) == CS_OK, "%s", err.msg);
	int64_t l[CS_NET_MAX_HOPS], ties = 0;
	for (int64_t a = 0; a < M; a++)
		for (int64_t b = 0; b < M; b++) {
			if (a == b)
				continue;
			const int64_t k = a * M + b;
			const int h = cs__net_route(p, M, a, b, l);
			ck_assert_msg(hops[k] == h + (dims ? 0 : 2), "%s: %lld -> %lld: SimGrid %d links, ours %d",
			              topology, (long long)a, (long long)b, (int)hops[k], h);
			/* a tie (half way round an even ring) SimGrid breaks the - way
			 * from the ring's middle to its 0 (TorusZone.cpp tests the
			 * source's coordinate against d / 2 with >), we the + way as
			 * the SeaStar does: either is a shortest route */
			bool tie = false;
			for (int j = 0; dims && j < 3; j++) {
				int64_t d = dims[j], ca = a, cb = b;
				for (int q = 0; q < j; q++) {
					ca /= dims[q];
					cb /= dims[q];
				}
				const int64_t delta = (cb % d - ca % d + d) % d;
				tie |= d > 2 && d % 2 == 0 && delta == d / 2; /* a 2-ring: one neighbour */
			}
			ties += tie;
			for (int i = 0; dims && !tie && i < h; i++) {
				int64_t from, to;
				torus_step(dims, l[i], &from, &to);
				ck_assert_msg(path[k * maxhops + i] == to,
				              "%s: %lld -> %lld, hop %d: SimGrid to %lld, ours %lld -> %lld", topology,
				              (long long)a, (long long)b, i, (long long)path[k * maxhops + i],
				              (long long)from, (long long)to);
			}
		}
	/* ties are a minority: most routes are compared hop by hop */
	ck_assert(!dims || ties < M * (M - 1) / 2);
	free(hops);
	free(path);
	cs_platform_free(p);
}

START_TEST(simgrid_routes)
{
	static const int32_t xt4[3] = {8, 8, 8}, odd[3] = {5, 3, 2}, even[3] = {4, 6, 2};
	routes_agree("torus 8x8x8", xt4);
	routes_agree("torus 5x3x2", odd);
	routes_agree("torus 4x6x2", even);
	routes_agree("fat-tree 4 3", NULL);
	routes_agree("fat-tree 3 3", NULL);
	routes_agree("fat-tree 8 2", NULL);
}
END_TEST

/* A module of another interface (one an older `meson install` left) is
 * passed over for the next place, not called: the entry found is not the
 * fake's, though the fake has it. */
START_TEST(simgrid_module_interface)
{
	const char *fake = getenv("CS_FAKE_SIMGRID_MODULE"), *mine = getenv("CS_SIMGRID_MODULE");
	REQUIRE(fake && mine, "the test environment names the modules (tests/meson.build)");
	char keep[4096];
	snprintf(keep, sizeof keep, "%s", mine);
	void *h = dlopen(fake, RTLD_NOW | RTLD_LOCAL);
	ck_assert_ptr_nonnull(h);
	void *theirs = dlsym(h, "cs_simgrid_run");
	ck_assert_ptr_nonnull(theirs);
	setenv("CS_SIMGRID_MODULE", fake, 1);
	struct cs_err err;
	void *f = cs__sg_symbol("cs_simgrid_run", &err);
	setenv("CS_SIMGRID_MODULE", keep, 1);
	ck_assert_msg(f != NULL, "%s", err.msg);
	ck_assert_ptr_ne(f, theirs);
	Dl_info where;
	ck_assert(dladdr(f, &where) != 0);
	ck_assert_str_ne(where.dli_fname, fake);
	dlclose(h);
}
END_TEST
#endif

/* A build without SimGrid names what it lacks (run only there). */
START_TEST(simgrid_unavailable)
{
	cs_platform *p = NULL;
	struct cs_err err;
	ck_assert_int_eq(cs_platform_preset("xt4", &p, &err), CS_OK);
	cs_schedule *s = plan_ok("binary-swap", 4, 64, 64);
	struct cs_time_options o = {.engine = CS_ENGINE_SIMGRID};
	cs_timing *t = (cs_timing *)1;
	ck_assert_int_eq(cs_time_schedule(s, p, &o, &t, &err), CS_EDEPENDENCY);
	ck_assert_ptr_null(t);
	ck_assert_msg(strstr(err.msg, "no SimGrid"), "%s", err.msg);
	cs_schedule_free(s);
	cs_platform_free(p);
}
END_TEST

int main(int argc, char **argv)
{
	/* `test_network simgrid`: the SimGrid agreement alone (its own meson
	 * test, out of the valgrind setup) */
	const bool sg = argc > 1 && strcmp(argv[1], "simgrid") == 0;
	/* meson's skip status: the run counts as neither pass nor fail */
	if (sg && !cs_engine_available(CS_ENGINE_SIMGRID)) {
		printf("network-simgrid: skipped, this build has no SimGrid (-Dsimgrid)\n");
		return 77;
	}
	Suite *s = suite_create("network");
	TCase *tc = tcase_create("network");
	tcase_set_timeout(tc, 600);
	if (sg) {
#ifdef CS_TEST_SIMGRID
		tcase_add_test(tc, simgrid_routes);
		tcase_add_test(tc, simgrid_module_interface);
#endif
		tcase_add_test(tc, simgrid_agrees);
		tcase_add_test(tc, simgrid_pauses);
		suite_add_tcase(s, tc);
		return run_suite(s);
	}
	if (!cs_engine_available(CS_ENGINE_SIMGRID))
		tcase_add_test(tc, simgrid_unavailable);
	tcase_add_test(tc, two_flows_share_a_link);
	tcase_add_test(tc, max_min_by_hand);
	tcase_add_test(tc, local_updates_are_max_min);
	tcase_add_test(tc, routes);
	tcase_add_test(tc, crossbar_binary_swap);
	tcase_add_test(tc, crossbar_direct_send);
	tcase_add_test(tc, crossbar_lower_bound);
	tcase_add_test(tc, ring_by_hand);
	tcase_add_test(tc, torus_by_hand);
	tcase_add_test(tc, nic_shared_by_two_ranks);
	tcase_add_test(tc, cores_shared_by_ranks);
	tcase_add_test(tc, nics_per_node);
	tcase_add_test(tc, dragonfly_routing);
	tcase_add_test(tc, torus_blocks);
	tcase_add_test(tc, bounds);
	tcase_add_test(tc, one_round_bounds);
	tcase_add_test(tc, auto_pruning_keeps_the_choice);
	tcase_add_test(tc, deterministic);
	tcase_add_test(tc, engine_budget);
	tcase_add_test(tc, posts_before_blends);
	tcase_add_test(tc, suspend_by_hand);
	tcase_add_test(tc, progress_in_calls);
	tcase_add_test(tc, blend_cost_joins);
	tcase_add_test(tc, progress_both);
	tcase_add_test(tc, blend_run_cost);
	tcase_add_test(tc, plain_order_converges);
	tcase_add_test(tc, rendezvous);
	tcase_add_test(tc, platforms);
	tcase_add_test(tc, docs_list_every_field_and_preset);
	tcase_add_test(tc, loopback_by_ranks);
	tcase_add_test(tc, loopback_per_rank);
	tcase_add_test(tc, loopback_alltoall_by_ranks);
	suite_add_tcase(s, tc);
	SRunner *sr = srunner_create(s);
	srunner_run_all(sr, CK_NORMAL);
	int failed = srunner_ntests_failed(sr);
	srunner_free(sr);
	return failed ? 1 : 0;
}
