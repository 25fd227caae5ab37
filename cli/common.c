/* The helpers the tools share (cli.h), in the helper library that
 * compsched and compsched-mpi link: one-line failures, argument parsers
 * that say what they reject, the memory limit, the platform options, and
 * making a schedule by planning (with -a auto's report) or loading. */
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <compsched/compsched.h>

#include "cli.h"
#include "scene.h"

const char *cmd = "compsched";

int fail(const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	fprintf(stderr, "%s: ", cmd);
	vfprintf(stderr, fmt, ap);
	fputc('\n', stderr);
	va_end(ap);
	return 2;
}

/* Exit 2 for anything the input caused; 1 when the machine ran out of memory. */
int fail_err(const struct cs_err *e)
{
	fail("%s", e->msg[0] ? e->msg : cs_status_str(e->status));
	/* 2 is bad input (a missing dependency included: the user asked for
	 * what this installation cannot do); the machine running short and our
	 * own bugs are not the user's input */
	return e->status == CS_ENOMEM || e->status == CS_EINTERNAL ? 1 : 2;
}

bool parse_i64(const char *s, int64_t min, int64_t max, int64_t *out)
{
	if (!s || !*s || *s == '+' || *s == ' ')
		return false;
	errno = 0;
	char *end;
	long long v = strtoll(s, &end, 10);
	if (errno || *end || v < min || v > max)
		return false;
	*out = v;
	return true;
}

int opt_max_visits(const char *s, int64_t *visits)
{
	if (!parse_i64(s, 0, INT64_MAX, visits))
		return fail("--max-visits: '%s' is not a count of flow visits (0: no budget)", s);
	return 0;
}

bool parse_double(const char *s, double *out)
{
	if (!s || !*s)
		return false;
	errno = 0;
	char *end;
	double v = strtod(s, &end);
	if (errno || *end || !isfinite(v))
		return false;
	*out = v;
	return true;
}

static int parse_ranks(const char *s, int32_t *out)
{
	int64_t v;
	if (!parse_i64(s, INT64_MIN, INT64_MAX, &v))
		return fail("-n: '%s' is not a rank count (an integer 1..%d)", s, (int)CS_MAX_RANKS);
	if (v < 1 || v > CS_MAX_RANKS)
		return fail("-n: %s is outside 1..%d", s, (int)CS_MAX_RANKS);
	*out = (int32_t)v;
	return 0;
}

/* "A..B" or "N" */
int parse_rank_range(const char *s, int32_t *lo, int32_t *hi)
{
	const char *dots = strstr(s, "..");
	if (!dots) {
		int rc = parse_ranks(s, lo);
		*hi = *lo;
		return rc;
	}
	char a[32];
	size_t len = (size_t)(dots - s);
	if (len == 0 || len >= sizeof a || dots[2] == '\0')
		return fail("-n: '%s' is not a range A..B of rank counts", s);
	memcpy(a, s, len);
	a[len] = '\0';
	int rc = parse_ranks(a, lo);
	if (!rc)
		rc = parse_ranks(dots + 2, hi);
	if (!rc && *hi < *lo)
		return fail("-n: the range %s is empty (%d > %d)", s, (int)*lo, (int)*hi);
	return rc;
}

int parse_rank_list(const char *s, int32_t **out, size_t *count)
{
	*out = NULL;
	*count = 0;
	char *copy = strdup(s);
	if (!copy)
		return fail("out of memory");
	size_t cap = 0;
	int rc = 0;
	for (char *save = NULL, *tok = strtok_r(copy, ",", &save); tok && !rc;
	     tok = strtok_r(NULL, ",", &save)) {
		int32_t lo, hi;
		if ((rc = parse_rank_range(tok, &lo, &hi)))
			break;
		if (*count + (size_t)(hi - lo) + 1 > (size_t)CS_MAX_RANKS) {
			rc = fail("-n: '%s' lists more than %d rank counts", s, (int)CS_MAX_RANKS);
			break;
		}
		for (int32_t n = lo; n <= hi; n++) {
			if (*count == cap) {
				cap = cap ? 2 * cap : 64;
				int32_t *t = realloc(*out, cap * sizeof *t);
				if (!t) {
					rc = fail("out of memory");
					break;
				}
				*out = t;
			}
			(*out)[(*count)++] = n;
		}
	}
	free(copy);
	if (!rc && *count == 0)
		rc = fail("-n: '%s' names no rank count", s);
	if (rc) {
		free(*out);
		*out = NULL;
		*count = 0;
	}
	return rc;
}

