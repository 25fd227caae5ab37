/* The validator (planner/validate.c): each rule of schedule.h, broken once
 * in an otherwise valid schedule, is caught and named by its JSON path.
 * The base is 2-3 swap on 5 ranks and 10 pixels, small enough to read:
 * stage 1 groups (0 1)(2 3 4); stage 2 one group 2 0 3 1 4. */
#include "mutate.h"

static cJSON *base(void) { return doc_of("2-3-swap", 5, 10, 1); }

START_TEST(base_is_valid)
{
	cJSON *d = base();
	expect(d, CS_OK, NULL);
	cJSON_Delete(d);
}
END_TEST

START_TEST(range_beyond_pixels)
{
	cJSON *d = base();
	set_int(d, "stages.0.messages.0.end", 11);
	expect(d, CS_EINVALID, "stages[0].messages[0].end: 11 > pixels");
	cJSON_Delete(d);
}
END_TEST

START_TEST(reversed_and_empty_ranges)
{
	cJSON *d = base();
	set_int(d, "stages.1.messages.2.begin", 7);
	expect(d, CS_EINVALID, "stages[1].messages[2]: range [7, 6) is reversed");
	set_int(d, "stages.1.messages.2.begin", 6);
	expect(d, CS_EINVALID, "stages[1].messages[2]: range [6, 6) is empty");
	cJSON_Delete(d);
}
END_TEST

START_TEST(dropped_message)
{
	cJSON *d = base();
	/* stage 1 message 1 -> 0 over [0, 5) */
	cJSON_DeleteItemFromArray(at(d, "stages.0.messages"), 1);
	expect(d, CS_EINVALID,
	       "stages[0].blends[0].sources[1]: no message of stage 1 brings rank 1's pixel 0 to "
	       "rank 0");
	cJSON_Delete(d);
}
END_TEST

START_TEST(duplicated_message)
{
	cJSON *d = base();
	cJSON *arr = at(d, "stages.0.messages");
	cJSON_AddItemToArray(arr, cJSON_Duplicate(cJSON_GetArrayItem(arr, 3), 1));
	expect(d, CS_EINVALID, "stages[0].messages[8]: overlaps messages[3] (same src and dst)");
	cJSON_Delete(d);
}
END_TEST

START_TEST(sender_does_not_hold)
{
	cJSON *d = base();
	/* stage 2: 0 -> 2 over [0, 2); rank 0 holds [0, 5) after stage 1 */
	set_int(d, "stages.1.messages.0.begin", 5);
	set_int(d, "stages.1.messages.0.end", 7);
	expect(d, CS_EINVALID, "stages[1].messages[0]: rank 0 holds no data at pixel 5");
	cJSON_Delete(d);
}
END_TEST

START_TEST(sources_out_of_order)
{
	cJSON *d = base();
	cJSON *src = at(d, "stages.0.blends.0.sources");
	cJSON_SetNumberValue(cJSON_GetArrayItem(src, 0), 1);
	cJSON_SetNumberValue(cJSON_GetArrayItem(src, 1), 0);
	expect(d, CS_EINVALID, "stages[0].blends[0].sources[1]: rank 0 brings layers 0..0 but the "
	                       "sources before it end at layer 1");
	cJSON_Delete(d);
}
END_TEST

START_TEST(dropped_middle_source)
{
	cJSON *d = base();
	/* rank 2 blends [0, 3) from 2, 3, 4; without 3 the layers skip one */
	cJSON_DeleteItemFromArray(at(d, "stages.0.blends.2.sources"), 1);
	expect(d, CS_EINVALID, "stages[0].blends[2].sources[1]: rank 4 brings layers 4..4");
	cJSON_Delete(d);
}
END_TEST

START_TEST(dropped_last_source)
{
	cJSON *d = base();
	/* 2 and 3 are adjacent, so the blend is fine, but 4's pixels go unused */
	cJSON_DeleteItemFromArray(at(d, "stages.0.blends.2.sources"), 2);
	expect(d, CS_EINVALID, "reaches rank 2 but no blend of stage 1 uses it");
	cJSON_Delete(d);
}
END_TEST

START_TEST(source_listed_twice)
{
	cJSON *d = base();
	cJSON_SetNumberValue(cJSON_GetArrayItem(at(d, "stages.0.blends.2.sources"), 2), 2);
	expect(d, CS_EINVALID, "stages[0].blends[2].sources[2]: rank 2 is listed twice");
	cJSON_Delete(d);
}
END_TEST

START_TEST(overlapping_blends)
{
	cJSON *d = base();
	/* rank 0's stage-2 record [2, 3) twice */
	cJSON *arr = at(d, "stages.1.blends");
	cJSON_AddItemToArray(arr, cJSON_Duplicate(cJSON_GetArrayItem(arr, 0), 1));
	expect(d, CS_EINVALID, "stages[1].blends[7]: overlaps blends[0] (same rank 0)");
	cJSON_Delete(d);
}
END_TEST

