/* A schedule's traffic for one scene (compsched/traffic.h): the layout of
 * its links and blend records, their TSV form and its reader.  The counts
 * come from the simulator's pass (simulate.c, cs_traffic_compute).
 *
 * A link is what programs.c times as one message: the messages of a stage
 * from one sender to one receiver, consecutive in the sender's program.
 * Its size on the wire is kernel.h's cs__wire_bytes, the definition
 * mpi/compositor.c sends by, so the three cannot drift. */
#include <errno.h>
#include <inttypes.h>
#include <stdlib.h>
#include <string.h>

#include "core.h"
#include "traffic.h"

void cs_traffic_free(cs_traffic *t)
{
	if (!t)
		return;
	free(t->order);
	free(t->link);
	free(t->blend);
	free(t->blend_runs);
	free(t->link_off);
	free(t->blend_off);
	free(t->msg_off);
	free(t->msg_link);
	free(t->open);
	free(t->cont);
	free(t->own_open);
	free(t);
}

enum cs_status cs__traffic_layout(const cs_schedule *s, size_t bpp, bool counting, cs_traffic **out,
                                  struct cs_err *err)
{
	*out = NULL;
	cs_traffic *t = calloc(1, sizeof *t);
	if (!t)
		return cs__fail(err, CS_ENOMEM, "out of memory");
	t->ranks = cs_schedule_ranks(s);
	t->stages = cs_schedule_stages(s);
	t->bpp = bpp;
	const size_t ns = (size_t)t->stages;
	const int32_t *ord = cs_schedule_order(s);
	for (int32_t i = 0; i < t->ranks && !t->order; i++)
		if (ord[i] != i) {
			if (!(t->order = malloc((size_t)t->ranks * sizeof *t->order)))
				goto oom;
			memcpy(t->order, ord, (size_t)t->ranks * sizeof *t->order);
		}
	t->link_off = calloc(ns + 1, sizeof *t->link_off);
	t->blend_off = calloc(ns + 1, sizeof *t->blend_off);
	t->msg_off = calloc(ns + 1, sizeof *t->msg_off);
	if (!t->link_off || !t->blend_off || !t->msg_off)
		goto oom;
	size_t nmsg = 0;
	for (int32_t st = 1; st <= t->stages; st++) {
		size_t nm, nb;
		cs_schedule_messages(s, st, &nm);
		cs_schedule_blends(s, st, &nb);
		nmsg += nm;
		t->msg_off[st] = nmsg;
		t->nblends += nb;
		t->blend_off[st] = t->nblends;
	}
	/* at most a link a message; trimmed below */
	t->link = malloc((nmsg ? nmsg : 1) * sizeof *t->link);
	t->blend = malloc((t->nblends ? t->nblends : 1) * sizeof *t->blend);
	t->blend_runs = calloc(t->nblends ? t->nblends : 1, sizeof *t->blend_runs);
	if (counting) {
		t->msg_link = malloc((nmsg ? nmsg : 1) * sizeof *t->msg_link);
		t->open = calloc(nmsg ? nmsg : 1, sizeof *t->open);
		t->cont = calloc(nmsg ? nmsg : 1, sizeof *t->cont);
		t->own_open = calloc((size_t)t->stages * (size_t)t->ranks + 1, sizeof *t->own_open);
	}
	if (!t->link || !t->blend || !t->blend_runs ||
	    (counting && (!t->msg_link || !t->open || !t->cont || !t->own_open)))
		goto oom;
	for (int32_t st = 1; st <= t->stages; st++) {
		size_t nm, nb;
		const struct cs_message *mm = cs_schedule_messages(s, st, &nm);
		const struct cs_blend *bb = cs_schedule_blends(s, st, &nb);
		/* rank 0's program starts the whole stage's, senders in rank order
		 * (programs.c walks it the same way) */
		const size_t *sends = cs_schedule_rank(s, st, 0).sends;
		for (size_t i = 0; i < nm; i++) {
			const struct cs_message *x = &mm[sends[i]];
			struct cs_link_traffic *L =
				t->nlinks > t->link_off[st - 1] ? &t->link[t->nlinks - 1] : NULL;
			if (!L || L->src != x->src || L->dst != x->dst) {
				L = &t->link[t->nlinks];
				*L = (struct cs_link_traffic){st, x->src, x->dst, x->begin, x->end, 0, 0, 0};
				t->nlinks++;
			}
			L->end = x->end;
			L->bytes += x->end - x->begin; /* its dense pixels, for now */
			t->dense += x->end - x->begin;
			if (counting)
				t->msg_link[t->msg_off[st - 1] + sends[i]] = (size_t)(L - t->link);
		}
		t->link_off[st] = t->nlinks;
		for (size_t j = 0; j < nb; j++)
			t->blend[t->blend_off[st - 1] + j] =
				(struct cs_blend_traffic){st, bb[j].rank, bb[j].begin, bb[j].end, 0};
	}
	*out = t;
	return CS_OK;
oom:
	cs_traffic_free(t);
	return cs__fail(err, CS_ENOMEM, "out of memory laying out the traffic");
}

