/* A trace (struct cs_trace, network.h) as an OTF2 archive, which Vampir and
 * otf2-print read: the only file that includes OTF2 (-Dotf2, Debian's
 * libopen-trace-format2-dev).  Choices made here:
 *  - a location group (process) per rank, four locations (threads) in it:
 *    the rank itself, whose regions are the stages and whose events are
 *    the messages (MpiSend at a send's posting, MpiRecv when the receiver
 *    had it, tag = the stage), then "send", "receive wait" and "blend",
 *    the intervals of cs_rank_time as regions, as the JSON trace's threads;
 *  - one communicator, the ranks' world, whose members are the ranks' own
 *    locations, so that a viewer pairs each MpiSend with its MpiRecv;
 *  - timestamps in nanoseconds from the trace's start;
 *  - PATH.otf2 is the anchor file, PATH.def and PATH/ beside it (OTF2's
 *    archive layout), written in a temporary folder beside them and moved
 *    into place when whole, the anchor last. */
#define _XOPEN_SOURCE 700 /* nftw */
#include <errno.h>
#include <ftw.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <otf2/otf2.h>

#include "cs_otf2.h"

static OTF2_FlushType pre_flush(void *user, OTF2_FileType type, OTF2_LocationRef loc, void *caller,
                                bool final)
{
	(void)user, (void)type, (void)loc, (void)caller, (void)final;
	return OTF2_FLUSH;
}

static OTF2_TimeStamp post_flush(void *user, OTF2_FileType type, OTF2_LocationRef loc)
{
	(void)user, (void)type, (void)loc;
	return 0;
}

static const OTF2_FlushCallbacks flush = {.otf2_pre_flush = pre_flush,
                                          .otf2_post_flush = post_flush};

/* nanoseconds, never before the trace's start */
static OTF2_TimeStamp ns(double seconds)
{
	return seconds > 0 ? (OTF2_TimeStamp)llround(seconds * 1e9) : 0;
}

enum { L_RANK, L_SEND, L_RECV, L_BLEND, LOCATIONS };
enum { S_EMPTY, S_MACHINE, S_NODE, S_SEND, S_RECV, S_BLEND, S_WORLD, S_LOC0 };

/* A point event of a rank's own location: a message posted or in hand. */
struct point {
	OTF2_TimeStamp t;
	bool recv;
	uint32_t peer, tag;
	uint64_t bytes;
};

/* by stage, then time: a stage's messages inside its region */
static int by_time(const void *a, const void *b)
{
	const struct point *x = a, *y = b;
	if (x->tag != y->tag)
		return x->tag < y->tag ? -1 : 1;
	if (x->t != y->t)
		return x->t < y->t ? -1 : 1;
	return (int)x->recv - (int)y->recv;
}

static int rm_entry(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
	(void)sb, (void)flag, (void)ftw;
	return remove(path);
}

static void rm_tree(const char *path)
{
	nftw(path, rm_entry, 16, FTW_DEPTH | FTW_PHYS);
}

/* The events of every location into the open archive; the counts per
 * location into nev.  false when OTF2 refused a call or memory ran out. */
