/* The rank programs (cs_schedule_rank): every list against a brute-force
 * scan of the stage's records, for every algorithm at N = 1..64, and for
 * loaded files whose records are out of order or name ranks out of range. */
#include "common.h"

static int64_t msg_key(const struct cs_message *m, bool sends)
{
	return sends ? m->dst : m->src;
}

/* The brute-force list: positions of the stage's messages of rank r (as
 * sender or receiver), by (peer, begin, position); returns the count. */
static size_t scan_messages(const struct cs_message *m, size_t nm, int32_t r, bool sends,
                            size_t *out)
{
	size_t k = 0;
	for (size_t i = 0; i < nm; i++) {
		if ((sends ? m[i].src : m[i].dst) != r)
			continue;
		/* insertion: the lists are short and the scan is the oracle */
		size_t j = k++;
		for (; j > 0; j--) {
			const struct cs_message *p = &m[out[j - 1]];
			if (msg_key(p, sends) < msg_key(&m[i], sends) ||
			    (msg_key(p, sends) == msg_key(&m[i], sends) && p->begin <= m[i].begin))
				break;
			out[j] = out[j - 1];
		}
		out[j] = i;
	}
	return k;
}

static uint32_t distinct_peers(const struct cs_message *m, const size_t *at, size_t n, bool sends)
{
	uint32_t c = 0;
	for (size_t i = 0; i < n; i++)
		c += i == 0 || msg_key(&m[at[i]], sends) != msg_key(&m[at[i - 1]], sends);
	return c;
}

static void check_programs(const cs_schedule *s)
{
	const int32_t n = cs_schedule_ranks(s);
	for (int32_t st = 1; st <= cs_schedule_stages(s); st++) {
		size_t nm, nb;
		const struct cs_message *m = cs_schedule_messages(s, st, &nm);
		const struct cs_blend *b = cs_schedule_blends(s, st, &nb);
		size_t *want = malloc((nm > nb ? nm : nb) * sizeof *want + 1);
		ck_assert_ptr_nonnull(want);
		const struct cs_rank_stage r0 = cs_schedule_rank(s, st, 0);
		size_t sends_at = 0, recvs_at = 0, blends_at = 0;
		for (int32_t r = 0; r < n; r++) {
			const struct cs_rank_stage p = cs_schedule_rank(s, st, r);
			/* contiguous across ranks: rank 0's pointers start the stage */
			REQUIRE_T(p.sends == r0.sends + sends_at);
			REQUIRE_T(p.recvs == r0.recvs + recvs_at);
			REQUIRE_T(p.blends == r0.blends + blends_at);
			sends_at += p.nsends;
			recvs_at += p.nrecvs;
			blends_at += p.nblends;
			for (int dir = 0; dir < 2; dir++) {
				const bool sends = dir == 0;
				const size_t k = scan_messages(m, nm, r, sends, want);
				const size_t *got = sends ? p.sends : p.recvs;
				REQUIRE_I(sends ? p.nsends : p.nrecvs, ==, k);
				for (size_t i = 0; i < k; i++)
					REQUIRE_I(got[i], ==, want[i]);
				REQUIRE_I(sends ? p.send_partners : p.recv_partners, ==,
				          distinct_peers(m, want, k, sends));
			}
			size_t k = 0;
			for (size_t i = 0; i < nb; i++)
				if (b[i].rank == r)
					want[k++] = i;
			REQUIRE_I(p.nblends, ==, k);
			for (size_t i = 0; i < k; i++) {
				REQUIRE_I(p.blends[i], ==, want[i]); /* canonical: by begin already */
				if (i)
					REQUIRE_I(b[p.blends[i - 1]].begin, <, b[p.blends[i]].begin);
			}
		}
		REQUIRE_I(sends_at, ==, nm);
		REQUIRE_I(recvs_at, ==, nm);
		REQUIRE_I(blends_at, ==, nb);
		free(want);
	}
}

START_TEST(every_algorithm_every_n)
{
	const char *alg = cs_algorithm_name((size_t)_i);
	for (int32_t n = 1; n <= 64; n++) {
		struct cs_err err;
		if (cs_algorithm_supports(alg, n, &err) != CS_OK)
			continue;
		const int64_t sizes[][2] = {{1000, 1}, {7, 1}, {64, 48}};
		for (size_t z = 0; z < 3; z++) {
			cs_schedule *s = plan_ok(alg, n, sizes[z][0], sizes[z][1]);
			check_programs(s);
			cs_schedule_free(s);
		}
	}
}
END_TEST

START_TEST(out_of_range_queries)
{
	cs_schedule *s = plan_ok("2-3-swap", 7, 100, 1);
	const int32_t bad[][2] = {{0, 0}, {3, 0}, {1, -1}, {1, 7}, {-5, 2}};
	for (size_t i = 0; i < 5; i++) {
		const struct cs_rank_stage p = cs_schedule_rank(s, bad[i][0], bad[i][1]);
		REQUIRE_T(!p.sends && !p.recvs && !p.blends);
		REQUIRE_T(p.nsends == 0 && p.nrecvs == 0 && p.nblends == 0);
		REQUIRE_T(p.send_partners == 0 && p.recv_partners == 0);
	}
	REQUIRE_T(cs_schedule_rank(NULL, 1, 0).sends == NULL);
	cs_schedule_free(s);
}
END_TEST

