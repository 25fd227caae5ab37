/* Schedule JSON, the reader: the pull parser's events (jsonpull.c) go
 * straight into the schedule, the file read in 64 KiB pieces, with no
 * document tree in between.  cJSON's tree cost ten times the text (2.6 GiB
 * and 13-19 s for the 277 MB N = 65535 2-3 swap file).
 *
 * Details chosen here:
 * - JSON objects are unordered, so every field may come in any order (a
 *   Python user's json.dump(sort_keys=True) puts "final" before "ranks");
 *   the header is checked and set once the whole document has been read,
 *   and values that depend on it (the order's ranks, the slice's rank) are
 *   range-checked then.  Record fields are checked as they arrive.
 * - A field given twice is refused (cJSON silently took the first); an
 *   unknown field is skipped whatever its value, up to 1000 levels deep (a
 *   later version's additions).
 * - Errors name the JSON path, built from the open frames only when one is
 *   reported; a syntax error names the line and column. */
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include <compsched/json.h>

#include "internal.h"
#include "jsonpull.h"

enum kind {
	K_ROOT,
	K_ORDER,    /* [rank], the visibility order */
	K_TREE,     /* a tree node */
	K_CHILDREN, /* [node] */
	K_STAGES,
	K_STAGE,
	K_GROUPS,
	K_GROUP,
	K_GORDER,   /* a group's [rank] */
	K_RANGES,   /* [[begin, end]] */
	K_PAIR,     /* [begin, end] */
	K_MESSAGES,
	K_MESSAGE,
	K_BLENDS,
	K_BLEND,
	K_SOURCES,  /* a blend's [rank] */
	K_FINAL,
	K_PIECE,
	K_PARAMS,   /* "parameters": how the schedule was made */
	K_PK,       /* its radix-k factors */
	K_AUTO,     /* what -a auto chose by */
	K_RUK,      /* the runner-up's factors */
};

/* JSON's types; T_REAL only in field tables: a number kept as a double */
enum vtype { T_NUMBER, T_STRING, T_OBJECT, T_ARRAY, T_BOOL, T_NULL, T_REAL };

static const char *const type_names[] = {"a number", "a string", "an object",
                                         "an array", "a boolean", "null"};

#define MAXR ((int64_t)CS_MAX_RANKS - 1)

/* A field of an object kind: an integer kept in slot `slot` of the frame,
 * a string, or an array or object read as frame kind `child`. */
struct field {
	const char *name;
	size_t len;
	enum vtype type;
	int64_t min, max;
	int slot;
	enum kind child;
};

/* The root's slots */
enum { R_FORMAT, R_VERSION, R_ALGORITHM, R_RANKS, R_WIDTH, R_HEIGHT, R_PIXELS, R_SLICE, R_DEPTH,
       R_ORDER, R_TREE, R_STAGES, R_FINAL, R_PARAMS };

static const struct field root_fields[] = {
	{"format", 6, T_STRING, 0, 0, 0, 0},
	{"version", 7, T_NUMBER, INT32_MIN, INT32_MAX, 1, 0},
	{"algorithm", 9, T_STRING, 0, 0, 2, 0},
	{"ranks", 5, T_NUMBER, 1, CS_MAX_RANKS, 3, 0},
	{"width", 5, T_NUMBER, 1, CS_MAX_PIXELS, 4, 0},
	{"height", 6, T_NUMBER, 1, CS_MAX_PIXELS, 5, 0},
	{"pixels", 6, T_NUMBER, 1, CS_MAX_PIXELS, 6, 0},
	{"slice", 5, T_NUMBER, 0, MAXR, 7, 0},
	{"depth", 5, T_NUMBER, 0, MAXR, 8, 0},
	{"order", 5, T_ARRAY, 0, 0, 9, K_ORDER},
	{"tree", 4, T_OBJECT, 0, 0, 10, K_TREE},
	{"stages", 6, T_ARRAY, 0, 0, 11, K_STAGES},
	{"final", 5, T_ARRAY, 0, 0, 12, K_FINAL},
	{"parameters", 10, T_OBJECT, 0, 0, 13, K_PARAMS},
	{NULL, 0, 0, 0, 0, 0, 0},
};
static const struct field tree_fields[] = {
	{"rank", 4, T_NUMBER, 0, MAXR, 0, 0},
	{"stage", 5, T_NUMBER, 1, INT32_MAX, 1, 0},
	{"group", 5, T_NUMBER, 0, INT32_MAX, 2, 0},
	{"children", 8, T_ARRAY, 0, 0, 3, K_CHILDREN},
	{NULL, 0, 0, 0, 0, 0, 0},
};
static const struct field stage_fields[] = {
	{"stage", 5, T_NUMBER, INT32_MIN, INT32_MAX, 0, 0},
	{"groups", 6, T_ARRAY, 0, 0, 1, K_GROUPS},
	{"messages", 8, T_ARRAY, 0, 0, 2, K_MESSAGES},
	{"blends", 6, T_ARRAY, 0, 0, 3, K_BLENDS},
	{NULL, 0, 0, 0, 0, 0, 0},
};
static const struct field group_fields[] = {
	{"order", 5, T_ARRAY, 0, 0, 0, K_GORDER},
	{"ranges", 6, T_ARRAY, 0, 0, 1, K_RANGES},
	{NULL, 0, 0, 0, 0, 0, 0},
};
static const struct field message_fields[] = {
	{"src", 3, T_NUMBER, 0, MAXR, 0, 0},
	{"dst", 3, T_NUMBER, 0, MAXR, 1, 0},
	{"begin", 5, T_NUMBER, 0, CS_MAX_PIXELS, 2, 0},
	{"end", 3, T_NUMBER, 0, CS_MAX_PIXELS, 3, 0},
	{NULL, 0, 0, 0, 0, 0, 0},
};
static const struct field blend_fields[] = {
	{"rank", 4, T_NUMBER, 0, MAXR, 0, 0},
	{"begin", 5, T_NUMBER, 0, CS_MAX_PIXELS, 1, 0},
	{"end", 3, T_NUMBER, 0, CS_MAX_PIXELS, 2, 0},
	{"sources", 7, T_ARRAY, 0, 0, 3, K_SOURCES},
	{NULL, 0, 0, 0, 0, 0, 0},
};
static const struct field piece_fields[] = {
	{"rank", 4, T_NUMBER, 0, MAXR, 0, 0},
	{"begin", 5, T_NUMBER, 0, CS_MAX_PIXELS, 1, 0},
	{"end", 3, T_NUMBER, 0, CS_MAX_PIXELS, 2, 0},
	{NULL, 0, 0, 0, 0, 0, 0},
};

