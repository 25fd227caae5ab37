/* Schedule JSON.  Reading uses cJSON.  Writing streams with stdio: a
 * 65536-rank schedule has millions of records, and building a cJSON tree
 * for it first would cost gigabytes; cJSON still escapes the one free-form
 * string (the algorithm name).  The layout is fixed, one record per line, so
 * output is deterministic and diffs read well. */
#include <errno.h>
#include <stdarg.h>
#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include <compsched/json.h>

#include "internal.h"

/* ---- writer ---------------------------------------------------------- */

/* False when the tree is deeper than a valid one can be. */
static bool write_tree(const cs_schedule *s, FILE *out)
{
	size_t nn;
	uint32_t root;
	const struct cs_tree_node *t = cs_schedule_tree(s, &nn, &root);
	struct frame {
		uint32_t node, next;
	};
	/* depth is bounded by the stage count + 1 (stages fall towards leaves) */
	const size_t cap = (size_t)s->nstages + 2;
	struct frame *stack = malloc(cap * sizeof *stack);
	if (!stack)
		return false;
	size_t depth = 0;
	stack[depth++] = (struct frame){root, 0};
	bool first = true;
	while (depth > 0) {
		struct frame *f = &stack[depth - 1];
		const struct cs_tree_node *x = &t[f->node];
		if (f->next == 0) {
			if (!first)
				fprintf(out, "%*s", (int)(2 * depth), "");
			first = false;
			if (x->group < 0) {
				fprintf(out, "{\"rank\": %d}", (int)x->rank);
				depth--;
				goto sibling;
			}
			fprintf(out, "{\"stage\": %d, \"group\": %d, \"children\": [", (int)x->stage,
			        (int)x->group);
			bool flat = true;
			for (uint32_t c = 0; c < x->nchildren; c++)
				flat = flat && t[x->children[c]].group < 0;
			if (flat) {
				for (uint32_t c = 0; c < x->nchildren; c++)
					fprintf(out, "%s{\"rank\": %d}", c ? ", " : "", (int)t[x->children[c]].rank);
				fputs("]}", out);
				depth--;
				goto sibling;
			}
			fputs("\n", out);
		}
		if (f->next < x->nchildren) {
			if (depth == cap) {
				free(stack);
				return false;
			}
			stack[depth++] = (struct frame){x->children[f->next++], 0};
			continue;
		}
		fprintf(out, "\n%*s]}", (int)(2 * depth), "");
		depth--;
	sibling:
		if (depth > 0) {
			const struct frame *p = &stack[depth - 1];
			if (p->next < t[p->node].nchildren)
				fputs(",\n", out);
		}
	}
	free(stack);
	return true;
}

