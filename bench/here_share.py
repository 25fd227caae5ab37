#!/usr/bin/env python3
"""A sizing of the term the `here` platform lacks (BENCHMARKS.md, issue 12
item 7): if every rank of a node is runnable (the waiting ones poll), a
rank's CPU work runs at C / R of a core when R ranks share C cores, and the
composite takes at least W R / C, W one rank's work: the copies into and
out of the shared segment of what it sends and receives (at the calibrated
copy rate, B_sendrecv), its blends (B_blend) and the intake scan of its
image.  W from the schedule's per-stage maxima (compsched.plan().cost()).

    bench/here.sh > here.tsv; python3 bench/here_share.py < here.tsv
"""
import collections
import sys

import compsched

COPY, BLEND, SCAN, CORES = 1.96e10, 3.17e10, 1.96e10, 2  # network/presets.c `here`

measured = collections.defaultdict(list)
for line in sys.stdin:
    f = line.rstrip("\n").split("\t")
    if len(f) == 6 and f[0].isdigit():
        measured[(int(f[1]), f[2])].append(float(f[3]))
print("N\talgorithm\tW_ms\tW_R_over_C_ms\tmeasured_ms\tratio")
for (n, alg), ms in sorted(measured.items()):
    s = compsched.plan(alg, n, (1024, 768))
    st = s.cost().stages
    w = ((st["max_psend"].sum() + st["max_precv"].sum()) * 16 / COPY +
         st["max_pblend"].sum() * 16 / BLEND + s.pixels * 16 / SCAN)
    est = w * n / CORES
    print(f"{n}\t{alg}\t{w * 1e3:.2f}\t{est * 1e3:.2f}\t{min(ms) * 1e3:.2f}-{max(ms) * 1e3:.2f}\t"
          f"{est / max(ms):.2f}-{est / min(ms):.2f}")
