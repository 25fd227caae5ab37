/* Schedule JSON (planner/json_read.c on jsonpull.c, json_write.c): golden
 * files byte for byte, lossless round trips, the stream and the text
 * readers agreeing, fields in any order, and a named error for every
 * malformed input. */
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


/* The schedule read back from a stream of `text` (in 64 KiB pieces). */
static enum cs_status from_stream(const char *text, size_t len, cs_schedule **out,
                                  struct cs_err *err)
{
	FILE *f = tmpfile();
	ck_assert_ptr_nonnull(f);
	ck_assert_uint_eq(fwrite(text, 1, len, f), len);
	rewind(f);
	enum cs_status st = cs_schedule_read_json(f, out, err);
	fclose(f);
	return st;
}

/* Both readers: the same status and message, and on success the same
 * schedule (its JSON); returns the status. */
static enum cs_status both_readers(const char *text, size_t len, char *msg, size_t cap)
{
	cs_schedule *a, *b;
	struct cs_err ea, eb;
	enum cs_status sa = cs_schedule_from_json(text, len, &a, &ea);
	enum cs_status sb = from_stream(text, len, &b, &eb);
	ck_assert_int_eq(sa, sb);
	if (sa == CS_OK) {
		char *ja = json_of(a), *jb = json_of(b);
		ck_assert_str_eq(ja, jb);
		free(ja);
		free(jb);
		cs_schedule_free(a);
		cs_schedule_free(b);
		if (msg)
			msg[0] = '\0';
	} else {
		ck_assert_str_eq(ea.msg, eb.msg);
		ck_assert_ptr_null(a);
		ck_assert_ptr_null(b);
		if (msg)
			snprintf(msg, cap, "%s", ea.msg);
	}
	return sa;
}

/* Files of many 64 KiB pieces: every token may straddle a boundary */
START_TEST(stream_and_text_agree)
{
	const char *algs[] = {"2-3-swap", "direct-send", "radix-k", "tree"};
	const int32_t ns[] = {300, 120, 500, 2000};
	for (int i = 0; i < 4; i++) {
		cs_schedule *s = plan_ok(algs[i], ns[i], 1024, 1024);
		char *text = json_of(s);
		const size_t len = strlen(text);
		REQUIRE(len > 4 * 65536, "%s: %zu bytes, want several pieces", algs[i], len);
		ck_assert_int_eq(both_readers(text, len, NULL, 0), CS_OK);
		cs_schedule *back;
		struct cs_err err;
		ck_assert_int_eq(from_stream(text, len, &back, &err), CS_OK);
		char *again = json_of(back);
		ck_assert_str_eq(again, text);
		free(again);
		cs_schedule_free(back);
		/* an error far into the file is located alike: a '}' turned
		 * into ']' on line 4000 */
		char *p = text;
		for (int line = 1; line < 4000; line++)
			p = strchr(p, '\n') + 1;
		char *brace = strchr(p, '}');
		*brace = ']';
		char msg[CS_ERR_MSG_SIZE];
		ck_assert_int_eq(both_readers(text, len, msg, sizeof msg), CS_EPARSE);
		char want[64];
		snprintf(want, sizeof want, "at line 4000, column %d:", (int)(brace - p) + 1);
		REQUIRE(strstr(msg, want) != NULL, "%s: '%s' lacks '%s'", algs[i], msg, want);
		free(text);
		cs_schedule_free(s);
	}
}
END_TEST

/* Rebuild every object of x with its fields in reverse order. */
static cJSON *reversed(const cJSON *x)
{
	if (cJSON_IsArray(x)) {
		cJSON *a = cJSON_CreateArray();
		const cJSON *e;
		cJSON_ArrayForEach(e, x) cJSON_AddItemToArray(a, reversed(e));
		return a;
	}
	if (!cJSON_IsObject(x))
		return cJSON_Duplicate(x, true);
	cJSON *o = cJSON_CreateObject();
	const cJSON *last = x->child;
	while (last && last->next)
		last = last->next;
	for (const cJSON *e = last; e; e = e == x->child ? NULL : e->prev)
		cJSON_AddItemToObject(o, e->string, reversed(e));
	return o;
}

/* JSON objects are unordered: "final" before "ranks", "end" before "src"
 * (Python's json.dump(sort_keys=True) does much the same) */
