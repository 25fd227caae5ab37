/* The timeline of a timing (network.h): each message's times
 * (cs_timing_messages) and the trace-event JSON (cs_timing_write_trace),
 * read back with cJSON and held against the engine's own records. */
#include <cjson/cJSON.h>
#include <math.h>

#include <compsched/network.h>

#include "common.h"

static cs_timing *timed(const cs_schedule *s, const cs_platform *p, bool lockstep, bool gather,
                        bool messages)
{
	struct cs_time_options o = {.lockstep = lockstep, .gather = gather, .messages = messages};
	cs_timing *t;
	struct cs_err err;
	ck_assert_msg(cs_time_schedule(s, p, &o, &t, &err) == CS_OK, "%s", err.msg);
	return t;
}

static cJSON *trace_of(const cs_timing *t)
{
	char *buf = NULL;
	size_t len = 0;
	FILE *f = open_memstream(&buf, &len);
	ck_assert_ptr_nonnull(f);
	struct cs_err err;
	ck_assert_msg(cs_timing_write_trace(t, "a \"title\"\n", f, &err) == CS_OK, "%s", err.msg);
	fclose(f);
	cJSON *j = cJSON_Parse(buf);
	ck_assert_msg(j != NULL, "the trace is not JSON near '%.40s'", cJSON_GetErrorPtr());
	free(buf);
	return j;
}

static double num(const cJSON *o, const char *key)
{
	const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
	REQUIRE(cJSON_IsNumber(v), "event lacks the number '%s'", key);
	return v->valuedouble;
}

static const char *str(const cJSON *o, const char *key)
{
	const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
	REQUIRE(cJSON_IsString(v), "event lacks the string '%s'", key);
	return v->valuestring;
}

/* Written with three decimals of a microsecond: to the nanosecond. */
#define REQUIRE_US(us, seconds)                                                                \
	REQUIRE(fabs((us) - (seconds) * 1e6) <= 1e-3 + 1e-12 * fabs((seconds) * 1e6),              \
	        "%s:%d: %.6f us in the trace, %.9g s in the timing", __FILE__, __LINE__, (double)(us), \
	        (double)(seconds))

enum { T_STAGE = 1, T_SEND, T_RECV, T_BLEND };

