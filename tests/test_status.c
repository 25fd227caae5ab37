/* Status codes (planner/status.c): every code has its own name, and each
 * failure says what kind it is: a builder's misuse (a planner bug) is an
 * internal error, never "out of memory". */
#include "common.h"

#include "internal.h"

START_TEST(names_are_distinct)
{
	const enum cs_status all[] = {CS_OK,      CS_EINVAL,   CS_EUNSUPPORTED, CS_ENOMEM,
	                              CS_EIO,     CS_EPARSE,   CS_EFORMAT,      CS_EINVALID,
	                              CS_ELIMIT,  CS_EINTERNAL, CS_EDEPENDENCY};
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

int main(void)
{
	Suite *suite = suite_create("status");
	TCase *tc = tcase_create("status");
	tcase_add_test(tc, names_are_distinct);
	tcase_add_test(tc, a_planner_bug_is_internal);
	suite_add_tcase(suite, tc);
	return run_suite(suite);
}
