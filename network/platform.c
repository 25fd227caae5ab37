/* Platforms: the text form ("key = value" lines), its checks, the writer,
 * and the rank-to-node mapping.  The presets are texts in this same form
 * (presets.c), so they pass the checks a user's file does. */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "net.h"

enum ftype { F_DOUBLE, F_INT };

/* The numeric fields: name, type, offset, and the open or closed lower
 * bound (every bandwidth > 0, every time >= 0). */
static const struct field {
	const char *key;
	enum ftype type;
	size_t off;
	double min;
	bool strict; /* value > min rather than >= min */
	double max;
	const char *what;
} fields[] = {
#define D(k, m, s, x, w) {#k, F_DOUBLE, offsetof(struct cs_platform, k), m, s, x, w}
#define I(k, m, x, w) {#k, F_INT, offsetof(struct cs_platform, k), m, false, x, w}
	I(ranks_per_node, 1, 1 << 20, "ranks sharing a node, its NICs and its cores"),
	I(cores_per_node, 1, 1 << 20, "cores a node's ranks share for blending"),
	I(nics_per_node, 1, 1 << 20,
	  "NICs of a node (at most ranks_per_node), each its own endpoint of the topology"),
	D(link_bandwidth, 0, true, 1e18, "bytes/s per direction of a network link"),
	D(link_latency, 0, false, 1, "seconds per link a message crosses"),
	D(injection_bandwidth, 0, true, 1e18, "bytes/s a node's NIC sends"),
	D(ejection_bandwidth, 0, true, 1e18, "bytes/s a node's NIC receives"),
	D(loopback_bandwidth, 0, true, 1e18, "bytes/s of a message inside a node"),
	D(loopback_latency, 0, false, 1, "seconds per message inside a node"),
	D(latency, 0, false, 1, "seconds per message (NIC and MPI), besides the hops"),
	D(send_overhead, 0, false, 1, "CPU seconds to post a send"),
	D(recv_overhead, 0, false, 1, "CPU seconds to complete a receive"),
	D(eager_limit, 0, false, 1e18, "largest eager message in bytes (0: all rendezvous)"),
	D(unshared_bytes, 0, false, 1e18,
	  "messages of at most this many bytes are no flow: their route's least equal share, "
	  "the others' rates untouched (0: all shared; an approximation, docs/network.md)"),
	I(tx_inflight, 0, 1 << 20, "messages a NIC sends at once (0: unlimited)"),
	I(rx_inflight, 0, 1 << 20, "messages a NIC receives at once (0: unlimited)"),
	D(blend_rate, 0, true, 1e18, "bytes of input pixels a core blends per second"),
	D(blend_run_cost, 0, false, 1,
	  "seconds a blend record takes per run of its sources in its range, besides its bytes at "
	  "blend_rate (the cache misses at each run's start; 0: none)"),
	D(copy_rate, 0, false, 1e18,
	  "bytes a core copies per second packing a message that is not sent in place (more than "
	  "16 runs, or a range its sender blends into in the stage; 0: packing costs nothing)"),
	{"oversubscription", F_DOUBLE, offsetof(struct cs_platform, ft_oversubscription), 1, false, 1e6,
	 "fat tree: leaf uplinks carry link_bandwidth / this"},
	{"global_bandwidth", F_DOUBLE, offsetof(struct cs_platform, df_global_bandwidth), 0, true,
	 1e18, "dragonfly: bytes/s of a global link"},
	{"global_links", F_INT, offsetof(struct cs_platform, df_global_links), 1, false, 1 << 20,
	 "dragonfly: global links between two groups"},
#undef D
#undef I
};

/* The fields that are words or lists, for cs_platform_field(): the values
 * set_field() takes, its default and what it means. */
static const struct text_field {
	const char *key, *values, *fallback, *what;
} text_fields[] = {
	{"name", "a word", "platform", "shown in reports"},
	{"topology", "crossbar, torus XxYxZ, fat-tree K LEVELS or dragonfly G A P", NULL,
	 "the network between the NICs (docs/network.md: machines and routes)"},
	{"nic_binding", "round-robin, or one NIC index per local rank", "round-robin",
	 "which NIC each of a node's ranks sends and receives on"},
	{"loopback_by_ranks", "R:B R:B ... (R >= 2, increasing, at most 64 entries)", "none",
	 "the loopback's bytes/s when the node holds R ranks, linear between entries"},
	{"loopback_alltoall_by_ranks", "R:B R:B ... (R >= 2, increasing, at most 64 entries)", "none",
	 "the loopback's bytes/s when each of the node's R ranks sends to all the others at once; "
	 "linear between loopback_by_ranks' rate at R flows and this at R (R - 1)"},
	{"loopback_latency_by_ranks", "R:S R:S ... (R >= 2, increasing, at most 64 entries)", "none",
	 "a message's latency inside a node that holds R ranks, linear between entries"},
	{"loopback_per_rank", "yes or no", "no",
	 "a rank's messages inside its node also share its part of the loopback, 2 x its rate / "
	 "the node's ranks (a shared-memory transport's copies)"},
	{"loopback_progress", "async, calls or both", "async",
	 "calls: a rendezvous message inside a node moves only while its sender is inside MPI, not "
	 "blending or packing (a shared-memory transport that copies in its sender's MPI calls); "
	 "both: only while its sender and its receiver are (the copy out is the receiver's, in its "
	 "calls); async: it moves while they compute"},
	{"blend_cost", "input or joins", "input",
	 "input: a blend record costs its input bytes at blend_rate; joins: a record of k > 2 "
	 "sources 2 (k - 1) / k times that (the kernel's k - 1 two-source joins)"},
	{"send_order", "plain or staggered", "plain",
	 "a rank's sends in rank order, or rank+1, rank+2, ..."},
	{"routing", "minimal, valiant or ugal", "minimal",
	 "dragonfly: direct, through a third group, or chosen per message by load"},
	{"torus_block", "AxBxC or none", "none", "torus: a job gets whole blocks, its own torus"},
	{"mapping", "linear, round-robin, random:SEED or file:PATH", "linear",
	 "which node (slot) each rank runs on"},
};

/* The fields a platform must state: nothing about the machine is assumed. */
static const char *const required[] = {"topology", "link_bandwidth", "injection_bandwidth",
                                       "ejection_bandwidth", "loopback_bandwidth", "latency",
                                       "blend_rate", "eager_limit"};
static const size_t nrequired = sizeof required / sizeof *required;

static cs_platform *platform_new(void);

size_t cs_platform_field_count(void)
{
	return sizeof text_fields / sizeof *text_fields + sizeof fields / sizeof *fields;
}

