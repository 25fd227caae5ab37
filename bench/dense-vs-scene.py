#!/usr/bin/env python3
"""Per N, the dense ranking beside a scene's (REPRODUCTION.md, "Sparse
images"): both are `compare --format tsv` rows as bench/scale.sh ranking
writes them.  The next algorithm's margin is its time over the fastest, or
"at least" its lower bound over it when it was not timed (pruned by that
bound); an untimed one whose bound is below the fastest is named: the
ranking is not proven against it.
Usage: bench/dense-vs-scene.py DENSE.tsv SCENE.tsv"""
import csv
import sys
def rows(p):
    with open(p) as f:
        return list(csv.DictReader(f, delimiter='\t'))
dense = {}
for r in rows(sys.argv[1]):
    dense.setdefault(int(r['ranks']), []).append(r)
sparse = {}
for r in rows(sys.argv[2]):
    sparse.setdefault(int(r['ranks']), []).append(r)
def best(rs):
    t = [r for r in rs if r['simulated'] != '-' and r['fastest'] == '1']
    return t[0] if t else None
def fnum(x):
    return float(x)


def ms(t):
    return f"{1e3 * t:.2f} ms" if t >= 1e-3 else f"{1e6 * t:.1f} µs"
# the scene's part of bench/scale.sh's name: scale-PLATFORM-SIDE-SCENE[-KEY-VALUE].tsv
scene = sys.argv[2].rsplit('/', 1)[-1].removesuffix('.tsv').split('-', 3)[-1]
print(f"| N | dense: fastest | its time | {scene}: fastest | its time | next, over the fastest | dense / sparse time | sparse winner binds at |")
print("|---|---|---|---|---|---|---|---|")
for n in sorted(sparse):
    b = best(sparse[n]); d = best(dense.get(n, []))
    if not b: continue
    tb = fnum(b['simulated'])
    nxt = None
    for r in sparse[n]:
        if r['algorithm'] == b['algorithm']: continue
        if r['simulated'] != '-':
            v, how = fnum(r['simulated']), ''
        elif r['bound'] not in ('-', ''):
            v, how = fnum(r['bound']), 'bound'
        else:
            continue
        if v == tb: continue
        if v < tb:  # a bound below: not proven
            continue
        if nxt is None or v < nxt[0]:
            nxt = (v, how, r['algorithm'])
    unproven = [r['algorithm'] for r in sparse[n] if r['simulated'] == '-' and r['bound'] not in ('-', '') and fnum(r['bound']) < tb]
    nx = '-' if not nxt else f"{nxt[2]} {'at least ' if nxt[1] else ''}x{nxt[0]/tb:.2f}"
    if unproven: nx += f"; {', '.join(unproven)} bounded below it"
    dn = f"{d['algorithm']}" if d else '-'
    dt = ms(fnum(d['simulated'])) if d else '-'
    ratio = f"{fnum(d['simulated'])/tb:.0f}" if d else '-'
    bind = b['binding'].split(':')[0]
    print(f"| {n} | {dn} | {dt} | {b['algorithm']} | {ms(tb)} | {nx} | {ratio} | {bind} |")