void cs__traffic_finish(cs_traffic *t)
{
	for (size_t i = 0; i < t->nlinks; i++)
		t->link[i].bytes = cs__wire_bytes(t->link[i].runs, t->link[i].pixels, t->bpp);
	free(t->msg_link);
	free(t->open);
	free(t->cont);
	free(t->own_open);
	t->msg_link = NULL;
	t->open = NULL;
	t->cont = t->own_open = NULL;
}

const struct cs_link_traffic *cs_traffic_links(const cs_traffic *t, size_t *count)
{
	*count = t->nlinks;
	return t->link;
}

const struct cs_blend_traffic *cs_traffic_blends(const cs_traffic *t, size_t *count)
{
	*count = t->nblends;
	return t->blend;
}

const int64_t *cs_traffic_blend_runs(const cs_traffic *t, size_t *count)
{
	*count = t->nblends;
	return t->blend_runs;
}

size_t cs_traffic_bytes_per_pixel(const cs_traffic *t) { return t->bpp; }

int64_t cs_traffic_total_bytes(const cs_traffic *t)
{
	int64_t b = 0;
	for (size_t i = 0; i < t->nlinks; i++)
		b += t->link[i].bytes;
	return b;
}

int64_t cs_traffic_dense_bytes(const cs_traffic *t)
{
	return t->dense * (int64_t)t->bpp;
}

/* ---- TSV ------------------------------------------------------------- */

#define TRAFFIC_MAGIC "# compsched traffic 1"
static const char header[] = "kind\tstage\trank\tpeer\tbegin\tend\truns\tpixels\tbytes";

/* "kind\tv0\t...\tv7\n" into out (at least 9 x 21 bytes); its length. */
static size_t put_row(char *out, const char *kind, const int64_t v[8])
{
	size_t n = strlen(kind);
	memcpy(out, kind, n);
	for (int k = 0; k < 8; k++) {
		out[n++] = '\t';
		uint64_t x = v[k] < 0 ? (uint64_t)0 - (uint64_t)v[k] : (uint64_t)v[k];
		if (v[k] < 0)
			out[n++] = '-';
		char digits[20];
		int d = 0;
		do {
			digits[d++] = (char)('0' + x % 10);
			x /= 10;
		} while (x);
		while (d)
			out[n++] = digits[--d];
	}
	out[n++] = '\n';
	return n;
}

bool cs_traffic_write(const cs_traffic *t, const char *source, FILE *f)
{
	fprintf(f, TRAFFIC_MAGIC "\n");
	fprintf(f, "# ranks %d, stages %d, links %zu, blends %zu, bytes_per_pixel %zu\n",
	        (int)t->ranks, (int)t->stages, t->nlinks, t->nblends, t->bpp);
	if (t->order) {
		fputs("# order ", f);
		for (int32_t i = 0; i < t->ranks; i++)
			fprintf(f, "%s%d", i ? "," : "", (int)t->order[i]);
		fputc('\n', f);
	}
	if (source && *source) {
		fputs("# source: ", f);
		for (const char *c = source; *c; c++)
			fputc(*c == '\n' ? ' ' : *c, f);
		fputc('\n', f);
	}
	fprintf(f, "# a link is one message on the wire: 8 bytes of run count, 8 a run, the "
	           "active pixels; a blend row counts the pixels entering the record and its "
	           "sources' runs in its range\n");
	fprintf(f, "%s\n", header);
	/* rows by hand, not printf: at N = 65536 they are two million, and
	 * printf's parsing was most of writing them */
	char row[256];
	for (size_t i = 0; i < t->nlinks; i++) {
		const struct cs_link_traffic *L = &t->link[i];
		const int64_t v[8] = {L->stage, L->src, L->dst, L->begin, L->end, L->runs, L->pixels,
		                      L->bytes};
		fwrite(row, 1, put_row(row, "link", v), f);
	}
	for (size_t i = 0; i < t->nblends; i++) {
		const struct cs_blend_traffic *B = &t->blend[i];
		const int64_t v[8] = {B->stage, B->rank, -1, B->begin, B->end, t->blend_runs[i],
		                      B->pixels, B->pixels * (int64_t)t->bpp};
		fwrite(row, 1, put_row(row, "blend", v), f);
	}
	return !ferror(f);
}