static void check_case(const char *alg, int32_t n, const char *platform, bool lockstep,
                       bool gather)
{
	cs_platform *p = preset_ok(platform);
	cs_schedule *s = plan_ok(alg, n, 96, 64);
	cs_timing *t = timed(s, p, lockstep, gather, true);
	cs_timing *plain = timed(s, p, lockstep, gather, false);
	const int32_t ns = cs_timing_stages(t);
	REQUIRE_I(ns, ==, cs_schedule_stages(s) + (gather ? 1 : 0));
	/* keeping the times changes none of them */
	REQUIRE_T(cs_timing_makespan(t) == cs_timing_makespan(plain));
	for (int32_t st = 1; st <= ns; st++)
		REQUIRE(memcmp(cs_timing_ranks(t, st), cs_timing_ranks(plain, st),
		               (size_t)n * sizeof(struct cs_rank_time)) == 0,
		        "%s N=%d %s: stage %d's rank times moved", alg, (int)n, platform, (int)st);
	int64_t none;
	REQUIRE_T(cs_timing_messages(plain, &none) == NULL && none == 0);
	int64_t nm;
	const struct cs_message_time *m = cs_timing_messages(t, &nm);
	/* one message a link, stage by stage, each once */
	bool *seen = malloc((size_t)n * (size_t)n * sizeof *seen);
	ck_assert_ptr_nonnull(seen);
	int64_t at = 0;
	for (int32_t st = 1; st <= ns; st++) {
		const int64_t k = schedule_links(s, st, seen);
		const struct cs_rank_time *x = cs_timing_ranks(t, st);
		for (int64_t i = at; i < at + k; i++) {
			REQUIRE(i < nm && m[i].stage == st, "%s N=%d: message %lld is not of stage %d", alg,
			        (int)n, (long long)i, (int)st);
			REQUIRE(seen[m[i].src * n + m[i].dst], "%s N=%d stage %d: %d -> %d twice or not a link",
			        alg, (int)n, (int)st, (int)m[i].src, (int)m[i].dst);
			seen[m[i].src * n + m[i].dst] = false;
			/* posted in the sender's stage, moved, landed, taken in the
			 * receiver's, in that order */
			REQUIRE_T(m[i].posted >= x[m[i].src].start);
			REQUIRE_T(m[i].start >= m[i].posted && m[i].end >= m[i].start);
			REQUIRE_T(m[i].usable >= m[i].end && m[i].usable >= x[m[i].dst].start);
			REQUIRE_T(m[i].end <= x[m[i].src].send_end);
			REQUIRE_T(m[i].usable <= x[m[i].dst].recv_end);
			REQUIRE_T(m[i].bytes > 0);
		}
		at += k;
	}
	REQUIRE_I(at, ==, nm);
	free(seen);

	/* the trace: one slice per rank, thread and stage, lasting what the
	 * timing says; one arrow per message from its sender's send slice to
	 * its receiver's receive wait */
	cJSON *j = trace_of(t);
	const cJSON *other = cJSON_GetObjectItemCaseSensitive(j, "otherData");
	ck_assert_str_eq(str(other, "title"), "a \"title\"\n");
	REQUIRE_T(num(other, "makespan_s") == cs_timing_makespan(t));
	REQUIRE_T(num(other, "ranks") == n && num(other, "messages") == (double)nm);
	const cJSON *ev = cJSON_GetObjectItemCaseSensitive(j, "traceEvents");
	REQUIRE_T(cJSON_IsArray(ev));
	const size_t slots = (size_t)ns * (size_t)n * 5;
	int *slices = calloc(slots, sizeof *slices);
	double *ts0 = calloc(slots, sizeof *ts0), *ts1 = calloc(slots, sizeof *ts1);
	int64_t *flow_s = calloc((size_t)nm + 1, sizeof *flow_s), *flow_f = calloc((size_t)nm + 1, sizeof *flow_f);
	ck_assert(slices && ts0 && ts1 && flow_s && flow_f);
	int counters = 0;
	const cJSON *e;
	cJSON_ArrayForEach(e, ev) {
		const char *ph = str(e, "ph");
		if (strcmp(ph, "X") == 0) {
			const int pid = (int)num(e, "pid"), tid = (int)num(e, "tid");
			const int st = (int)num(cJSON_GetObjectItemCaseSensitive(e, "args"), "stage");
			REQUIRE(pid >= 0 && pid < n && tid >= T_STAGE && tid <= T_BLEND && st >= 1 && st <= ns,
			        "slice pid %d tid %d stage %d", pid, tid, st);
			const size_t k = ((size_t)(st - 1) * (size_t)n + (size_t)pid) * 5 + (size_t)tid;
			slices[k]++;
			ts0[k] = num(e, "ts");
			ts1[k] = ts0[k] + num(e, "dur");
			const struct cs_rank_time *x = &cs_timing_ranks(t, st)[pid];
			const double want0 = tid == T_BLEND ? x->blend_start : x->start;
			const double want1 = tid == T_STAGE  ? x->end
			                     : tid == T_SEND ? x->send_end
			                     : tid == T_RECV ? x->recv_end
			                                     : x->blend_end;
			REQUIRE_US(ts0[k], want0);
			REQUIRE_US(num(e, "dur"), want1 - want0);
			if (tid == T_BLEND)
				REQUIRE_US(num(cJSON_GetObjectItemCaseSensitive(e, "args"), "busy_us"),
				           x->blend_busy);
		} else if (strcmp(ph, "s") == 0 || strcmp(ph, "f") == 0) {
			const int64_t id = (int64_t)num(e, "id");
			REQUIRE(id >= 0 && id < nm, "flow id %lld of %lld", (long long)id, (long long)nm);
			const bool start = ph[0] == 's';
			(start ? flow_s : flow_f)[id]++;
			REQUIRE_I((int64_t)num(e, "pid"), ==, start ? m[id].src : m[id].dst);
			REQUIRE_I((int64_t)num(e, "tid"), ==, start ? T_SEND : T_RECV);
			REQUIRE_US(num(e, "ts"), start ? m[id].posted : m[id].usable);
			if (start) {
				const cJSON *a = cJSON_GetObjectItemCaseSensitive(e, "args");
				REQUIRE_T(num(a, "bytes") == m[id].bytes && num(a, "stage") == m[id].stage);
			} else {
				ck_assert_str_eq(str(e, "bp"), "e");
			}
		} else if (strcmp(ph, "C") == 0) {
			REQUIRE_I((int)num(e, "pid"), ==, n);
			counters++;
		}
	}
	for (size_t k = 0; k < slots; k++)
		REQUIRE(slices[k] == (k % 5 == 0 ? 0 : 1), "%s N=%d: slot %zu has %d slices", alg, (int)n,
		        k, slices[k]);
	/* every arrow starts inside its sender's send slice and ends inside its
	 * receiver's receive wait, as the viewers bind them */
	for (int64_t i = 0; i < nm; i++) {
		REQUIRE(flow_s[i] == 1 && flow_f[i] == 1, "message %lld: %lld starts, %lld ends",
		        (long long)i, (long long)flow_s[i], (long long)flow_f[i]);
		const size_t ks = ((size_t)(m[i].stage - 1) * (size_t)n + (size_t)m[i].src) * 5 + T_SEND;
		const size_t kf = ((size_t)(m[i].stage - 1) * (size_t)n + (size_t)m[i].dst) * 5 + T_RECV;
		REQUIRE_T(m[i].posted * 1e6 >= ts0[ks] - 1e-3 && m[i].posted * 1e6 <= ts1[ks] + 1e-3);
		REQUIRE_T(m[i].usable * 1e6 >= ts0[kf] - 1e-3 && m[i].usable * 1e6 <= ts1[kf] + 1e-3);
	}
	/* two counters per stage and their fall to zero at the end */
	REQUIRE_I(counters, ==, ns > 0 ? 2 * ns + 2 : 0);
	free(slices);
	free(ts0);
	free(ts1);
	free(flow_s);
	free(flow_f);
	cJSON_Delete(j);
	cs_timing_free(t);
	cs_timing_free(plain);
	cs_schedule_free(s);
	cs_platform_free(p);
}