bool cs_platform_field(size_t i, struct cs_platform_field *out)
{
	const size_t nt = sizeof text_fields / sizeof *text_fields;
	*out = (struct cs_platform_field){0};
	if (i < nt) {
		const struct text_field *t = &text_fields[i];
		out->key = t->key;
		out->what = t->what;
		snprintf(out->values, sizeof out->values, "%s", t->values);
		snprintf(out->fallback, sizeof out->fallback, "%s", t->fallback ? t->fallback : "required");
		return true;
	}
	if ((i -= nt) >= sizeof fields / sizeof *fields)
		return false;
	const struct field *f = &fields[i];
	out->key = f->key;
	out->what = f->what;
	if (f->type == F_INT)
		snprintf(out->values, sizeof out->values, "an integer in %.0f..%.0f", f->min, f->max);
	else
		snprintf(out->values, sizeof out->values, "a number %s %g", f->strict ? ">" : ">=", f->min);
	bool req = false;
	for (size_t k = 0; k < nrequired; k++)
		req = req || strcmp(required[k], f->key) == 0;
	if (req) {
		snprintf(out->fallback, sizeof out->fallback, "required");
	} else if (strcmp(f->key, "global_bandwidth") == 0) {
		/* the parser asks for it when the topology is a dragonfly */
		snprintf(out->fallback, sizeof out->fallback, "required on a dragonfly");
	} else {
		/* the default is what a platform that leaves the field out holds */
		cs_platform *p = platform_new();
		if (!p)
			return false;
		if (f->type == F_INT)
			snprintf(out->fallback, sizeof out->fallback, "%d",
			         (int)*(const int32_t *)(const void *)((const char *)p + f->off));
		else
			snprintf(out->fallback, sizeof out->fallback, "%g",
			         *(const double *)(const void *)((const char *)p + f->off));
		free(p);
	}
	return true;
}

static double *dfield(cs_platform *p, const struct field *f)
{
	return (double *)(void *)((char *)p + f->off);
}

static const struct field *find_field(const char *key)
{
	for (size_t i = 0; i < sizeof fields / sizeof fields[0]; i++)
		if (strcmp(fields[i].key, key) == 0)
			return &fields[i];
	return NULL;
}

static bool parse_int32(const char *s, int64_t lo, int64_t hi, int32_t *out)
{
	char *end;
	errno = 0;
	long long v = strtoll(s, &end, 10);
	if (errno || end == s || *end || v < lo || v > hi)
		return false;
	*out = (int32_t)v;
	return true;
}

static enum cs_status set_topology(cs_platform *p, const char *v, const char *at,
                                   struct cs_err *err)
{
	char kind[32];
	int used = 0;
	if (sscanf(v, "%31s %n", kind, &used) != 1)
		return cs__fail(err, CS_EINVAL, "%stopology: empty", at);
	const char *rest = v + used;
	if (strcmp(kind, "crossbar") == 0) {
		if (*rest)
			return cs__fail(err, CS_EINVAL, "%stopology: crossbar takes no size", at);
		p->topo = CS_TOPO_CROSSBAR;
		return CS_OK;
	}
	if (strcmp(kind, "torus") == 0) {
		long long x, y, z;
		char extra;
		if (sscanf(rest, "%lldx%lldx%lld %c", &x, &y, &z, &extra) != 3 || x < 1 || y < 1 ||
		    z < 1 || x > 4096 || y > 4096 || z > 4096 || x * y * z > ((long long)1 << 24))
			return cs__fail(err, CS_EINVAL,
			                "%stopology: '%s': a torus is 'torus XxYxZ', each 1..4096, at most "
			                "2^24 nodes", at, v);
		p->topo = CS_TOPO_TORUS;
		p->torus[0] = (int32_t)x;
		p->torus[1] = (int32_t)y;
		p->torus[2] = (int32_t)z;
		return CS_OK;
	}
	if (strcmp(kind, "fat-tree") == 0) {
		long long k, n;
		char extra;
		double nodes = 0;
		if (sscanf(rest, "%lld %lld %c", &k, &n, &extra) == 2 && k >= 2 && k <= 1024 && n >= 1 &&
		    n <= 16)
			nodes = pow((double)k, (double)n);
		if (nodes < 2 || nodes > (double)(1 << 24))
			return cs__fail(err, CS_EINVAL,
			                "%stopology: '%s': a fat tree is 'fat-tree K LEVELS' (a k-ary n-tree "
			                "of K^LEVELS nodes, K >= 2, at most 2^24 nodes)", at, v);
		p->topo = CS_TOPO_FAT_TREE;
		p->ft_k = (int32_t)k;
		p->ft_levels = (int32_t)n;
		return CS_OK;
	}
	if (strcmp(kind, "dragonfly") == 0) {
		long long g, a, n;
		char extra;
		if (sscanf(rest, "%lld %lld %lld %c", &g, &a, &n, &extra) != 3 || g < 1 || a < 1 ||
		    n < 1 || g > 4096 || a > 4096 || n > 4096 || g * a * n > ((long long)1 << 24))
			return cs__fail(err, CS_EINVAL,
			                "%stopology: '%s': a dragonfly is 'dragonfly GROUPS ROUTERS NODES' "
			                "(routers per group, nodes per router; at most 2^24 nodes)", at, v);
		p->topo = CS_TOPO_DRAGONFLY;
		p->df_groups = (int32_t)g;
		p->df_routers = (int32_t)a;
		p->df_nodes = (int32_t)n;
		return CS_OK;
	}
	return cs__fail(err, CS_EINVAL,
	                "%stopology: '%s': expected crossbar, torus XxYxZ, fat-tree K LEVELS or "
	                "dragonfly GROUPS ROUTERS NODES", at, v);
}

/* A field of two words, `first` or `second` (named in that order when v
 * is neither): *flag is whether v is `on`, one of the two. */
static enum cs_status set_either(bool *flag, const char *key, const char *v, const char *first,
                                 const char *second, const char *on, const char *at,
                                 struct cs_err *err)
{
	if (strcmp(v, first) != 0 && strcmp(v, second) != 0)
		return cs__fail(err, CS_EINVAL, "%s%s: '%s': expected %s or %s", at, key, v, first, second);
	*flag = strcmp(v, on) == 0;
	return CS_OK;
}

/* "AxBxC": a job gets a torus of whole A x B x C blocks of the machine's
 * (Blue Gene's midplanes); "none" (or 0x0x0) for the machine's own. */
