/* --trace FILE for both programs: trace-event JSON (Perfetto,
 * chrome://tracing), or an OTF2 archive (Vampir) when FILE ends in .otf2
 * and the build has OTF2 (otf2/). */
#include <string.h>

#include <compsched/network.h>

#include "cli.h"
#include "output.h"
#ifdef CS_HAVE_OTF2
#include "cs_otf2.h"
#endif

static bool is_otf2(const char *path)
{
	const size_t n = strlen(path);
	return n >= 5 && strcmp(path + n - 5, ".otf2") == 0;
}

int opt_trace(const char *path, struct cs_err *e)
{
#ifndef CS_HAVE_OTF2
	if (is_otf2(path)) {
		e->status = CS_EDEPENDENCY;
		snprintf(e->msg, sizeof e->msg,
		         "--trace %s: this build has no OTF2 (configure with -Dotf2=enabled and "
		         "libopen-trace-format2-dev installed), or name a .json trace",
		         path);
		return 2;
	}
#endif
	if (is_otf2(path) && strlen(path) == 5) {
		e->status = CS_EINVAL;
		snprintf(e->msg, sizeof e->msg, "--trace %s: an OTF2 trace needs a name before .otf2", path);
		return 2;
	}
	(void)path;
	return 0;
}

int write_trace(const char *path, const struct cs_trace *t, const cs_timing *model)
{
	struct cs_err err;
	if (is_otf2(path)) {
#ifdef CS_HAVE_OTF2
		if (trace_write_otf2(path, t, err.msg, sizeof err.msg)) {
			err.status = CS_EIO;
			return fail_err(&err);
		}
		return 0;
#else
		return fail("--trace %s: this build has no OTF2", path);
#endif
	}
	struct output o = {.f = NULL};
	if (!output_open(&o, path))
		return write_failed(path);
	const enum cs_status st = model ? cs_timing_write_trace(model, t->title, o.f, &err)
	                                : cs_trace_write(t, o.f, &err);
	if (st != CS_OK || !output_commit(&o)) {
		output_abort(&o);
		return write_failed(path);
	}
	return 0;
}
