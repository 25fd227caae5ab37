/* The OTF2 writer the programs share (otf2/otf2.c, built with -Dotf2):
 * the tools call it for `--trace NAME.otf2`.  Programs-internal, like the
 * CLI helpers: public compsched headers only, no OTF2 header here. */
#ifndef COMPSCHED_OTF2_H
#define COMPSCHED_OTF2_H

#include <stddef.h>

#include <compsched/network.h>

/* t as the OTF2 archive PATH (ending in .otf2, with PATH's .def and folder
 * beside it), whole or not at all; 0, or 2 with the reason in msg. */
int trace_write_otf2(const char *path, const struct cs_trace *t, char *msg, size_t cap);

#endif