static enum cs_status set_block(cs_platform *p, const char *v, const char *at,
                                struct cs_err *err)
{
	long long x, y, z;
	char extra;
	if (strcmp(v, "none") == 0) {
		p->block[0] = p->block[1] = p->block[2] = 0;
		return CS_OK;
	}
	if (sscanf(v, "%lldx%lldx%lld %c", &x, &y, &z, &extra) != 3 || x < 1 || y < 1 || z < 1 ||
	    x > 4096 || y > 4096 || z > 4096)
		return cs__fail(err, CS_EINVAL,
		                "%storus_block: '%s': a block is 'AxBxC', each 1..4096, or none", at, v);
	p->block[0] = (int32_t)x;
	p->block[1] = (int32_t)y;
	p->block[2] = (int32_t)z;
	return CS_OK;
}

static enum cs_status set_mapping(cs_platform *p, const char *v, const char *at,
                                  struct cs_err *err)
{
	if (strcmp(v, "linear") == 0) {
		p->mapping = CS_MAP_LINEAR;
		return CS_OK;
	}
	if (strcmp(v, "round-robin") == 0) {
		p->mapping = CS_MAP_ROUND_ROBIN;
		return CS_OK;
	}
	if (strncmp(v, "random:", 7) == 0) {
		char *end;
		errno = 0;
		unsigned long long s = strtoull(v + 7, &end, 10);
		if (errno || end == v + 7 || *end || v[7] == '-')
			return cs__fail(err, CS_EINVAL, "%smapping: '%s': the seed is a non-negative integer",
			                at, v);
		p->mapping = CS_MAP_RANDOM;
		p->seed = s;
		return CS_OK;
	}
	if (strncmp(v, "file:", 5) == 0) {
		const char *path = v + 5;
		if (!*path || strlen(path) >= sizeof p->map_path)
			return cs__fail(err, CS_EINVAL, "%smapping: '%s': no file name, or one too long", at,
			                v);
		FILE *f = fopen(path, "r");
		if (!f)
			return cs__fail(err, CS_EIO, "%smapping: %s: %s", at, path, strerror(errno));
		int32_t *m = NULL;
		size_t n = 0, cap = 0;
		long long x;
		int rc;
		enum cs_status st = CS_OK;
		while ((rc = fscanf(f, "%lld", &x)) == 1) {
			if (x < 0 || x >= (1LL << 24)) {
				st = cs__fail(err, CS_EINVAL, "%smapping: %s: entry %zu: slot %lld out of range",
				              at, path, n, x);
				break;
			}
			if (n == cap) {
				size_t c = cap ? 2 * cap : 1024;
				int32_t *q = realloc(m, c * sizeof *q);
				if (!q) {
					st = cs__fail(err, CS_ENOMEM, "out of memory reading %s", path);
					break;
				}
				m = q;
				cap = c;
			}
			m[n++] = (int32_t)x;
		}
		if (st == CS_OK && rc != EOF)
			st = cs__fail(err, CS_EINVAL,
			              "%smapping: %s: entry %zu is not a slot number (one per rank, "
			              "whitespace-separated)", at, path, n);
		if (st == CS_OK && n == 0)
			st = cs__fail(err, CS_EINVAL, "%smapping: %s: no entries", at, path);
		if (st == CS_OK && n > (size_t)CS_MAX_RANKS)
			st = cs__fail(err, CS_EINVAL, "%smapping: %s: more than %d entries", at, path,
			              (int)CS_MAX_RANKS);
		fclose(f);
		if (st != CS_OK) {
			free(m);
			return st;
		}
		free(p->map);
		p->map = m;
		p->nmap = (int32_t)n;
		p->mapping = CS_MAP_FILE;
		snprintf(p->map_path, sizeof p->map_path, "%s", path);
		return CS_OK;
	}
	return cs__fail(err, CS_EINVAL,
	                "%smapping: '%s': expected linear, round-robin, random:SEED or file:PATH", at, v);
}

/* "R:V R:V ..." (spaces or commas between entries), R increasing, each
 * R >= 2 (one rank sends nothing through its loopback), V in (lo, 1e18]
 * (lo excluded: a rate) or [0, 1] (a latency); empty clears. */
static enum cs_status set_by_ranks(struct cs__by_ranks *t, const char *key, bool rate,
                                   const char *v, const char *at, struct cs_err *err)
{
	struct cs__by_ranks x = {.n = 0};
	const char *unit = rate ? "BYTES_PER_S" : "SECONDS";
	/* "none", the field's default as the field list and cs_platform_get
	 * name it, is the empty table */
	for (const char *s = strcmp(v, "none") == 0 ? "" : v;;) {
		while (*s == ' ' || *s == '\t' || *s == ',')
			s++;
		if (!*s)
			break;
		const int32_t n = x.n;
		if (n == CS_NET_MAX_LBR)
			return cs__fail(err, CS_EINVAL, "%s%s: more than %d entries", at, key, CS_NET_MAX_LBR);
		char *end;
		errno = 0;
		long r = strtol(s, &end, 10);
		if (errno || end == s || *end != ':' || r < 2 || r > (1 << 20))
			return cs__fail(err, CS_EINVAL,
			                "%s%s: entry %d: expected RANKS:%s with RANKS an integer in 2..%d", at,
			                key, (int)n + 1, unit, 1 << 20);
		if (n > 0 && r <= x.ranks[n - 1])
			return cs__fail(err, CS_EINVAL,
			                "%s%s: entry %d: %ld ranks after %d (increasing, one entry per rank "
			                "count)", at, key, (int)n + 1, r, (int)x.ranks[n - 1]);
		const char *b = end + 1;
		errno = 0;
		double y = strtod(b, &end);
		if (errno || end == b || (*end && *end != ' ' && *end != '\t' && *end != ',') ||
		    !isfinite(y) || (rate ? !(y > 0) || y > 1e18 : !(y >= 0) || y > 1))
			return cs__fail(err, CS_EINVAL, "%s%s: entry %d: %s", at, key, (int)n + 1,
			                rate ? "the bandwidth is not a number > 0 and <= 1e+18"
			                     : "the latency is not a number of seconds in 0..1");
		x.ranks[n] = (int32_t)r;
		x.value[x.n++] = y;
		s = end;
	}
	*t = x;
	return CS_OK;
}

/* "round-robin" (local rank l on NIC l mod K), or a NIC index per local
 * rank, whitespace- or comma-separated; the lengths and ranges are checked
 * against ranks_per_node and nics_per_node by check_nics(), once every
 * field is known. */