enum cs_status cs_schedule_write_json(const cs_schedule *s, FILE *out, struct cs_err *err)
{
	cJSON *name = cJSON_CreateString(s->algorithm);
	char *quoted = name ? cJSON_PrintUnformatted(name) : NULL;
	cJSON_Delete(name);
	if (!quoted)
		return cs__fail(err, CS_ENOMEM, "out of memory writing JSON");
	fprintf(out,
	        "{\n  \"format\": \"compsched-schedule\",\n  \"version\": 1,\n"
	        "  \"algorithm\": %s,\n  \"ranks\": %d,\n  \"width\": %" PRId64
	        ",\n  \"height\": %" PRId64 ",\n  \"pixels\": %" PRId64 ",\n",
	        quoted, (int)s->nranks, s->width, s->height, s->pixels);
	free(quoted);
	if (s->slice >= 0) {
		/* a slice: its rank and depth stand for the order; no tree */
		fprintf(out, "  \"slice\": %d,\n  \"depth\": %d,\n  \"stages\": [", (int)s->slice,
		        (int)s->depth);
	} else {
		fputs("  \"order\": [", out);
		for (int32_t i = 0; i < s->nranks; i++)
			fprintf(out, "%s%d", i ? ", " : "", (int)s->order[i]);
		fputs("],\n  \"tree\": ", out);
		if (!write_tree(s, out))
			return cs__fail(err, CS_EINVALID,
			                "tree: deeper than its %d stages allow, or out of memory",
			                (int)s->nstages);
		fputs(",\n  \"stages\": [", out);
	}
	for (int32_t st = 1; st <= s->nstages; st++) {
		size_t ng, nm, nb;
		const struct cs_group *g = cs_schedule_groups(s, st, &ng);
		const struct cs_message *m = cs_schedule_messages(s, st, &nm);
		const struct cs_blend *b = cs_schedule_blends(s, st, &nb);
		fprintf(out, "%s\n    {\n      \"stage\": %d,\n      \"groups\": [", st > 1 ? "," : "",
		        (int)st);
		for (size_t i = 0; i < ng; i++) {
			fprintf(out, "%s\n        {\"order\": [", i ? "," : "");
			for (uint32_t j = 0; j < g[i].size; j++)
				fprintf(out, "%s%d", j ? ", " : "", (int)g[i].ranks[j]);
			fputs("], \"ranges\": [", out);
			for (uint32_t j = 0; j < g[i].size; j++)
				fprintf(out, "%s[%" PRId64 ", %" PRId64 "]", j ? ", " : "", g[i].ranges[j].begin,
				        g[i].ranges[j].end);
			fputs("]}", out);
		}
		fputs(ng ? "\n      ],\n      \"messages\": [" : "],\n      \"messages\": [", out);
		for (size_t i = 0; i < nm; i++)
			fprintf(out,
			        "%s\n        {\"src\": %d, \"dst\": %d, \"begin\": %" PRId64
			        ", \"end\": %" PRId64 "}",
			        i ? "," : "", (int)m[i].src, (int)m[i].dst, m[i].begin, m[i].end);
		fputs(nm ? "\n      ],\n      \"blends\": [" : "],\n      \"blends\": [", out);
		for (size_t i = 0; i < nb; i++) {
			fprintf(out,
			        "%s\n        {\"rank\": %d, \"begin\": %" PRId64 ", \"end\": %" PRId64
			        ", \"sources\": [",
			        i ? "," : "", (int)b[i].rank, b[i].begin, b[i].end);
			for (uint32_t j = 0; j < b[i].nsources; j++)
				fprintf(out, "%s%d", j ? ", " : "", (int)b[i].sources[j]);
			fputs("]}", out);
		}
		fputs(nb ? "\n      ]\n    }" : "]\n    }", out);
	}
	fputs(s->nstages ? "\n  ],\n  \"final\": [" : "],\n  \"final\": [", out);
	size_t nf;
	const struct cs_piece *f = cs_schedule_final(s, &nf);
	for (size_t i = 0; i < nf; i++)
		fprintf(out, "%s\n    {\"rank\": %d, \"begin\": %" PRId64 ", \"end\": %" PRId64 "}",
		        i ? "," : "", (int)f[i].rank, f[i].begin, f[i].end);
	fputs(nf ? "\n  ]\n}\n" : "]\n}\n", out);
	if (fflush(out) != 0 || ferror(out))
		return cs__fail(err, CS_EIO, "writing JSON: %s", strerror(errno));
	return CS_OK;
}

enum cs_status cs_schedule_to_json(const cs_schedule *s, char **text, size_t *length,
                                   struct cs_err *err)
{
	*text = NULL;
	char *buf = NULL;
	size_t len = 0;
	FILE *f = open_memstream(&buf, &len);
	if (!f)
		return cs__fail(err, CS_ENOMEM, "out of memory writing JSON");
	enum cs_status st = cs_schedule_write_json(s, f, err);
	if (fclose(f) != 0 && st == CS_OK)
		st = cs__fail(err, CS_ENOMEM, "out of memory writing JSON");
	if (st != CS_OK) {
		free(buf);
		return st;
	}
	*text = buf;
	if (length)
		*length = len;
	return CS_OK;
}