/* The slots of "parameters" and its "auto" are fields of struct
 * cs_parameters, filled as they arrive (param_field()). */
enum { P_K, P_RULE, P_TARGET, P_AUTO };
static const struct field param_fields[] = {
	{"k", 1, T_ARRAY, 0, 0, P_K, K_PK},
	{"k_rule", 6, T_STRING, 0, 0, P_RULE, 0},
	{"k_target", 8, T_NUMBER, 2, CS_MAX_RANKS, P_TARGET, 0},
	{"auto", 4, T_OBJECT, 0, 0, P_AUTO, K_AUTO},
	{NULL, 0, 0, 0, 0, 0, 0},
};
enum { A_BY, A_PLATFORM, A_ENGINE, A_LATENCY, A_BANDWIDTH, A_BLEND, A_BPP, A_TIME, A_RUNNER,
       A_RUNNER_K, A_RUNNER_TIME };
static const struct field auto_fields[] = {
	{"by", 2, T_STRING, 0, 0, A_BY, 0},
	{"platform", 8, T_STRING, 0, 0, A_PLATFORM, 0},
	{"engine", 6, T_STRING, 0, 0, A_ENGINE, 0},
	{"latency", 7, T_REAL, 0, 0, A_LATENCY, 0},
	{"bandwidth", 9, T_REAL, 0, 0, A_BANDWIDTH, 0},
	{"blend_rate", 10, T_REAL, 0, 0, A_BLEND, 0},
	{"bytes_per_pixel", 15, T_REAL, 0, 0, A_BPP, 0},
	{"time", 4, T_REAL, 0, 0, A_TIME, 0},
	{"runner_up", 9, T_STRING, 0, 0, A_RUNNER, 0},
	{"runner_up_k", 11, T_ARRAY, 0, 0, A_RUNNER_K, K_RUK},
	{"runner_up_time", 14, T_REAL, 0, 0, A_RUNNER_TIME, 0},
	{NULL, 0, 0, 0, 0, 0, 0},
};

/* Each kind: its fields (objects) or what its elements are (arrays). */
static const struct kind_info {
	const struct field *fields;
	enum vtype elem;      /* arrays: T_NUMBER, T_OBJECT or T_ARRAY */
	enum kind child;      /* arrays of objects or arrays: their kind */
	int64_t min, max;     /* arrays of numbers */
} kinds[] = {
	[K_ROOT] = {root_fields, 0, 0, 0, 0},
	[K_ORDER] = {NULL, T_NUMBER, 0, 0, MAXR},
	[K_TREE] = {tree_fields, 0, 0, 0, 0},
	[K_CHILDREN] = {NULL, T_OBJECT, K_TREE, 0, 0},
	[K_STAGES] = {NULL, T_OBJECT, K_STAGE, 0, 0},
	[K_STAGE] = {stage_fields, 0, 0, 0, 0},
	[K_GROUPS] = {NULL, T_OBJECT, K_GROUP, 0, 0},
	[K_GROUP] = {group_fields, 0, 0, 0, 0},
	[K_GORDER] = {NULL, T_NUMBER, 0, 0, MAXR},
	[K_RANGES] = {NULL, T_ARRAY, K_PAIR, 0, 0},
	[K_PAIR] = {NULL, T_NUMBER, 0, 0, CS_MAX_PIXELS},
	[K_MESSAGES] = {NULL, T_OBJECT, K_MESSAGE, 0, 0},
	[K_MESSAGE] = {message_fields, 0, 0, 0, 0},
	[K_BLENDS] = {NULL, T_OBJECT, K_BLEND, 0, 0},
	[K_BLEND] = {blend_fields, 0, 0, 0, 0},
	[K_SOURCES] = {NULL, T_NUMBER, 0, 0, MAXR},
	[K_FINAL] = {NULL, T_OBJECT, K_PIECE, 0, 0},
	[K_PIECE] = {piece_fields, 0, 0, 0, 0},
	[K_PARAMS] = {param_fields, 0, 0, 0, 0},
	[K_PK] = {NULL, T_NUMBER, 0, 2, CS_MAX_RANKS},
	[K_AUTO] = {auto_fields, 0, 0, 0, 0},
	[K_RUK] = {NULL, T_NUMBER, 0, 2, CS_MAX_RANKS},
};

