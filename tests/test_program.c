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

static bool same_message(const struct cs_message *x, const struct cs_message *y)
{
	return x->src == y->src && x->dst == y->dst && x->begin == y->begin && x->end == y->end;
}

static bool same_blend(const struct cs_blend *x, const struct cs_blend *y)
{
	return x->rank == y->rank && x->begin == y->begin && x->end == y->end &&
	       x->nsources == y->nsources &&
	       memcmp(x->sources, y->sources, x->nsources * sizeof *x->sources) == 0;
}

static bool has_rank(const struct cs_group *g, int32_t r)
{
	for (uint32_t j = 0; j < g->size; j++)
		if (g->ranks[j] == r)
			return true;
	return false;
}

/* Slice r against a filter of the whole schedule: the same records, in the
 * same order. */
static void check_slice_records(const cs_schedule *s, const cs_schedule *t, int32_t r)
{
	for (int32_t st = 1; st <= cs_schedule_stages(s); st++) {
		size_t nm, nb, ng, tm, tb, tg;
		const struct cs_message *m = cs_schedule_messages(s, st, &nm), *mt =
			cs_schedule_messages(t, st, &tm);
		const struct cs_blend *b = cs_schedule_blends(s, st, &nb), *bt = cs_schedule_blends(t, st, &tb);
		const struct cs_group *g = cs_schedule_groups(s, st, &ng), *gt = cs_schedule_groups(t, st, &tg);
		size_t k = 0;
		for (size_t i = 0; i < nm; i++)
			if (m[i].src == r || m[i].dst == r) {
				REQUIRE(k < tm && same_message(&m[i], &mt[k]), "rank %d stage %d message %zu", (int)r,
				        (int)st, i);
				k++;
			}
		REQUIRE_I(k, ==, tm);
		k = 0;
		for (size_t i = 0; i < nb; i++)
			if (b[i].rank == r) {
				REQUIRE(k < tb && same_blend(&b[i], &bt[k]), "rank %d stage %d blend %zu", (int)r,
				        (int)st, i);
				k++;
			}
		REQUIRE_I(k, ==, tb);
		k = 0;
		for (size_t i = 0; i < ng; i++)
			if (has_rank(&g[i], r)) {
				/* the rank's own entries, in the group's order */
				REQUIRE(k < tg, "rank %d stage %d group %zu", (int)r, (int)st, i);
				uint32_t e = 0;
				for (uint32_t j = 0; j < g[i].size; j++)
					if (g[i].ranks[j] == r) {
						REQUIRE(e < gt[k].size && gt[k].ranks[e] == r &&
						            gt[k].ranges[e].begin == g[i].ranges[j].begin &&
						            gt[k].ranges[e].end == g[i].ranges[j].end,
						        "rank %d stage %d group %zu entry %u", (int)r, (int)st, i, j);
						e++;
					}
				REQUIRE_I(e, ==, gt[k].size);
				k++;
			}
		REQUIRE_I(k, ==, tg);
		/* the slice's program is the whole schedule's for its rank */
		const struct cs_rank_stage p = cs_schedule_rank(s, st, r), q = cs_schedule_rank(t, st, r);
		REQUIRE_I(p.nsends, ==, q.nsends);
		REQUIRE_I(p.nrecvs, ==, q.nrecvs);
		REQUIRE_I(p.nblends, ==, q.nblends);
		REQUIRE_I(p.send_partners, ==, q.send_partners);
		REQUIRE_I(p.recv_partners, ==, q.recv_partners);
		for (size_t i = 0; i < q.nsends; i++)
			REQUIRE_T(same_message(&mt[q.sends[i]], &m[p.sends[i]]));
		for (size_t i = 0; i < q.nrecvs; i++)
			REQUIRE_T(same_message(&mt[q.recvs[i]], &m[p.recvs[i]]));
		REQUIRE_T(cs_schedule_rank(t, st, (r + 1) % cs_schedule_ranks(s)).nsends == 0 ||
		          cs_schedule_ranks(s) == 1);
	}
	size_t nf, tf;
	const struct cs_piece *f = cs_schedule_final(s, &nf), *ft = cs_schedule_final(t, &tf);
	size_t k = 0;
	for (size_t i = 0; i < nf; i++)
		if (f[i].rank == r) {
			REQUIRE(k < tf && ft[k].begin == f[i].begin && ft[k].end == f[i].end, "final %zu", i);
			k++;
		}
	REQUIRE_I(k, ==, tf);
}

static char *to_json(const cs_schedule *s, size_t *len)
{
	char *text;
	struct cs_err err;
	REQUIRE(cs_schedule_to_json(s, &text, len, &err) == CS_OK, "%s", err.msg);
	return text;
}

