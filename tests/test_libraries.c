/* The installed libraries as a loader sees them: what each exports
 * (`nm -D --defined-only`) and what each needs (`readelf -d`, NEEDED).
 *
 * Each library exports exactly what its headers declare: libcompsched the
 * CS_API names of its public headers and the private tier the version
 * script lists (libcompsched.map, every name of it declared CS_PRIVATE in a
 * private header and the reverse), libcompsched-diagram the CS_API names of
 * diagram.h, libcompsched-mpi the CS_MPI_API names of mpi.h, the SimGrid
 * module the two entries network/ looks up by name.  And each needs only
 * what README says: libcompsched libc and libm; the others libcompsched
 * and their one dependency.  A sanitizer build adds its runtimes, which
 * are allowed and nothing else.
 *
 * Usage: test_libraries compsched|diagram|mpi|simgrid; the library's path
 * is in LIBCOMPSCHED, LIBCOMPSCHED_DIAGRAM, LIBCOMPSCHED_MPI or
 * CS_SIMGRID_MODULE. */
#include <ctype.h>

#include "common.h"

static const char *which;

/* A set of names: a NUL-separated list, small enough to scan. */
struct names {
	char **v;
	size_t n, cap;
};

static void add(struct names *s, const char *name, size_t len)
{
	for (size_t i = 0; i < s->n; i++)
		if (strlen(s->v[i]) == len && memcmp(s->v[i], name, len) == 0)
			return;
	if (s->n == s->cap) {
		s->cap = s->cap ? 2 * s->cap : 64;
		s->v = realloc(s->v, s->cap * sizeof *s->v);
		ck_assert_ptr_nonnull(s->v);
	}
	s->v[s->n] = strndup(name, len);
	ck_assert_ptr_nonnull(s->v[s->n]);
	s->n++;
}

static bool has(const struct names *s, const char *name)
{
	for (size_t i = 0; i < s->n; i++)
		if (strcmp(s->v[i], name) == 0)
			return true;
	return false;
}

static void names_free(struct names *s)
{
	for (size_t i = 0; i < s->n; i++)
		free(s->v[i]);
	free(s->v);
}

static char *source_file(const char *rel)
{
	char path[4096];
	snprintf(path, sizeof path, "%s/%s", getenv("CS_SOURCE_DIR"), rel);
	return read_text(path);
}

/* The functions a header declares with `mark` (CS_API, CS_MPI_API,
 * CS_PRIVATE): the identifier before the first '(' after each mark. */
static void declared(struct names *s, const char *rel, const char *mark)
{
	char *text = source_file(rel);
	const size_t ml = strlen(mark);
	for (const char *p = text; (p = strstr(p, mark)); p += ml) {
		const bool word = (p == text || !(isalnum((unsigned char)p[-1]) || p[-1] == '_')) &&
		                  !(isalnum((unsigned char)p[ml]) || p[ml] == '_');
		/* the mark's own #define, and the comments that name it */
		const char *line = p;
		while (line > text && line[-1] != '\n')
			line--;
		if (!word || p != line)
			continue;
		const char *paren = strchr(p, '(');
		ck_assert_ptr_nonnull(paren);
		const char *e = paren;
		while (e > p && isspace((unsigned char)e[-1]))
			e--;
		const char *b = e;
		while (b > p && (isalnum((unsigned char)b[-1]) || b[-1] == '_'))
			b--;
		ck_assert_msg(e > b, "%s: a %s without a function name", rel, mark);
		add(s, b, (size_t)(e - b));
	}
	free(text);
}

/* The names of a version script's node, in order. */
static void version_node(struct names *s, const char *rel, const char *node)
{
	char *text = source_file(rel);
	char head[128];
	snprintf(head, sizeof head, "\n%s {", node);
	const char *p = strstr(text, head);
	ck_assert_msg(p, "%s: no node %s", rel, node);
	const char *end = strstr(p, "\n}");
	ck_assert_ptr_nonnull(end);
	p = strstr(p, "global:");
	ck_assert_msg(p && p < end, "%s: %s has no global list", rel, node);
	for (p += 7; p < end;) {
		if (p[0] == '/' && p[1] == '*') {
			p = strstr(p, "*/") + 2;
			continue;
		}
		if (isalpha((unsigned char)*p) || *p == '_') {
			const char *b = p;
			while (isalnum((unsigned char)*p) || *p == '_')
				p++;
			if (*p == ':') /* local: ends the list */
				break;
			ck_assert_msg(*p == ';', "%s: '%.*s' is not a plain name", rel, (int)(p - b), b);
			add(s, b, (size_t)(p - b));
		}
		p++;
	}
	free(text);
}

