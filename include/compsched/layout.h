/* compsched: the public headers' layout, for language bindings.
 *
 * A binding that mirrors the headers' structs and constants by hand
 * (Python's ctypes, python/compsched/_lib.py) checks its copy against the
 * library it loaded, so that a change to a header fails at import instead
 * of corrupting memory.  The strings are static; nothing is allocated. */
#ifndef COMPSCHED_LAYOUT_H
#define COMPSCHED_LAYOUT_H

#include <stdint.h>

#include <compsched/status.h>

#ifdef __cplusplus
extern "C" {
#endif

/* "struct cs_candidate": its sizeof; "cs_candidate.bound": the field's
 * offsetof; "CS_CHOOSE_MAX", "CS_RGBA8": a constant's or an enumerator's
 * value.  -1 for a name it does not know (or NULL).  Covers the structs
 * a binding passes by value or reads in place (status.h, planner.h,
 * schedule.h's records, cost.h, choose.h, simulate.h's options and error,
 * network.h's options and stage times) and the constants that size or
 * select them. */
CS_API int64_t cs_layout(const char *name);

/* Memory the library allocated for the caller and says to free with
 * free() (cs_schedule_to_json's text): freed by the library's own free(),
 * for callers that do not share its C runtime (a binding).  NULL is
 * accepted. */
CS_API void cs_free(void *p);

#ifdef __cplusplus
}
#endif
#endif