/* An open object or array.  Objects: `key` is the field whose value comes
 * next (-1 between fields), `seen` the fields given, `v` their integers.
 * Arrays: `index` counts the elements so far (the open one's position). */
struct frame {
	enum kind kind;
	int key;
	uint32_t seen;
	size_t index;
	size_t base;  /* K_TREE: where its children start on the kids stack */
	int64_t v[9];
};

/* The schema is 6 deep below the root; the tree adds 2 a level. */
#define TREE_DEPTH 256
#define MAX_FRAMES (8 + 2 * (TREE_DEPTH + 1))
#define SKIP_DEPTH 1000

struct reader {
	struct cs_err *err;
	struct cs_jpull j;
	cs_schedule *s;
	bool failed;
	enum cs_status status; /* when failed (err may be NULL) */
	struct frame f[MAX_FRAMES];
	int depth;      /* frames open */
	int tree_depth; /* K_TREE frames open */
	bool skip_next; /* the next value is an unknown field's */
	int skip;       /* levels open inside a skipped value */
	char *algorithm;
	int32_t stage;  /* the stage being read, from 1 */
	struct cs__vec order, ranks, ranges, kids; /* int32, int32, cs_range, uint32 */
	/* The header's problems wait for the end (finish()) and are told in
	 * the header's order, as the tree-walking reader told them (a record's
	 * problem met first gives way to them): defer is the field being
	 * read, header[k] field k's problem. */
	int defer;
	char header[R_DEPTH + 1][CS_ERR_MSG_SIZE];
	struct cs_parameters params; /* "parameters", as read */
};

/* The JSON path of the top frame (with its open member when `member`),
 * as the old tree-walking reader wrote it: stages[0].messages[2].src. */
static void path_of(const struct reader *r, bool member, char *out, size_t cap)
{
	size_t len = 0;
	out[0] = '\0';
	for (int i = 0; i < r->depth; i++) {
		const struct frame *p = &r->f[i];
		if (i + 1 == r->depth && !member)
			break;
		if (kinds[p->kind].fields) {
			if (p->key < 0)
				break;
			len += (size_t)snprintf(out + len, len < cap ? cap - len : 0, "%s%s",
			                        len ? "." : "", kinds[p->kind].fields[p->key].name);
		} else {
			len += (size_t)snprintf(out + len, len < cap ? cap - len : 0, "[%zu]", p->index);
		}
		if (len >= cap)
			break;
	}
}

static int bad(struct reader *r, bool member, const char *fmt, ...) CS_PRINTF(3, 4);
static int bad(struct reader *r, bool member, const char *fmt, ...)
{
	char path[256], detail[256];
	path_of(r, member, path, sizeof path);
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(detail, sizeof detail, fmt, ap);
	va_end(ap);
	if (r->defer >= 0) {
		snprintf(r->header[r->defer], sizeof r->header[0], "%s%s", path, detail);
		return 0;
	}
	for (int k = 0; k <= R_DEPTH; k++)
		if (r->header[k][0]) {
			r->status = cs__fail(r->err, CS_EFORMAT, "%s", r->header[k]);
			r->failed = true;
			return 0;
		}
	r->status = cs__fail(r->err, CS_EFORMAT, "%s%s", path, detail);
	r->failed = true;
	return 0;
}

static int nomem(struct reader *r)
{
	r->status = cs__fail(r->err, CS_ENOMEM, "out of memory reading JSON");
	r->failed = true;
	return 0;
}

/* A JSON number's text (its syntax checked by the parser, not
 * NUL-terminated) as a double, as strtod reads it. */
static int real(struct reader *r, const char *t, size_t len, double *out)
{
	char small[64], *tmp = len < sizeof small ? small : malloc(len + 1);
	if (!tmp)
		return nomem(r);
	memcpy(tmp, t, len);
	tmp[len] = '\0';
	*out = strtod(tmp, NULL);
	if (tmp != small)
		free(tmp);
	return 1;
}

/* A JSON number as an integer in min..max (the path's member is the
 * value).  Plain integers of up to 15 digits, nearly every number in a
 * schedule, are exact in a double, so the fast path agrees with strtod. */