/* ---- reader ---------------------------------------------------------- */

struct reader {
	struct cs_err *err;
	cs_schedule *s;
	char path[256];
};

static const char *type_name(const cJSON *x)
{
	if (!x)
		return "nothing";
	if (cJSON_IsNumber(x))
		return "a number";
	if (cJSON_IsString(x))
		return "a string";
	if (cJSON_IsArray(x))
		return "an array";
	if (cJSON_IsObject(x))
		return "an object";
	if (cJSON_IsBool(x))
		return "a boolean";
	if (cJSON_IsNull(x))
		return "null";
	return "an unknown value";
}

static enum cs_status bad(struct reader *r, const char *fmt, ...) CS_PRINTF(2, 3);
static enum cs_status bad(struct reader *r, const char *fmt, ...)
{
	char detail[256];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(detail, sizeof detail, fmt, ap);
	va_end(ap);
	return cs__fail(r->err, CS_EFORMAT, "%s%s", r->path, detail);
}

/* r->path is the JSON path of the value being read; these helpers extend it
 * for the duration of one field. */
static size_t push(struct reader *r, const char *fmt, ...) CS_PRINTF(2, 3);
static size_t push(struct reader *r, const char *fmt, ...)
{
	size_t len = strlen(r->path);
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(r->path + len, sizeof r->path - len, fmt, ap);
	va_end(ap);
	return len;
}
static void pop(struct reader *r, size_t len) { r->path[len] = '\0'; }

static enum cs_status as_int(struct reader *r, const cJSON *x, int64_t min, int64_t max,
                             int64_t *out)
{
	if (!x)
		return bad(r, ": missing");
	if (!cJSON_IsNumber(x))
		return bad(r, ": expected an integer, got %s", type_name(x));
	double d = x->valuedouble;
	if (!isfinite(d) || d != floor(d))
		return bad(r, ": %g is not an integer", d);
	if (d < (double)min || d > (double)max)
		return bad(r, ": %.17g is outside %" PRId64 "..%" PRId64, d, min, max);
	*out = (int64_t)d;
	return CS_OK;
}

static enum cs_status field_int(struct reader *r, const cJSON *obj, const char *key, int64_t min,
                                int64_t max, int64_t *out)
{
	size_t mark = push(r, "%s%s", r->path[0] ? "." : "", key);
	enum cs_status st = as_int(r, cJSON_GetObjectItemCaseSensitive(obj, key), min, max, out);
	pop(r, mark);
	return st;
}

static const cJSON *field(struct reader *r, const cJSON *obj, const char *key, bool array,
                          enum cs_status *st)
{
	const cJSON *x = cJSON_GetObjectItemCaseSensitive(obj, key);
	if (!x || (array ? !cJSON_IsArray(x) : !cJSON_IsObject(x))) {
		size_t mark = push(r, "%s%s", r->path[0] ? "." : "", key);
		*st = x ? bad(r, ": expected %s, got %s", array ? "an array" : "an object", type_name(x))
		        : bad(r, ": missing");
		pop(r, mark);
		return NULL;
	}
	return x;
}

static enum cs_status int_array(struct reader *r, const cJSON *arr, int64_t min, int64_t max,
                                int32_t *out, size_t expect)
{
	size_t i = 0;
	const cJSON *x;
	cJSON_ArrayForEach(x, arr)
	{
		if (i >= expect)
			return bad(r, ": more than %zu entries", expect);
		size_t mark = push(r, "[%zu]", i);
		int64_t v;
		enum cs_status st = as_int(r, x, min, max, &v);
		pop(r, mark);
		if (st != CS_OK)
			return st;
		out[i++] = (int32_t)v;
	}
	if (i != expect)
		return bad(r, ": %zu entries, expected %zu", i, expect);
	return CS_OK;
}