static enum cs_status set_binding(cs_platform *p, const char *v, const char *at,
                                  struct cs_err *err)
{
	if (strcmp(v, "round-robin") == 0) {
		free(p->bind);
		p->bind = NULL;
		p->nbind = 0;
		return CS_OK;
	}
	int32_t *b = NULL;
	int32_t n = 0, cap = 0;
	for (const char *s = v;;) {
		while (*s == ' ' || *s == '\t' || *s == ',')
			s++;
		if (!*s)
			break;
		char *end;
		errno = 0;
		long x = strtol(s, &end, 10);
		if (errno || end == s || (*end && *end != ' ' && *end != '\t' && *end != ',') || x < 0 ||
		    x >= (1 << 20)) {
			free(b);
			return cs__fail(err, CS_EINVAL,
			                "%snic_binding: entry %d: expected round-robin or one NIC index "
			                "(0..nics_per_node - 1) per local rank", at, (int)n + 1);
		}
		if (n == cap) {
			cap = cap ? 2 * cap : 16;
			int32_t *q = realloc(b, (size_t)cap * sizeof *q);
			if (!q) {
				free(b);
				return cs__fail(err, CS_ENOMEM, "out of memory");
			}
			b = q;
		}
		b[n++] = (int32_t)x;
		s = end;
	}
	if (n == 0)
		return cs__fail(err, CS_EINVAL, "%snic_binding: empty (round-robin, or a NIC per local "
		                "rank)", at);
	free(p->bind);
	p->bind = b;
	p->nbind = n;
	return CS_OK;
}

/* The fields that must agree with each other: the NICs with the ranks
 * per node, the routing with the topology. */
static enum cs_status check_nics(const cs_platform *p, const char *origin, struct cs_err *err)
{
	if (p->block[0] && (p->topo != CS_TOPO_TORUS || p->torus[0] % p->block[0] ||
	                    p->torus[1] % p->block[1] || p->torus[2] % p->block[2]))
		return cs__fail(err, CS_EINVAL,
		                "%storus_block: %dx%dx%d does not tile the topology (a torus whose sides "
		                "are whole blocks)", origin, (int)p->block[0], (int)p->block[1],
		                (int)p->block[2]);
	if (p->routing != CS_ROUTE_MINIMAL && p->topo != CS_TOPO_DRAGONFLY)
		return cs__fail(err, CS_EINVAL,
		                "%srouting: %s is a dragonfly's (a torus, fat tree or crossbar routes "
		                "minimally)", origin, p->routing == CS_ROUTE_VALIANT ? "valiant" : "ugal");
	if (p->nics_per_node > p->ranks_per_node)
		return cs__fail(err, CS_EINVAL,
		                "%snics_per_node: %d NICs for %d ranks per node (each NIC serves at least "
		                "one rank)", origin, (int)p->nics_per_node, (int)p->ranks_per_node);
	if (!p->bind)
		return CS_OK;
	if (p->nbind != p->ranks_per_node)
		return cs__fail(err, CS_EINVAL,
		                "%snic_binding: %d entries for %d ranks per node (one NIC per local rank, "
		                "or round-robin)", origin, (int)p->nbind, (int)p->ranks_per_node);
	for (int32_t i = 0; i < p->nbind; i++)
		if (p->bind[i] >= p->nics_per_node)
			return cs__fail(err, CS_EINVAL,
			                "%snic_binding: entry %d: NIC %d of a node with %d (0..%d)", origin,
			                (int)i + 1, (int)p->bind[i], (int)p->nics_per_node,
			                (int)p->nics_per_node - 1);
	return CS_OK;
}

static double by_ranks(const struct cs__by_ranks *t, int64_t ranks, double below)
{
	const int32_t n = t->n;
	if (n == 0 || ranks < t->ranks[0])
		return below;
	for (int32_t i = 0; i + 1 < n; i++)
		if (ranks < t->ranks[i + 1]) {
			const double f = (double)(ranks - t->ranks[i]) / (double)(t->ranks[i + 1] - t->ranks[i]);
			return t->value[i] + f * (t->value[i + 1] - t->value[i]);
		}
	return t->value[n - 1];
}

double cs__net_loopback(const cs_platform *p, int64_t ranks)
{
	return by_ranks(&p->lbr, ranks, p->loopback_bandwidth);
}

double cs__net_loopback_latency(const cs_platform *p, int64_t ranks)
{
	return by_ranks(&p->lbl, ranks, p->loopback_latency);
}

/* A rank's part of a node's loopback `rate`: each byte is copied twice. */
static double copy_part(double rate, int64_t ranks)
{
	return 2 * rate / (double)(ranks > 1 ? ranks : 1);
}

double cs__net_rank_copy(const cs_platform *p, int64_t ranks)
{
	if (!p->loopback_per_rank)
		return INFINITY;
	return copy_part(cs__net_loopback(p, ranks), ranks);
}

double cs__net_loopback_peak(const cs_platform *p, int64_t ranks, bool rank_part)
{
	const double fixed = rank_part ? cs__net_rank_copy(p, ranks) : cs__net_loopback(p, ranks);
	struct cs__load_rule r;
	if (!cs__net_loopback_load(p, ranks, rank_part, &r))
		return fixed;
	return r.c_hi > fixed ? r.c_hi : fixed;
}

bool cs__net_loopback_load(const cs_platform *p, int64_t ranks, bool rank_part,
                           struct cs__load_rule *rule)
{
	if (p->lba.n == 0 || ranks < p->lba.ranks[0] || ranks < 3 || (rank_part && !p->loopback_per_rank))
		return false;
	const double lo = cs__net_loopback(p, ranks), hi = by_ranks(&p->lba, ranks, lo);
	/* a node's flows: R in pairs, R (R - 1) all to all; a rank's own (its
	 * sends and receives): 2 and 2 (R - 1); c_lo is then the capacity the
	 * resource has without the table (cs__net_loopback, cs__net_rank_copy) */
	const double per = rank_part ? 2 : (double)ranks;
	*rule = (struct cs__load_rule){.n_lo = per, .n_hi = per * (double)(ranks - 1),
	                               .c_lo = rank_part ? copy_part(lo, ranks) : lo,
	                               .c_hi = rank_part ? copy_part(hi, ranks) : hi};
	return true;
}