static int integer(struct reader *r, const char *t, size_t len, int64_t min, int64_t max,
                   int64_t *out)
{
	double d;
	size_t neg = t[0] == '-', k = neg;
	int64_t v = 0;
	if (len - neg <= 15) {
		while (k < len && t[k] >= '0' && t[k] <= '9')
			v = v * 10 + (t[k++] - '0');
	}
	if (k == len && len > neg) {
		v = neg ? -v : v;
		if (v >= min && v <= max) {
			*out = v;
			return 1;
		}
		d = (double)v;
	} else if (!real(r, t, len, &d)) {
		return 0;
	}
	if (!isfinite(d) || d != floor(d))
		return bad(r, true, ": %g is not an integer", d);
	if (d < (double)min || d > (double)max)
		return bad(r, true, ": %.17g is outside %" PRId64 "..%" PRId64, d, min, max);
	*out = (int64_t)d;
	return 1;
}

static struct frame *open_frame(struct reader *r, enum kind k)
{
	if (k == K_TREE && r->tree_depth > TREE_DEPTH) {
		bad(r, true, ": the tree is nested too deep");
		return NULL;
	}
	if (r->depth == MAX_FRAMES) { /* cannot happen: the schema bounds it */
		bad(r, true, ": nested too deep");
		return NULL;
	}
	struct frame *f = &r->f[r->depth++];
	*f = (struct frame){.kind = k, .key = -1};
	switch (k) {
	case K_TREE:
		r->tree_depth++;
		f->base = r->kids.len;
		break;
	case K_STAGE:
		r->stage = cs__add_stage(r->s);
		if (!r->stage) {
			nomem(r);
			return NULL;
		}
		break;
	case K_GROUP:
		r->ranks.len = 0;
		r->ranges.len = 0;
		break;
	case K_BLEND:
		r->ranks.len = 0;
		break;
	default:
		break;
	}
	return f;
}

static int type_error(struct reader *r, const char *want, enum vtype got)
{
	return bad(r, true, ": expected %s, got %s", want, type_names[got]);
}

/* One of the root's header fields (its problem deferred, see defer). */
static int header_field(struct reader *r, struct frame *f, const struct field *fd, enum vtype t,
                        const char *text, size_t len)
{
	if (fd->slot == R_FORMAT) {
		if (t != T_STRING || len != 18 || memcmp(text, "compsched-schedule", 18) != 0)
			return bad(r, true, ": expected \"compsched-schedule\"");
		return 1;
	}
	if (fd->slot == R_ALGORITHM) {
		if (t != T_STRING || len == 0)
			return type_error(r, "a non-empty string", t);
		if (memchr(text, '\0', len))
			return bad(r, true, ": holds a NUL character");
		r->algorithm = malloc(len + 1);
		if (!r->algorithm)
			return nomem(r);
		memcpy(r->algorithm, text, len);
		r->algorithm[len] = '\0';
		return 1;
	}
	if (t != T_NUMBER)
		return type_error(r, "an integer", t);
	if (!integer(r, text, len, fd->min, fd->max, &f->v[fd->slot]))
		return 0;
	if (fd->slot == R_VERSION && f->v[R_VERSION] != 1)
		return bad(r, true, ": %" PRId64 " is not supported (this build reads version 1)",
		           f->v[R_VERSION]);
	return 1;
}

/* A scalar field of "parameters" or its "auto", into r->params. */
static int param_field(struct reader *r, const struct frame *f, const struct field *fd,
                       enum vtype t, const char *text, size_t len)
{
	struct cs_parameters *p = &r->params;
	if (fd->type == T_NUMBER) { /* k_target */
		int64_t v;
		if (t != T_NUMBER)
			return type_error(r, "an integer", t);
		if (!integer(r, text, len, fd->min, fd->max, &v))
			return 0;
		p->k_target = (int32_t)v;
		return 1;
	}
	if (fd->type == T_REAL) {
		if (t != T_NUMBER)
			return type_error(r, "a number", t);
		double d;
		if (!real(r, text, len, &d))
			return 0;
		if (!isfinite(d) || d < 0)
			return bad(r, true, ": %g is not a finite number >= 0", d);
		double *dst[] = {[A_LATENCY] = &p->latency,   [A_BANDWIDTH] = &p->bandwidth,
		                 [A_BLEND] = &p->blend_rate,  [A_BPP] = &p->bytes_per_pixel,
		                 [A_TIME] = &p->time,         [A_RUNNER_TIME] = &p->runner_up_time};
		*dst[fd->slot] = d;
		return 1;
	}
	/* a string */
	if (t != T_STRING)
		return type_error(r, "a string", t);
	char name[64];
	if (len >= sizeof name || memchr(text, '\0', len))
		return bad(r, true, ": not a name (at most %zu bytes, no NUL)", sizeof name - 1);
	memcpy(name, text, len);
	name[len] = '\0';
	if (f->kind == K_PARAMS) { /* k_rule */
		struct cs_err e;
		if (cs_k_rule_from_name(name, &p->k_rule, &e) != CS_OK)
			return bad(r, true, ": %s", e.msg);
		return 1;
	}
	switch (fd->slot) {
	case A_BY:
		if (strcmp(name, "equation 10") != 0 && strcmp(name, "platform") != 0 &&
		    strcmp(name, "lower bound") != 0)
			return bad(r, true, ": expected \"equation 10\", \"platform\" or \"lower bound\"");
		memcpy(p->by, name, len + 1); /* one of the three names: it fits */
		return 1;
	case A_ENGINE:
		if (strcmp(name, "flow") != 0 && strcmp(name, "simgrid") != 0)
			return bad(r, true, ": expected \"flow\" or \"simgrid\"");
		memcpy(p->engine, name, len + 1);
		return 1;
	case A_PLATFORM:
		memcpy(p->platform, name, len + 1); /* len < sizeof name == sizeof platform */
		return 1;
	default: /* runner_up */
		if (len >= sizeof p->runner_up)
			return bad(r, true, ": not a name (at most %zu bytes)", sizeof p->runner_up - 1);
		memcpy(p->runner_up, name, len + 1);
		return 1;
	}
}