START_TEST(every_algorithm)
{
	static const int32_t ns[] = {1, 2, 5, 7, 13, 16};
	for (size_t a = 0; a < cs_algorithm_count(); a++)
		for (size_t i = 0; i < sizeof ns / sizeof *ns; i++) {
			const char *alg = cs_algorithm_name(a);
			struct cs_err err;
			if (cs_algorithm_supports(alg, ns[i], &err) != CS_OK)
				continue;
			check_case(alg, ns[i], "xt4", false, false);
			check_case(alg, ns[i], "frontier", i % 2 == 0, i % 3 == 0);
			check_case(alg, ns[i], "here", true, true);
		}
}
END_TEST

/* The same under SimGrid (built only when the build has it, and then the
 * engine must load): its messages' times are its own, and the trace holds
 * them the same way. */
#ifdef CS_TEST_SIMGRID
START_TEST(simgrid_messages)
{
	ck_assert_msg(cs_engine_available(CS_ENGINE_SIMGRID),
	              "the build has SimGrid but its engine does not load (CS_SIMGRID_MODULE)");
	cs_platform *p = preset_ok("xt4");
	cs_schedule *s = plan_ok("2-3-swap", 7, 96, 64);
	struct cs_time_options o = {.engine = CS_ENGINE_SIMGRID, .messages = true};
	cs_timing *t;
	struct cs_err err;
	ck_assert_msg(cs_time_schedule(s, p, &o, &t, &err) == CS_OK, "%s", err.msg);
	int64_t nm;
	const struct cs_message_time *m = cs_timing_messages(t, &nm);
	bool seen[49];
	REQUIRE_I(nm, ==, schedule_links(s, 1, seen) + schedule_links(s, 2, seen));
	for (int64_t i = 0; i < nm; i++)
		REQUIRE_T(m[i].posted <= m[i].start && m[i].start <= m[i].end && m[i].end <= m[i].usable &&
		          m[i].usable <= cs_timing_makespan(t) && m[i].end > 0);
	cJSON_Delete(trace_of(t));
	cs_timing_free(t);
	cs_schedule_free(s);
	cs_platform_free(p);
}
END_TEST
#endif

int main(void)
{
	Suite *su = suite_create("trace");
	TCase *tc = tcase_create("trace");
	tcase_set_timeout(tc, 600);
	tcase_add_test(tc, every_algorithm);
#ifdef CS_TEST_SIMGRID
	tcase_add_test(tc, simgrid_messages);
#endif
	suite_add_tcase(su, tc);
	return run_suite(su);
}
