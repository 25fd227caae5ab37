/* Status names and the caller's error context (status.h): the one place a
 * status becomes text. */
#include <stdarg.h>
#include <stdio.h>

#include "core.h"

const char *cs_status_str(enum cs_status status)
{
	switch (status) {
	case CS_OK: return "ok";
	case CS_EINVAL: return "invalid argument";
	case CS_EUNSUPPORTED: return "unsupported rank count";
	case CS_ENOMEM: return "out of memory";
	case CS_EIO: return "input/output error";
	case CS_EPARSE: return "malformed JSON";
	case CS_EFORMAT: return "not a compsched schedule";
	case CS_EINVALID: return "invalid schedule";
	case CS_ELIMIT: return "beyond limits";
	case CS_EINTERNAL: return "internal error";
	case CS_EDEPENDENCY: return "missing dependency";
	case CS_ESTOPPED: return "stopped at its budget";
	}
	return "unknown status";
}

void cs_err_clear(struct cs_err *err)
{
	if (err) {
		err->status = CS_OK;
		err->msg[0] = '\0';
	}
}

enum cs_status cs__fail(struct cs_err *err, enum cs_status status, const char *fmt, ...)
{
	if (err) {
		va_list ap;
		va_start(ap, fmt);
		vsnprintf(err->msg, sizeof err->msg, fmt, ap);
		va_end(ap);
		err->status = status;
	}
	return status;
}

const char *cs__private_abi(void)
{
	return CS__PRIVATE_ABI_STRING;
}