START_TEST(swapped_order)
{
	cJSON *d = base();
	cJSON *o = at(d, "order");
	cJSON_SetNumberValue(cJSON_GetArrayItem(o, 0), 1);
	cJSON_SetNumberValue(cJSON_GetArrayItem(o, 1), 0);
	/* rank 1 is now in front, but blends still list 0 first */
	expect(d, CS_EINVALID, "stages[0].blends[0].sources[1]: rank 1 brings layers 0..0");
	cJSON_Delete(d);
}
END_TEST

START_TEST(order_not_a_permutation)
{
	cJSON *d = base();
	cJSON_SetNumberValue(cJSON_GetArrayItem(at(d, "order"), 4), 3);
	expect(d, CS_EINVALID, "order[4]: 3 is listed twice");
	cJSON_Delete(d);
}
END_TEST

START_TEST(group_disagrees_with_blends)
{
	cJSON *d = base();
	cJSON_SetNumberValue(cJSON_GetArrayItem(at(d, "stages.0.groups.0.ranges.0"), 1), 4);
	expect(d, CS_EINVALID, "stages[0].groups[0]: rank 0's pieces do not match");
	cJSON_Delete(d);
}
END_TEST

START_TEST(rank_in_two_groups)
{
	cJSON *d = base();
	cJSON_SetNumberValue(cJSON_GetArrayItem(at(d, "stages.0.groups.1.order"), 0), 0);
	expect(d, CS_EINVALID, "stages[0].groups[1].order[0]: rank 0 is also in groups[0]");
	cJSON_Delete(d);
}
END_TEST

START_TEST(send_to_self)
{
	cJSON *d = base();
	set_int(d, "stages.0.messages.0.dst", 0);
	expect(d, CS_EINVALID, "stages[0].messages[0]: rank 0 sends to itself");
	cJSON_Delete(d);
}
END_TEST

START_TEST(rank_out_of_range)
{
	cJSON *d = base();
	set_int(d, "stages.0.messages.0.dst", 5);
	expect(d, CS_EINVALID, "stages[0].messages[0].dst: rank 5 is outside 0..4");
	cJSON_Delete(d);
}
END_TEST

START_TEST(final_overlap_and_gap)
{
	cJSON *d = base();
	set_int(d, "final.1.begin", 1);
	expect(d, CS_EINVALID, "final[1]");
	cJSON_Delete(d);
	d = base();
	cJSON_DeleteItemFromArray(at(d, "final"), 2);
	expect(d, CS_EINVALID, "final: pixels [4, 6) are owned by no rank");
	cJSON_Delete(d);
}
END_TEST

START_TEST(final_not_composited)
{
	cJSON *d = base();
	/* rank 2's final piece [0, 2) claimed by rank 0, which holds [2, 4) */
	set_int(d, "final.0.rank", 0);
	expect(d, CS_EINVALID, "final[0]: rank 0 holds no data at pixel 0");
	cJSON_Delete(d);
	/* rank 0 keeps its own layer instead of blending rank 1's: its final
	 * piece lacks a layer */
	d = doc_of("2-3-swap", 2, 2, 1);
	cJSON_DeleteItemFromArray(at(d, "stages.0.messages"), 1); /* 1 -> 0 */
	cJSON_DeleteItemFromArray(at(d, "stages.0.blends.0.sources"), 1);
	expect(d, CS_EINVALID, "final[0]: rank 0's pixels [0, 1) hold layers 0..0, not all of 0..1");
	cJSON_Delete(d);
}
END_TEST

START_TEST(tree_errors)
{
	cJSON *d = base();
	set_int(d, "tree.children.0.children.0.rank", 1);
	expect(d, CS_EINVALID, "tree.children[0].children[0].rank: leaf 0 is rank 1, but order[0] is 0");
	cJSON_Delete(d);
	d = base();
	set_int(d, "tree.children.1.group", 0);
	expect(d, CS_EINVALID, "tree.children[1].group: stages[0].groups[0] is named by two nodes");
	cJSON_Delete(d);
	d = base();
	set_int(d, "tree.children.1.stage", 2);
	expect(d, CS_EINVALID, "tree.children[1].stage: 2 is not below the parent's 2");
	cJSON_Delete(d);
}
END_TEST

START_TEST(pixels_changed)
{
	cJSON *d = base();
	set_int(d, "pixels", 11);
	expect(d, CS_EFORMAT, "pixels: 11 is not width x height");
	set_int(d, "width", 11);
	/* consistent header, but final now leaves pixel 10 to nobody */
	expect(d, CS_EINVALID, "final: pixels [10, 11) are owned by no rank");
	cJSON_Delete(d);
}
END_TEST

/* Every planned schedule validates in memory too (the loader is not the
 * only way in): one pass over each algorithm at awkward sizes. */
START_TEST(planned_schedules_validate)
{
	for (size_t a = 0; a < cs_algorithm_count(); a++)
		for (int32_t n = 1; n <= 70; n++) {
			if (cs_algorithm_supports(cs_algorithm_name(a), n, NULL) != CS_OK)
				continue;
			cs_schedule *s = plan_ok(cs_algorithm_name(a), n, 13, 5);
			validate_ok(s);
			cs_schedule_free(s);
		}
}
END_TEST