int parse_algorithms(const char *algs, int32_t only_n, const char **names, size_t *nalg,
                     char **list)
{
	*nalg = 0;
	if (!(*list = strdup(algs)))
		return fail("out of memory");
	int rc = 0;
	for (char *save = NULL, *tok = strtok_r(*list, ",", &save); tok && !rc;
	     tok = strtok_r(NULL, ",", &save)) {
		struct cs_err err;
		if (*nalg == 64)
			rc = fail("-a: too many algorithms");
		else if (cs_algorithm_supports(tok, 1, &err) != CS_OK)
			rc = fail_err(&err);
		else if (only_n && cs_algorithm_supports(tok, only_n, &err) != CS_OK)
			rc = fail_err(&err);
		else
			names[(*nalg)++] = tok;
	}
	if (!rc && *nalg == 0)
		rc = fail("-a: no algorithm named");
	if (rc) {
		free(*list);
		*list = NULL;
	}
	return rc;
}

/* Fill e with a bad-input message; 2. */
static int bad(struct cs_err *e, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static int bad(struct cs_err *e, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(e->msg, sizeof e->msg, fmt, ap);
	va_end(ap);
	e->status = CS_EINVAL;
	return 2;
}

/* "WxH" or a pixel count (then width = P, height = 1) */
int opt_pixels(const char *s, int64_t *w, int64_t *h, struct cs_err *e)
{
	if (!s)
		return bad(e, "-p: missing; give WxH or a pixel count");
	const char *x = strchr(s, 'x');
	if (!x) {
		if (!parse_i64(s, 1, CS_MAX_PIXELS, w))
			return bad(e, "-p: '%s' is not WxH or a pixel count in 1..2^53", s);
		*h = 1;
		return 0;
	}
	char a[32];
	size_t len = (size_t)(x - s);
	if (len == 0 || len >= sizeof a)
		return bad(e, "-p: '%s' is not WxH", s);
	memcpy(a, s, len);
	a[len] = '\0';
	if (!parse_i64(a, 1, CS_MAX_PIXELS, w) || !parse_i64(x + 1, 1, CS_MAX_PIXELS, h))
		return bad(e, "-p: '%s' is not WxH with positive integers", s);
	if (*h > CS_MAX_PIXELS / *w)
		return bad(e, "-p: %s is more than 2^53 pixels", s);
	return 0;
}

int parse_pixels(const char *s, int64_t *w, int64_t *h)
{
	struct cs_err e;
	return opt_pixels(s, w, h, &e) ? fail_err(&e) : 0;
}

int opt_seed(const char *v, uint64_t *seed, struct cs_err *e)
{
	int64_t x;
	if (!parse_i64(v, 0, INT64_MAX, &x))
		return bad(e, "--seed: '%s' is not a non-negative integer", v);
	*seed = (uint64_t)x;
	return 0;
}

int opt_coverage(const char *v, double *out, struct cs_err *e)
{
	if (!parse_double(v, out) || !(*out > 0 && *out <= 1))
		return bad(e, "--coverage: '%s' is not a fraction in (0, 1]", v);
	return 0;
}

int opt_alpha(const char *name, const char *v, double *out, struct cs_err *e)
{
	if (!parse_double(v, out) || !(*out >= 0 && *out <= 1))
		return bad(e, "--%s: '%s' is not a number in [0, 1]", name, v);
	return 0;
}

int opt_factors(const char *v, int32_t *k, size_t *nk, struct cs_err *e)
{
	*nk = 0;
	for (const char *q = v;;) {
		char tok[32];
		const char *c = strchr(q, ',');
		size_t len = c ? (size_t)(c - q) : strlen(q);
		int64_t x;
		if (len == 0 || len >= sizeof tok)
			return bad(e, "--k: '%s' is not a comma list of factors", v);
		if (*nk == CS_RADIX_K_MAX_FACTORS)
			return bad(e, "--k: '%s' has more than %d factors", v, (int)CS_RADIX_K_MAX_FACTORS);
		memcpy(tok, q, len);
		tok[len] = '\0';
		if (!parse_i64(tok, 2, CS_MAX_RANKS, &x))
			return bad(e, "--k: '%s' is not a factor in 2..%d", tok, (int)CS_MAX_RANKS);
		k[(*nk)++] = (int32_t)x;
		if (!c)
			return 0;
		q = c + 1;
	}
}

int opt_k_given(const char *algorithm, bool k, bool k_target, bool k_rule, struct cs_err *e)
{
	if ((k || k_target || k_rule) && (!algorithm || strcmp(algorithm, "radix-k") != 0))
		return bad(e, "--k, --k-target and --k-rule apply to radix-k only");
	if (k && (k_target || k_rule))
		return bad(e, "--k gives the factors; --k-target and --k-rule choose them: give one");
	return 0;
}

int opt_k_rule(const char *v, enum cs_k_rule *rule, struct cs_err *e)
{
	struct cs_err why;
	if (cs_k_rule_from_name(v, rule, &why) != CS_OK)
		return bad(e, "--k-rule: %s", why.msg);
	return 0;
}

/* "reverse", "front" (the default) or a comma list of ranks */
static int parse_order(const char *s, int32_t n, int32_t **out)
{
	*out = NULL;
	if (!s || strcmp(s, "front") == 0)
		return 0;
	int32_t *o = malloc((size_t)n * sizeof *o);
	if (!o)
		return fail("out of memory");
	if (strcmp(s, "reverse") == 0) {
		for (int32_t i = 0; i < n; i++)
			o[i] = n - 1 - i;
		*out = o;
		return 0;
	}
	int32_t k = 0;
	const char *p = s;
	while (*p) {
		char tok[32];
		const char *c = strchr(p, ',');
		size_t len = c ? (size_t)(c - p) : strlen(p);
		int64_t v;
		if (len == 0 || len >= sizeof tok) {
			free(o);
			return fail("--order: '%s' is not a comma list of ranks", s);
		}
		memcpy(tok, p, len);
		tok[len] = '\0';
		if (!parse_i64(tok, 0, n - 1, &v)) {
			free(o);
			return fail("--order: '%s' is not a rank in 0..%d", tok, (int)n - 1);
		}
		if (k == n) {
			free(o);
			return fail("--order: more than %d ranks", (int)n);
		}
		o[k++] = (int32_t)v;
		p = c ? c + 1 : p + len;
		if (c && !*p) {
			free(o);
			return fail("--order: '%s' ends with a comma", s);
		}
	}
	if (k != n) {
		free(o);
		return fail("--order: %d ranks listed, the schedule has %d", (int)k, (int)n);
	}
	*out = o;
	return 0;
}

int write_failed(const char *path)
{
	return fail("cannot write %s: %s", path ? path : "standard output", strerror(errno));
}


int opt_model(int c, const char *v, struct cs_net *net, struct cs_err *e)
{
	static const struct {
		int c;
		const char *name;
	} names[] = {{'L', "latency"}, {'B', "bandwidth"}, {'R', "blend-rate"}, {'b', "bpp"}};
	double *dst = c == 'L' ? &net->latency : c == 'B' ? &net->bandwidth
	            : c == 'R' ? &net->blend_rate : &net->bytes_per_pixel;
	if (parse_double(v, dst) && *dst >= 0 && (*dst > 0 || c == 'L'))
		return 0;
	const char *name = "";
	for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
		if (names[i].c == c)
			name = names[i].name;
	return bad(e, "--%s: '%s' is not a %s number", name, v, c == 'L' ? "non-negative" : "positive");
}

int parse_model_opt(int c, const char *v, struct cs_net *net)
{
	struct cs_err e;
	return opt_model(c, v, net, &e) ? fail_err(&e) : 0;
}

int parse_plan(const char *ranks, const char *pixels, const char *order, int32_t *n, int64_t *w,
               int64_t *h, int32_t **order_out)
{
	*order_out = NULL;
	if (!ranks)
		return fail("-n N is required");
	int rc = parse_ranks(ranks, n);
	if (!rc)
		rc = parse_pixels(pixels, w, h);
	if (!rc)
		rc = parse_order(order, *n, order_out);
	return rc;
}

static void format_factors(const struct cs_candidate *c, char *buf, size_t cap)
{
	size_t len = 0;
	buf[0] = '\0';
	for (size_t i = 0; i < c->nk && len < cap; i++)
		len += (size_t)snprintf(buf + len, cap - len, "%s%d", i ? "," : "", (int)c->k[i]);
	if (c->nk == 0)
		snprintf(buf, cap, "-");
}

void print_choice(FILE *f, const struct cs_choice *w, int64_t pixels, bool all)
{
	const struct cs_candidate *b = &w->c[0];
	char k[160];
	const bool sim = w->by_simulation;
	if (all) {
		fprintf(f, "%4s  %-24s %-14s %6s %9s %11s %9s %9s %12s%s\n", "", "candidate", "k",
		        "stages", "Nsendrecv", "messages", "Psr/P", "Pblend/P", "T_comp (s)",
		        sim ? "  simulated (s)" : "");
		for (size_t i = 0; i < w->count; i++) {
			const struct cs_candidate *c = &w->c[i];
			format_factors(c, k, sizeof k);
			if (c->skipped) {
				fprintf(f, "%4s  %-24s %-14s skipped: about %" PRId64 " messages\n", "-",
				        c->algorithm, k, c->messages);
				continue;
			}
			if (c->pruned) {
				fprintf(f, "%4s  %-24s %-14s pruned: lower bound %.6g s, above the best time "
				           "found\n", "-", c->algorithm, k, c->bound);
				continue;
			}
			fprintf(f, "%4zu  %-24s %-14s %6d %9" PRId64 " %11" PRId64 " %9.4f %9.4f %12.6g",
			        i + 1, c->algorithm, k, (int)c->stages, c->nsendrecv, c->messages,
			        (double)c->psendrecv / (double)pixels, (double)c->pblend / (double)pixels,
			        c->predicted.t_comp);
			if (sim && c->untimed && c->messages > CS_CHOOSE_TIME_LIMIT)
				fprintf(f, "  not timed (more than %lld messages), lower bound %.6g",
				        (long long)CS_CHOOSE_TIME_LIMIT, c->bound);
			else if (sim && c->untimed)
				fprintf(f, "  not timed (the engine stopped at its budget), lower bound %.6g",
				        c->bound);
			else if (sim)
				fprintf(f, "  %13.6g", c->simulated);
			fputc('\n', f);
		}
	}
	format_factors(b, k, sizeof k);
	if (sim && b->untimed)
		fprintf(f, "auto: chose %s%s%s%s by the least lower bound, %.6g s, none of the candidates "
		           "timed (equation 10: %.6g s)",
		        b->algorithm, b->nk ? " (k = " : "", b->nk ? k : "", b->nk ? ")" : "", b->bound,
		        b->predicted.t_comp);
	else if (sim)
		fprintf(f, "auto: chose %s%s%s%s: simulated %.6g s on the platform (equation 10: %.6g s)",
		        b->algorithm, b->nk ? " (k = " : "", b->nk ? k : "", b->nk ? ")" : "",
		        b->simulated, b->predicted.t_comp);
	else
		fprintf(f, "auto: chose %s%s%s%s: predicted T_comp %.6g s (latency %.3g + transfer %.3g + "
		           "blend %.3g)",
		        b->algorithm, b->nk ? " (k = " : "", b->nk ? k : "", b->nk ? ")" : "",
		        b->predicted.t_comp, b->predicted.t_latency, b->predicted.t_transfer,
		        b->predicted.t_blend);
	/* the runner-up of another algorithm, or radix-k with other factors */
	if (w->count > 1 && !w->c[1].skipped && !w->c[1].pruned && !w->c[1].untimed) {
		const struct cs_candidate *c = &w->c[1];
		const double tb = sim ? b->simulated : b->predicted.t_comp;
		const double tc = sim ? c->simulated : c->predicted.t_comp;
		format_factors(c, k, sizeof k);
		fprintf(f, "; next %s%s%s%s at %.6g s", c->algorithm, c->nk ? " (k = " : "",
		        c->nk ? k : "", c->nk ? ")" : "", tc);
		/* a relative difference only where there is a time to be relative to
		 * (N = 1 predicts 0 s for every candidate) */
		if (tb > 0)
			fprintf(f, " (%+.1f%%)", 100.0 * (tc / tb - 1.0));
		else if (tc == tb)
			fputs(" (a tie)", f);
	}
	size_t pruned = 0, untimed = 0, stopped = 0;
	double below = INFINITY;
	for (size_t i = 0; i < w->count; i++) {
		pruned += w->c[i].pruned;
		/* untimed: too many messages to time, or stopped at the budget */
		untimed += w->c[i].untimed && w->c[i].messages > CS_CHOOSE_TIME_LIMIT;
		stopped += w->c[i].untimed && w->c[i].messages <= CS_CHOOSE_TIME_LIMIT;
		if (w->c[i].untimed && w->c[i].bound < b->simulated)
			below = fmin(below, w->c[i].bound);
	}
	fprintf(f, "; %zu candidates%s", w->count, all ? "" : " (--explain lists them)");
	if (pruned)
		fprintf(f, ", %zu pruned by their lower bounds", pruned);
	if (untimed)
		fprintf(f, ", %zu too large to time", untimed);
	if (stopped)
		fprintf(f, ", %zu stopped at the engine's budget", stopped);
	if (isfinite(below))
		fprintf(f, " (one's bound, %.6g s, is below the choice: not proven the fastest)", below);
	fputc('\n', f);
}

int64_t memory_limit(void)
{
	const char *v = getenv("COMPSCHED_MAX_MEMORY");
	if (v && *v) {
		char *end;
		double x = strtod(v, &end);
		double unit = *end == 'K' ? 0x1p10 : *end == 'M' ? 0x1p20 : *end == 'G' ? 0x1p30
		            : *end == 'T' ? 0x1p40 : 1;
		if (x > 0 && (unit == 1 ? *end == '\0' : end[1] == '\0') && x * unit < 0x1p62)
			return (int64_t)(x * unit);
		return -1; /* not a size: check_memory() says so */
	}
	/* the machine's memory: beyond it a plan would only swap or be killed */
	long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
	return pages > 0 && size > 0 ? (int64_t)pages * size : INT64_MAX;
}

static double mib_of(int64_t bytes) { return (double)bytes / 1048576.0; }

int check_memory(const char *what, int64_t need, const char *detail)
{
	const int64_t limit = memory_limit();
	if (limit < 0)
		return fail("COMPSCHED_MAX_MEMORY: '%s' is not a size (bytes, or with K, M, G or T)",
		            getenv("COMPSCHED_MAX_MEMORY"));
	if (need <= limit)
		return 0;
	return fail("%s would need about %.0f MiB%s, beyond the limit of %.0f MiB (set "
	            "COMPSCHED_MAX_MEMORY, e.g. 64G, to change it)",
	            what, mib_of(need), detail ? detail : "", mib_of(limit));
}

int check_plan(const struct cs_plan_params *p)
{
	struct cs_plan_size z;
	struct cs_err err;
	if (cs_plan_size(p, &z, &err) != CS_OK)
		return 0; /* cs_plan() itself will name the problem */
	char what[96], detail[64];
	snprintf(what, sizeof what, "planning %s for %d ranks", p->algorithm, (int)p->ranks);
	snprintf(detail, sizeof detail, " (up to %" PRId64 " messages)", z.messages);
	return check_memory(what, z.bytes, detail);
}

int plan_with(const struct cs_plan_params *p, const struct cs_net *net,
              const struct platform_args *pa, FILE *say, bool explain, cs_schedule **s)
{
	struct cs_err err;
	if (!p->algorithm || strcmp(p->algorithm, "auto") != 0) {
		int rc = check_plan(p);
		if (rc)
			return rc;
		return cs_plan(p, s, &err) == CS_OK ? 0 : fail_err(&err);
	}
	struct cs_choice *w = malloc(sizeof *w);
	if (!w)
		return fail("out of memory");
	enum cs_status st;
	if (pa && pa->platform) {
		cs_platform *pf;
		int rc = open_platform(pa, &pf);
		if (rc) {
			free(w);
			return rc;
		}
		struct cs_time_options to = {.bytes_per_pixel = net->bytes_per_pixel,
		                             .engine = pa->engine,
		                             .max_visits = platform_visits(pa, false)};
		cs_layers *layers = NULL;
		struct cs_sim_options so;
		if (pa->scene && ((rc = scene_sim_options(pa->scene, &so)) ||
		                  (rc = scene_layers_for(pa->scene, p->ranks, p->width, p->height,
		                                         p->order, &layers)) ||
		                  (rc = scene_keep(layers)))) {
			cs_layers_free(layers);
			cs_platform_free(pf);
			free(w);
			return rc;
		}
		if (layers) {
			to.bytes_per_pixel = 0; /* the traffic's format */
			to.layers = layers;
			to.sim = &so;
		}
		st = cs_plan_auto_on(p, net, pf, &to, w, s, &err);
		if (st == CS_OK && layers && say && explain) {
			/* the same choice dense, beside the scene's */
			char desc[400];
			scene_describe(pa->scene, desc, sizeof desc);
			fprintf(say, "on the images (%s): each candidate timed at what it sends\n", desc);
			print_choice(say, w, p->width * p->height, explain);
			to.layers = NULL;
			to.sim = NULL;
			to.bytes_per_pixel = net->bytes_per_pixel;
			cs_schedule *dense = NULL;
			st = cs_plan_auto_on(p, net, pf, &to, w, &dense, &err);
			cs_schedule_free(dense);
			if (st == CS_OK) {
				fprintf(say, "dense, every pixel active (the choice above stands):\n");
			} else {
				cs_schedule_free(*s);
				*s = NULL;
			}
		}
		cs_layers_free(layers);
		cs_platform_free(pf);
	} else {
		st = cs_plan_auto(p, net, w, s, &err);
	}
	if (st == CS_OK && say)
		print_choice(say, w, p->width * p->height, explain);
	free(w);
	return st == CS_OK ? 0 : fail_err(&err);
}

/* --platform and its overrides (PLATFORM_OPTIONS in cli.h). */
int64_t platform_visits(const struct platform_args *a, bool force)
{
	return force ? 0 : a->visits_given ? a->max_visits : CS_TIME_VISITS_LIMIT;
}

int parse_platform_opt(int c, const char *v, struct platform_args *a)
{
	switch (c) {
	case PO_PLATFORM:
		a->platform = v;
		return 0;
	case PO_VISITS:
		a->visits_given = true;
		return opt_max_visits(v, &a->max_visits);
	case PO_ENGINE:
		if (strcmp(v, "flow") == 0)
			a->engine = CS_ENGINE_FLOW;
		else if (strcmp(v, "simgrid") == 0)
			a->engine = CS_ENGINE_SIMGRID;
		else
			return fail("--engine: '%s': expected flow or simgrid", v);
		return 0;
	default:
		break;
	}
	if (a->nsets == sizeof a->values / sizeof a->values[0])
		return fail("too many platform overrides (at most 64)");
	const char *key = c == PO_RPN ? "ranks_per_node" : c == PO_MAPPING ? "mapping" : "send_order";
	size_t klen = strlen(key);
	if (c == PO_SET) {
		const char *eq = strchr(v, '=');
		if (!eq || eq == v)
			return fail("--set: '%s' is not KEY=VALUE", v);
		key = v;
		klen = (size_t)(eq - v);
		v = eq + 1;
	}
	if (klen >= sizeof a->keys[0])
		return fail("--set: '%.*s' is not a platform field", (int)klen, key);
	memcpy(a->keys[a->nsets], key, klen);
	a->keys[a->nsets][klen] = '\0';
	a->values[a->nsets++] = v;
	return 0;
}

int open_platform(const struct platform_args *a, cs_platform **p)
{
	struct cs_err err;
	*p = NULL;
	if (!a->platform)
		return a->nsets || a->engine ? fail("platform overrides need --platform; see --help") : 0;
	if (cs_platform_open(a->platform, p, &err) != CS_OK)
		return fail("--platform: %s", err.msg);
	for (size_t i = 0; i < a->nsets; i++)
		if (cs_platform_set(*p, a->keys[i], a->values[i], &err) != CS_OK) {
			cs_platform_free(*p);
			*p = NULL;
			return fail("%s", err.msg);
		}
	return 0;
}

/* What loading a schedule file takes, measured (validate's peak RSS over
 * the file's size, every algorithm at N = 1024 and 16384): 1.0-1.7 times
 * the text for all but the tree, whose N-sized rank programs outweigh its
 * few records (3.6-4.4 times a file of a few MiB).  Four times the text
 * plus 16 MiB covers them all. */
int load_checked(const char *file, cs_schedule **s)
{
	struct stat st;
	if (strcmp(file, "-") != 0 && stat(file, &st) == 0 && S_ISREG(st.st_mode)) {
		char what[600];
		snprintf(what, sizeof what, "loading %s (%.0f MiB of JSON)", file, mib_of(st.st_size));
		int rc = check_memory(what, (int64_t)st.st_size * 4 + ((int64_t)16 << 20), NULL);
		if (rc)
			return rc;
	}
	struct cs_err err;
	return cs_schedule_load(file, s, &err) == CS_OK ? 0 : fail_err(&err);
}

int load_or_plan(const char *file, const char *algorithm, const char *ranks, const char *pixels,
                 const char *order, cs_schedule **s)
{
	if (file) {
		if (algorithm || ranks || pixels || order)
			return fail("give a SCHEDULE file or -a/-n/-p, not both");
		return load_checked(file, s);
	}
	if (!algorithm)
		return fail("a SCHEDULE file or -a ALGO -n N -p PIXELS is required; see --help");
	int32_t n;
	int64_t w, h;
	int32_t *o;
	int rc = parse_plan(ranks, pixels, order, &n, &w, &h, &o);
	if (!rc)
		rc = plan_ordered(algorithm, n, w, h, o, s);
	free(o);
	return rc;
}

int plan_ordered(const char *algorithm, int32_t n, int64_t w, int64_t h, const int32_t *order,
                 cs_schedule **s)
{
	struct cs_plan_params p = {.algorithm = algorithm, .ranks = n, .width = w, .height = h,
	                           .order = order};
	const struct cs_net net = cs_net_default();
	return plan_with(&p, &net, NULL, stderr, false, s);
}