static enum cs_status read_tree(struct reader *r, const cJSON *x, int depth, uint32_t *out)
{
	if (!cJSON_IsObject(x))
		return bad(r, ": expected an object, got %s", type_name(x));
	if (depth > 256)
		return bad(r, ": the tree is nested too deep");
	const int64_t maxr = CS_MAX_RANKS - 1;
	if (cJSON_GetObjectItemCaseSensitive(x, "rank")) {
		int64_t rank;
		enum cs_status st = field_int(r, x, "rank", 0, maxr, &rank);
		if (st != CS_OK)
			return st;
		*out = cs__add_leaf(r->s, (int32_t)rank);
		return CS_OK;
	}
	int64_t stage, group;
	enum cs_status st;
	if ((st = field_int(r, x, "stage", 1, INT32_MAX, &stage)) != CS_OK ||
	    (st = field_int(r, x, "group", 0, INT32_MAX, &group)) != CS_OK)
		return st;
	const cJSON *kids = field(r, x, "children", true, &st);
	if (!kids)
		return st;
	int n = cJSON_GetArraySize(kids);
	uint32_t *idx = malloc(((size_t)n + 1) * sizeof *idx);
	if (!idx)
		return cs__fail(r->err, CS_ENOMEM, "out of memory reading JSON");
	int i = 0;
	const cJSON *c;
	cJSON_ArrayForEach(c, kids)
	{
		size_t mark = push(r, ".children[%d]", i);
		st = read_tree(r, c, depth + 1, &idx[i]);
		pop(r, mark);
		if (st != CS_OK) {
			free(idx);
			return st;
		}
		i++;
	}
	*out = cs__add_node(r->s, (int32_t)stage, (int32_t)group, (uint32_t)n, idx);
	free(idx);
	return CS_OK;
}

static enum cs_status read_range_pair(struct reader *r, const cJSON *x, struct cs_range *out)
{
	if (!cJSON_IsArray(x) || cJSON_GetArraySize(x) != 2)
		return bad(r, ": expected [begin, end], got %s", type_name(x));
	int64_t v[2];
	for (int k = 0; k < 2; k++) {
		size_t mark = push(r, "[%d]", k);
		enum cs_status st = as_int(r, cJSON_GetArrayItem(x, k), 0, CS_MAX_PIXELS, &v[k]);
		pop(r, mark);
		if (st != CS_OK)
			return st;
	}
	*out = (struct cs_range){v[0], v[1]};
	return CS_OK;
}