START_TEST(fields_in_any_order)
{
	const char *algs[] = {"2-3-swap", "234-swap", "telescoping-binary-swap", "radix-k"};
	for (int i = 0; i < 4; i++) {
		cs_schedule *s = plan_ok(algs[i], 13, 64, 8);
		char *text = json_of(s);
		cJSON *doc = cJSON_Parse(text);
		cJSON *rev = reversed(doc);
		char *rtext = cJSON_Print(rev);
		REQUIRE(strncmp(rtext, "{\n\t\"final\"", 10) == 0, "%.20s", rtext);
		ck_assert_int_eq(both_readers(rtext, strlen(rtext), NULL, 0), CS_OK);
		cs_schedule *back;
		struct cs_err err;
		ck_assert_int_eq(cs_schedule_from_json(rtext, strlen(rtext), &back, &err), CS_OK);
		char *again = json_of(back);
		ck_assert_str_eq(again, text);
		free(again);
		cs_schedule_free(back);
		/* a slice too */
		cs_schedule *sl;
		ck_assert_int_eq(cs_schedule_slice(s, 5, &sl, &err), CS_OK);
		char *stext = json_of(sl);
		cJSON *sdoc = cJSON_Parse(stext), *srev = reversed(sdoc);
		char *srtext = cJSON_PrintUnformatted(srev);
		ck_assert_int_eq(both_readers(srtext, strlen(srtext), NULL, 0), CS_OK);
		ck_assert_int_eq(cs_schedule_from_json(srtext, strlen(srtext), &back, &err), CS_OK);
		again = json_of(back);
		ck_assert_str_eq(again, stext);
		free(again);
		cs_schedule_free(back);
		free(srtext);
		cJSON_Delete(srev);
		cJSON_Delete(sdoc);
		free(stext);
		cs_schedule_free(sl);
		free(rtext);
		cJSON_Delete(rev);
		cJSON_Delete(doc);
		free(text);
		cs_schedule_free(s);
	}
}
END_TEST

/* Syntax errors say what was expected, at the byte that broke it */
START_TEST(syntax_is_strict)
{
	static const struct {
		const char *text, *needle;
	} bad[] = {
		{"{\"a\": [1, 2,]}", "line 1, column 13: expected a value"},
		{"{\"a\": 1,}", "line 1, column 9: expected a field name in double quotes"},
		{"{\"a\" 1}", "line 1, column 6: expected ':' after the field name"},
		{"{\"a\": 1 \"b\": 2}", "line 1, column 9: expected ',' or '}'"},
		{"{\"a\": [1 2]}", "line 1, column 10: expected ',' or ']'"},
		{"{\"a\": 01}", "line 1, column 8: a bad number"},
		{"{\"a\": 1.}", "line 1, column 9: a bad number (a digit must follow '.')"},
		{"{\"a\": 1e+}", "line 1, column 10: a bad number (a digit must follow the exponent)"},
		{"{\"a\": -}", "line 1, column 8: a bad number"},
		{"{\"a\": +1}", "line 1, column 7: expected a value"},
		{"{\"a\": tru}", "line 1, column 7: expected a value"},
		{"{\"a\": \"x\ty\"}", "line 1, column 9: a control character in a string (write it as \\u0009)"},
		{"{\"a\": \"\\x\"}", "line 1, column 8: a bad escape in a string"},
		{"{\"a\": \"\\ud800\"}", "line 1, column 8: a bad escape in a string"},
		{"{\"a\": \"\\udc00\\ud800\"}", "line 1, column 8: a bad escape in a string"},
		{"{\"a\": \"\\u12g4\"}", "line 1, column 8: a bad escape in a string"},
		{"{\"a\":\n\n  \"abc", "line 3, column 6 (the input ends too early)"},
		{"{\"a\": [1, 2", "line 1, column 11 (the input ends too early)"},
		{"{\"a\": 12", "line 1, column 8 (the input ends too early)"},
		{"{\"a\": fal", "line 1, column 9 (the input ends too early)"},
		{"{}\n\n   {}", "text after the document at line 3, column 4"},
		{"\xef\xbb\xbf{}", "line 1, column 1: expected a value"},
	};
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
		char msg[CS_ERR_MSG_SIZE];
		enum cs_status st = both_readers(bad[i].text, strlen(bad[i].text), msg, sizeof msg);
		REQUIRE(st == CS_EPARSE, "%s: %s", bad[i].text, cs_status_str(st));
		REQUIRE(strstr(msg, bad[i].needle) != NULL, "%s: '%s' lacks '%s'", bad[i].text, msg,
		        bad[i].needle);
	}
	/* a number ending the stream, after the buffer moved (found by the
	 * fuzzer), and a header field holding an array */
	char msg0[CS_ERR_MSG_SIZE];
	ck_assert_int_eq(both_readers(" 0", 2, msg0, sizeof msg0), CS_EFORMAT);
	ck_assert_str_eq(msg0, "the document: expected an object, got a number");
	static const char arr[] = "{\"format\": [0, {\"a\": 2}], \"ranks\": 3}";
	ck_assert_int_eq(both_readers(arr, strlen(arr), msg0, sizeof msg0), CS_EFORMAT);
	ck_assert_str_eq(msg0, "format: expected \"compsched-schedule\"");
	/* a NUL byte is not JSON text */
	char msg[CS_ERR_MSG_SIZE];
	ck_assert_int_eq(both_readers("{}\0", 3, msg, sizeof msg), CS_EPARSE);
	ck_assert_ptr_nonnull(strstr(msg, "text after the document at line 1, column 3"));
	/* unknown fields may hold anything, nested up to 1000 levels */
	cJSON *d = doc_of("2-3-swap", 3, 4, 1);
	char *text = cJSON_PrintUnformatted(d);
	char *deep = malloc(strlen(text) + 5000);
	ck_assert_ptr_nonnull(deep);
	for (int levels = 999; levels <= 1001; levels += 2) {
		int k = sprintf(deep, "{\"later\": ");
		for (int l = 0; l < levels; l++) {
			if (l % 2)
				k += sprintf(deep + k, "{\"x\": ");
			else
				deep[k++] = '[';
		}
		for (int l = levels - 1; l >= 0; l--)
			deep[k++] = l % 2 ? '}' : ']';
		sprintf(deep + k, ", %s", text + 1);
		enum cs_status st = both_readers(deep, strlen(deep), msg, sizeof msg);
		if (levels < 1000)
			REQUIRE(st == CS_OK, "%d levels: %s", levels, msg);
		else
			REQUIRE(st == CS_EFORMAT && strstr(msg, "nested deeper than 1000 levels"), "%s", msg);
	}
	free(deep);
	free(text);
	cJSON_Delete(d);
}
END_TEST

