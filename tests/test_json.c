/* Schedule JSON (planner/json.c): golden files byte for byte, lossless
 * round trips, and a named error for every malformed input. */
#include <errno.h>
#include <unistd.h>

#include "mutate.h"

START_TEST(golden_schedules)
{
	const int32_t ns[] = {5, 7, 9};
	char path[512];
	snprintf(path, sizeof path, "%s/schedules/2-3-swap-n%d-1024x1024.json", source_dir(), ns[_i]);
	char *want = read_text(path);
	cs_schedule *s = plan_ok("2-3-swap", ns[_i], 1024, 1024);
	char *got = json_of(s);
	ck_assert_msg(strcmp(got, want) == 0, "%s differs from the planner's output", path);
	/* and the file loads, validates and writes back unchanged */
	cs_schedule *loaded;
	struct cs_err err;
	ck_assert_msg(cs_schedule_load(path, &loaded, &err) == CS_OK, "%s", err.msg);
	char *again = json_of(loaded);
	ck_assert_str_eq(again, want);
	free(again);
	free(got);
	free(want);
	cs_schedule_free(s);
	cs_schedule_free(loaded);
}
END_TEST

/* write -> read -> write gives the same bytes, and the read schedule has the
 * same records, for every algorithm */
START_TEST(round_trip)
{
	const char *alg = cs_algorithm_name((size_t)_i);
	const int32_t ns[] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 12, 16, 31, 33, 64, 100, 127, 128, 255};
	const int64_t sizes[][2] = {{1024, 1024}, {1000, 1}, {7, 1}};
	for (size_t i = 0; i < sizeof ns / sizeof ns[0]; i++)
		for (size_t k = 0; k < 3; k++) {
			if (cs_algorithm_supports(alg, ns[i], NULL) != CS_OK)
				continue;
			cs_schedule *s = plan_ok(alg, ns[i], sizes[k][0], sizes[k][1]);
			char *text = json_of(s);
			cs_schedule *back;
			struct cs_err err;
			REQUIRE(cs_schedule_from_json(text, strlen(text), &back, &err) == CS_OK, "%s N=%d: %s",
			        alg, (int)ns[i], err.msg);
			char *again = json_of(back);
			REQUIRE(strcmp(text, again) == 0, "%s N=%d: round trip changed the text", alg,
			        (int)ns[i]);
			REQUIRE_I(cs_schedule_stages(back), ==, cs_schedule_stages(s));
			for (int32_t st = 1; st <= cs_schedule_stages(s); st++) {
				size_t a, b;
				const struct cs_message *ma = cs_schedule_messages(s, st, &a);
				const struct cs_message *mb = cs_schedule_messages(back, st, &b);
				REQUIRE_I(a, ==, b);
				REQUIRE_T(memcmp(ma, mb, a * sizeof *ma) == 0);
			}
			free(text);
			free(again);
			cs_schedule_free(s);
			cs_schedule_free(back);
		}
}
END_TEST

START_TEST(malformed_text)
{
	expect_text("", CS_EPARSE, "the input is empty");
	expect_text("  \n ", CS_EPARSE, "the input is empty");
	expect_text("{\"format\": \"compsched-schedule\",\n \"version\": ", CS_EPARSE,
	            "at line 2, column 12 (the input ends too early)");
	expect_text("{\"a\": NaN}", CS_EPARSE, "malformed JSON at line 1, column 7");
	expect_text("{} x", CS_EPARSE, "text after the document at line 1, column 4");
	expect_text("[1, 2]", CS_EFORMAT, "the document: expected an object, got an array");
	expect_text("{\"format\": \"other\"}", CS_EFORMAT, "format: expected \"compsched-schedule\"");
}
END_TEST

START_TEST(truncated_file_text)
{
	cs_schedule *s = plan_ok("2-3-swap", 9, 64, 64);
	char *text = json_of(s);
	size_t len = strlen(text);
	/* every proper prefix fails cleanly */
	for (size_t cut = 0; cut + 1 < len; cut += 1 + cut / 7) {
		cs_schedule *back = (cs_schedule *)text;
		struct cs_err err;
		REQUIRE(cs_schedule_from_json(text, cut, &back, &err) == CS_EPARSE, "cut at %zu: %s",
		        cut, err.msg);
		REQUIRE_T(back == NULL);
	}
	free(text);
	cs_schedule_free(s);
}
END_TEST

