/* Status codes (core/status.c): every code has its own name, and each
 * failure says what kind it is: a builder's misuse (a planner bug) is an
 * internal error, never "out of memory". */
#include "common.h"

#include "internal.h"

START_TEST(names_are_distinct)
{
	const enum cs_status all[] = {CS_OK,      CS_EINVAL,   CS_EUNSUPPORTED, CS_ENOMEM,
	                              CS_EIO,     CS_EPARSE,   CS_EFORMAT,      CS_EINVALID,
	                              CS_ELIMIT,  CS_EINTERNAL, CS_EDEPENDENCY, CS_ESTOPPED};
	const size_t n = sizeof all / sizeof all[0];
	for (size_t i = 0; i < n; i++) {
		const char *a = cs_status_str(all[i]);
		ck_assert_ptr_nonnull(a);
		ck_assert_uint_gt(strlen(a), 0);
		for (size_t j = 0; j < i; j++)
			REQUIRE(strcmp(a, cs_status_str(all[j])) != 0, "%d and %d are both '%s'",
			        (int)all[i], (int)all[j], a);
	}
	ck_assert_str_eq(cs_status_str(CS_EINTERNAL), "internal error");
	ck_assert_str_eq(cs_status_str(CS_EDEPENDENCY), "missing dependency");
	ck_assert_ptr_nonnull(cs_status_str((enum cs_status)99));
}
END_TEST

START_TEST(a_planner_bug_is_internal)
{
	cs_schedule *s = cs__schedule_new("buggy", 4, 4, 1, NULL);
	ck_assert_ptr_nonnull(s);
	cs__set_stages(s, 2);
	cs__add_message(s, 3, 0, 1, 0, 1); /* stage 3 of 2 */
	struct cs_err err;
	ck_assert_int_eq(cs__finish(s, &err), CS_EINTERNAL);
	ck_assert_msg(strstr(err.msg, "internal error: buggy wrote a record for a stage outside 1..2"),
	              "%s", err.msg);
	cs_schedule_free(s);
	/* out of memory stays out of memory */
	s = cs__schedule_new("fine", 4, 4, 1, NULL);
	s->oom = true;
	ck_assert_int_eq(cs__finish(s, &err), CS_ENOMEM);
	cs_schedule_free(s);
}
END_TEST

/* cs_layout (core/layout.c): the sizes, offsets and constants a binding
 * mirrors, as this compiler lays them out; unknown names are -1. */
START_TEST(layout_by_name)
{
	ck_assert_int_eq(cs_layout("struct cs_err"), (int64_t)sizeof(struct cs_err));
	ck_assert_int_eq(cs_layout("cs_err.msg"), (int64_t)offsetof(struct cs_err, msg));
	ck_assert_int_eq(cs_layout("struct cs_choice"), (int64_t)sizeof(struct cs_choice));
	ck_assert_int_eq(cs_layout("cs_choice.c"), (int64_t)offsetof(struct cs_choice, c));
	ck_assert_int_eq(cs_layout("cs_candidate.untimed"),
	                 (int64_t)offsetof(struct cs_candidate, untimed));
	ck_assert_int_eq(cs_layout("cs_stage_time.nic"), (int64_t)offsetof(struct cs_stage_time, nic));
	ck_assert_int_eq(cs_layout("CS_CHOOSE_MAX"), CS_CHOOSE_MAX);
	ck_assert_int_eq(cs_layout("CS_EDEPENDENCY"), CS_EDEPENDENCY);
	ck_assert_int_eq(cs_layout("CS_RGBA8"), CS_RGBA8);
	ck_assert_int_eq(cs_layout("CS_ENGINE_SIMGRID"), CS_ENGINE_SIMGRID);
	ck_assert_int_eq(cs_layout("cs_candidate.nope"), -1);
	ck_assert_int_eq(cs_layout("struct cs_candidat"), -1);
	ck_assert_int_eq(cs_layout(""), -1);
	ck_assert_int_eq(cs_layout(NULL), -1);
	/* the header's version is the build's (meson.build's, which the
	 * private tier's revision names) */
	ck_assert_str_eq(cs__private_abi(), CS__PRIVATE_ABI_STRING);
	ck_assert_ptr_nonnull(strstr(cs__private_abi(), "compsched " COMPSCHED_VERSION ", private ABI "));
	/* cs_free takes what the library allocated for the caller, and NULL */
	cs_schedule *s = plan_ok("2-3-swap", 3, 4, 4);
	char *text = NULL;
	ck_assert_int_eq(cs_schedule_to_json(s, &text, NULL, NULL), CS_OK);
	cs_free(text);
	cs_free(NULL);
	cs_schedule_free(s);
}
END_TEST

int main(void)
{
	Suite *suite = suite_create("status");
	TCase *tc = tcase_create("status");
	tcase_add_test(tc, names_are_distinct);
	tcase_add_test(tc, a_planner_bug_is_internal);
	tcase_add_test(tc, layout_by_name);
	suite_add_tcase(suite, tc);
	return run_suite(suite);
}
