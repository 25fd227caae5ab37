/* Schedule JSON, the writer (json_read.c reads).  It streams with stdio: a
 * 65536-rank schedule has millions of records, and building a cJSON tree
 * for it first would cost gigabytes.  The layout is fixed, one record per
 * line, so output is deterministic and diffs read well.  Strings are escaped
 * here (RFC 8259, section 7): the library links no JSON library for the few
 * names it writes. */
#include <errno.h>
#include <inttypes.h>
#include <stdlib.h>
#include <string.h>

#include <compsched/json.h>

#include "internal.h"

/* CS_EINVALID when the tree is deeper than a valid one can be. */
static enum cs_status write_tree(const cs_schedule *s, FILE *out)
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
		return CS_ENOMEM;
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
				return CS_EINVALID;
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
	return CS_OK;
}

static void put_double(FILE *out, const char *key, double d)
{
	fprintf(out, ", \"%s\": ", key);
	cs__json_double(out, d);
}

static void put_factors(FILE *out, const char *key, const int32_t *k, size_t nk)
{
	fprintf(out, "\"%s\": [", key);
	for (size_t i = 0; i < nk; i++)
		fprintf(out, "%s%d", i ? ", " : "", (int)k[i]);
	fputc(']', out);
}

static void put_string(FILE *out, const char *prefix, const char *v)
{
	fputs(prefix, out);
	cs__json_string(out, v);
}

/* The "parameters" line, when there is anything to say. */
static void write_parameters(const struct cs_parameters *p, FILE *out)
{
	if (p->nk == 0 && !p->chosen)
		return;
	fputs("  \"parameters\": {", out);
	const char *sep = "";
	if (p->nk) {
		put_factors(out, "k", p->k, p->nk);
		if (p->k_target)
			fprintf(out, ", \"k_rule\": \"%s\", \"k_target\": %d", cs_k_rule_name(p->k_rule),
			        (int)p->k_target);
		sep = ", ";
	}
	if (p->chosen) {
		put_string(out, sep, "auto");
		put_string(out, ": {\"by\": ", p->by);
		if (p->platform[0]) {
			put_string(out, ", \"platform\": ", p->platform);
			put_string(out, ", \"engine\": ", p->engine);
		}
		put_double(out, "latency", p->latency);
		put_double(out, "bandwidth", p->bandwidth);
		put_double(out, "blend_rate", p->blend_rate);
		put_double(out, "bytes_per_pixel", p->bytes_per_pixel);
		put_double(out, "time", p->time);
		if (p->runner_up[0]) {
			put_string(out, ", \"runner_up\": ", p->runner_up);
			if (p->runner_up_nk) {
				fputs(", ", out);
				put_factors(out, "runner_up_k", p->runner_up_k, p->runner_up_nk);
			}
			put_double(out, "runner_up_time", p->runner_up_time);
		}
		fputc('}', out);
	}
	fputs("},\n", out);
}

enum cs_status cs_schedule_write_json(const cs_schedule *s, FILE *out, struct cs_err *err)
{
	fputs("{\n  \"format\": \"compsched-schedule\",\n  \"version\": 1,\n", out);
	put_string(out, "  \"algorithm\": ", s->algorithm);
	fprintf(out,
	        ",\n  \"ranks\": %d,\n  \"width\": %" PRId64 ",\n  \"height\": %" PRId64
	        ",\n  \"pixels\": %" PRId64 ",\n",
	        (int)s->nranks, s->width, s->height, s->pixels);
	write_parameters(&s->params, out);
	if (s->slice >= 0) {
		/* a slice: its rank and depth stand for the order; no tree */
		fprintf(out, "  \"slice\": %d,\n  \"depth\": %d,\n  \"stages\": [", (int)s->slice,
		        (int)s->depth);
	} else {
		fputs("  \"order\": [", out);
		for (int32_t i = 0; i < s->nranks; i++)
			fprintf(out, "%s%d", i ? ", " : "", (int)s->order[i]);
		fputs("],\n  \"tree\": ", out);
		const enum cs_status st = write_tree(s, out);
		if (st == CS_ENOMEM)
			return cs__fail(err, CS_ENOMEM, "out of memory writing the tree");
		if (st != CS_OK)
			return cs__fail(err, CS_EINVALID, "tree: deeper than its %d stages allow",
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