/* The next tab-separated integer field of a row. */
static bool field(char **at, int64_t *v)
{
	char *p = *at, *end;
	if (*p == '\t')
		p++;
	else if (p != *at || *p == '\0')
		return false;
	errno = 0;
	long long x = strtoll(p, &end, 10);
	if (end == p || errno || (*end != '\t' && *end != '\0' && *end != '\n'))
		return false;
	*v = x;
	*at = end;
	return true;
}

enum cs_status cs_traffic_read(const cs_schedule *s, const char *path, cs_traffic **out,
                               struct cs_err *err)
{
	*out = NULL;
	FILE *f = fopen(path, "r");
	if (!f)
		return cs__fail(err, CS_EIO, "%s: %s", path, strerror(errno));
	cs_traffic *t = NULL;
	char *line = NULL;
	size_t cap = 0;
	int64_t lineno = 0;
	size_t nl = 0, nb = 0, bpp = 0;
	enum cs_status st = CS_OK;
	bool counts = false, head = false, ordered = false;
	int ranks = -1, stages = -1;
#define BAD(...)                                                                         \
	do {                                                                                 \
		char m_[192];                                                                    \
		snprintf(m_, sizeof m_, __VA_ARGS__);                                            \
		st = cs__fail(err, CS_EINVAL, "%s:%lld: %s", path, (long long)lineno, m_);     \
		goto done;                                                                       \
	} while (0)
	while (getline(&line, &cap, f) > 0) {
		lineno++;
		line[strcspn(line, "\r\n")] = '\0';
		if (line[0] == '\0' && lineno > 1)
			continue; /* a blank line, as an editor may leave at the end */
		if (lineno == 1) {
			if (strcmp(line, TRAFFIC_MAGIC) != 0)
				BAD("not a compsched traffic file (its first line is not '%s')", TRAFFIC_MAGIC);
			continue;
		}
		if (line[0] == '#') {
			if (!counts && strncmp(line, "# ranks ", 8) == 0) {
				if (sscanf(line, "# ranks %d, stages %d, links %zu, blends %zu, bytes_per_pixel %zu",
				           &ranks, &stages, &nl, &nb, &bpp) != 5)
					BAD("malformed counts line");
				if (ranks != cs_schedule_ranks(s) || stages != cs_schedule_stages(s))
					BAD("a traffic of %d ranks and %d stages; the schedule has %d and %d", ranks,
					    stages, (int)cs_schedule_ranks(s), (int)cs_schedule_stages(s));
				if (bpp != 4 && bpp != 8 && bpp != 16)
					BAD("bytes_per_pixel %zu is no storage format's (4, 8 or 16)", bpp);
				if ((st = cs__traffic_layout(s, bpp, false, &t, err)))
					goto done;
				if (nl != t->nlinks || nb != t->nblends)
					BAD("%zu links and %zu blend records; the schedule has %zu and %zu", nl, nb,
					    t->nlinks, t->nblends);
				counts = true;
			} else if (counts && strncmp(line, "# order ", 8) == 0) {
				/* the schedule's order, where it is not the identity */
				const char *p = line + 8;
				for (int32_t i = 0; i < t->ranks; i++) {
					char *end;
					errno = 0;
					long v = strtol(p, &end, 10);
					const int32_t want = t->order ? t->order[i] : i;
					if (end == p || errno || v != want)
						BAD("the traffic's visibility order is not the schedule's (rank %d "
						    "at depth %d)", (int)want, (int)i);
					p = *end == ',' ? end + 1 : end;
				}
				if (*p)
					BAD("the order lists more than %d ranks", (int)t->ranks);
				ordered = true;
			}
			continue;
		}
		if (!counts)
			BAD("no counts line ('# ranks R, stages S, links L, blends B, bytes_per_pixel K') "
			    "before the rows");
		if (!head) {
			if (t->order && !ordered)
				BAD("no '# order' line: the traffic is of a schedule in rank order, this one "
				    "is not");
			if (strcmp(line, header) != 0)
				BAD("the header is not '%s'", "kind\\tstage\\trank\\tpeer\\tbegin\\tend\\truns\\tpixels\\tbytes");
			head = true;
			nl = nb = 0;
			continue;
		}
		bool is_link = strncmp(line, "link\t", 5) == 0;
		if (!is_link && strncmp(line, "blend\t", 6) != 0)
			BAD("a row is 'link' or 'blend', then 8 integers separated by tabs");
		char *p = line + (is_link ? 4 : 5);
		int64_t v[8];
		for (int k = 0; k < 8; k++)
			if (!field(&p, &v[k]))
				BAD("field %d is not an integer", k + 2);
		if (*p)
			BAD("more than 9 fields");
		if (is_link) {
			if (nl == t->nlinks)
				BAD("more link rows than the schedule's %zu links", t->nlinks);
			struct cs_link_traffic *L = &t->link[nl];
			if (v[0] != L->stage || v[1] != L->src || v[2] != L->dst || v[3] != L->begin ||
			    v[4] != L->end)
				BAD("link %zu of the schedule is stage %d, %d to %d, [%lld, %lld); the row says "
				    "stage %lld, %lld to %lld, [%lld, %lld)",
				    nl + 1, (int)L->stage, (int)L->src, (int)L->dst, (long long)L->begin,
				    (long long)L->end, (long long)v[0], (long long)v[1], (long long)v[2],
				    (long long)v[3], (long long)v[4]);
			if (v[5] < 0 || v[6] < 0 || v[7] < 0)
				BAD("negative runs, pixels or bytes");
			if (v[6] > L->bytes || v[5] > v[6])
				BAD("%lld pixels in %lld runs do not fit the link's %lld pixels", (long long)v[6],
				    (long long)v[5], (long long)L->bytes);
			if (v[7] != cs__wire_bytes(v[5], v[6], bpp))
				BAD("%lld bytes; %lld runs and %lld pixels are %lld on the wire", (long long)v[7],
				    (long long)v[5], (long long)v[6], (long long)cs__wire_bytes(v[5], v[6], bpp));
			L->runs = v[5];
			L->pixels = v[6];
			L->bytes = v[7];
			nl++;
		} else {
			if (nb == t->nblends)
				BAD("more blend rows than the schedule's %zu records", t->nblends);
			struct cs_blend_traffic *B = &t->blend[nb];
			if (v[0] != B->stage || v[1] != B->rank || v[2] != -1 || v[3] != B->begin ||
			    v[4] != B->end)
				BAD("blend record %zu of the schedule is stage %d, rank %d, [%lld, %lld) (peer "
				    "-1)",
				    nb + 1, (int)B->stage, (int)B->rank, (long long)B->begin, (long long)B->end);
			/* runs -1: a file written before records counted their runs */
			if (v[5] < -1 || v[6] < 0 || v[7] < 0)
				BAD("negative runs, pixels or bytes");
			if (v[5] > v[6])
				BAD("%lld runs hold more than the record's %lld pixels", (long long)v[5],
				    (long long)v[6]);
			if (v[7] != v[6] * (int64_t)bpp)
				BAD("%lld bytes are not %lld pixels of %zu bytes", (long long)v[7],
				    (long long)v[6], bpp);
			B->pixels = v[6];
			t->blend_runs[nb] = v[5];
			nb++;
		}
	}
	lineno++;
	if (ferror(f))
		BAD("read error");
	if (!counts)
		BAD("no counts line: not a complete traffic file");
	if (nl != t->nlinks || nb != t->nblends)
		BAD("the file ends after %zu of %zu links and %zu of %zu blend records", nl, t->nlinks,
		    nb, t->nblends);
#undef BAD
done:
	free(line);
	fclose(f);
	if (st) {
		cs_traffic_free(t);
		return st;
	}
	*out = t;
	return CS_OK;
}
