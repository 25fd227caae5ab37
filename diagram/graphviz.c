/* Diagrams through Graphviz: the only file that includes cgraph and gvc.
 *
 * The tree follows the paper's Figures 1-3: leaves (ranks) in visibility
 * order along the bottom, each group above its children, labelled with its
 * stage and its ranks in assignment order (the order in which Algorithm 2
 * hands out image pieces).  The communication matrices are HTML-like table
 * labels, one per stage, which gvc renders like any node: row = sender,
 * column = receiver, shade = pixels sent as a fraction of the image. */
#include <graphviz/cgraph.h>
#include <graphviz/gvc.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <compsched/diagram.h>

#include "core.h"

enum cs_status cs_diagram_format_parse(const char *name, enum cs_diagram_format *out,
                                       struct cs_err *err)
{
	static const char *names[] = {"dot", "svg", "png"};
	for (int i = 0; name && i < 3; i++)
		if (strcmp(name, names[i]) == 0) {
			*out = (enum cs_diagram_format)i;
			return CS_OK;
		}
	return cs__fail(err, CS_EINVAL, "unknown diagram format '%s' (known: dot, svg, png)",
	                name ? name : "(null)");
}

/* A growable string for labels. */
struct buf {
	char *s;
	size_t n, cap;
	bool oom;
};

