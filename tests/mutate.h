/* Editing a schedule's JSON in tests: plan, parse with cJSON, change one
 * thing, load it back through the library. */
#ifndef COMPSCHED_TEST_MUTATE_H
#define COMPSCHED_TEST_MUTATE_H

#include <cjson/cJSON.h>

#include "common.h"

static inline cJSON *doc_of(const char *alg, int32_t n, int64_t w, int64_t h)
{
	cs_schedule *s = plan_ok(alg, n, w, h);
	char *text = json_of(s);
	cJSON *doc = cJSON_Parse(text);
	ck_assert_ptr_nonnull(doc);
	free(text);
	cs_schedule_free(s);
	return doc;
}

/* "stages.0.messages.3.end": object keys and array indices, dot separated */
static inline cJSON *at(cJSON *doc, const char *path)
{
	char buf[256];
	snprintf(buf, sizeof buf, "%s", path);
	cJSON *x = doc;
	for (char *save = NULL, *tok = strtok_r(buf, ".", &save); tok && x;
	     tok = strtok_r(NULL, ".", &save))
		x = cJSON_IsArray(x) ? cJSON_GetArrayItem(x, atoi(tok))
		                     : cJSON_GetObjectItemCaseSensitive(x, tok);
	ck_assert_msg(x != NULL, "no %s in the document", path);
	return x;
}

static inline void set_int(cJSON *doc, const char *path, double v)
{
	cJSON_SetNumberValue(at(doc, path), v);
}

/* Load `text`: expect `status`, and on failure no schedule and one line
 * holding `needle`. */
static inline void expect_text(const char *text, enum cs_status status, const char *needle)
{
	cs_schedule *s = (cs_schedule *)&s; /* must come back NULL on failure */
	struct cs_err err;
	enum cs_status st = cs_schedule_from_json(text, strlen(text), &s, &err);
	ck_assert_msg(st == status, "expected %s, got %s: %s", cs_status_str(status),
	              cs_status_str(st), st == CS_OK ? "(loaded)" : err.msg);
	if (status == CS_OK) {
		ck_assert_ptr_nonnull(s);
		cs_schedule_free(s);
		return;
	}
	ck_assert_ptr_null(s);
	ck_assert_msg(strstr(err.msg, needle) != NULL, "message '%s' lacks '%s'", err.msg, needle);
	ck_assert_ptr_null(strchr(err.msg, '\n'));
}

/* Load the edited document, as expect_text(). */
static inline void expect(cJSON *doc, enum cs_status status, const char *needle)
{
	char *text = cJSON_PrintUnformatted(doc);
	ck_assert_ptr_nonnull(text);
	expect_text(text, status, needle);
	free(text);
}

#endif
