/* The storage formats a schedule's pixels travel and rest in (simulate.h):
 * names, sizes, and the simulator's default options. */
#include <string.h>

#include <compsched/simulate.h>

#include "core.h"

const char *cs_format_name(enum cs_format f)
{
	switch (f) {
	case CS_RGBA32F: return "rgba32f";
	case CS_RGBA16F: return "rgba16f";
	case CS_RGBA8: return "rgba8";
	}
	return "unknown";
}

size_t cs_format_bytes(enum cs_format f)
{
	switch (f) {
	case CS_RGBA32F: return 16;
	case CS_RGBA16F: return 8;
	case CS_RGBA8: return 4;
	}
	return 16;
}

enum cs_status cs_format_parse(const char *name, enum cs_format *out, struct cs_err *err)
{
	static const enum cs_format all[] = {CS_RGBA32F, CS_RGBA16F, CS_RGBA8};
	for (size_t i = 0; name && i < 3; i++)
		if (strcmp(name, cs_format_name(all[i])) == 0) {
			*out = all[i];
			return CS_OK;
		}
	return cs__fail(err, CS_EINVAL, "unknown pixel format '%s' (known: rgba32f, rgba16f, rgba8)",
	                name ? name : "(null)");
}

struct cs_sim_options cs_sim_options_default(void)
{
	return (struct cs_sim_options){.format = CS_RGBA32F};
}