/* What the schema says beyond types: a field given twice, a leaf with
 * children, escapes in names and keys, the header's problems first */
START_TEST(schema_details)
{
	cJSON *d = doc_of("2-3-swap", 5, 10, 1);
	char *text = cJSON_PrintUnformatted(d);
	char *p = strstr(text, "\"dst\":");
	ck_assert_ptr_nonnull(p);
	/* "src": 0, "dst" -> "src": 0, "src": 0, ... : the field twice */
	char *twice = malloc(strlen(text) + 32);
	ck_assert_ptr_nonnull(twice);
	const char *src = strstr(text, "{\"src\":");
	size_t pre = (size_t)(src - text) + 1;
	memcpy(twice, text, pre);
	sprintf(twice + pre, "\"src\":1,%s", text + pre);
	expect_text(twice, CS_EFORMAT, "stages[0].messages[0].src: given twice");
	/* an escaped key is the same key */
	sprintf(twice + pre, "\"\\u0073rc\":1,%s", text + pre);
	expect_text(twice, CS_EFORMAT, "stages[0].messages[0].src: given twice");
	free(twice);
	cJSON_Delete(d);
	free(text);

	d = doc_of("2-3-swap", 5, 10, 1);
	cJSON *leaf = at(d, "tree.children.0");
	while (!cJSON_GetObjectItemCaseSensitive(leaf, "rank"))
		leaf = cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(leaf, "children"), 0);
	cJSON_AddItemToObject(leaf, "children", cJSON_CreateArray());
	expect(d, CS_EFORMAT, ": a node with a rank is a leaf, but has children");
	cJSON_Delete(d);

	/* escapes decode, surrogate pairs to one code point */
	d = doc_of("2-3-swap", 3, 4, 1);
	cJSON_ReplaceItemInObject(d, "algorithm", cJSON_CreateString("ALG"));
	text = cJSON_PrintUnformatted(d);
	char *alg = strstr(text, "\"ALG\"");
	char *esc = malloc(strlen(text) + 64);
	memcpy(esc, text, (size_t)(alg - text));
	sprintf(esc + (alg - text), "\"caf\\u00e9 \\ud83d\\ude00\\t\\/\"%s", alg + 5);
	cs_schedule *s;
	struct cs_err err;
	ck_assert_int_eq(cs_schedule_from_json(esc, strlen(esc), &s, &err), CS_OK);
	ck_assert_str_eq(cs_schedule_algorithm(s), "caf\xc3\xa9 \xf0\x9f\x98\x80\t/");
	cs_schedule_free(s);
	sprintf(esc + (alg - text), "\"a\\u0000b\"%s", alg + 5);
	expect_text(esc, CS_EFORMAT, "algorithm: holds a NUL character");
	free(esc);
	free(text);
	cJSON_Delete(d);

	/* the header's problem is told before a record's, wherever it is */
	d = doc_of("2-3-swap", 5, 10, 1);
	cJSON_ReplaceItemInObject(d, "width", cJSON_CreateString("10"));
	cJSON_ReplaceItemInObject(at(d, "stages.0.messages.1"), "dst", cJSON_CreateNumber(-1));
	expect(d, CS_EFORMAT, "width: expected an integer, got a string");
	cJSON_Delete(d);
	d = doc_of("2-3-swap", 5, 10, 1);
	cJSON_DeleteItemFromObject(d, "pixels");
	cJSON_ReplaceItemInObject(d, "version", cJSON_CreateNumber(7));
	expect(d, CS_EFORMAT, "version: 7 is not supported");
	cJSON_Delete(d);
	d = doc_of("2-3-swap", 5, 10, 1);
	cJSON_DeleteItemFromObject(d, "pixels");
	expect(d, CS_EFORMAT, "pixels: missing");
	cJSON_Delete(d);
	/* values checked against the header wherever the header comes */
	d = doc_of("2-3-swap", 5, 10, 1);
	set_int(d, "order.2", 5);
	expect(d, CS_EFORMAT, "order[2]: 5 is outside 0..4");
	set_int(d, "order.2", 2);
	cJSON_DeleteItemFromArray(at(d, "order"), 4);
	expect(d, CS_EFORMAT, "order: 4 entries, expected 5");
	cJSON_Delete(d);
}
END_TEST

