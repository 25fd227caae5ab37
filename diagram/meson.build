diagram_sources = files('graphviz.c')