static bool write_events(OTF2_Archive *ar, const struct cs_trace *t, uint64_t *nev)
{
	const int32_t n = t->ranks;
	/* each rank's messages: its sends, then its receives */
	size_t *cnt = calloc((size_t)n + 1, sizeof *cnt);
	if (!cnt)
		return false;
	for (int64_t i = 0; i < t->nmessages; i++) {
		cnt[t->messages[i].src]++;
		cnt[t->messages[i].dst]++;
	}
	size_t most = 0;
	for (int32_t r = 0; r < n; r++)
		most = cnt[r] > most ? cnt[r] : most;
	struct point *pt = malloc((most ? most : 1) * sizeof *pt);
	bool ok = pt != NULL;
	for (int32_t r = 0; ok && r < n; r++) {
		size_t np = 0;
		for (int64_t i = 0; i < t->nmessages; i++) {
			const struct cs_message_time *m = &t->messages[i];
			if (m->src == r)
				pt[np++] = (struct point){ns(m->posted), false, (uint32_t)m->dst,
				                          (uint32_t)m->stage, (uint64_t)m->bytes};
			if (m->dst == r)
				pt[np++] = (struct point){ns(m->usable), true, (uint32_t)m->src,
				                          (uint32_t)m->stage, (uint64_t)m->bytes};
		}
		qsort(pt, np, sizeof *pt, by_time);
		for (int k = 0; ok && k < LOCATIONS; k++) {
			const OTF2_LocationRef loc = (OTF2_LocationRef)r * LOCATIONS + (OTF2_LocationRef)k;
			OTF2_EvtWriter *w = OTF2_Archive_GetEvtWriter(ar, loc);
			if (!w) {
				ok = false;
				break;
			}
			size_t p = 0;
			for (int32_t st = 1; ok && st <= t->stages; st++) {
				const struct cs_rank_time *x = &t->times[(size_t)(st - 1) * (size_t)n + (size_t)r];
				/* regions: the stages (0..stages-1), then send, receive
				 * wait and blend */
				const OTF2_RegionRef reg = k == L_RANK ? (OTF2_RegionRef)(st - 1)
				                                       : (OTF2_RegionRef)t->stages + (OTF2_RegionRef)(k - 1);
				const double t0 = k == L_BLEND ? x->blend_start : x->start;
				const double t1 = k == L_RANK   ? x->end
				                  : k == L_SEND ? x->send_end
				                  : k == L_RECV ? x->recv_end
				                                : x->blend_end;
				OTF2_TimeStamp a = ns(t0), b = ns(t1);
				b = b < a ? a : b;
				ok = OTF2_EvtWriter_Enter(w, NULL, a, reg) == OTF2_SUCCESS;
				/* the stage's messages, inside its region and in time order */
				while (ok && k == L_RANK && p < np && pt[p].tag == (uint32_t)st) {
					const OTF2_TimeStamp at = pt[p].t < a ? a : pt[p].t > b ? b : pt[p].t;
					ok = (pt[p].recv ? OTF2_EvtWriter_MpiRecv(w, NULL, at, pt[p].peer, 0,
					                                          pt[p].tag, pt[p].bytes)
					                 : OTF2_EvtWriter_MpiSend(w, NULL, at, pt[p].peer, 0,
					                                          pt[p].tag, pt[p].bytes)) ==
					     OTF2_SUCCESS;
					p++;
				}
				ok = ok && OTF2_EvtWriter_Leave(w, NULL, b, reg) == OTF2_SUCCESS;
			}
			ok = ok && OTF2_EvtWriter_GetNumberOfEvents(w, &nev[loc]) == OTF2_SUCCESS;
			ok = OTF2_Archive_CloseEvtWriter(ar, w) == OTF2_SUCCESS && ok;
		}
	}
	free(pt);
	free(cnt);
	return ok;
}