static enum cs_status set_field(cs_platform *p, const char *key, const char *v, const char *at,
                                struct cs_err *err)
{
	if (strcmp(key, "name") == 0) {
		if (!*v || strlen(v) >= sizeof p->name)
			return cs__fail(err, CS_EINVAL, "%sname: empty or longer than %zu characters", at,
			                sizeof p->name - 1);
		snprintf(p->name, sizeof p->name, "%s", v);
		return CS_OK;
	}
	if (strcmp(key, "topology") == 0)
		return set_topology(p, v, at, err);
	if (strcmp(key, "mapping") == 0)
		return set_mapping(p, v, at, err);
	if (strcmp(key, "loopback_by_ranks") == 0)
		return set_by_ranks(&p->lbr, key, true, v, at, err);
	if (strcmp(key, "loopback_alltoall_by_ranks") == 0)
		return set_by_ranks(&p->lba, key, true, v, at, err);
	if (strcmp(key, "loopback_latency_by_ranks") == 0)
		return set_by_ranks(&p->lbl, key, false, v, at, err);
	if (strcmp(key, "nic_binding") == 0)
		return set_binding(p, v, at, err);
	if (strcmp(key, "torus_block") == 0)
		return set_block(p, v, at, err);
	if (strcmp(key, "routing") == 0) {
		if (strcmp(v, "minimal") == 0)
			p->routing = CS_ROUTE_MINIMAL;
		else if (strcmp(v, "valiant") == 0)
			p->routing = CS_ROUTE_VALIANT;
		else if (strcmp(v, "ugal") == 0)
			p->routing = CS_ROUTE_UGAL;
		else
			return cs__fail(err, CS_EINVAL, "%srouting: '%s': expected minimal, valiant or ugal",
			                at, v);
		return CS_OK;
	}
	if (strcmp(key, "loopback_per_rank") == 0)
		return set_either(&p->loopback_per_rank, key, v, "yes", "no", "yes", at, err);
	if (strcmp(key, "loopback_progress") == 0) {
		if (strcmp(v, "both") == 0) {
			p->progress_in_calls = p->progress_receiver = true;
			return CS_OK;
		}
		if (strcmp(v, "async") != 0 && strcmp(v, "calls") != 0)
			return cs__fail(err, CS_EINVAL, "%s%s: '%s': expected async, calls or both", at, key,
			                v);
		p->progress_receiver = false;
		p->progress_in_calls = strcmp(v, "calls") == 0;
		return CS_OK;
	}
	if (strcmp(key, "blend_cost") == 0)
		return set_either(&p->blend_joins, key, v, "input", "joins", "joins", at, err);
	if (strcmp(key, "send_order") == 0) {
		if (strcmp(v, "plain") == 0)
			p->order = CS_ORDER_PLAIN;
		else if (strcmp(v, "staggered") == 0)
			p->order = CS_ORDER_STAGGERED;
		else
			return cs__fail(err, CS_EINVAL, "%ssend_order: '%s': expected plain or staggered", at,
			                v);
		return CS_OK;
	}
	const struct field *f = find_field(key);
	if (!f)
		return cs__fail(err, CS_EINVAL, "%s'%s': unknown field (see docs/network.md)", at, key);
	if (f->type == F_INT) {
		int32_t x;
		if (!parse_int32(v, (int64_t)f->min, (int64_t)f->max, &x))
			return cs__fail(err, CS_EINVAL, "%s%s: '%s': an integer in %.0f..%.0f (%s)", at, key,
			                v, f->min, f->max, f->what);
		*(int32_t *)(void *)((char *)p + f->off) = x;
		return CS_OK;
	}
	char *end;
	errno = 0;
	double x = strtod(v, &end);
	if (errno || end == v || *end || !isfinite(x) || x > f->max ||
	    (f->strict ? !(x > f->min) : !(x >= f->min)))
		return cs__fail(err, CS_EINVAL, "%s%s: '%s' is not a number %s %g and <= %g (%s)", at,
		                key, v, f->strict ? ">" : ">=", f->min, f->max, f->what);
	*dfield(p, f) = x;
	return CS_OK;
}

static cs_platform *platform_new(void)
{
	cs_platform *p = calloc(1, sizeof *p);
	if (!p)
		return NULL;
	/* Defaults for fields a file leaves out: one rank per node, no
	 * per-message CPU cost, unlimited NIC queues, plain order. */
	snprintf(p->name, sizeof p->name, "platform");
	p->topo = CS_TOPO_CROSSBAR;
	p->ranks_per_node = 1;
	p->cores_per_node = 1;
	p->nics_per_node = 1;
	p->ft_oversubscription = 1;
	p->df_global_links = 1;
	p->routing = CS_ROUTE_MINIMAL;
	p->order = CS_ORDER_PLAIN;
	p->mapping = CS_MAP_LINEAR;
	return p;
}


enum cs_status cs_platform_parse(const char *text, const char *origin, cs_platform **out,
                                 struct cs_err *err)
{
	*out = NULL;
	cs_platform *p = platform_new();
	if (!p)
		return cs__fail(err, CS_ENOMEM, "out of memory");
	bool seen[sizeof required / sizeof required[0]] = {false};
	bool dragonfly_global = false;
	enum cs_status st = CS_OK;
	int lineno = 0;
	/* the fields given so far and their lines: a second one is refused
	 * (the last line silently winning let a stray line change a machine) */
	struct given {
		char key[64];
		int line;
	} given[128];
	size_t ngiven = 0;
	const char *s = text;
	while (*s && st == CS_OK) {
		lineno++;
		const char *eol = strchr(s, '\n');
		size_t len = eol ? (size_t)(eol - s) : strlen(s);
		char line[1024];
		if (len >= sizeof line) {
			st = cs__fail(err, CS_EINVAL, "%s:%d: line longer than %zu characters", origin, lineno,
			              sizeof line - 1);
			break;
		}
		memcpy(line, s, len);
		line[len] = 0;
		s += len + (eol ? 1 : 0);
		char *hash = strchr(line, '#');
		if (hash)
			*hash = 0;
		char *a = line;
		while (isspace((unsigned char)*a))
			a++;
		char *z = a + strlen(a);
		while (z > a && isspace((unsigned char)z[-1]))
			*--z = 0;
		if (!*a)
			continue;
		char *eq = strchr(a, '=');
		char at[96];
		snprintf(at, sizeof at, "%s:%d: ", origin, lineno);
		if (!eq) {
			st = cs__fail(err, CS_EINVAL, "%sexpected 'key = value', got '%s'", at, a);
			break;
		}
		char *k = a, *v = eq + 1;
		*eq = 0;
		for (char *e = eq; e > k && isspace((unsigned char)e[-1]);)
			*--e = 0;
		while (isspace((unsigned char)*v))
			v++;
		size_t g = 0;
		while (g < ngiven && strcmp(given[g].key, k) != 0)
			g++;
		if (g < ngiven) {
			st = cs__fail(err, CS_EINVAL, "%s%s: given twice, on lines %d and %d", at, k,
			              given[g].line, lineno);
			break;
		}
		st = set_field(p, k, v, at, err);
		/* set_field refused any key that is not a field, so they are few */
		if (st == CS_OK && ngiven < sizeof given / sizeof given[0] &&
		    strlen(k) < sizeof given[0].key) {
			snprintf(given[ngiven].key, sizeof given[0].key, "%s", k);
			given[ngiven++].line = lineno;
		}
		for (size_t i = 0; i < sizeof required / sizeof required[0]; i++)
			if (strcmp(k, required[i]) == 0)
				seen[i] = true;
		if (strcmp(k, "global_bandwidth") == 0)
			dragonfly_global = true;
	}
	for (size_t i = 0; st == CS_OK && i < sizeof required / sizeof required[0]; i++)
		if (!seen[i])
			st = cs__fail(err, CS_EINVAL, "%s: %s: missing (every platform states it)", origin,
			              required[i]);
	if (st == CS_OK && p->topo == CS_TOPO_DRAGONFLY && !dragonfly_global)
		st = cs__fail(err, CS_EINVAL, "%s: global_bandwidth: missing (a dragonfly states it)",
		              origin);
	if (st == CS_OK) {
		char at[300];
		snprintf(at, sizeof at, "%s: ", origin);
		st = check_nics(p, at, err);
	}
	if (st != CS_OK) {
		cs_platform_free(p);
		return st;
	}
	*out = p;
	return CS_OK;
}