/* A stream cut anywhere fails cleanly too (sampled prefixes) */
START_TEST(truncated_stream)
{
	cs_schedule *s = plan_ok("2-3-swap", 200, 64, 64);
	char *text = json_of(s);
	size_t len = strlen(text);
	for (size_t cut = 0; cut + 1 < len; cut += 1 + cut / 3) {
		cs_schedule *back;
		struct cs_err err;
		REQUIRE(from_stream(text, cut, &back, &err) == CS_EPARSE, "cut at %zu: %s", cut, err.msg);
		REQUIRE_T(back == NULL);
	}
	free(text);
	cs_schedule_free(s);
}
END_TEST


/* A schedule written, read back and written again: the same bytes, and
 * the same parameters. */
static cs_schedule *round_trip_of(const cs_schedule *s)
{
	char *text = json_of(s);
	cs_schedule *back;
	struct cs_err err;
	REQUIRE(cs_schedule_from_json(text, strlen(text), &back, &err) == CS_OK, "%s", err.msg);
	char *again = json_of(back);
	ck_assert_str_eq(again, text);
	const struct cs_parameters *a = cs_schedule_parameters(s), *b = cs_schedule_parameters(back);
	ck_assert_uint_eq(a->nk, b->nk);
	ck_assert(memcmp(a->k, b->k, a->nk * sizeof *a->k) == 0);
	ck_assert_int_eq(a->k_target, b->k_target);
	ck_assert_int_eq(a->k_target ? (int)a->k_rule : 0, b->k_target ? (int)b->k_rule : 0);
	ck_assert_int_eq(a->chosen, b->chosen);
	ck_assert_str_eq(a->by, b->by);
	ck_assert_str_eq(a->platform, b->platform);
	ck_assert_str_eq(a->engine, b->engine);
	ck_assert_str_eq(a->runner_up, b->runner_up);
	ck_assert(a->time == b->time && a->runner_up_time == b->runner_up_time);
	ck_assert(a->latency == b->latency && a->bandwidth == b->bandwidth &&
	          a->blend_rate == b->blend_rate && a->bytes_per_pixel == b->bytes_per_pixel);
	ck_assert_uint_eq(a->runner_up_nk, b->runner_up_nk);
	free(again);
	free(text);
	return back;
}

