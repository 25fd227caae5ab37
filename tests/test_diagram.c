/* Diagrams (diagram/graphviz.c): the trees and matrices of Figures 1-3 read
 * back with cgraph, node and edge counts and labels; SVG and PNG render. */
#include <graphviz/cgraph.h>

#include <compsched/diagram.h>

#include "common.h"

static char *draw(const cs_schedule *s, bool matrix, enum cs_diagram_format fmt, size_t *len)
{
	FILE *f = tmpfile();
	struct cs_err err;
	ck_assert_ptr_nonnull(f);
	enum cs_status st = matrix ? cs_draw_matrix(s, 0, fmt, f, &err) : cs_draw_tree(s, fmt, f, &err);
	ck_assert_msg(st == CS_OK, "%s", err.msg);
	long n = ftell(f);
	rewind(f);
	char *text = malloc((size_t)n + 1);
	ck_assert_uint_eq(fread(text, 1, (size_t)n, f), (size_t)n);
	text[n] = '\0';
	fclose(f);
	if (len)
		*len = (size_t)n;
	return text;
}

static const char *label_of(Agraph_t *g, const char *node)
{
	Agnode_t *v = agnode(g, (char *)node, 0);
	ck_assert_msg(v != NULL, "no node %s", node);
	return agget(v, "label");
}

/* Figures 1-3: 2-3 swap for N = 5, 7, 9.  The group labels are the ranks
 * in assignment order, as the golden schedules have them. */
START_TEST(trees_of_figures_1_to_3)
{
	static const struct {
		int n;
		int groups;
		const char *root_name, *root_label, *first_group;
	} fig[] = {
		{5, 3, "s2g0", "stage 2\\n2 0 3 1 4", "stage 1\\n0 1"},
		{7, 4, "s2g0", "stage 2\\n4 0 2 5 1 3 6", "stage 1\\n0 1"},
		{9, 7, "s3g0", "stage 3\\n6 0 4 2 7 1 5 3 8", "stage 1\\n0 1"},
	};
	for (size_t i = 0; i < 3; i++) {
		cs_schedule *s = plan_ok("2-3-swap", fig[i].n, 1024, 1024);
		char *dot = draw(s, false, CS_DIAGRAM_DOT, NULL);
		Agraph_t *g = agmemread(dot);
		ck_assert_ptr_nonnull(g);
		ck_assert_int_eq(agnnodes(g), fig[i].n + fig[i].groups);
		ck_assert_int_eq(agnedges(g), fig[i].n + fig[i].groups - 1); /* a tree */
		ck_assert_str_eq(label_of(g, fig[i].root_name), fig[i].root_label);
		ck_assert_str_eq(label_of(g, "s1g0"), fig[i].first_group);
		/* leaves: one per rank, labelled with it, each with one parent and
		 * no children */
		for (int r = 0; r < fig[i].n; r++) {
			char name[16], want[16];
			snprintf(name, sizeof name, "r%d", r);
			snprintf(want, sizeof want, "%d", r);
			Agnode_t *v = agnode(g, name, 0);
			ck_assert_ptr_nonnull(v);
			ck_assert_str_eq(agget(v, "label"), want);
			ck_assert_int_eq(agdegree(g, v, 1, 0), 1);
			ck_assert_int_eq(agdegree(g, v, 0, 1), 0);
		}
		/* the root has no parent; its children are the last stage's groups */
		Agnode_t *root = agnode(g, (char *)fig[i].root_name, 0);
		ck_assert_int_eq(agdegree(g, root, 1, 0), 0);
		agclose(g);
		free(dot);
		cs_schedule_free(s);
	}
}
END_TEST

/* Every internal node's label is its group: stage and ranks in order. */
START_TEST(tree_labels_are_the_groups)
{
	for (int32_t n = 1; n <= 40; n++) {
		cs_schedule *s = plan_ok("2-3-swap", n, 100, 100);
		char *dot = draw(s, false, CS_DIAGRAM_DOT, NULL);
		Agraph_t *g = agmemread(dot);
		ck_assert_ptr_nonnull(g);
		size_t nn;
		uint32_t root;
		cs_schedule_tree(s, &nn, &root);
		REQUIRE_I(agnnodes(g), ==, (int)nn);
		REQUIRE_I(agnedges(g), ==, (int)nn - 1);
		for (int32_t st = 1; st <= cs_schedule_stages(s); st++) {
			size_t ng;
			const struct cs_group *gr = cs_schedule_groups(s, st, &ng);
			for (size_t k = 0; k < ng; k++) {
				char name[32], want[4096];
				snprintf(name, sizeof name, "s%dg%zu", (int)st, k);
				int len = snprintf(want, sizeof want, "stage %d\\n", (int)st); /* DOT's escape */
				for (uint32_t j = 0; j < gr[k].size; j++)
					len += snprintf(want + len, sizeof want - (size_t)len, "%s%d", j ? " " : "",
					                (int)gr[k].ranks[j]);
				REQUIRE(strcmp(label_of(g, name), want) == 0, "N=%d %s: '%s' vs '%s'", (int)n, name,
				        label_of(g, name), want);
			}
		}
		agclose(g);
		free(dot);
		cs_schedule_free(s);
	}
}
END_TEST

