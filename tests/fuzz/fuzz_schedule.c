/* libFuzzer harness: the schedule JSON reader (text and stream) and
 * validator.  Any input must load or be refused with a message, the same
 * from a stream as from the text; one that loads must write back to JSON
 * that loads again to the same bytes (the writer is deterministic and the
 * loader keeps a file's order), and its cost model must build. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <compsched/compsched.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	cs_schedule *s = NULL, *viastream = NULL;
	struct cs_err err, serr;
	enum cs_status st = cs_schedule_from_json((const char *)data, size, &s, &err);
	/* fmemopen refuses an empty buffer */
	FILE *f = size ? fmemopen((void *)(uintptr_t)data, size, "rb") : NULL;
	if (f) {
		enum cs_status sst = cs_schedule_read_json(f, &viastream, &serr);
		fclose(f);
		if (sst != st || (st != CS_OK && strcmp(err.msg, serr.msg) != 0))
			__builtin_trap(); /* the two readers disagree */
	}
	if (st != CS_OK) {
		if (s || viastream || err.msg[0] == '\0')
			__builtin_trap(); /* a refusal returns nothing and says why */
		return 0;
	}
	char *a = NULL, *b = NULL;
	size_t la, lb;
	cs_schedule *t = NULL;
	cs_cost *c = NULL;
	if (viastream) {
		char *v = NULL;
		size_t lv;
		if (cs_schedule_to_json(viastream, &v, &lv, &err) != CS_OK ||
		    cs_schedule_to_json(s, &a, &la, &err) != CS_OK || lv != la || memcmp(a, v, la) != 0)
			__builtin_trap();
		free(v);
		free(a);
		a = NULL;
		cs_schedule_free(viastream);
	}
	if (cs_schedule_to_json(s, &a, &la, &err) != CS_OK ||
	    cs_schedule_from_json(a, la, &t, &err) != CS_OK ||
	    cs_schedule_to_json(t, &b, &lb, &err) != CS_OK || la != lb || memcmp(a, b, la) != 0 ||
	    cs_cost_create(s, &c, &err) != CS_OK)
		__builtin_trap();
	cs_cost_free(c);
	free(a);
	free(b);
	cs_schedule_free(t);
	cs_schedule_free(s);
	return 0;
}