static enum cs_status read_stage(struct reader *r, const cJSON *x, int32_t stage)
{
	if (!cJSON_IsObject(x))
		return bad(r, ": expected an object, got %s", type_name(x));
	int64_t num;
	enum cs_status st = field_int(r, x, "stage", INT32_MIN, INT32_MAX, &num);
	if (st != CS_OK)
		return st;
	if (num != stage)
		return bad(r, ".stage: %" PRId64 ", expected %d (stages count from 1 in order)", num,
		           (int)stage);
	const cJSON *groups = field(r, x, "groups", true, &st), *msgs, *blends;
	if (!groups || !(msgs = field(r, x, "messages", true, &st)) ||
	    !(blends = field(r, x, "blends", true, &st)))
		return st;
	const int64_t maxr = CS_MAX_RANKS - 1;
	size_t i = 0;
	const cJSON *g;
	cJSON_ArrayForEach(g, groups)
	{
		size_t mark = push(r, ".groups[%zu]", i++);
		const cJSON *ord = NULL, *rng = NULL;
		if (!cJSON_IsObject(g))
			st = bad(r, ": expected an object, got %s", type_name(g));
		else if ((ord = field(r, g, "order", true, &st)) && (rng = field(r, g, "ranges", true, &st)) &&
		         cJSON_GetArraySize(ord) != cJSON_GetArraySize(rng))
			st = bad(r, ".ranges: %d entries for %d ranks in order", cJSON_GetArraySize(rng),
			         cJSON_GetArraySize(ord));
		if (st == CS_OK && ord && rng) {
			size_t n = (size_t)cJSON_GetArraySize(ord);
			int32_t *ranks = malloc((n + 1) * sizeof *ranks);
			struct cs_range *ranges = malloc((n + 1) * sizeof *ranges);
			if (!ranks || !ranges)
				st = cs__fail(r->err, CS_ENOMEM, "out of memory reading JSON");
			size_t m2 = push(r, ".order");
			if (st == CS_OK)
				st = int_array(r, ord, 0, maxr, ranks, n);
			pop(r, m2);
			size_t k = 0;
			const cJSON *e;
			cJSON_ArrayForEach(e, rng)
			{
				if (st != CS_OK)
					break;
				size_t m3 = push(r, ".ranges[%zu]", k);
				st = read_range_pair(r, e, &ranges[k++]);
				pop(r, m3);
			}
			if (st == CS_OK)
				cs__add_group(r->s, stage, (uint32_t)n, ranks, ranges);
			free(ranks);
			free(ranges);
		}
		pop(r, mark);
		if (st != CS_OK)
			return st;
	}
	i = 0;
	const cJSON *m;
	cJSON_ArrayForEach(m, msgs)
	{
		size_t mark = push(r, ".messages[%zu]", i++);
		int64_t src, dst, b, e;
		if (!cJSON_IsObject(m))
			st = bad(r, ": expected an object, got %s", type_name(m));
		else if ((st = field_int(r, m, "src", 0, maxr, &src)) == CS_OK &&
		         (st = field_int(r, m, "dst", 0, maxr, &dst)) == CS_OK &&
		         (st = field_int(r, m, "begin", 0, CS_MAX_PIXELS, &b)) == CS_OK &&
		         (st = field_int(r, m, "end", 0, CS_MAX_PIXELS, &e)) == CS_OK)
			cs__add_message(r->s, stage, (int32_t)src, (int32_t)dst, b, e);
		pop(r, mark);
		if (st != CS_OK)
			return st;
	}
	i = 0;
	const cJSON *b;
	cJSON_ArrayForEach(b, blends)
	{
		size_t mark = push(r, ".blends[%zu]", i++);
		int64_t rank, beg, end;
		const cJSON *srcs = NULL;
		if (!cJSON_IsObject(b))
			st = bad(r, ": expected an object, got %s", type_name(b));
		else if ((st = field_int(r, b, "rank", 0, maxr, &rank)) == CS_OK &&
		         (st = field_int(r, b, "begin", 0, CS_MAX_PIXELS, &beg)) == CS_OK &&
		         (st = field_int(r, b, "end", 0, CS_MAX_PIXELS, &end)) == CS_OK &&
		         (srcs = field(r, b, "sources", true, &st)) != NULL) {
			size_t n = (size_t)cJSON_GetArraySize(srcs);
			int32_t *v = malloc((n + 1) * sizeof *v);
			if (!v)
				st = cs__fail(r->err, CS_ENOMEM, "out of memory reading JSON");
			size_t m2 = push(r, ".sources");
			if (st == CS_OK)
				st = int_array(r, srcs, 0, maxr, v, n);
			pop(r, m2);
			if (st == CS_OK)
				cs__add_blend(r->s, stage, (int32_t)rank, beg, end, (uint32_t)n, v);
			free(v);
		}
		pop(r, mark);
		if (st != CS_OK)
			return st;
	}
	return CS_OK;
}