/* A scalar, or the start of an object or array (text NULL). */
static int on_value(struct reader *r, enum vtype t, const char *text, size_t len)
{
	if (r->skip_next || r->skip) {
		r->skip_next = false;
		if (t == T_OBJECT || t == T_ARRAY) {
			if (++r->skip > SKIP_DEPTH)
				return bad(r, true, ": nested deeper than %d levels", SKIP_DEPTH);
		} else if (r->skip == 0 && r->depth > 0) {
			r->f[r->depth - 1].key = -1;
		}
		return 1;
	}
	if (r->depth == 0) {
		if (t != T_OBJECT)
			return bad(r, false, "the document: expected an object, got %s", type_names[t]);
		r->s = cs__schedule_blank();
		if (!r->s)
			return nomem(r);
		return open_frame(r, K_ROOT) != NULL;
	}
	struct frame *f = &r->f[r->depth - 1];
	const struct kind_info *ki = &kinds[f->kind];
	if (ki->fields) {
		const struct field *fd = &ki->fields[f->key];
		if ((f->kind == K_PARAMS || f->kind == K_AUTO) && fd->type != T_ARRAY &&
		    fd->type != T_OBJECT) {
			const int ok = param_field(r, f, fd, t, text, len);
			f->key = -1;
			return ok;
		}
		if (f->kind == K_ROOT && fd->slot <= R_DEPTH) {
			r->defer = fd->slot;
			header_field(r, f, fd, t, text, len);
			r->defer = -1;
			f->key = -1;
			if (t == T_OBJECT || t == T_ARRAY)
				r->skip = 1; /* a header field is never one: its problem waits, its value goes */
			return !r->failed;
		}
		if (fd->type == T_NUMBER) {
			if (t != T_NUMBER)
				return type_error(r, "an integer", t);
			if (!integer(r, text, len, fd->min, fd->max, &f->v[fd->slot]))
				return 0;
			if (f->kind == K_STAGE && fd->slot == 0 && f->v[0] != r->stage)
				return bad(r, true, ": %" PRId64 ", expected %d (stages count from 1 in order)",
				           f->v[0], (int)r->stage);
			f->key = -1;
			return 1;
		}
		if (t != fd->type)
			return type_error(r, fd->type == T_ARRAY ? "an array" : "an object", t);
		return open_frame(r, fd->child) != NULL;
	}
	/* an array's element */
	if (ki->elem == T_NUMBER) {
		if (t != T_NUMBER)
			return type_error(r, "an integer", t);
		int64_t v;
		if (f->kind == K_PAIR && f->index == 2) {
			r->depth--; /* the pair's own path */
			bad(r, true, ": expected [begin, end], got an array");
			r->depth++;
			return 0;
		}
		if (!integer(r, text, len, ki->min, ki->max, &v))
			return 0;
		if (f->kind == K_PAIR) {
			f->v[f->index++] = v;
			return 1;
		}
		if (f->kind == K_PK || f->kind == K_RUK) {
			size_t *n = f->kind == K_PK ? &r->params.nk : &r->params.runner_up_nk;
			int32_t *k = f->kind == K_PK ? r->params.k : r->params.runner_up_k;
			if (*n == CS_RADIX_K_MAX_FACTORS)
				return bad(r, true, ": more than %d factors", CS_RADIX_K_MAX_FACTORS);
			k[(*n)++] = (int32_t)v;
			f->index++;
			return 1;
		}
		int32_t *slot = cs__vec_push(f->kind == K_ORDER ? &r->order : &r->ranks);
		if (!slot)
			return nomem(r);
		*slot = (int32_t)v;
		f->index++;
		return 1;
	}
	if (t != ki->elem)
		return type_error(r, ki->child == K_PAIR ? "[begin, end]" : "an object", t);
	return open_frame(r, ki->child) != NULL;
}

/* The first of an object's fields (in the kind's table order) not given:
 * its name, or NULL when all of `want` (a bit mask) are there. */
static const char *first_missing(const struct frame *f, uint32_t want)
{
	const uint32_t gone = want & ~f->seen;
	if (!gone)
		return NULL;
	for (int i = 0;; i++)
		if (gone & (1u << i))
			return kinds[f->kind].fields[i].name;
}

static int missing(struct reader *r, const char *name)
{
	return bad(r, false, ".%s: missing", name);
}

