/* compsched: status codes and the caller-owned error context.
 *
 * Every fallible function returns an enum cs_status.  When it fails and the
 * caller passed a struct cs_err, the struct receives the same status and a
 * one-line message that names the problem (for schedules, the JSON path of
 * the offending field).  There is no global error state: the struct belongs
 * to the caller, typically on its stack, and may be NULL when the detail is
 * not wanted. */
#ifndef COMPSCHED_STATUS_H
#define COMPSCHED_STATUS_H

#ifdef __cplusplus
extern "C" {
#endif

#if defined(CS_BUILDING_LIBRARY)
#define CS_API __attribute__((visibility("default")))
#else
#define CS_API
#endif

enum cs_status {
	CS_OK = 0,
	CS_EINVAL,       /* an argument is out of range or malformed */
	CS_EUNSUPPORTED, /* the algorithm cannot handle this rank count */
	CS_ENOMEM,       /* an allocation failed */
	CS_EIO,          /* a file could not be read or written */
	CS_EPARSE,       /* the text is not well-formed JSON */
	CS_EFORMAT,      /* JSON that is not a compsched schedule (types, fields) */
	CS_EINVALID,     /* a schedule that is well formed but semantically wrong */
	CS_ELIMIT,       /* a size beyond the library's limits */
	CS_EINTERNAL,    /* a bug in compsched itself (please report it), never bad input */
	CS_EDEPENDENCY,  /* a library or plugin missing at run time or from this build
	                  * (a Graphviz renderer, the SimGrid module) */
	CS_ESTOPPED,     /* a computation stopped at the budget its caller set
	                  * (cs_time_options.max_visits): not an error of its input */
};

#define CS_ERR_MSG_SIZE 512

struct cs_err {
	enum cs_status status;
	char msg[CS_ERR_MSG_SIZE];
};

/* A static, never-NULL name for a status ("ok", "invalid argument", ...). */
CS_API const char *cs_status_str(enum cs_status status);

/* Reset an error context to CS_OK with an empty message.  NULL is accepted. */
CS_API void cs_err_clear(struct cs_err *err);

#ifdef __cplusplus
}
#endif
#endif