static void put(struct buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void put(struct buf *b, const char *fmt, ...)
{
	if (b->oom)
		return;
	for (;;) {
		va_list ap;
		va_start(ap, fmt);
		int k = vsnprintf(b->s ? b->s + b->n : NULL, b->s ? b->cap - b->n : 0, fmt, ap);
		va_end(ap);
		if (k < 0) {
			b->oom = true;
			return;
		}
		if (b->s && (size_t)k < b->cap - b->n) {
			b->n += (size_t)k;
			return;
		}
		size_t cap = b->cap ? b->cap : 256;
		while (cap < b->n + (size_t)k + 1)
			cap *= 2;
		char *s = realloc(b->s, cap);
		if (!s) {
			b->oom = true;
			return;
		}
		b->s = s;
		b->cap = cap;
	}
}

static void set(void *obj, char *name, const char *value)
{
	agsafeset(obj, name, (char *)value, "");
}

/* One gvc context for the process, made on first use and kept: Graphviz's
 * plugins hold process-wide state, and with Graphviz 2.42 (Debian 12) the
 * pango plugin reads freed memory when a context is made after another was
 * freed (seen under AddressSanitizer).  gvc is not thread-safe either way. */
static GVC_t *context(void)
{
	static GVC_t *gvc;
	if (!gvc)
		gvc = gvContext();
	return gvc;
}

/* Lay out and write g in the format; DOT is written before layout. */
static enum cs_status emit(Agraph_t *g, enum cs_diagram_format format, FILE *out,
                           struct cs_err *err)
{
	if (format == CS_DIAGRAM_DOT)
		return agwrite(g, out) == 0 ? CS_OK : cs__fail(err, CS_EIO, "cannot write DOT");
	GVC_t *gvc = context();
	if (!gvc)
		return cs__fail(err, CS_ENOMEM, "Graphviz: no context");
	enum cs_status st = CS_OK;
	if (gvLayout(gvc, g, "dot") != 0) {
		st = cs__fail(err, CS_EIO, "Graphviz: the dot layout failed");
	} else {
		const char *fmt = format == CS_DIAGRAM_SVG ? "svg" : "png";
		if (gvRender(gvc, g, fmt, out) != 0)
			st = cs__fail(err, CS_EDEPENDENCY,
			              "Graphviz cannot render %s here (is its plugin installed?)", fmt);
		gvFreeLayout(gvc, g);
	}
	if (!st && (fflush(out) != 0 || ferror(out)))
		st = cs__fail(err, CS_EIO, "write failed");
	return st;
}

static Agraph_t *new_graph(const char *name)
{
	/* Graphviz would print its own warnings on stderr; a tool prints one
	 * line of its own instead. */
	agseterr(AGMAX);
	/* gvContext() declares the default node label ("\N") for every graph
	 * opened after it, so the DOT text of a graph would depend on whether
	 * the process had drawn a picture before (Python draws both in one
	 * process): the context comes first, always. */
	(void)context();
	Agraph_t *g = agopen((char *)name, Agdirected, NULL);
	if (g) {
		agattr(g, AGRAPH, "fontname", "Helvetica");
		agattr(g, AGNODE, "fontname", "Helvetica");
		agattr(g, AGEDGE, "arrowhead", "none");
	}
	return g;
}

enum cs_status cs_draw_tree(const cs_schedule *s, enum cs_diagram_format format, FILE *out,
                            struct cs_err *err)
{
	if (cs_schedule_slice_rank(s) >= 0)
		return cs__fail(err, CS_EINVAL, "the schedule is rank %d's slice, which has no tree",
		                (int)cs_schedule_slice_rank(s));
	size_t nn;
	uint32_t root;
	const struct cs_tree_node *t = cs_schedule_tree(s, &nn, &root);
	Agraph_t *g = new_graph("compositing_tree");
	if (!g)
		return cs__fail(err, CS_ENOMEM, "out of memory");
	char title[256];
	snprintf(title, sizeof title, "%s, %d ranks", cs_schedule_algorithm(s), (int)cs_schedule_ranks(s));
	set(g, "label", title);
	set(g, "labelloc", "t");
	set(g, "ordering", "out"); /* children left to right, front first */
	Agraph_t *leaves = agsubg(g, "leaves", 1);
	set(leaves, "rank", "same");
	Agnode_t **node = calloc(nn ? nn : 1, sizeof *node);
	struct buf b = {0};
	enum cs_status st = CS_OK;
	if (!node) {
		agclose(g);
		return cs__fail(err, CS_ENOMEM, "out of memory");
	}
	for (size_t i = 0; i < nn; i++) {
		char name[48];
		b.n = 0;
		if (t[i].nchildren == 0) {
			snprintf(name, sizeof name, "r%d", (int)t[i].rank);
			node[i] = agnode(leaves, name, 1);
			put(&b, "%d", (int)t[i].rank);
			set(node[i], "shape", "box");
		} else {
			size_t ng;
			const struct cs_group *gr = cs_schedule_groups(s, t[i].stage, &ng);
			const struct cs_group *grp = &gr[t[i].group];
			snprintf(name, sizeof name, "s%dg%d", (int)t[i].stage, (int)t[i].group);
			node[i] = agnode(g, name, 1);
			put(&b, "stage %d\\n", (int)t[i].stage);
			for (uint32_t k = 0; k < grp->size; k++)
				put(&b, "%s%d", k ? " " : "", (int)grp->ranks[k]);
			set(node[i], "shape", "ellipse");
		}
		if (b.oom || !node[i]) {
			st = cs__fail(err, CS_ENOMEM, "out of memory");
			goto done;
		}
		set(node[i], "label", b.s);
	}
	for (size_t i = 0; i < nn; i++)
		for (uint32_t c = 0; c < t[i].nchildren; c++)
			if (!agedge(g, node[i], node[t[i].children[c]], NULL, 1)) {
				st = cs__fail(err, CS_ENOMEM, "out of memory");
				goto done;
			}
	st = emit(g, format, out, err);
done:
	free(b.s);
	free(node);
	agclose(g);
	return st;
}

/* White to dark blue by the fraction f in [0, 1] of the image. */
static void shade(double f, char out[8])
{
	f = f < 0 ? 0 : f > 1 ? 1 : f;
	int r = (int)(255 - 200 * f), gg = (int)(255 - 170 * f), bl = (int)(255 - 60 * f);
	snprintf(out, 8, "#%02x%02x%02x", r, gg, bl);
}

static void matrix_label(struct buf *b, const cs_schedule *s, int32_t stage, int64_t *cells)
{
	int32_t n = cs_schedule_ranks(s);
	double P = (double)cs_schedule_pixels(s);
	size_t nm;
	const struct cs_message *m = cs_schedule_messages(s, stage, &nm);
	memset(cells, 0, (size_t)n * (size_t)n * sizeof *cells);
	for (size_t i = 0; i < nm; i++)
		cells[(size_t)m[i].src * (size_t)n + (size_t)m[i].dst] += m[i].end - m[i].begin;
	bool text = n <= 16;
	put(b, "<TABLE BORDER=\"0\" CELLBORDER=\"1\" CELLSPACING=\"0\" CELLPADDING=\"%d\">",
	    text ? 4 : 2);
	put(b, "<TR><TD COLSPAN=\"%d\" BORDER=\"0\"><B>stage %d</B> (row sends to column)</TD></TR>",
	    (int)n + 1, (int)stage);
	put(b, "<TR><TD BORDER=\"0\"></TD>");
	for (int32_t d = 0; d < n; d++)
		put(b, "<TD BORDER=\"0\">%d</TD>", (int)d);
	put(b, "</TR>");
	for (int32_t r = 0; r < n; r++) {
		put(b, "<TR><TD BORDER=\"0\">%d</TD>", (int)r);
		for (int32_t d = 0; d < n; d++) {
			int64_t px = cells[(size_t)r * (size_t)n + (size_t)d];
			char col[8];
			shade((double)px / P * 2, col); /* half the image is the darkest */
			if (px && text)
				put(b, "<TD BGCOLOR=\"%s\">%.2f</TD>", col, (double)px / P);
			else
				put(b, "<TD BGCOLOR=\"%s\"> </TD>", px ? col : "#ffffff");
		}
		put(b, "</TR>");
	}
	put(b, "</TABLE>");
}

enum cs_status cs_draw_matrix(const cs_schedule *s, int32_t stage, enum cs_diagram_format format,
                              FILE *out, struct cs_err *err)
{
	int32_t n = cs_schedule_ranks(s), ns = cs_schedule_stages(s);
	if (n > CS_MATRIX_MAX_RANKS)
		return cs__fail(err, CS_ELIMIT, "a matrix of %d ranks has %lld cells; at most %d ranks",
		                (int)n, (long long)n * n, (int)CS_MATRIX_MAX_RANKS);
	if (stage < 0 || stage > ns)
		return cs__fail(err, CS_EINVAL, "stage %d outside 1..%d (0 for all)", (int)stage, (int)ns);
	if (ns == 0)
		return cs__fail(err, CS_EINVAL, "a schedule of one rank has no stage to draw");
	Agraph_t *g = new_graph("communication");
	int64_t *cells = malloc((size_t)n * (size_t)n * sizeof *cells);
	if (!g || !cells) {
		if (g)
			agclose(g);
		free(cells);
		return cs__fail(err, CS_ENOMEM, "out of memory");
	}
	char title[256];
	snprintf(title, sizeof title, "%s, %d ranks: pixels sent per stage, as a fraction of P",
	         cs_schedule_algorithm(s), (int)n);
	set(g, "label", title);
	set(g, "labelloc", "t");
	Agraph_t *row = agsubg(g, "stages", 1);
	set(row, "rank", "same");
	enum cs_status st = CS_OK;
	struct buf b = {0};
	for (int32_t i = stage ? stage : 1; i <= (stage ? stage : ns); i++) {
		char name[32];
		snprintf(name, sizeof name, "stage%d", (int)i);
		Agnode_t *v = agnode(row, name, 1);
		b.n = 0;
		matrix_label(&b, s, i, cells);
		char *html = b.oom ? NULL : agstrdup_html(g, b.s);
		if (!v || !html) {
			st = cs__fail(err, CS_ENOMEM, "out of memory");
			break;
		}
		set(v, "shape", "plaintext");
		agsafeset(v, "label", html, "");
		agstrfree(g, html);
	}
	if (!st)
		st = emit(g, format, out, err);
	free(b.s);
	free(cells);
	agclose(g);
	return st;
}