/* `command 'path'`'s output. */
static char *output_of(const char *command, const char *path)
{
	char cmd[4096];
	snprintf(cmd, sizeof cmd, "%s '%s'", command, path);
	FILE *p = popen(cmd, "r");
	ck_assert_ptr_nonnull(p);
	size_t cap = 1 << 16, n = 0;
	char *text = malloc(cap);
	ck_assert_ptr_nonnull(text);
	for (size_t got; (got = fread(text + n, 1, cap - n - 1, p)) > 0;) {
		n += got;
		if (cap - n < 4096) {
			cap *= 2;
			text = realloc(text, cap);
			ck_assert_ptr_nonnull(text);
		}
	}
	text[n] = '\0';
	ck_assert_msg(pclose(p) == 0, "%s failed", cmd);
	ck_assert_uint_gt(n, 0);
	return text;
}

static const char *library_path(void)
{
	const char *var = strcmp(which, "compsched") == 0 ? "LIBCOMPSCHED"
	                  : strcmp(which, "diagram") == 0 ? "LIBCOMPSCHED_DIAGRAM"
	                  : strcmp(which, "mpi") == 0     ? "LIBCOMPSCHED_MPI"
	                                                  : "CS_SIMGRID_MODULE";
	const char *path = getenv(var);
	ck_assert_msg(path && *path, "%s is not set", var);
	return path;
}

/* The public headers of libcompsched: every one installed but the
 * siblings' own. */
static const char *const core_headers[] = {
	"status.h", "schedule.h", "planner.h", "json.h",    "cost.h",
	"choose.h", "simulate.h", "traffic.h", "image.h",   "network.h", "layout.h",
};

START_TEST(exports_are_the_declared_api)
{
	struct names want = {0}, private = {0};
	char rel[256];
	if (strcmp(which, "compsched") == 0) {
		for (size_t i = 0; i < sizeof core_headers / sizeof *core_headers; i++) {
			snprintf(rel, sizeof rel, "include/compsched/%s", core_headers[i]);
			declared(&want, rel, "CS_API");
		}
		/* the private tier: the map's names, each declared CS_PRIVATE */
		version_node(&private, "libcompsched.map", "COMPSCHED_PRIVATE");
		struct names marked = {0};
		declared(&marked, "core/core.h", "CS_PRIVATE");
		declared(&marked, "kernel/kernel.h", "CS_PRIVATE");
		for (size_t i = 0; i < private.n; i++)
			ck_assert_msg(has(&marked, private.v[i]),
			              "libcompsched.map lists %s, which no private header marks CS_PRIVATE",
			              private.v[i]);
		for (size_t i = 0; i < marked.n; i++)
			ck_assert_msg(has(&private, marked.v[i]),
			              "%s is marked CS_PRIVATE but not in libcompsched.map", marked.v[i]);
		names_free(&marked);
		for (size_t i = 0; i < private.n; i++)
			add(&want, private.v[i], strlen(private.v[i]));
	} else if (strcmp(which, "diagram") == 0) {
		declared(&want, "include/compsched/diagram.h", "CS_API");
	} else if (strcmp(which, "mpi") == 0) {
		declared(&want, "include/compsched/mpi.h", "CS_MPI_API");
	} else {
		/* the module's entries, looked up by name (network/sg.c, sg_run.c),
		 * and the interface stamp the library checks first */
		add(&want, "cs_simgrid_interface", strlen("cs_simgrid_interface"));
		add(&want, "cs_simgrid_run", strlen("cs_simgrid_run"));
		add(&want, "cs_simgrid_cluster_routes", strlen("cs_simgrid_cluster_routes"));
	}
	ck_assert_uint_gt(want.n, 0);
	const char *path = library_path();
	char *text = output_of("nm -D --defined-only", path);
	struct names got = {0};
	for (char *save = NULL, *line = strtok_r(text, "\n", &save); line;
	     line = strtok_r(NULL, "\n", &save)) {
		/* "address type name[@@version]" */
		char type = 0, name[512];
		ck_assert_msg(sscanf(line, "%*s %c %511s", &type, name) == 2, "nm: '%s'", line);
		if (type == 'A') /* a version node's own entry */
			continue;
		char *at = strchr(name, '@');
		if (at) {
			/* the API and the private tier in their own nodes */
			const char *node = at + (at[1] == '@' ? 2 : 1);
			*at = '\0';
			if (strcmp(which, "compsched") == 0)
				ck_assert_msg(strcmp(node, has(&private, name) ? "COMPSCHED_PRIVATE"
				                                               : "COMPSCHED_0") == 0,
				              "%s is exported at version %s", name, node);
		}
		ck_assert_msg(has(&want, name), "%s exports %s, which its headers do not declare", path,
		              name);
		add(&got, name, strlen(name));
	}
	for (size_t i = 0; i < want.n; i++)
		ck_assert_msg(has(&got, want.v[i]), "%s does not export %s", path, want.v[i]);
	free(text);
	names_free(&got);
	names_free(&want);
	names_free(&private);
}
END_TEST