/* A loaded file keeps its records' order; the programs still list them by
 * (peer, begin).  (The loader refuses a rank out of range, so only a
 * planner bug could bring one: cs__canonicalize leaves such a stage as it
 * was, for validation to name.) */
START_TEST(loaded_out_of_order)
{
	/* direct send of 12 pixels over 3 ranks, records out of order and split */
	const char *doc =
		"{\"format\":\"compsched-schedule\",\"version\":1,\"algorithm\":\"hand\",\"ranks\":3,"
		"\"width\":12,\"height\":1,\"pixels\":12,\"order\":[0,1,2],"
		"\"tree\":{\"stage\":1,\"group\":0,\"children\":[{\"rank\":0},{\"rank\":1},{\"rank\":2}]},"
		"\"stages\":[{\"stage\":1,\"groups\":[{\"order\":[0,1,2],"
		"\"ranges\":[[0,4],[4,8],[8,12]]}],\"messages\":["
		"{\"src\":2,\"dst\":0,\"begin\":0,\"end\":4},"
		"{\"src\":1,\"dst\":0,\"begin\":2,\"end\":4},"
		"{\"src\":1,\"dst\":0,\"begin\":0,\"end\":2},"
		"{\"src\":0,\"dst\":2,\"begin\":8,\"end\":12},"
		"{\"src\":0,\"dst\":1,\"begin\":4,\"end\":8},"
		"{\"src\":2,\"dst\":1,\"begin\":4,\"end\":8},"
		"{\"src\":1,\"dst\":2,\"begin\":8,\"end\":12}],"
		"\"blends\":["
		"{\"rank\":2,\"begin\":8,\"end\":12,\"sources\":[0,1,2]},"
		"{\"rank\":0,\"begin\":2,\"end\":4,\"sources\":[0,1,2]},"
		"{\"rank\":0,\"begin\":0,\"end\":2,\"sources\":[0,1,2]},"
		"{\"rank\":1,\"begin\":4,\"end\":8,\"sources\":[0,1,2]}]}],"
		"\"final\":[{\"rank\":0,\"begin\":0,\"end\":4},{\"rank\":1,\"begin\":4,\"end\":8},"
		"{\"rank\":2,\"begin\":8,\"end\":12}]}";
	cs_schedule *s = NULL;
	struct cs_err err;
	enum cs_status st = cs_schedule_from_json(doc, strlen(doc), &s, &err);
	ck_assert_msg(st == CS_OK, "%s", err.msg);
	const struct cs_rank_stage p0 = cs_schedule_rank(s, 1, 0), p1 = cs_schedule_rank(s, 1, 1);
	const size_t s0[] = {4, 3}, r0[] = {2, 1, 0}, b0[] = {2, 1}, s1[] = {2, 1, 6}, r1[] = {4, 5};
#define SAME(list, n, want)                                      \
	do {                                                         \
		ck_assert_uint_eq(n, sizeof want / sizeof *want);        \
		for (size_t i_ = 0; i_ < n; i_++)                        \
			ck_assert_uint_eq(list[i_], want[i_]);               \
	} while (0)
	SAME(p0.sends, p0.nsends, s0);  /* to 1, then to 2 */
	SAME(p0.recvs, p0.nrecvs, r0);  /* from 1: [0, 2) before [2, 4); then from 2 */
	SAME(p0.blends, p0.nblends, b0); /* by begin */
	SAME(p1.sends, p1.nsends, s1);
	SAME(p1.recvs, p1.nrecvs, r1);
#undef SAME
	ck_assert_uint_eq(p0.send_partners, 2);
	ck_assert_uint_eq(p0.recv_partners, 2);
	ck_assert_uint_eq(p1.send_partners, 2);
	ck_assert_uint_eq(cs_schedule_rank(s, 1, 2).nblends, 1);
	size_t total = 0;
	for (int32_t r = 0; r < 3; r++)
		total += cs_schedule_rank(s, 1, r).nsends;
	ck_assert_uint_eq(total, 7);
	cs_schedule_free(s);
}
END_TEST

int main(void)
{
	Suite *su = suite_create("program");
	TCase *tc = tcase_create("program");
	tcase_set_timeout(tc, 600);
	tcase_add_loop_test(tc, every_algorithm_every_n, 0, (int)cs_algorithm_count());
	tcase_add_test(tc, out_of_range_queries);
	tcase_add_test(tc, loaded_out_of_order);
	suite_add_tcase(su, tc);
	SRunner *sr = srunner_create(su);
	srunner_run_all(sr, CK_NORMAL);
	int failed = srunner_ntests_failed(sr);
	srunner_free(sr);
	return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