/* An object or array closes: add its record, then let the parent go on. */
static int on_close(struct reader *r)
{
	if (r->skip) {
		if (--r->skip == 0 && r->depth > 0)
			r->f[r->depth - 1].key = -1;
		return 1;
	}
	struct frame *f = &r->f[r->depth - 1];
	const int32_t stage = r->stage;
	const char *gone;
	switch (f->kind) {
	case K_ROOT:
		/* the header is checked once the whole text is read (finish()),
		 * so that text after the document is reported first */
		return 1;
	case K_PARAMS: {
		/* a rule and its target come together, with the factors */
		const uint32_t rule = 1u << P_RULE, target = 1u << P_TARGET, k = 1u << P_K;
		if ((f->seen & (rule | target)) && (gone = first_missing(f, rule | target | k)))
			return missing(r, gone);
		break;
	}
	case K_AUTO:
		if ((gone = first_missing(f, (1u << A_BY) | (1u << A_TIME))))
			return missing(r, gone);
		if (strcmp(r->params.by, "equation 10") != 0 &&
		    (gone = first_missing(f, (1u << A_PLATFORM) | (1u << A_ENGINE))))
			return missing(r, gone);
		if ((f->seen & ((1u << A_RUNNER_K) | (1u << A_RUNNER_TIME))) &&
		    (gone = first_missing(f, (1u << A_RUNNER) | (1u << A_RUNNER_TIME))))
			return missing(r, gone);
		if ((f->seen & (1u << A_RUNNER)) && (gone = first_missing(f, 1u << A_RUNNER_TIME)))
			return missing(r, gone);
		r->params.chosen = true;
		break;
	case K_MESSAGE:
		if ((gone = first_missing(f, 0xf)))
			return missing(r, gone);
		cs__add_message(r->s, stage, (int32_t)f->v[0], (int32_t)f->v[1], f->v[2], f->v[3]);
		break;
	case K_BLEND:
		if ((gone = first_missing(f, 0xf)))
			return missing(r, gone);
		cs__add_blend(r->s, stage, (int32_t)f->v[0], f->v[1], f->v[2], (uint32_t)r->ranks.len,
		              r->ranks.data);
		break;
	case K_PIECE:
		if ((gone = first_missing(f, 0x7)))
			return missing(r, gone);
		cs__add_final(r->s, (int32_t)f->v[0], f->v[1], f->v[2]);
		break;
	case K_GROUP:
		if ((gone = first_missing(f, 0x3)))
			return missing(r, gone);
		if (r->ranges.len != r->ranks.len)
			return bad(r, false, ".ranges: %zu entries for %zu ranks in order", r->ranges.len,
			           r->ranks.len);
		cs__add_group(r->s, stage, (uint32_t)r->ranks.len, r->ranks.data, r->ranges.data);
		break;
	case K_STAGE:
		if ((gone = first_missing(f, 0xf)))
			return missing(r, gone);
		break;
	case K_PAIR: {
		if (f->index != 2) {
			r->depth--;
			bad(r, true, ": expected [begin, end], got an array");
			r->depth++;
			return 0;
		}
		struct cs_range *x = cs__vec_push(&r->ranges);
		if (!x)
			return nomem(r);
		*x = (struct cs_range){f->v[0], f->v[1]};
		break;
	}
	case K_TREE: {
		uint32_t node;
		if (f->seen & 1) {
			if (f->seen & 8)
				return bad(r, false, ": a node with a rank is a leaf, but has children");
			node = cs__add_leaf(r->s, (int32_t)f->v[0]);
		} else {
			if ((gone = first_missing(f, 0xe)))
				return missing(r, gone);
			const uint32_t *kids = r->kids.data ? (const uint32_t *)r->kids.data + f->base : NULL;
			node = cs__add_node(r->s, (int32_t)f->v[1], (int32_t)f->v[2],
			                    (uint32_t)(r->kids.len - f->base), kids);
		}
		r->kids.len = f->base;
		r->tree_depth--;
		if (r->depth >= 2 && r->f[r->depth - 2].kind == K_CHILDREN) {
			uint32_t *k = cs__vec_push(&r->kids);
			if (!k)
				return nomem(r);
			*k = node;
		}
		break;
	}
	default:
		break;
	}
	r->depth--;
	struct frame *p = &r->f[r->depth - 1];
	if (kinds[p->kind].fields)
		p->key = -1;
	else
		p->index++;
	return 1;
}

static int on_key(struct reader *r, const char *key, size_t len)
{
	if (r->skip)
		return 1;
	struct frame *f = &r->f[r->depth - 1];
	const struct field *fd = kinds[f->kind].fields;
	for (int i = 0; fd[i].name; i++) {
		if (fd[i].len != len || fd[i].name[0] != key[0] || memcmp(fd[i].name, key, len) != 0)
			continue;
		f->key = i;
		if (f->seen & (1u << i))
			return bad(r, true, ": given twice");
		f->seen |= 1u << i;
		return 1;
	}
	r->skip_next = true; /* a later version's field */
	return 1;
}