/* The sonames a library needs, by prefix ("libmpi.so." matches any Open
 * MPI soname), and those it may: a sanitizer's runtime, and for the
 * SimGrid module the C++ runtime of its one C++ file (simgrid/sg_comm.cpp;
 * libsimgrid needs it anyway). */
START_TEST(needs_only_its_dependencies)
{
	static const char *const compsched[] = {"libc.so.", "libm.so.", NULL};
	static const char *const diagram[] = {"libc.so.",      "libcompsched.so.", "libpng16.so.",
	                                      "libcgraph.so.", "libgvc.so.",       NULL};
	static const char *const mpi[] = {"libc.so.", "libcompsched.so.", "libmpi.so.", NULL};
	static const char *const simgrid[] = {"libc.so.", "libsimgrid.so.", NULL};
	static const char *const may[] = {"libasan.so.", "libubsan.so.", "libstdc++.so.", "libgcc_s.so."};
	const size_t nmay = strcmp(which, "simgrid") == 0 ? 4 : 2;
	const char *const *want = strcmp(which, "compsched") == 0 ? compsched
	                          : strcmp(which, "diagram") == 0 ? diagram
	                          : strcmp(which, "mpi") == 0     ? mpi
	                                                          : simgrid;
	const char *path = library_path();
	char *text = output_of("readelf -d", path);
	bool seen[8] = {false};
	for (char *save = NULL, *line = strtok_r(text, "\n", &save); line;
	     line = strtok_r(NULL, "\n", &save)) {
		if (!strstr(line, "(NEEDED)"))
			continue;
		const char *b = strchr(line, '['), *e = b ? strchr(b, ']') : NULL;
		ck_assert_msg(b && e, "readelf: '%s'", line);
		const char *so = b + 1;
		bool ok = false;
		for (size_t i = 0; want[i]; i++)
			if (strncmp(so, want[i], strlen(want[i])) == 0) {
				seen[i] = ok = true;
			}
		for (size_t i = 0; i < nmay; i++)
			ok = ok || strncmp(so, may[i], strlen(may[i])) == 0;
		ck_assert_msg(ok, "%s needs %.*s", path, (int)(e - so), so);
	}
	/* each for a reason (libm: sqrt, exp, ...); libc may go unnamed where
	 * a sanitizer's runtime takes its calls */
	for (size_t i = 0; want[i]; i++)
		ck_assert_msg(seen[i] || strcmp(want[i], "libc.so.") == 0,
		              "%s does not need %s*, which it should", path, want[i]);
	free(text);
}
END_TEST

int main(int argc, char **argv)
{
	which = argc > 1 ? argv[1] : "compsched";
	Suite *s = suite_create("libraries");
	TCase *tc = tcase_create("libraries");
	tcase_add_test(tc, exports_are_the_declared_api);
	tcase_add_test(tc, needs_only_its_dependencies);
	suite_add_tcase(s, tc);
	return run_suite(s);
}