enum cs_status cs_platform_load(const char *path, cs_platform **out, struct cs_err *err)
{
	*out = NULL;
	FILE *f = fopen(path, "rb");
	if (!f)
		return cs__fail(err, CS_EIO, "%s: %s", path, strerror(errno));
	char *buf;
	size_t n;
	/* a platform is a few hundred bytes; 16 MiB is surely not one */
	enum cs_status st = cs__read_stream(f, path, (size_t)1 << 24, &buf, &n, err);
	fclose(f);
	if (st == CS_OK) {
		if (memchr(buf, 0, n))
			st = cs__fail(err, CS_EINVAL, "%s: a NUL byte: not a platform text", path);
		else
			st = cs_platform_parse(buf, path, out, err);
	}
	free(buf);
	return st;
}

enum cs_status cs_platform_set(cs_platform *p, const char *key, const char *value,
                               struct cs_err *err)
{
	/* a value that breaks the NIC fields' agreement is refused, and the
	 * platform left as it was */
	const int32_t rpn = p->ranks_per_node, npn = p->nics_per_node;
	const enum cs_routing routing = p->routing;
	const enum cs_topo topo = p->topo;
	int32_t torus[3], block[3];
	memcpy(torus, p->torus, sizeof torus);
	memcpy(block, p->block, sizeof block);
	int32_t *const bind = p->bind;
	const int32_t nbind = p->nbind;
	const bool binding = strcmp(key, "nic_binding") == 0;
	if (binding) {
		p->bind = NULL;
		p->nbind = 0;
	}
	enum cs_status st = set_field(p, key, value, "", err);
	if (st == CS_OK)
		st = check_nics(p, "", err);
	if (st != CS_OK) {
		if (binding) {
			free(p->bind);
			p->bind = bind;
			p->nbind = nbind;
		}
		p->ranks_per_node = rpn;
		p->nics_per_node = npn;
		p->routing = routing;
		p->topo = topo;
		memcpy(p->torus, torus, sizeof torus);
		memcpy(p->block, block, sizeof block);
		return st;
	}
	if (binding)
		free(bind);
	return CS_OK;
}

void cs_platform_free(cs_platform *p)
{
	if (!p)
		return;
	free(p->map);
	free(p->bind);
	free(p);
}

/* A field of one topology (the writer leaves it out of the others, and
 * cs_platform_get refuses it there). */
static bool other_topology(const cs_platform *p, const char *key)
{
	static const struct {
		const char *key;
		enum cs_topo topo;
	} only[] = {{"oversubscription", CS_TOPO_FAT_TREE}, {"global_bandwidth", CS_TOPO_DRAGONFLY},
	            {"global_links", CS_TOPO_DRAGONFLY},    {"routing", CS_TOPO_DRAGONFLY},
	            {"torus_block", CS_TOPO_TORUS}};
	for (size_t i = 0; i < sizeof only / sizeof *only; i++)
		if (strcmp(key, only[i].key) == 0)
			return p->topo != only[i].topo;
	return false;
}

enum cs_status cs_platform_get(const cs_platform *p, const char *key, char *buf, size_t cap,
                               struct cs_err *err)
{
	struct cs_platform_field pf = {0};
	bool known = false;
	for (size_t i = 0; !known && cs_platform_field(i, &pf); i++)
		known = strcmp(pf.key, key) == 0;
	if (!known)
		return cs__fail(err, CS_EINVAL, "'%s': unknown field (see docs/network.md)", key);
	/* the writer's text, so that a value reads as it is written */
	char *text = NULL;
	size_t len = 0;
	FILE *f = open_memstream(&text, &len);
	if (!f)
		return cs__fail(err, CS_ENOMEM, "out of memory reading %s", key);
	const enum cs_status st = cs_platform_write(p, f, err);
	if (fclose(f) != 0 || st != CS_OK) {
		free(text);
		return st != CS_OK ? st : cs__fail(err, CS_ENOMEM, "out of memory reading %s", key);
	}
	const size_t kl = strlen(key);
	const char *v = NULL;
	size_t vl = 0;
	for (const char *line = text; *line;) {
		const char *end = strchr(line, '\n');
		const size_t ll = end ? (size_t)(end - line) : strlen(line);
		if (ll >= kl + 3 && strncmp(line, key, kl) == 0 && strncmp(line + kl, " = ", 3) == 0) {
			v = line + kl + 3;
			vl = ll - kl - 3;
			break;
		}
		line += ll + (end != NULL);
	}
	if (!v && other_topology(p, key)) {
		free(text);
		return cs__fail(err, CS_EINVAL, "%s does not apply to this platform's topology", key);
	}
	if (!v) {
		v = pf.fallback;
		vl = strlen(v);
	}
	if (vl + 1 > cap) {
		free(text);
		return cs__fail(err, CS_ELIMIT, "%s: its value takes %zu bytes, the buffer %zu", key, vl + 1,
		                cap);
	}
	memcpy(buf, v, vl);
	buf[vl] = '\0';
	free(text);
	return CS_OK;
}

const char *cs_platform_name(const cs_platform *p) { return p->name; }

/* The shortest form that reads back to the same double. */
static void shortest(char *num, size_t cap, double x)
{
	for (int prec = 1; prec <= 17; prec++) {
		snprintf(num, cap, "%.*g", prec, x);
		if (strtod(num, NULL) == x)
			break;
	}
}