static enum cs_status read_schedule(struct reader *r, const cJSON *root)
{
	if (!cJSON_IsObject(root))
		return bad(r, "the document: expected an object, got %s", type_name(root));
	const cJSON *fmt = cJSON_GetObjectItemCaseSensitive(root, "format");
	if (!cJSON_IsString(fmt) || strcmp(fmt->valuestring, "compsched-schedule") != 0)
		return bad(r, "format: expected \"compsched-schedule\"");
	int64_t version, ranks, width, height, pixels;
	enum cs_status st;
	if ((st = field_int(r, root, "version", INT32_MIN, INT32_MAX, &version)) != CS_OK)
		return st;
	if (version != 1)
		return bad(r, "version: %" PRId64 " is not supported (this build reads version 1)",
		           version);
	const cJSON *alg = cJSON_GetObjectItemCaseSensitive(root, "algorithm");
	if (!cJSON_IsString(alg) || alg->valuestring[0] == '\0')
		return bad(r, "algorithm: expected a non-empty string, got %s", type_name(alg));
	if ((st = field_int(r, root, "ranks", 1, CS_MAX_RANKS, &ranks)) != CS_OK ||
	    (st = field_int(r, root, "width", 1, CS_MAX_PIXELS, &width)) != CS_OK ||
	    (st = field_int(r, root, "height", 1, CS_MAX_PIXELS, &height)) != CS_OK ||
	    (st = field_int(r, root, "pixels", 1, CS_MAX_PIXELS, &pixels)) != CS_OK)
		return st;
	if (height > CS_MAX_PIXELS / width || pixels != width * height)
		return bad(r, "pixels: %" PRId64 " is not width x height (%" PRId64 " x %" PRId64 ")",
		           pixels, width, height);
	const cJSON *slice = cJSON_GetObjectItemCaseSensitive(root, "slice");
	int64_t slice_rank = -1, depth = -1;
	if (slice) {
		if ((st = field_int(r, root, "slice", 0, ranks - 1, &slice_rank)) != CS_OK ||
		    (st = field_int(r, root, "depth", 0, ranks - 1, &depth)) != CS_OK)
			return st;
		if (cJSON_GetObjectItemCaseSensitive(root, "order") ||
		    cJSON_GetObjectItemCaseSensitive(root, "tree"))
			return bad(r, "%s: a slice has no order and no tree (its depth stands for them)",
			           cJSON_GetObjectItemCaseSensitive(root, "order") ? "order" : "tree");
		r->s = cs__slice_new(alg->valuestring, (int32_t)ranks, width, height,
		                     (int32_t)slice_rank, (int32_t)depth);
		if (!r->s)
			return cs__fail(r->err, CS_ENOMEM, "out of memory reading JSON");
	}
	size_t mark;
	if (!slice) {
		const cJSON *order = field(r, root, "order", true, &st);
		if (!order)
			return st;
		int32_t *ord = malloc((size_t)ranks * sizeof *ord);
		if (!ord)
			return cs__fail(r->err, CS_ENOMEM, "out of memory reading JSON");
		mark = push(r, "order");
		st = int_array(r, order, 0, ranks - 1, ord, (size_t)ranks);
		pop(r, mark);
		if (st == CS_OK) {
			r->s = cs__schedule_new(alg->valuestring, (int32_t)ranks, width, height, ord);
			if (!r->s)
				st = cs__fail(r->err, CS_ENOMEM, "out of memory reading JSON");
		}
		free(ord);
		if (st != CS_OK)
			return st;
	}
	const cJSON *stages = field(r, root, "stages", true, &st), *tree = NULL, *final;
	if (!stages || (!slice && !(tree = field(r, root, "tree", false, &st))) ||
	    !(final = field(r, root, "final", true, &st)))
		return st;
	cs__set_stages(r->s, cJSON_GetArraySize(stages));
	int32_t i = 0;
	const cJSON *x;
	cJSON_ArrayForEach(x, stages)
	{
		mark = push(r, "stages[%d]", (int)i);
		st = read_stage(r, x, i + 1);
		pop(r, mark);
		if (st != CS_OK)
			return st;
		i++;
	}
	if (tree) {
		mark = push(r, "tree");
		uint32_t rootnode;
		st = read_tree(r, tree, 0, &rootnode);
		pop(r, mark);
		if (st != CS_OK)
			return st;
		r->s->root = rootnode;
	}
	size_t k = 0;
	cJSON_ArrayForEach(x, final)
	{
		mark = push(r, "final[%zu]", k++);
		int64_t rank, b, e;
		if (!cJSON_IsObject(x))
			st = bad(r, ": expected an object, got %s", type_name(x));
		else if ((st = field_int(r, x, "rank", 0, CS_MAX_RANKS - 1, &rank)) == CS_OK &&
		         (st = field_int(r, x, "begin", 0, CS_MAX_PIXELS, &b)) == CS_OK &&
		         (st = field_int(r, x, "end", 0, CS_MAX_PIXELS, &e)) == CS_OK)
			cs__add_final(r->s, (int32_t)rank, b, e);
		pop(r, mark);
		if (st != CS_OK)
			return st;
	}
	return cs__finish(r->s, r->err);
}

