#!/usr/bin/env python3
"""The paper's Figure 7 from Python: 2-3 swap's Nsendrecv (equation 9, the
per-stage maxima of partners summed over stages) for N = 1..1024 at
1024^2, against Table 1's bound 4 ceil(log2 N) and the paper's average
1.98 x (stages), drawn with matplotlib from compsched.sweep.

    python3 python/examples/figure7.py [OUT.png] [--max N]

It prints the figures it draws: the mean of Nsendrecv over ceil(log2 N)
and over the stage count floor(log2 N) (REPRODUCTION.md says why both).
"""
import sys

import matplotlib
matplotlib.use("Agg")  # a file, no display
import matplotlib.pyplot as plt
import numpy as np

import compsched


def main():
    args = sys.argv[1:]
    top = 1024
    if "--max" in args:
        i = args.index("--max")
        top = int(args[i + 1])
        del args[i:i + 2]
    out = args[0] if args else "figure7.png"
    rows = compsched.sweep("2-3-swap", range(1, top + 1), (1024, 1024), frame=False)
    n = rows["ranks"]
    nsr = rows["nsendrecv"]
    ceil_lg = np.ceil(np.log2(np.maximum(n, 1)))
    floor_lg = np.floor(np.log2(np.maximum(n, 1)))
    has = n >= 2
    print(f"N = 2..{top}: mean Nsendrecv / ceil(log2 N) = {np.mean(nsr[has] / ceil_lg[has]):.4f}, "
          f"/ floor(log2 N) = {np.mean(nsr[has] / floor_lg[has]):.4f} (paper: 1.98); "
          f"largest {nsr.max()} at N = {n[np.argmax(nsr)]}, bound 4 ceil(log2 N) "
          f"{'held' if np.all(nsr <= 4 * ceil_lg) else 'broken'}")
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(n, 4 * ceil_lg, lw=2, label="4 x ceil(log2 N) (Table 1)")
    ax.plot(n, nsr, ".", ms=3, label="2-3 swap, compsched")
    ax.plot(n, 1.98 * ceil_lg, "--", lw=1, label="paper average 1.98 x ceil(log2 N)")
    ax.plot(n, 1.98 * floor_lg, ":", lw=1, label="1.98 x floor(log2 N)")
    ax.set_xlabel("N")
    ax.set_ylabel("Nsendrecv")
    ax.set_title("Figure 7: 2-3 swap, maximum number of communications (1024^2)")
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