enum cs_status cs_platform_write(const cs_platform *p, FILE *f, struct cs_err *err)
{
	fprintf(f, "name = %s\n", p->name);
	switch (p->topo) {
	case CS_TOPO_CROSSBAR:
		fprintf(f, "topology = crossbar\n");
		break;
	case CS_TOPO_TORUS:
		fprintf(f, "topology = torus %dx%dx%d\n", (int)p->torus[0], (int)p->torus[1],
		        (int)p->torus[2]);
		if (p->block[0])
			fprintf(f, "torus_block = %dx%dx%d\n", (int)p->block[0], (int)p->block[1],
			        (int)p->block[2]);
		break;
	case CS_TOPO_FAT_TREE:
		fprintf(f, "topology = fat-tree %d %d\n", (int)p->ft_k, (int)p->ft_levels);
		break;
	case CS_TOPO_DRAGONFLY:
		fprintf(f, "topology = dragonfly %d %d %d\n", (int)p->df_groups, (int)p->df_routers,
		        (int)p->df_nodes);
		break;
	}
	for (size_t i = 0; i < sizeof fields / sizeof fields[0]; i++) {
		const struct field *fd = &fields[i];
		if (other_topology(p, fd->key))
			continue;
		if (fd->type == F_INT)
			fprintf(f, "%s = %d\n", fd->key, (int)*(const int32_t *)(const void *)((const char *)p + fd->off));
		else {
			char num[40];
			shortest(num, sizeof num, *dfield((cs_platform *)p, fd));
			fprintf(f, "%s = %s\n", fd->key, num);
		}
	}
	const struct {
		const char *key;
		const struct cs__by_ranks *t;
	} tables[] = {{"loopback_by_ranks", &p->lbr},
	              {"loopback_alltoall_by_ranks", &p->lba},
	              {"loopback_latency_by_ranks", &p->lbl}};
	for (size_t k = 0; k < sizeof tables / sizeof *tables; k++) {
		if (tables[k].t->n == 0)
			continue;
		fprintf(f, "%s =", tables[k].key);
		for (int32_t i = 0; i < tables[k].t->n; i++) {
			char num[40];
			shortest(num, sizeof num, tables[k].t->value[i]);
			fprintf(f, " %d:%s", (int)tables[k].t->ranks[i], num);
		}
		fprintf(f, "\n");
	}
	fprintf(f, "loopback_per_rank = %s\n", p->loopback_per_rank ? "yes" : "no");
	fprintf(f, "loopback_progress = %s\n",
	        !p->progress_in_calls ? "async" : p->progress_receiver ? "both" : "calls");
	fprintf(f, "blend_cost = %s\n", p->blend_joins ? "joins" : "input");
	if (p->bind) {
		fprintf(f, "nic_binding =");
		for (int32_t i = 0; i < p->nbind; i++)
			fprintf(f, " %d", (int)p->bind[i]);
		fprintf(f, "\n");
	} else {
		fprintf(f, "nic_binding = round-robin\n");
	}
	if (!other_topology(p, "routing"))
		fprintf(f, "routing = %s\n", p->routing == CS_ROUTE_VALIANT ? "valiant"
		                              : p->routing == CS_ROUTE_UGAL  ? "ugal"
		                                                             : "minimal");
	fprintf(f, "send_order = %s\n", p->order == CS_ORDER_STAGGERED ? "staggered" : "plain");
	switch (p->mapping) {
	case CS_MAP_LINEAR:
		fprintf(f, "mapping = linear\n");
		break;
	case CS_MAP_ROUND_ROBIN:
		fprintf(f, "mapping = round-robin\n");
		break;
	case CS_MAP_RANDOM:
		fprintf(f, "mapping = random:%llu\n", (unsigned long long)p->seed);
		break;
	case CS_MAP_FILE:
		fprintf(f, "mapping = file:%s\n", p->map_path);
		break;
	}
	if (ferror(f))
		return cs__fail(err, CS_EIO, "write error");
	return CS_OK;
}

cs_platform cs__net_job_platform(const cs_platform *p, int32_t nranks)
{
	cs_platform q = *p;
	if (p->topo != CS_TOPO_TORUS || !p->block[0])
		return q;
	/* The fewest blocks that hold the job's nodes, in a box of blocks no
	 * larger than the machine's, the most cubic of those (the smallest
	 * longest side, then the smallest middle one), x before y before z on
	 * a tie: how a Blue Gene scheduler hands a job a partition of
	 * midplanes, which is a torus of its own. */
	const int64_t per = (int64_t)p->block[0] * p->block[1] * p->block[2];
	const int64_t nodes = ((int64_t)nranks + p->ranks_per_node - 1) / p->ranks_per_node;
	const int64_t need = (nodes * p->nics_per_node + per - 1) / per;
	int64_t best[3] = {0, 0, 0}, bvol = 0, bmax = 0, bmid = 0;
	const int64_t mx = p->torus[0] / p->block[0], my = p->torus[1] / p->block[1],
	              mz = p->torus[2] / p->block[2];
	for (int64_t z = 1; z <= mz; z++)
		for (int64_t y = 1; y <= my; y++)
			for (int64_t x = 1; x <= mx; x++) {
				const int64_t v = x * y * z;
				if (v < need)
					continue;
				const int64_t hi = x > y ? (x > z ? x : z) : (y > z ? y : z);
				const int64_t lo = x < y ? (x < z ? x : z) : (y < z ? y : z);
				const int64_t mid = x + y + z - hi - lo;
				if (!bvol || v < bvol || (v == bvol && (hi < bmax || (hi == bmax && mid < bmid)))) {
					best[0] = x;
					best[1] = y;
					best[2] = z;
					bvol = v;
					bmax = hi;
					bmid = mid;
				}
			}
	if (bvol) {
		for (int d = 0; d < 3; d++)
			q.torus[d] = (int32_t)(best[d] * p->block[d]);
	}
	q.block[0] = q.block[1] = q.block[2] = 0;
	return q;
}

int64_t cs__net_endpoints(const cs_platform *p, int32_t nranks)
{
	switch (p->topo) {
	case CS_TOPO_TORUS:
		if (p->block[0]) {
			const cs_platform q = cs__net_job_platform(p, nranks);
			return (int64_t)q.torus[0] * q.torus[1] * q.torus[2];
		}
		return (int64_t)p->torus[0] * p->torus[1] * p->torus[2];
	case CS_TOPO_FAT_TREE: {
		int64_t n = 1;
		for (int32_t i = 0; i < p->ft_levels; i++)
			n *= p->ft_k;
		return n;
	}
	case CS_TOPO_DRAGONFLY:
		return (int64_t)p->df_groups * p->df_routers * p->df_nodes;
	case CS_TOPO_CROSSBAR:
	default:
		/* as many nodes as the ranks need, each with its NICs */
		return ((int64_t)nranks + p->ranks_per_node - 1) / p->ranks_per_node * p->nics_per_node;
	}
}