static int count(const char *text, const char *needle)
{
	int k = 0;
	for (const char *p = text; (p = strstr(p, needle)); p += strlen(needle))
		k++;
	return k;
}

/* A matrix per stage with N x N cells; the shaded ones are the messages. */
START_TEST(matrices_of_figures_1_to_3)
{
	static const int ns[] = {5, 7, 9};
	for (size_t i = 0; i < 3; i++) {
		int n = ns[i];
		cs_schedule *s = plan_ok("2-3-swap", n, 1024, 1024);
		char *dot = draw(s, true, CS_DIAGRAM_DOT, NULL);
		Agraph_t *g = agmemread(dot);
		ck_assert_ptr_nonnull(g);
		ck_assert_int_eq(agnnodes(g), cs_schedule_stages(s));
		ck_assert_int_eq(count(dot, "<TD BGCOLOR"), n * n * cs_schedule_stages(s));
		/* cells with a number are the (src, dst) pairs that exchange pixels */
		int pairs = 0;
		for (int32_t st = 1; st <= cs_schedule_stages(s); st++) {
			size_t nm;
			const struct cs_message *m = cs_schedule_messages(s, st, &nm);
			for (size_t k = 0; k < nm; k++)
				pairs += k == 0 || m[k].src != m[k - 1].src || m[k].dst != m[k - 1].dst;
		}
		ck_assert_int_eq(n * n * cs_schedule_stages(s) - count(dot, "> </TD>"), pairs);
		agclose(g);
		free(dot);
		cs_schedule_free(s);
	}
}
END_TEST

START_TEST(svg_and_png_render)
{
	cs_schedule *s = plan_ok("2-3-swap", 7, 1024, 1024);
	size_t len;
	char *svg = draw(s, false, CS_DIAGRAM_SVG, &len);
	ck_assert_ptr_nonnull(strstr(svg, "<svg"));
	ck_assert_int_eq(count(svg, "class=\"node\""), 7 + 4);
	ck_assert_int_eq(count(svg, "class=\"edge\""), 7 + 4 - 1);
	free(svg);
	char *png = draw(s, true, CS_DIAGRAM_PNG, &len);
	ck_assert_uint_gt(len, 1000);
	ck_assert_mem_eq(png, "\x89PNG\r\n\x1a\n", 8);
	free(png);
	cs_schedule_free(s);
}
END_TEST

START_TEST(large_matrices_are_refused)
{
	cs_schedule *s = plan_ok("2-3-swap", 200, 100, 100);
	struct cs_err err;
	FILE *f = tmpfile();
	ck_assert_int_eq(cs_draw_matrix(s, 0, CS_DIAGRAM_SVG, f, &err), CS_ELIMIT);
	ck_assert_ptr_nonnull(strstr(err.msg, "at most 128 ranks"));
	ck_assert_int_eq(cs_draw_matrix(s, 99, CS_DIAGRAM_SVG, f, &err), CS_ELIMIT);
	cs_schedule_free(s);
	s = plan_ok("2-3-swap", 9, 100, 100);
	ck_assert_int_eq(cs_draw_matrix(s, 4, CS_DIAGRAM_SVG, f, &err), CS_EINVAL);
	ck_assert_ptr_nonnull(strstr(err.msg, "stage 4 outside 1..3"));
	fclose(f);
	cs_schedule_free(s);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("diagram");
	TCase *tc = tcase_create("diagram");
	tcase_set_timeout(tc, 300);
	tcase_add_test(tc, trees_of_figures_1_to_3);
	tcase_add_test(tc, tree_labels_are_the_groups);
	tcase_add_test(tc, matrices_of_figures_1_to_3);
	tcase_add_test(tc, svg_and_png_render);
	tcase_add_test(tc, large_matrices_are_refused);
	suite_add_tcase(s, tc);
	return run_suite(s);
}