START_TEST(slices_hold_the_records)
{
	const char *alg = cs_algorithm_name((size_t)_i);
	const int32_t ns[] = {1, 2, 3, 7, 12, 100, 1000};
	for (size_t z = 0; z < sizeof ns / sizeof *ns; z++) {
		const int32_t n = ns[z];
		struct cs_err err;
		if (cs_algorithm_supports(alg, n, &err) != CS_OK)
			continue;
		cs_schedule *s = plan_ok(alg, n, 64, 48);
		size_t total_m = 0, total_b = 0, total_f = 0, whole_m = 0, whole_b = 0, nf;
		for (int32_t st = 1; st <= cs_schedule_stages(s); st++) {
			size_t c;
			cs_schedule_messages(s, st, &c);
			whole_m += c;
			cs_schedule_blends(s, st, &c);
			whole_b += c;
		}
		for (int32_t r = 0; r < n; r++) {
			cs_schedule *t = NULL;
			REQUIRE(cs_schedule_slice(s, r, &t, &err) == CS_OK, "%s N=%d rank %d: %s", alg, (int)n,
			        (int)r, err.msg);
			REQUIRE_I(cs_schedule_slice_rank(t), ==, r);
			REQUIRE_I(cs_schedule_depth(t, r), ==, cs_schedule_depth(s, r));
			REQUIRE_T(cs_schedule_order(t) == NULL);
			REQUIRE_I(cs_schedule_stages(t), ==, cs_schedule_stages(s));
			validate_ok(t);
			for (int32_t st = 1; st <= cs_schedule_stages(t); st++) {
				size_t c;
				cs_schedule_messages(t, st, &c);
				total_m += c;
				cs_schedule_blends(t, st, &c);
				total_b += c;
			}
			cs_schedule_final(t, &nf);
			total_f += nf;
			/* every rank of a small N, a sample of the large ones (the
			 * filter is O(records) a rank) */
			if (n <= 100 || r % 97 == 0 || r == n - 1)
				check_slice_records(s, t, r);
			if (r < 3) {
				/* JSON round trip, byte-identical */
				size_t l1, l2;
				char *j1 = to_json(t, &l1);
				cs_schedule *u = NULL;
				REQUIRE(cs_schedule_from_json(j1, l1, &u, &err) == CS_OK, "%s", err.msg);
				REQUIRE_I(cs_schedule_slice_rank(u), ==, r);
				char *j2 = to_json(u, &l2);
				REQUIRE(l1 == l2 && memcmp(j1, j2, l1) == 0, "%s N=%d rank %d: round trip differs",
				        alg, (int)n, (int)r);
				REQUIRE_T(strstr(j1, "\"slice\"") != NULL);
				free(j1);
				free(j2);
				cs_schedule_free(u);
			}
			cs_schedule_free(t);
		}
		/* every message is in its two ranks' slices, every blend and piece in one */
		cs_schedule_final(s, &nf);
		REQUIRE_I(total_m, ==, 2 * whole_m);
		REQUIRE_I(total_b, ==, whole_b);
		REQUIRE_I(total_f, ==, nf);
		cs_schedule_free(s);
	}
}
END_TEST

START_TEST(slice_refusals)
{
	cs_schedule *s = plan_ok("2-3-swap", 7, 100, 1), *t = NULL, *u = NULL;
	struct cs_err err;
	ck_assert_int_eq(cs_schedule_slice(s, 7, &t, &err), CS_EINVAL);
	ck_assert_ptr_null(t);
	ck_assert_int_eq(cs_schedule_slice(s, -1, &t, &err), CS_EINVAL);
	ck_assert_int_eq(cs_schedule_slice(s, 3, &t, &err), CS_OK);
	ck_assert_int_eq(cs_schedule_slice(t, 3, &u, &err), CS_EINVAL);
	ck_assert_msg(strstr(err.msg, "already rank 3's slice") != NULL, "%s", err.msg);
	ck_assert_int_eq(cs_schedule_depth(t, 2), -1);
	/* a slice's JSON with a record of another rank is refused, by path */
	size_t len;
	char *text = to_json(t, &len);
	size_t off = 0;
	while (off + 9 <= len && memcmp(text + off, "\"rank\": 3", 9) != 0)
		off++;
	REQUIRE_T(off + 9 <= len);
	text[off + 8] = '2';
	ck_assert_int_eq(cs_schedule_from_json(text, len, &u, &err), CS_EINVALID);
	ck_assert_msg(strstr(err.msg, "in rank 3's slice") != NULL, "%s", err.msg);
	free(text);
	cs_schedule_free(t);
	cs_schedule_free(s);
}
END_TEST