/* "parameters": how a schedule was made goes into its file and comes back */
START_TEST(parameters_recorded)
{
	struct cs_err err;
	cs_schedule *s;
	/* radix-k's factors, and the rule that chose them */
	struct cs_plan_params p = {.algorithm = "radix-k", .ranks = 9, .width = 64, .height = 1};
	ck_assert_int_eq(cs_plan(&p, &s, &err), CS_OK);
	char *text = json_of(s);
	ck_assert_ptr_nonnull(strstr(
	    text, "\n  \"pixels\": 64,\n  \"parameters\": {\"k\": [3, 3], \"k_rule\": \"minigraphics\", "
	          "\"k_target\": 8},\n  \"order\""));
	free(text);
	cs_schedule_free(round_trip_of(s));
	cs_schedule_free(s);
	p.ranks = 18;
	p.k_rule = CS_K_RULE_ICET;
	ck_assert_int_eq(cs_plan(&p, &s, &err), CS_OK);
	text = json_of(s);
	ck_assert_ptr_nonnull(
	    strstr(text, "\"parameters\": {\"k\": [9, 2], \"k_rule\": \"icet\", \"k_target\": 8},"));
	free(text);
	/* a slice says how the whole was made */
	cs_schedule *sl;
	ck_assert_int_eq(cs_schedule_slice(s, 4, &sl, &err), CS_OK);
	ck_assert_uint_eq(cs_schedule_parameters(sl)->nk, 2);
	cs_schedule_free(round_trip_of(sl));
	cs_schedule_free(sl);
	cs_schedule_free(s);
	/* factors given: no rule */
	p = (struct cs_plan_params){.algorithm = "radix-k", .ranks = 12, .width = 64, .height = 1,
	                            .k = (const int32_t[]){4, 3}, .nk = 2};
	ck_assert_int_eq(cs_plan(&p, &s, &err), CS_OK);
	text = json_of(s);
	ck_assert_ptr_nonnull(strstr(text, "\"parameters\": {\"k\": [4, 3]},\n"));
	free(text);
	cs_schedule_free(s);
	/* other algorithms record nothing: the golden files stay as they are */
	s = plan_ok("2-3-swap", 7, 1024, 1024);
	text = json_of(s);
	ck_assert_ptr_null(strstr(text, "parameters"));
	ck_assert_uint_eq(cs_schedule_parameters(s)->nk, 0);
	ck_assert(!cs_schedule_parameters(s)->chosen);
	free(text);
	cs_schedule_free(s);
	/* -a auto: the yardstick, the winner's time, the runner-up */
	const struct cs_net net = cs_net_default();
	struct cs_choice w;
	p = (struct cs_plan_params){.algorithm = "auto", .ranks = 100, .width = 1024, .height = 1024};
	ck_assert_int_eq(cs_plan_auto(&p, &net, &w, &s, &err), CS_OK);
	const struct cs_parameters *q = cs_schedule_parameters(s);
	ck_assert(q->chosen);
	ck_assert_str_eq(q->by, "equation 10");
	ck_assert(q->time == w.c[0].predicted.t_comp && q->runner_up_time == w.c[1].predicted.t_comp);
	ck_assert_str_eq(q->runner_up, w.c[1].algorithm);
	ck_assert(q->latency == net.latency && q->bandwidth == net.bandwidth);
	ck_assert_str_eq(q->platform, "");
	cs_schedule_free(round_trip_of(s));
	cs_schedule_free(s);
	/* -a auto on a platform */
	cs_platform *pf;
	ck_assert_int_eq(cs_platform_preset("crossbar", &pf, &err), CS_OK);
	p.ranks = 12;
	ck_assert_int_eq(cs_plan_auto_on(&p, &net, pf, NULL, &w, &s, &err), CS_OK);
	q = cs_schedule_parameters(s);
	ck_assert_str_eq(q->by, "platform");
	ck_assert_str_eq(q->platform, "crossbar");
	ck_assert_str_eq(q->engine, "flow");
	ck_assert(q->time == w.c[0].simulated);
	cs_schedule_free(round_trip_of(s));
	cs_schedule_free(s);
	/* a platform's name is the user's: escaped as JSON says, read back the
	 * same (the quote, the backslash, the short forms, \u00xx, UTF-8 as is) */
	cs_platform *odd;
	ck_assert_int_eq(cs_platform_preset("crossbar", &odd, &err), CS_OK);
	ck_assert_int_eq(cs_platform_set(odd, "name", "a \"b\"\\c\td\n\x01\x1f\x7f\xc3\xa9", &err),
	                 CS_OK);
	ck_assert_int_eq(cs_plan_auto_on(&p, &net, odd, NULL, &w, &s, &err), CS_OK);
	text = json_of(s);
	REQUIRE(strstr(text, "\"platform\": \"a \\\"b\\\"\\\\c\\td\\n\\u0001\\u001f\x7f\xc3\xa9\", "
	                     "\"engine\""),
	        "%.120s", strstr(text, "\"platform\""));
	free(text);
	cs_schedule_free(round_trip_of(s));
	cs_schedule_free(s);
	cs_platform_free(odd);
	cs_platform_free(pf);
}
END_TEST