static bool write_defs(OTF2_Archive *ar, const struct cs_trace *t, const uint64_t *nev)
{
	const int32_t n = t->ranks;
	OTF2_GlobalDefWriter *g = OTF2_Archive_GetGlobalDefWriter(ar);
	if (!g)
		return false;
	double end = t->makespan;
	for (size_t i = 0; i < (size_t)t->stages * (size_t)n; i++)
		end = fmax(end, t->times[i].end);
	bool ok = OTF2_GlobalDefWriter_WriteClockProperties(g, 1000000000, 0, ns(end) + 1,
	                                                    OTF2_UNDEFINED_TIMESTAMP) == OTF2_SUCCESS;
	static const char *const fixed[] = {"", "machine", "node", "send", "receive wait", "blend",
	                                    "MPI_COMM_WORLD"};
	for (uint32_t i = 0; ok && i < S_LOC0; i++)
		ok = OTF2_GlobalDefWriter_WriteString(g, i, fixed[i]) == OTF2_SUCCESS;
	/* strings after the fixed ones: per stage its name, per rank its
	 * name, then its locations' */
	char name[64];
	const uint32_t s_stage = S_LOC0, s_rank = s_stage + (uint32_t)t->stages;
	for (int32_t st = 1; ok && st <= t->stages; st++) {
		if (t->gather && st == t->stages)
			snprintf(name, sizeof name, "gather");
		else
			snprintf(name, sizeof name, "stage %d", (int)st);
		ok = OTF2_GlobalDefWriter_WriteString(g, s_stage + (uint32_t)(st - 1), name) == OTF2_SUCCESS;
	}
	for (int32_t r = 0; ok && r < n; r++) {
		snprintf(name, sizeof name, "rank %d", (int)r);
		ok = OTF2_GlobalDefWriter_WriteString(g, s_rank + (uint32_t)r, name) == OTF2_SUCCESS;
	}
	/* regions: the stages, then the three intervals */
	for (int32_t st = 1; ok && st <= t->stages; st++)
		ok = OTF2_GlobalDefWriter_WriteRegion(g, (OTF2_RegionRef)(st - 1), s_stage + (uint32_t)(st - 1),
		                                      s_stage + (uint32_t)(st - 1), S_EMPTY,
		                                      OTF2_REGION_ROLE_CODE, OTF2_PARADIGM_USER,
		                                      OTF2_REGION_FLAG_NONE, S_EMPTY, 0, 0) == OTF2_SUCCESS;
	for (uint32_t k = 0; ok && k < 3; k++)
		ok = OTF2_GlobalDefWriter_WriteRegion(g, (OTF2_RegionRef)t->stages + k, S_SEND + k,
		                                      S_SEND + k, S_EMPTY,
		                                      k == 2 ? OTF2_REGION_ROLE_FUNCTION
		                                             : OTF2_REGION_ROLE_POINT2POINT,
		                                      k == 2 ? OTF2_PARADIGM_USER : OTF2_PARADIGM_MPI,
		                                      OTF2_REGION_FLAG_NONE, S_EMPTY, 0, 0) == OTF2_SUCCESS;
	ok = ok && OTF2_GlobalDefWriter_WriteSystemTreeNode(g, 0, S_MACHINE, S_NODE,
	                                                     OTF2_UNDEFINED_SYSTEM_TREE_NODE) ==
	               OTF2_SUCCESS;
	static const uint32_t thread_name[LOCATIONS] = {0, S_SEND, S_RECV, S_BLEND};
	for (int32_t r = 0; ok && r < n; r++) {
		ok = OTF2_GlobalDefWriter_WriteLocationGroup(g, (OTF2_LocationGroupRef)r,
		                                             s_rank + (uint32_t)r,
		                                             OTF2_LOCATION_GROUP_TYPE_PROCESS, 0,
		                                             OTF2_UNDEFINED_LOCATION_GROUP) == OTF2_SUCCESS;
		for (int k = 0; ok && k < LOCATIONS; k++) {
			const OTF2_LocationRef loc = (OTF2_LocationRef)r * LOCATIONS + (OTF2_LocationRef)k;
			ok = OTF2_GlobalDefWriter_WriteLocation(g, loc,
			                                        k == L_RANK ? s_rank + (uint32_t)r : thread_name[k],
			                                        OTF2_LOCATION_TYPE_CPU_THREAD, nev[loc],
			                                        (OTF2_LocationGroupRef)r) == OTF2_SUCCESS;
		}
	}
	/* the world: its members are the ranks' own locations, and rank i of
	 * the communicator is member i */
	uint64_t *members = malloc(((size_t)n ? (size_t)n : 1) * sizeof *members);
	ok = ok && members;
	for (int32_t r = 0; ok && r < n; r++)
		members[r] = (uint64_t)r * LOCATIONS;
	ok = ok && OTF2_GlobalDefWriter_WriteGroup(g, 0, S_EMPTY, OTF2_GROUP_TYPE_COMM_LOCATIONS,
	                                           OTF2_PARADIGM_MPI, OTF2_GROUP_FLAG_NONE,
	                                           (uint32_t)n, members) == OTF2_SUCCESS;
	for (int32_t r = 0; ok && r < n; r++)
		members[r] = (uint64_t)r;
	ok = ok && OTF2_GlobalDefWriter_WriteGroup(g, 1, S_EMPTY, OTF2_GROUP_TYPE_COMM_GROUP,
	                                           OTF2_PARADIGM_MPI, OTF2_GROUP_FLAG_NONE,
	                                           (uint32_t)n, members) == OTF2_SUCCESS;
	free(members);
	ok = ok && OTF2_GlobalDefWriter_WriteComm(g, 0, S_WORLD, 1, OTF2_UNDEFINED_COMM,
	                                          OTF2_COMM_FLAG_NONE) == OTF2_SUCCESS;
	return ok;
}