START_TEST(wrong_types_name_the_field)
{
	cJSON *d = doc_of("2-3-swap", 5, 10, 1);
	cJSON_ReplaceItemInObject(at(d, "stages.0.messages.2"), "src", cJSON_CreateString("2"));
	expect(d, CS_EFORMAT, "stages[0].messages[2].src: expected an integer, got a string");
	cJSON_Delete(d);

	d = doc_of("2-3-swap", 5, 10, 1);
	set_int(d, "stages.1.blends.3.begin", 1.5);
	expect(d, CS_EFORMAT, "stages[1].blends[3].begin: 1.5 is not an integer");
	set_int(d, "stages.1.blends.3.begin", 1e300);
	expect(d, CS_EFORMAT, "stages[1].blends[3].begin: 1.0000000000000001e+300 is outside");
	set_int(d, "stages.1.blends.3.begin", -1);
	expect(d, CS_EFORMAT, "stages[1].blends[3].begin: -1 is outside 0..9007199254740992");
	cJSON_Delete(d);

	d = doc_of("2-3-swap", 5, 10, 1);
	cJSON_DeleteItemFromObject(at(d, "final.3"), "end");
	expect(d, CS_EFORMAT, "final[3].end: missing");
	cJSON_Delete(d);

	d = doc_of("2-3-swap", 5, 10, 1);
	cJSON_ReplaceItemInObject(d, "stages", cJSON_CreateObject());
	expect(d, CS_EFORMAT, "stages: expected an array, got an object");
	cJSON_Delete(d);

	d = doc_of("2-3-swap", 5, 10, 1);
	cJSON_ReplaceItemInArray(at(d, "stages.0.groups.1.ranges"), 2, cJSON_CreateNumber(3));
	expect(d, CS_EFORMAT, "stages[0].groups[1].ranges[2]: expected [begin, end], got a number");
	cJSON_Delete(d);

	d = doc_of("2-3-swap", 5, 10, 1);
	cJSON_AddItemToArray(at(d, "order"), cJSON_CreateNumber(0));
	expect(d, CS_EFORMAT, "order: more than 5 entries");
	cJSON_Delete(d);

	d = doc_of("2-3-swap", 5, 10, 1);
	set_int(d, "version", 2);
	expect(d, CS_EFORMAT, "version: 2 is not supported (this build reads version 1)");
	set_int(d, "version", 1);
	set_int(d, "stages.1.stage", 3);
	expect(d, CS_EFORMAT, "stages[1].stage: 3, expected 2");
	set_int(d, "stages.1.stage", 2);
	set_int(d, "ranks", 0);
	expect(d, CS_EFORMAT, "ranks: 0 is outside 1..1048576");
	cJSON_Delete(d);
}
END_TEST

/* unknown fields are ignored (room for later versions' additions), and a
 * free-form algorithm name survives a round trip escaped */
START_TEST(extra_fields_and_names)
{
	cJSON *d = doc_of("2-3-swap", 3, 4, 1);
	cJSON_AddStringToObject(d, "comment", "made by hand");
	cJSON_ReplaceItemInObject(d, "algorithm", cJSON_CreateString("my \"swap\"\n2"));
	char *text = cJSON_PrintUnformatted(d);
	cs_schedule *s;
	struct cs_err err;
	ck_assert_int_eq(cs_schedule_from_json(text, strlen(text), &s, &err), CS_OK);
	ck_assert_str_eq(cs_schedule_algorithm(s), "my \"swap\"\n2");
	char *out = json_of(s);
	ck_assert_ptr_nonnull(strstr(out, "\"algorithm\": \"my \\\"swap\\\"\\n2\""));
	cs_schedule *again;
	ck_assert_int_eq(cs_schedule_from_json(out, strlen(out), &again, &err), CS_OK);
	ck_assert_str_eq(cs_schedule_algorithm(again), "my \"swap\"\n2");
	free(out);
	free(text);
	cs_schedule_free(s);
	cs_schedule_free(again);
	cJSON_Delete(d);
}
END_TEST

START_TEST(unreadable_files)
{
	cs_schedule *s;
	struct cs_err err;
	ck_assert_int_eq(cs_schedule_load("/nonexistent/schedule.json", &s, &err), CS_EIO);
	ck_assert_ptr_nonnull(strstr(err.msg, "cannot open /nonexistent/schedule.json"));
	ck_assert_int_eq(cs_schedule_load(source_dir(), &s, &err), CS_EIO);
	ck_assert_ptr_nonnull(strstr(err.msg, "Is a directory"));
	ck_assert_ptr_null(s);
}
END_TEST

int main(void)
{
	Suite *suite = suite_create("json");
	TCase *tc = tcase_create("json");
	tcase_set_timeout(tc, 300);
	tcase_add_loop_test(tc, golden_schedules, 0, 3);
	tcase_add_loop_test(tc, round_trip, 0, (int)cs_algorithm_count());
	tcase_add_test(tc, malformed_text);
	tcase_add_test(tc, truncated_file_text);
	tcase_add_test(tc, wrong_types_name_the_field);
	tcase_add_test(tc, extra_fields_and_names);
	tcase_add_test(tc, unreadable_files);
	suite_add_tcase(suite, tc);
	return run_suite(suite);
}