int64_t cs_platform_nodes(const cs_platform *p, int32_t nranks)
{
	return cs__net_endpoints(p, nranks) / p->nics_per_node;
}

/* splitmix64: a seeded permutation needs only a well-mixed stream. */
static uint64_t mix(uint64_t *s)
{
	uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
	return z ^ (z >> 31);
}

/* The NIC (endpoint) of the rank in slot `slot` of the machine. */
static int32_t nic_of(const cs_platform *p, int64_t slot)
{
	const int64_t r = p->ranks_per_node, k = p->nics_per_node;
	const int64_t local = slot % r;
	return (int32_t)(slot / r * k + (p->bind ? p->bind[local] : local % k));
}

enum cs_status cs__net_map(const cs_platform *p, int32_t n, int32_t *node, int32_t *nic,
                           int64_t *nnodes, int64_t *nendpoints, struct cs_err *err)
{
	const int64_t have = cs_platform_nodes(p, n);
	const int64_t r = p->ranks_per_node;
	const int64_t need = ((int64_t)n + r - 1) / r;
	*nnodes = have;
	*nendpoints = have * p->nics_per_node;
	if (need > have)
		return cs__fail(err, CS_EINVAL,
		                "platform %s: %d ranks at %d per node need %lld nodes; the topology has "
		                "%lld", p->name, (int)n, (int)r, (long long)need, (long long)have);
	/* Each mapping gives every rank a slot, node x R + local index: the
	 * node is where it runs, the local index picks its NIC. */
	switch (p->mapping) {
	case CS_MAP_LINEAR:
		for (int32_t i = 0; i < n; i++) {
			node[i] = (int32_t)(i / r);
			nic[i] = nic_of(p, i);
		}
		break;
	case CS_MAP_ROUND_ROBIN:
		/* over the nodes the job occupies, as `aprun -cc`'s cyclic placement */
		for (int32_t i = 0; i < n; i++) {
			node[i] = (int32_t)(i % need);
			nic[i] = nic_of(p, (int64_t)(i % need) * r + i / need);
		}
		break;
	case CS_MAP_RANDOM: {
		/* the R slots of each of the first `need` nodes, shuffled
		 * (Fisher-Yates): the same job size with its ranks scattered over
		 * the same nodes */
		int64_t slots = need * r;
		int32_t *v = malloc((size_t)slots * sizeof *v);
		if (!v)
			return cs__fail(err, CS_ENOMEM, "out of memory mapping ranks");
		for (int64_t i = 0; i < slots; i++)
			v[i] = (int32_t)i;
		uint64_t s = p->seed;
		for (int64_t i = slots - 1; i > 0; i--) {
			int64_t j = (int64_t)(mix(&s) % (uint64_t)(i + 1));
			int32_t t = v[i];
			v[i] = v[j];
			v[j] = t;
		}
		for (int32_t i = 0; i < n; i++) {
			node[i] = (int32_t)(v[i] / r);
			nic[i] = nic_of(p, v[i]);
		}
		free(v);
		break;
	}
	case CS_MAP_FILE: {
		/* the file lists each rank's slot, slot s on node s / R: an
		 * injection of the ranks into the machine's slots */
		if (p->nmap != n)
			return cs__fail(err, CS_EINVAL, "mapping file %s: %d entries for %d ranks", p->map_path,
			                (int)p->nmap, (int)n);
		const int64_t slots = have * r;
		bool *used = calloc((size_t)slots, sizeof *used);
		if (!used)
			return cs__fail(err, CS_ENOMEM, "out of memory mapping ranks");
		enum cs_status st = CS_OK;
		for (int32_t i = 0; i < n && st == CS_OK; i++) {
			if (p->map[i] >= slots || used[p->map[i]])
				st = cs__fail(err, CS_EINVAL,
				              "mapping file %s: rank %d: slot %d %s: each rank needs its own "
				              "slot in 0..%lld (nodes x ranks_per_node - 1)", p->map_path, (int)i,
				              (int)p->map[i], p->map[i] >= slots ? "out of range" : "repeated",
				              (long long)slots - 1);
			else {
				used[p->map[i]] = true;
				node[i] = (int32_t)(p->map[i] / r);
				nic[i] = nic_of(p, p->map[i]);
			}
		}
		free(used);
		return st;
	}
	}
	return CS_OK;
}

struct cs_net cs_platform_equation_net(const cs_platform *p, double bpp)
{
	return (struct cs_net){
		.latency = p->latency,
		.bandwidth = p->injection_bandwidth < p->ejection_bandwidth ? p->injection_bandwidth
		                                                            : p->ejection_bandwidth,
		.blend_rate = p->blend_rate,
		.bytes_per_pixel = bpp > 0 ? bpp : 16.0};
}

void cs_platform_describe(const cs_platform *p, char *buf, size_t cap)
{
	char topo[64], map[300];
	switch (p->topo) {
	case CS_TOPO_TORUS:
		snprintf(topo, sizeof topo, "torus %dx%dx%d", (int)p->torus[0], (int)p->torus[1],
		         (int)p->torus[2]);
		break;
	case CS_TOPO_FAT_TREE:
		snprintf(topo, sizeof topo, "fat-tree %d %d", (int)p->ft_k, (int)p->ft_levels);
		break;
	case CS_TOPO_DRAGONFLY:
		snprintf(topo, sizeof topo, "dragonfly %d %d %d", (int)p->df_groups, (int)p->df_routers,
		         (int)p->df_nodes);
		break;
	default:
		snprintf(topo, sizeof topo, "crossbar");
	}
	switch (p->mapping) {
	case CS_MAP_ROUND_ROBIN:
		snprintf(map, sizeof map, "round-robin");
		break;
	case CS_MAP_RANDOM:
		snprintf(map, sizeof map, "random:%llu", (unsigned long long)p->seed);
		break;
	case CS_MAP_FILE:
		snprintf(map, sizeof map, "file:%s", p->map_path);
		break;
	default:
		snprintf(map, sizeof map, "linear");
	}
	char nics[48] = "";
	if (p->nics_per_node > 1)
		snprintf(nics, sizeof nics, " and %d NICs", (int)p->nics_per_node);
	snprintf(buf, cap, "%s (%s, %d rank%s%s per node, %s order, %s mapping)", p->name, topo,
	         (int)p->ranks_per_node, p->ranks_per_node == 1 ? "" : "s", nics,
	         p->order == CS_ORDER_STAGGERED ? "staggered" : "plain", map);
}