/* The per-rank size bound of compsched-mpi's scatter, without MPI: every
 * rank's slice of each log-depth algorithm at N = 65535 (65536 for binary
 * swap) holds at most 6 messages, 2 blend records and 2 group entries a
 * stage, so O(log N) records whatever N; and its JSON, what the scatter
 * sends, at most 16 KiB (sampled ranks).  The counts are what the
 * constructions give: a binary-swap stage one partner each way (padded
 * binary swap's stand-in rank twice), a 2-3 swap stage a merge of 2 or 3
 * groups where a rank's piece meets at most three others', a 234 swap
 * stage a merge of up to 4.  Direct send and radix-k are not log-depth: a
 * direct-send slice holds exactly 2 (N - 1) messages (at N = 1024), a
 * radix-k slice exactly 2 (k - 1) in a round of k (at N = 65536), one blend
 * record a stage, and their JSON grows with those.  Under valgrind
 * (CS_SWEEP_STRIDE set) N is 4095 (4096; direct send 256). */
START_TEST(slices_are_small)
{
	const char *alg = cs_algorithm_name((size_t)_i);
	const bool quick = getenv("CS_SWEEP_STRIDE") != NULL;
	const bool direct = strcmp(alg, "direct-send") == 0, radix = strcmp(alg, "radix-k") == 0;
	const bool pow2 = radix || strcmp(alg, "binary-swap") == 0;
	const int32_t n = direct ? (quick ? 256 : 1024)
	                  : pow2 ? (quick ? 4096 : 65536)
	                         : (quick ? 4095 : 65535);
	cs_schedule *s = plan_ok(alg, n, 1024, 1024);
	const struct cs_parameters *par = cs_schedule_parameters(s);
	ck_assert(!radix || par->nk == (size_t)cs_schedule_stages(s));
	const int32_t ns = cs_schedule_stages(s);
	size_t worst_json = 0;
	for (int32_t r = 0; r < n; r++) {
		cs_schedule *t = NULL;
		struct cs_err err;
		REQUIRE(cs_schedule_slice(s, r, &t, &err) == CS_OK, "%s rank %d: %s", alg, (int)r, err.msg);
		for (int32_t st = 1; st <= ns; st++) {
			size_t nm, nb, ng;
			cs_schedule_messages(t, st, &nm);
			cs_schedule_blends(t, st, &nb);
			const struct cs_group *g = cs_schedule_groups(t, st, &ng);
			size_t entries = 0;
			for (size_t i = 0; i < ng; i++)
				entries += g[i].size;
			if (direct || radix) {
				const size_t want = direct ? 2 * (size_t)(n - 1) : 2 * (size_t)(par->k[st - 1] - 1);
				REQUIRE(nm == want && nb == 1 && entries == 1,
				        "%s N=%d rank %d stage %d: %zu messages (%zu wanted), %zu blends, %zu "
				        "group entries",
				        alg, (int)n, (int)r, (int)st, nm, want, nb, entries);
			} else {
				REQUIRE(nm <= 6 && nb <= 2 && entries <= 2,
				        "%s N=%d rank %d stage %d: %zu messages, %zu blends, %zu group entries",
				        alg, (int)n, (int)r, (int)st, nm, nb, entries);
			}
		}
		if (r % 257 == 0 || r == n - 1) {
			size_t len;
			char *text = to_json(t, &len);
			worst_json = len > worst_json ? len : worst_json;
			free(text);
		}
		cs_schedule_free(t);
	}
	/* O(log N) records a slice; direct send's and radix-k's grow with their
	 * rounds (about 64 bytes a message) */
	size_t most = 0;
	for (size_t i = 0; radix && i < par->nk; i++)
		most += 2 * (size_t)(par->k[i] - 1);
	const size_t limit = 16384 + 64 * (direct ? 2 * (size_t)(n - 1) : most);
	REQUIRE(worst_json <= limit, "%s N=%d: a slice of %zu bytes of JSON (%zu allowed)", alg, (int)n,
	        worst_json, limit);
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
	tcase_add_loop_test(tc, slices_hold_the_records, 0, (int)cs_algorithm_count());
	tcase_add_test(tc, slice_refusals);
	tcase_add_loop_test(tc, slices_are_small, 0, (int)cs_algorithm_count());
	suite_add_tcase(su, tc);
	SRunner *sr = srunner_create(su);
	srunner_run_all(sr, CK_NORMAL);
	int failed = srunner_ntests_failed(sr);
	srunner_free(sr);
	return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
