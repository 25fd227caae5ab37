/* compsched: schedule JSON (format "compsched-schedule", version 1).
 *
 * The writer is deterministic: the same schedule always gives the same
 * bytes, so golden files compare byte for byte, and reading a file back and
 * writing it again reproduces it exactly.
 *
 * Ownership: the writer borrows the schedule and the FILE; the string
 * variant hands the caller a malloc'd, NUL-terminated buffer to free().
 * The readers hand the caller a new schedule in *out (free it with
 * cs_schedule_free()); on failure *out is NULL. */
#ifndef COMPSCHED_JSON_H
#define COMPSCHED_JSON_H

#include <stdio.h>

#include <compsched/schedule.h>

#ifdef __cplusplus
extern "C" {
#endif

CS_API enum cs_status cs_schedule_write_json(const cs_schedule *s, FILE *out, struct cs_err *err);
CS_API enum cs_status cs_schedule_to_json(const cs_schedule *s, char **text, size_t *length,
                                          struct cs_err *err);

/* Parse and check types and field ranges, then run cs_schedule_validate():
 * a schedule that loads is a valid schedule.  Errors name the JSON path. */
CS_API enum cs_status cs_schedule_from_json(const char *text, size_t length, cs_schedule **out,
                                            struct cs_err *err);
/* The same from a stream, read to its end in pieces (never held whole);
 * the stream stays the caller's. */
CS_API enum cs_status cs_schedule_read_json(FILE *in, cs_schedule **out, struct cs_err *err);
/* `path` "-" reads standard input; messages start with the path. */
CS_API enum cs_status cs_schedule_load(const char *path, cs_schedule **out, struct cs_err *err);

#ifdef __cplusplus
}
#endif
#endif
