/* compsched: pictures, libcompsched-diagram's API (`pkg-config --cflags
 * --libs compsched-diagram`), kept out of libcompsched so that a renderer
 * or a Python user compositing images loads neither Graphviz nor libpng.
 *
 * Diagrams of a schedule, drawn with Graphviz (cgraph builds the graph, gvc
 * lays it out and renders it; nothing shells out to `dot`):
 *
 *  - the compositing tree: leaves are the ranks in visibility order, each
 *    internal node is a group, labelled with its stage and its ranks in
 *    image-partition assignment order (the paper's Figures 1-3, left);
 *  - the communication matrix of each stage: a grid whose cell (row src,
 *    column dst) is shaded by the pixels src sends dst in that stage
 *    (Figures 1-3, right).
 *
 * and images as PNG (libpng): 8-bit RGBA with straight (un-premultiplied)
 * alpha.
 *
 * Ownership: the caller owns the FILE and the pixel buffers; these
 * functions neither close the FILE nor keep any pointer to the schedule or
 * the pixels.  Rendering SVG or PNG makes one
 * Graphviz context for the process on first use and keeps it (Graphviz's
 * plugins hold process-wide state); like Graphviz, not thread-safe. */
#ifndef COMPSCHED_DIAGRAM_H
#define COMPSCHED_DIAGRAM_H

#include <stdio.h>

#include <compsched/schedule.h>

#ifdef __cplusplus
extern "C" {
#endif

enum cs_diagram_format {
	CS_DIAGRAM_DOT, /* the graph as DOT text, before layout */
	CS_DIAGRAM_SVG,
	CS_DIAGRAM_PNG,
};

/* "dot", "svg" or "png". */
CS_API enum cs_status cs_diagram_format_parse(const char *name, enum cs_diagram_format *out,
                                              struct cs_err *err);

/* The compositing tree.  Nodes: "r<rank>" for leaves, "s<stage>g<group>"
 * for groups; edges point from a group to its children, front child first. */
CS_API enum cs_status cs_draw_tree(const cs_schedule *s, enum cs_diagram_format format, FILE *out,
                                   struct cs_err *err);

/* The communication matrices of every stage, side by side (stage = 0) or of
 * one stage.  A matrix has N x N cells, so N is limited to CS_MATRIX_MAX_RANKS;
 * larger schedules are refused with CS_ELIMIT. */
#define CS_MATRIX_MAX_RANKS 128
CS_API enum cs_status cs_draw_matrix(const cs_schedule *s, int32_t stage,
                                     enum cs_diagram_format format, FILE *out,
                                     struct cs_err *err);

/* Premultiplied float RGBA to an 8-bit straight-alpha PNG. */
CS_API enum cs_status cs_png_write(FILE *f, const float *rgba, int64_t width, int64_t height,
                                   struct cs_err *err);

#ifdef __cplusplus
}
#endif
#endif