/* Read the document's events into r->s. */
static enum cs_status parse(struct reader *r)
{
	for (;;) {
		enum cs_jev ev;
		const char *t;
		size_t n;
		enum cs_status st = cs__jpull_next(&r->j, &ev, &t, &n);
		if (st != CS_OK)
			return st;
		int ok;
		switch (ev) {
		case CS_J_END:
			return CS_OK;
		case CS_J_KEY:
			ok = on_key(r, t, n);
			break;
		case CS_J_CLOSE:
			ok = on_close(r);
			break;
		case CS_J_OBJECT:
			ok = on_value(r, T_OBJECT, NULL, 0);
			break;
		case CS_J_ARRAY:
			ok = on_value(r, T_ARRAY, NULL, 0);
			break;
		case CS_J_STRING:
			ok = on_value(r, T_STRING, t, n);
			break;
		case CS_J_NUMBER:
			ok = on_value(r, T_NUMBER, t, n);
			break;
		case CS_J_NULL:
			ok = on_value(r, T_NULL, NULL, 0);
			break;
		default:
			ok = on_value(r, T_BOOL, NULL, 0);
			break;
		}
		if (!ok)
			return r->status;
	}
}

static void reader_init(struct reader *r, struct cs_err *err)
{
	memset(r, 0, offsetof(struct reader, f));
	r->err = err;
	r->depth = r->tree_depth = r->skip = 0;
	r->skip_next = false;
	r->algorithm = NULL;
	r->stage = 0;
	r->defer = -1;
	for (int k = 0; k <= R_DEPTH; k++)
		r->header[k][0] = '\0';
	memset(&r->params, 0, sizeof r->params);
	cs__vec_init(&r->order, sizeof(int32_t));
	cs__vec_init(&r->ranks, sizeof(int32_t));
	cs__vec_init(&r->ranges, sizeof(struct cs_range));
	cs__vec_init(&r->kids, sizeof(uint32_t));
}

static void reader_free(struct reader *r)
{
	cs__jpull_free(&r->j);
	cs__vec_free(&r->order);
	cs__vec_free(&r->ranks);
	cs__vec_free(&r->ranges);
	cs__vec_free(&r->kids);
	free(r->algorithm);
	cs_schedule_free(r->s);
}

/* The ranks-dependent checks, and the header, once the text has ended. */
static enum cs_status finish(struct reader *r)
{
	r->depth = 1; /* the root frame, still as it closed */
	const struct frame *f = &r->f[0];
	const int64_t *v = f->v;
	static const char *const gone_as[] = {
		[R_FORMAT] = "format: expected \"compsched-schedule\"",
		[R_VERSION] = "version: missing",
		[R_ALGORITHM] = "algorithm: expected a non-empty string, got nothing",
		[R_RANKS] = "ranks: missing",
		[R_WIDTH] = "width: missing",
		[R_HEIGHT] = "height: missing",
		[R_PIXELS] = "pixels: missing",
	};
	for (int k = R_FORMAT; k <= R_PIXELS; k++) {
		if (r->header[k][0])
			return cs__fail(r->err, CS_EFORMAT, "%s", r->header[k]);
		if (!(f->seen & (1u << k)))
			return cs__fail(r->err, CS_EFORMAT, "%s", gone_as[k]);
	}
	const int64_t ranks = v[R_RANKS], width = v[R_WIDTH], height = v[R_HEIGHT];
	if (height > CS_MAX_PIXELS / width || v[R_PIXELS] != width * height)
		return cs__fail(r->err, CS_EFORMAT,
		                "pixels: %" PRId64 " is not width x height (%" PRId64 " x %" PRId64 ")",
		                v[R_PIXELS], width, height);
	const bool slice = f->seen & (1u << R_SLICE);
	if (slice) {
		if (r->header[R_SLICE][0])
			return cs__fail(r->err, CS_EFORMAT, "%s", r->header[R_SLICE]);
		if (v[R_SLICE] > ranks - 1)
			return cs__fail(r->err, CS_EFORMAT, "slice: %" PRId64 " is outside 0..%" PRId64,
			                v[R_SLICE], ranks - 1);
		if (r->header[R_DEPTH][0])
			return cs__fail(r->err, CS_EFORMAT, "%s", r->header[R_DEPTH]);
		if (!(f->seen & (1u << R_DEPTH)))
			return cs__fail(r->err, CS_EFORMAT, "depth: missing");
		if (v[R_DEPTH] > ranks - 1)
			return cs__fail(r->err, CS_EFORMAT, "depth: %" PRId64 " is outside 0..%" PRId64,
			                v[R_DEPTH], ranks - 1);
		if (f->seen & (3u << R_ORDER))
			return cs__fail(r->err, CS_EFORMAT,
			                "%s: a slice has no order and no tree (its depth stands for them)",
			                f->seen & (1u << R_ORDER) ? "order" : "tree");
	} else {
		if (!(f->seen & (1u << R_ORDER)))
			return cs__fail(r->err, CS_EFORMAT, "order: missing");
		const int32_t *o = r->order.data;
		for (size_t i = 0; i < r->order.len && i < (size_t)ranks; i++)
			if (o[i] >= ranks)
				return cs__fail(r->err, CS_EFORMAT, "order[%zu]: %d is outside 0..%" PRId64, i,
				                (int)o[i], ranks - 1);
		if (r->order.len > (size_t)ranks)
			return cs__fail(r->err, CS_EFORMAT, "order: more than %" PRId64 " entries", ranks);
		if (r->order.len < (size_t)ranks)
			return cs__fail(r->err, CS_EFORMAT, "order: %zu entries, expected %" PRId64,
			                r->order.len, ranks);
	}
	if (!(f->seen & (1u << R_STAGES)))
		return cs__fail(r->err, CS_EFORMAT, "stages: missing");
	if (!slice && !(f->seen & (1u << R_TREE)))
		return cs__fail(r->err, CS_EFORMAT, "tree: missing");
	if (!(f->seen & (1u << R_FINAL)))
		return cs__fail(r->err, CS_EFORMAT, "final: missing");
	const struct cs_parameters *p = &r->params;
	if (p->nk) {
		/* the factors are the schedule's rounds: they multiply to N, and a
		 * rule named gives them */
		int64_t prod = 1;
		for (size_t i = 0; i < p->nk && prod <= ranks; i++)
			prod *= p->k[i];
		if (prod != ranks)
			return cs__fail(r->err, CS_EFORMAT,
			                "parameters.k: the factors multiply to %s%" PRId64 ", not N = %" PRId64,
			                prod > ranks ? "more than " : "", prod, ranks);
		int32_t want[CS_RADIX_K_MAX_FACTORS];
		size_t nw = p->k_target ? cs_radix_k_factors((int32_t)ranks, p->k_target, p->k_rule, want)
		                        : p->nk;
		if (p->k_target && (nw != p->nk || memcmp(want, p->k, nw * sizeof *want) != 0))
			return cs__fail(r->err, CS_EFORMAT,
			                "parameters.k: not the factors %s gives for N = %" PRId64
			                " near %d",
			                cs_k_rule_name(p->k_rule), ranks, (int)p->k_target);
	}
	r->s->params = r->params;
	if (!cs__set_header(r->s, r->algorithm, (int32_t)ranks, width, height,
	                    slice ? NULL : r->order.data, slice ? (int32_t)v[R_SLICE] : -1,
	                    slice ? (int32_t)v[R_DEPTH] : 0))
		return cs__fail(r->err, CS_ENOMEM, "out of memory reading JSON");
	return cs__finish(r->s, r->err);
}