int trace_write_otf2(const char *path, const struct cs_trace *t, char *msg, size_t cap)
{
	const size_t len = strlen(path);
	if (len < 6 || strcmp(path + len - 5, ".otf2") != 0) {
		snprintf(msg, cap, "%s: an OTF2 trace's name ends in .otf2", path);
		return 2;
	}
	/* DIR/NAME.otf2: DIR and NAME */
	char dir[4096], name[1024], tmp[4200];
	const char *slash = strrchr(path, '/');
	snprintf(dir, sizeof dir, "%.*s", slash ? (int)(slash - path) : 1, slash ? path : ".");
	if (slash == path)
		snprintf(dir, sizeof dir, "/");
	snprintf(name, sizeof name, "%.*s", (int)(len - 5 - (size_t)(slash ? slash + 1 - path : 0)),
	         slash ? slash + 1 : path);
	if (snprintf(tmp, sizeof tmp, "%s/.%s.otf2-XXXXXX", dir, name) >= (int)sizeof tmp) {
		snprintf(msg, cap, "%s: the name is too long", path);
		return 2;
	}
	if (!mkdtemp(tmp)) {
		snprintf(msg, cap, "cannot write %s: %s", path, strerror(errno));
		return 2;
	}
	OTF2_Archive *ar = OTF2_Archive_Open(tmp, name, OTF2_FILEMODE_WRITE, 1024 * 1024,
	                                     4 * 1024 * 1024, OTF2_SUBSTRATE_POSIX,
	                                     OTF2_COMPRESSION_NONE);
	const size_t nloc = (size_t)t->ranks * LOCATIONS;
	uint64_t *nev = calloc(nloc ? nloc : 1, sizeof *nev);
	bool ok = ar && nev && OTF2_Archive_SetFlushCallbacks(ar, &flush, NULL) == OTF2_SUCCESS &&
	          OTF2_Archive_SetSerialCollectiveCallbacks(ar) == OTF2_SUCCESS &&
	          OTF2_Archive_SetCreator(ar, t->source ? t->source : "compsched") == OTF2_SUCCESS &&
	          OTF2_Archive_SetDescription(ar, t->title ? t->title : "") == OTF2_SUCCESS &&
	          OTF2_Archive_OpenEvtFiles(ar) == OTF2_SUCCESS;
	ok = ok && write_events(ar, t, nev);
	ok = ok && OTF2_Archive_CloseEvtFiles(ar) == OTF2_SUCCESS;
	/* every location's definitions are global; readers still open each
	 * location's own (empty) file */
	ok = ok && OTF2_Archive_OpenDefFiles(ar) == OTF2_SUCCESS;
	for (size_t l = 0; ok && l < nloc; l++) {
		OTF2_DefWriter *d = OTF2_Archive_GetDefWriter(ar, (OTF2_LocationRef)l);
		ok = d && OTF2_Archive_CloseDefWriter(ar, d) == OTF2_SUCCESS;
	}
	ok = ok && OTF2_Archive_CloseDefFiles(ar) == OTF2_SUCCESS;
	ok = ok && write_defs(ar, t, nev);
	if (ar)
		ok = OTF2_Archive_Close(ar) == OTF2_SUCCESS && ok;
	free(nev);
	/* into place: the definitions and the locations' folder, then the
	 * anchor, which is what a reader opens */
	static const char *const parts[] = {".def", "", ".otf2"};
	for (int i = 0; ok && i < 3; i++) {
		char from[8400], to[8400];
		if (snprintf(from, sizeof from, "%s/%s%s", tmp, name, parts[i]) >= (int)sizeof from ||
		    snprintf(to, sizeof to, "%s/%s%s", dir, name, parts[i]) >= (int)sizeof to) {
			ok = false;
			break;
		}
		if (i == 1)
			rm_tree(to); /* an earlier trace's locations */
		ok = rename(from, to) == 0;
	}
	if (!ok)
		snprintf(msg, cap, "cannot write %s: %s", path,
		         errno ? strerror(errno) : "OTF2 refused the trace");
	rm_tree(tmp);
	return ok ? 0 : 2;
}