/* A "parameters" object that cannot be this schedule's is refused */
START_TEST(parameters_checked)
{
	static const struct {
		const char *params, *needle;
	} bad[] = {
		{"{\"k\": [3, 2]}", "parameters.k: the factors multiply to 6, not N = 9"},
		{"{\"k\": [9], \"k_rule\": \"minigraphics\", \"k_target\": 8}",
		 "parameters.k: not the factors minigraphics gives for N = 9 near 8"},
		{"{\"k\": [3, 3], \"k_rule\": \"icet\", \"k_target\": 8}",
		 "parameters.k: not the factors icet gives for N = 9 near 8"},
		{"{\"k\": [3, 3], \"k_rule\": \"ice\", \"k_target\": 8}",
		 "parameters.k_rule: 'ice' is not a radix-k rule: minigraphics or icet"},
		{"{\"k\": [3, 3], \"k_rule\": \"minigraphics\"}", "parameters.k_target: missing"},
		{"{\"k_rule\": \"minigraphics\", \"k_target\": 8}", "parameters.k: missing"},
		{"{\"k\": [3, 1]}", "parameters.k[1]: 1 is outside 2..1048576"},
		{"{\"auto\": {\"time\": 1}}", "parameters.auto.by: missing"},
		{"{\"auto\": {\"by\": \"guess\", \"time\": 1}}",
		 "parameters.auto.by: expected \"equation 10\", \"platform\" or \"lower bound\""},
		{"{\"auto\": {\"by\": \"platform\", \"time\": 1}}", "parameters.auto.platform: missing"},
		{"{\"auto\": {\"by\": \"lower bound\", \"time\": 1}}", "parameters.auto.platform: missing"},
		{"{\"auto\": {\"by\": \"equation 10\", \"time\": -1}}",
		 "parameters.auto.time: -1 is not a finite number >= 0"},
		{"{\"auto\": {\"by\": \"equation 10\", \"time\": 1, \"runner_up\": \"tree\"}}",
		 "parameters.auto.runner_up_time: missing"},
		{"{\"auto\": {\"by\": \"equation 10\", \"time\": \"1\"}}",
		 "parameters.auto.time: expected a number, got a string"},
	};
	cs_schedule *s = plan_ok("radix-k", 9, 64, 1);
	char *text = json_of(s);
	const char *at = strstr(text, "\"parameters\": ");
	ck_assert_ptr_nonnull(at);
	const char *end = strstr(at, "},\n") + 1;
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
		char *doc = malloc(strlen(text) + strlen(bad[i].params) + 1);
		size_t pre = (size_t)(at - text) + strlen("\"parameters\": ");
		memcpy(doc, text, pre);
		strcpy(doc + pre, bad[i].params);
		strcat(doc, end);
		expect_text(doc, CS_EFORMAT, bad[i].needle);
		free(doc);
	}
	/* without the object, the file still loads */
	char *doc = malloc(strlen(text) + 1);
	memcpy(doc, text, (size_t)(at - text));
	strcpy(doc + (at - text), end + 3);
	expect_text(doc, CS_OK, NULL);
	free(doc);
	free(text);
	cs_schedule_free(s);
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
	tcase_add_test(tc, stream_and_text_agree);
	tcase_add_test(tc, fields_in_any_order);
	tcase_add_test(tc, syntax_is_strict);
	tcase_add_test(tc, schema_details);
	tcase_add_test(tc, truncated_stream);
	tcase_add_test(tc, parameters_recorded);
	tcase_add_test(tc, parameters_checked);
	suite_add_tcase(suite, tc);
	return run_suite(suite);
}