/* Parse, finish and validate; the schedule in *out; what r holds freed
 * either way. */
static enum cs_status run(struct reader *r, cs_schedule **out)
{
	enum cs_status st = parse(r);
	if (st == CS_OK)
		st = finish(r);
	if (st == CS_OK)
		st = cs_schedule_validate(r->s, r->err);
	if (st == CS_OK) {
		*out = r->s;
		r->s = NULL;
	}
	reader_free(r);
	return st;
}

/* The reader is some 60 KiB (its frames): on the heap, not a caller's stack. */
static struct reader *reader_new(struct cs_err *err)
{
	struct reader *r = malloc(sizeof *r);
	if (!r) {
		cs__fail(err, CS_ENOMEM, "out of memory reading JSON");
		return NULL;
	}
	reader_init(r, err);
	return r;
}

enum cs_status cs_schedule_from_json(const char *text, size_t length, cs_schedule **out,
                                     struct cs_err *err)
{
	*out = NULL;
	struct reader *r = reader_new(err);
	if (!r)
		return CS_ENOMEM;
	cs__jpull_text(&r->j, text, length, err);
	enum cs_status st = run(r, out);
	free(r);
	return st;
}

enum cs_status cs_schedule_read_json(FILE *in, cs_schedule **out, struct cs_err *err)
{
	*out = NULL;
	struct reader *r = reader_new(err);
	if (!r)
		return CS_ENOMEM;
	enum cs_status st;
	if (!cs__jpull_stream(&r->j, in, err)) {
		reader_free(r);
		st = cs__fail(err, CS_ENOMEM, "out of memory reading JSON");
	} else {
		st = run(r, out);
	}
	free(r);
	return st;
}

enum cs_status cs_schedule_load(const char *path, cs_schedule **out, struct cs_err *err)
{
	*out = NULL;
	bool std = strcmp(path, "-") == 0;
	FILE *f = std ? stdin : fopen(path, "rb");
	if (!f)
		return cs__fail(err, CS_EIO, "cannot open %s: %s", path, strerror(errno));
	enum cs_status st = cs_schedule_read_json(f, out, err);
	if (!std)
		fclose(f);
	if (st != CS_OK && err && !std) {
		char tmp[CS_ERR_MSG_SIZE];
		if (st == CS_EIO && strncmp(err->msg, "cannot read: ", 13) == 0)
			snprintf(tmp, sizeof tmp, "cannot read %.200s: %.290s", path, err->msg + 13);
		else
			snprintf(tmp, sizeof tmp, "%.200s: %.300s", path, err->msg);
		memcpy(err->msg, tmp, sizeof tmp);
	}
	return st;
}