static void locate(const char *text, const char *at, int *line, int *col)
{
	*line = 1;
	*col = 1;
	for (const char *p = text; p < at; p++) {
		if (*p == '\n') {
			(*line)++;
			*col = 1;
		} else {
			(*col)++;
		}
	}
}

enum cs_status cs_schedule_from_json(const char *text, size_t length, cs_schedule **out,
                                     struct cs_err *err)
{
	*out = NULL;
	size_t skip = 0;
	while (skip < length && strchr(" \t\r\n", text[skip]) && text[skip])
		skip++;
	if (skip == length)
		return cs__fail(err, CS_EPARSE, "malformed JSON: the input is empty");
	const char *end = NULL;
	cJSON *root = cJSON_ParseWithLengthOpts(text, length, &end, false);
	if (!root) {
		int line, col;
		const char *at = end ? end : text + length;
		if (at > text + length)
			at = text + length;
		locate(text, at, &line, &col);
		/* nothing but blanks after the error: the text was cut short */
		const char *rest = at;
		while (rest < text + length && *rest && strchr(" \t\r\n", *rest))
			rest++;
		return cs__fail(err, CS_EPARSE, "malformed JSON at line %d, column %d%s", line, col,
		                rest >= text + length || !*rest ? " (the input ends too early)" : "");
	}
	const char *tail = end;
	while (tail < text + length && *tail && strchr(" \t\r\n", *tail))
		tail++;
	if (tail < text + length && *tail) {
		int line, col;
		locate(text, tail, &line, &col);
		cJSON_Delete(root);
		return cs__fail(err, CS_EPARSE, "malformed JSON: text after the document at line %d, column %d",
		                line, col);
	}
	struct reader r = {.err = err};
	enum cs_status st = read_schedule(&r, root);
	cJSON_Delete(root);
	if (st == CS_OK)
		st = cs_schedule_validate(r.s, err);
	if (st != CS_OK) {
		cs_schedule_free(r.s);
		return st;
	}
	*out = r.s;
	return CS_OK;
}

enum cs_status cs_schedule_load(const char *path, cs_schedule **out, struct cs_err *err)
{
	*out = NULL;
	bool std = strcmp(path, "-") == 0;
	FILE *f = std ? stdin : fopen(path, "rb");
	if (!f)
		return cs__fail(err, CS_EIO, "cannot open %s: %s", path, strerror(errno));
	char *buf;
	size_t len;
	enum cs_status st = cs__read_stream(f, path, 0, &buf, &len, err);
	if (!std)
		fclose(f);
	if (st == CS_OK) {
		st = cs_schedule_from_json(buf, len, out, err);
		if (st != CS_OK && err && path && !std) {
			char tmp[CS_ERR_MSG_SIZE];
			snprintf(tmp, sizeof tmp, "%.200s: %.300s", path, err->msg);
			memcpy(err->msg, tmp, sizeof tmp);
		}
	}
	free(buf);
	return st;
}