/* Thousands of seeded random edits of valid schedules: each load either
 * succeeds (then the schedule validated and writes back) or fails with one
 * line naming a field; none crashes (the ASan run of the suite checks the
 * memory side).  Issue 7 grows this into the full mutation test. */
static uint64_t rng(uint64_t *s)
{
	*s ^= *s << 13;
	*s ^= *s >> 7;
	*s ^= *s << 17;
	return *s;
}

static void collect(cJSON *x, cJSON **nums, size_t *nn, cJSON **arrs, size_t *na, size_t cap)
{
	for (cJSON *c = x->child; c; c = c->next) {
		if (cJSON_IsNumber(c) && *nn < cap)
			nums[(*nn)++] = c;
		if (cJSON_IsArray(c) && cJSON_GetArraySize(c) > 0 && *na < cap)
			arrs[(*na)++] = c;
		collect(c, nums, nn, arrs, na, cap);
	}
}

START_TEST(random_edits_never_crash)
{
	const char *algs[] = {"2-3-swap", "reduced-binary-swap", "padded-binary-swap", "direct-send",
	                      "binary-swap"};
	const int32_t ns[] = {7, 6, 5, 4, 8};
	uint64_t seed = 0x2b992ddfa23249d6u + (uint64_t)_i;
	size_t ok = 0, rejected = 0;
	enum { CAP = 4096 };
	cJSON **nums = malloc(CAP * sizeof *nums), **arrs = malloc(CAP * sizeof *arrs);
	ck_assert(nums && arrs);
	for (int round = 0; round < 600; round++) {
		cJSON *d = doc_of(algs[_i], ns[_i], 12, 1);
		size_t nn = 0, na = 0;
		collect(d, nums, &nn, arrs, &na, CAP);
		const double p = 12, vals[] = {-1, 0, 1, 2, p - 1, p, p + 1, 3, 9007199254740993.0,
		                               1e300, 0.5, 4, 5, 6, 7};
		switch (rng(&seed) % 4) {
		case 0:
		case 1: {
			cJSON *x = nums[rng(&seed) % nn];
			double v = rng(&seed) % 2 ? vals[rng(&seed) % (sizeof vals / sizeof vals[0])]
			                          : x->valuedouble + (rng(&seed) % 2 ? 1 : -1);
			cJSON_SetNumberValue(x, v);
			break;
		}
		case 2: {
			cJSON *a = arrs[rng(&seed) % na];
			cJSON_DeleteItemFromArray(a, (int)(rng(&seed) % (uint64_t)cJSON_GetArraySize(a)));
			break;
		}
		default: {
			cJSON *a = arrs[rng(&seed) % na];
			cJSON *item = cJSON_GetArrayItem(a, (int)(rng(&seed) % (uint64_t)cJSON_GetArraySize(a)));
			cJSON_AddItemToArray(a, cJSON_Duplicate(item, 1));
		}
		}
		char *text = cJSON_PrintUnformatted(d);
		cs_schedule *s;
		struct cs_err err;
		if (cs_schedule_from_json(text, strlen(text), &s, &err) == CS_OK) {
			validate_ok(s);
			char *again = json_of(s);
			free(again);
			cs_schedule_free(s);
			ok++;
		} else {
			REQUIRE(s == NULL && err.msg[0] && !strchr(err.msg, '\n'), "bad error: '%s'", err.msg);
			rejected++;
		}
		free(text);
		cJSON_Delete(d);
	}
	/* most single edits break a schedule; some (a duplicated leaf of a
	 * group's order in padded swap, an edit to an ignored value) do not */
	ck_assert_uint_gt(rejected, 400);
	ck_assert_uint_eq(ok + rejected, 600);
	free(nums);
	free(arrs);
}
END_TEST

int main(void)
{
	Suite *suite = suite_create("validate");
	TCase *tc = tcase_create("rules");
	tcase_add_test(tc, base_is_valid);
	tcase_add_test(tc, range_beyond_pixels);
	tcase_add_test(tc, reversed_and_empty_ranges);
	tcase_add_test(tc, dropped_message);
	tcase_add_test(tc, duplicated_message);
	tcase_add_test(tc, sender_does_not_hold);
	tcase_add_test(tc, sources_out_of_order);
	tcase_add_test(tc, dropped_middle_source);
	tcase_add_test(tc, dropped_last_source);
	tcase_add_test(tc, source_listed_twice);
	tcase_add_test(tc, overlapping_blends);
	tcase_add_test(tc, swapped_order);
	tcase_add_test(tc, order_not_a_permutation);
	tcase_add_test(tc, group_disagrees_with_blends);
	tcase_add_test(tc, rank_in_two_groups);
	tcase_add_test(tc, send_to_self);
	tcase_add_test(tc, rank_out_of_range);
	tcase_add_test(tc, final_overlap_and_gap);
	tcase_add_test(tc, final_not_composited);
	tcase_add_test(tc, tree_errors);
	tcase_add_test(tc, pixels_changed);
	tcase_add_test(tc, planned_schedules_validate);
	tcase_add_loop_test(tc, random_edits_never_crash, 0, 5);
	suite_add_tcase(suite, tc);
	return run_suite(suite);
}
