"""The Python package against the command-line tool and numpy (pytest).

Run against the installed package (.ci/run): PYTHONPATH names its site
directory and COMPSCHED the installed `compsched`, whose output is the
reference for every comparison here.
"""
import ctypes
import json
import os
import re
import shutil
import subprocess
import tracemalloc

import numpy as np
import pytest

import compsched as cs

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(os.path.dirname(HERE))
CLI = os.environ.get("COMPSCHED") or shutil.which("compsched")


def run(*args, ok=True):
    assert CLI, "set COMPSCHED to the compsched program"
    p = subprocess.run([CLI, *args], capture_output=True, text=True)
    if ok:
        assert p.returncode == 0, p.stderr
    return p


def test_plan_save_load_round_trip_is_the_cli_file(tmp_path):
    for alg, n in [("2-3-swap", 7), ("radix-k", 12), ("binary-swap", 8), ("tree", 5)]:
        cli = tmp_path / f"{alg}-cli.json"
        run("plan", "-a", alg, "-n", str(n), "-p", "640x480", "-o", str(cli))
        ours = tmp_path / f"{alg}-py.json"
        s = cs.plan(alg, n, (640, 480))
        s.save(ours)
        assert ours.read_bytes() == cli.read_bytes()
        back = cs.Schedule.load(cli).validate()
        assert back.to_json() == s.to_json()
        again = tmp_path / f"{alg}-again.json"
        back.save(again)
        assert again.read_bytes() == cli.read_bytes()
        assert cs.Schedule.from_json(cli.read_text()).to_json() == s.to_json()
    assert (s.algorithm, s.ranks, s.width, s.height, s.pixels) == ("tree", 5, 640, 480, 640 * 480)


def test_auto_is_the_cli_choice(tmp_path):
    """plan("auto") and choose() pick what `compsched plan -a auto` picks,
    by equation 10 or, with a platform, by the simulated time, and list
    the candidates in the CLI's order."""
    cases = [((7, (1024, 768)), {}, []),
             ((12, (640, 480)), {"model": {"bandwidth": 1e8}}, ["--bandwidth", "1e8"]),
             ((8, (256, 256)), {"platform": "here"}, ["--platform", "here"]),
             ((8, (256, 256)), {"platform": "xt4", "ranks_per_node": 1},
              ["--platform", "xt4", "--ranks-per-node", "1"])]
    for (n, px), kw, flags in cases:
        cli = tmp_path / "cli.json"
        p = run("plan", "-a", "auto", "-n", str(n), "-p", f"{px[0]}x{px[1]}", *flags, "--explain",
                "-o", str(cli))
        s, cand = cs.choose(n, px, **kw)
        ours = tmp_path / "py.json"
        cs.plan("auto", n, px, **kw).save(ours)
        assert ours.read_bytes() == cli.read_bytes()
        s.save(ours)
        assert ours.read_bytes() == cli.read_bytes()
        # the --explain table's numbered rows (neither skipped nor pruned):
        # rank, name, k, ..., in the same order
        rows = [ln.split() for ln in p.stderr.splitlines() + p.stdout.splitlines()
                if re.match(r"^\s+\d+\s+[a-z0-9-]+\s", ln)]
        listed = cand[~cand["skipped"] & ~cand["pruned"]]
        assert [r[1] for r in rows] == list(listed["algorithm"])
        assert [r[2] for r in rows] == [",".join(map(str, k)) or "-" for k in listed["k"]]
        # and the pruned ones: named, with their bounds above the winner's time
        pruned = [ln.split()[1] for ln in p.stderr.splitlines() + p.stdout.splitlines()
                  if "pruned: lower bound" in ln]
        assert pruned == list(cand[cand["pruned"]]["algorithm"])
        assert (cand[cand["pruned"]]["bound"] > cand["simulated"][0]).all()
        timed = cand[~cand["skipped"] & ~cand["pruned"] & ~cand["untimed"]]
        key = timed["simulated"] if "platform" in kw else timed["t_comp"]
        assert (np.diff(key) >= 0).all()
        assert ((timed["simulated"] > 0) == ("platform" in kw)).all()
        assert ((timed["bound"] > 0) == ("platform" in kw)).all()
        assert (timed["bound"] <= timed["simulated"] * (1 + 1e-9)).all() or "platform" not in kw
        assert cand["algorithm"][0] == s.algorithm
    with pytest.raises(ValueError, match="apply to 'auto' only"):
        cs.plan("binary-swap", 4, 64, platform="xt4")
    with pytest.raises(ValueError, match="need a platform"):
        cs.choose(4, 64, ranks_per_node=2)
    with pytest.raises(cs.Error, match="not a preset"):
        cs.plan("auto", 4, 64, platform="xt5")
    with pytest.raises(cs.Error, match="ranks_per_node"):
        cs.choose(4, 64, platform="xt4", ranks_per_node=0)


def test_records_are_the_golden_schedule():
    path = os.path.join(SOURCE, "schedules", "2-3-swap-n7-1024x1024.json")
    gold = json.load(open(path))
    s = cs.plan("2-3-swap", 7, (1024, 1024))
    want = [(i + 1, m["src"], m["dst"], m["begin"], m["end"])
            for i, st in enumerate(gold["stages"]) for m in st["messages"]]
    got = [tuple(int(x) for x in r) for r in s.messages]
    assert got == want
    assert s.messages.dtype.names == ("stage", "src", "dst", "begin", "end")
    blends = [(i + 1, b["rank"], b["begin"], b["end"], list(b["sources"]))
              for i, st in enumerate(gold["stages"]) for b in st["blends"]]
    assert [(int(b["stage"]), int(b["rank"]), int(b["begin"]), int(b["end"]),
             b["sources"].tolist()) for b in s.blends] == blends
    assert [(int(p["rank"]), int(p["begin"]), int(p["end"])) for p in s.final] == \
        [(p["rank"], p["begin"], p["end"]) for p in gold["final"]]
    assert s.order.tolist() == gold["order"]
    # a loaded schedule gives the same arrays
    t = cs.Schedule.load(path)
    assert np.array_equal(t.messages, s.messages)


def _cli_cost(args):
    out = run("cost", *args).stdout
    tot = re.search(r"^Nsendrecv (\d+)\s+Psendrecv ([\d.]+) P\s+Pblend ([\d.]+) P", out, re.M)
    t10 = re.search(r"T_comp \(equation 10\) ([\d.]+) s = latency ([\d.]+) \+ transfer ([\d.]+) "
                    r"\+ blend ([\d.]+)", out)
    t8 = re.search(r"T_comp of the slowest rank \(equation 8\) ([\d.]+) s", out)
    rows = [tuple(float(x) for x in line.split()) for line in out.splitlines()
            if re.match(r"^\s+\d+\s+\d+\s+\d+\s+\d+\s+\d+\s", line)]
    return tot, t10, t8, rows


@pytest.mark.parametrize("alg,n", [("2-3-swap", 7), ("2-3-swap", 1000), ("direct-send", 6),
                                   ("radix-k", 64), ("reduced-binary-swap", 13)])
def test_cost_is_the_cli_cost(alg, n):
    model = {"latency": 2e-6, "bandwidth": 3.5e9, "blend_rate": 8e8}
    tot, t10, t8, rows = _cli_cost(["-a", alg, "-n", str(n), "-p", "1024x1024", "--latency", "2e-6",
                                    "--bandwidth", "3.5e9", "--blend-rate", "8e8"])
    c = cs.plan(alg, n, (1024, 1024)).cost(model)
    P = 1024 * 1024
    assert c.totals["nsendrecv"] == int(tot.group(1))
    assert round(c.totals["psendrecv"] / P, 6) == pytest.approx(float(tot.group(2)), abs=1e-6)
    assert round(c.totals["pblend"] / P, 6) == pytest.approx(float(tot.group(3)), abs=1e-6)
    p = c.prediction
    for k, g in zip(("t_comp", "t_latency", "t_transfer", "t_blend"), range(1, 5)):
        assert round(p[k], 6) == pytest.approx(float(t10.group(g)), abs=1e-6)
    assert round(p["t_comp_rank"], 6) == pytest.approx(float(t8.group(1)), abs=1e-6)
    assert len(rows) == len(c.stages)
    for row, st in zip(rows, c.stages):
        assert (int(row[0]), int(row[1]), int(row[2]), int(row[3]), int(row[4])) == \
            (st["stage"], st["messages"], st["max_nsend"], st["max_nrecv"], st["max_partners"])
    # equation 8 per stage, each the slowest rank's: their sum bounds the
    # slowest rank's own sum from above
    assert c.stages["time"].sum() >= p["t_comp_rank"] * (1 - 1e-12)


def test_sweep_is_the_cli_sweep():
    text = run("sweep", "-a", "2-3-swap,direct-send,binary-swap", "-n", "1..40", "-p",
               "1024x1024").stdout.splitlines()
    head = text[0].split("\t")
    got = cs.sweep(["2-3-swap", "direct-send", "binary-swap"], range(1, 41), (1024, 1024),
                   frame=False)
    assert list(got.dtype.names) == head
    assert len(got) == len(text) - 1
    with pytest.raises(cs.Error, match="fastest"):
        cs.sweep(["fastest"], range(1, 4), 64)
    for line, row in zip(text[1:], got):
        cells = line.split("\t")
        assert cells[0] == row["algorithm"] and int(cells[1]) == row["ranks"]
        for name, cell in zip(head[2:], cells[2:]):
            if name == "max_partners_per_stage":
                assert row[name] == cell
            elif name in ("psendrecv", "pblend", "rank_psendrecv", "rank_pblend", "pixels_moved"):
                assert round(float(row[name]), 6) == pytest.approx(float(cell), abs=1e-6)
            elif name.startswith("t_"):
                assert float(row[name]) == pytest.approx(float(cell), rel=1e-5)
            else:
                assert int(row[name]) == int(cell), name


def test_sweep_on_a_platform_is_the_cli_sweep():
    """platform=: the CLI's t_sim and t_bound columns, row for row; a
    budget the engine stops at leaves t_sim NaN and the bound."""
    text = run("sweep", "-a", "2-3-swap,radix-k", "-n", "60..64", "-p", "4096",
               "--platform", "dragonfly").stdout.splitlines()
    head = text[0].split("\t")
    got = cs.sweep(["2-3-swap", "radix-k"], range(60, 65), 4096, platform="dragonfly",
                   frame=False)
    assert list(got.dtype.names) == head and len(got) == len(text) - 1 == 10
    for line, row in zip(text[1:], got):
        cells = line.split("\t")
        assert cells[0] == row["algorithm"] and int(cells[1]) == row["ranks"]
        assert float(row["t_sim"]) == pytest.approx(float(cells[-2]), rel=1e-5)
        assert float(row["t_bound"]) == pytest.approx(float(cells[-1]), rel=1e-5)
        assert 0 < row["t_bound"] <= row["t_sim"]
    one = cs.sweep("radix-k", [64], 4096, platform="dragonfly", frame=False)
    stopped = cs.sweep("radix-k", [64], 4096, platform="dragonfly", max_visits=100,
                       frame=False)
    assert np.isnan(stopped["t_sim"][0]) and stopped["t_bound"][0] == one["t_bound"][0]
    assert stopped["t_comp"][0] == one["t_comp"][0]
    # without a platform: the CLI's columns alone
    assert "t_sim" not in cs.sweep("radix-k", [64], 4096, frame=False).dtype.names
    with pytest.raises(ValueError, match="platform"):
        cs.sweep("radix-k", [64], 4096, ranks_per_node=2)


def _images(n, h, w, seed=3):
    rng = np.random.default_rng(seed)
    out = []
    for r in range(n):
        a = rng.uniform(0, 1, (h, w)).astype(np.float32)
        a[rng.uniform(size=(h, w)) < 0.3] = 0  # blank pixels
        rgb = (rng.uniform(0, 1, (h, w, 3)) * a[..., None]).astype(np.float32)
        out.append(np.concatenate([rgb, a[..., None]], axis=2))
    return out


def _serial_over(images, order):
    acc = np.zeros(images[0].shape, np.float64)
    for r in order:  # front to back
        im = images[r].astype(np.float64)
        acc = acc + (1 - acc[..., 3:4]) * im
    return acc


@pytest.mark.parametrize("alg,n", [("2-3-swap", 7), ("radix-k", 12), ("direct-send", 5),
                                   ("binary-swap", 8), ("234-swap", 11)])
def test_simulate_is_numpy_over_within_the_bound(alg, n):
    h, w = 29, 37
    images = _images(n, h, w)
    order = np.random.default_rng(n).permutation(n)
    s = cs.plan(alg, n, (w, h), order=order)
    img, rep = cs.simulate(s, images)
    assert img.shape == (h, w, 4) and img.dtype == np.float32
    ref = _serial_over(images, order)
    assert rep["within"] and rep["bound_ratio"] <= 1
    assert np.all(np.abs(img.astype(np.float64) - ref) <= rep["bound"] * (1 + 1e-9))
    assert rep["max_abs"] == pytest.approx(np.abs(img - ref).max(), rel=1e-6, abs=1e-300)


def test_float64_and_fortran_inputs_give_the_float32_composite():
    images = _images(6, 17, 23, seed=11)
    s = cs.plan("2-3-swap", 6, (23, 17))
    want, rep = cs.simulate(s, images)
    assert rep["converted"] == 0
    for kind in (lambda a: a.astype(np.float64), np.asfortranarray,
                 lambda a: np.asfortranarray(a.astype(np.float64)), lambda a: a[:, :, :].copy()):
        got, rep2 = cs.simulate(s, [kind(a) for a in images])
        assert np.array_equal(got, want)
        assert rep2["max_abs"] == rep["max_abs"]
    _, rep3 = cs.simulate(s, [np.asfortranarray(a) for a in images])
    assert rep3["converted"] == 6


def test_npy_files_numpy_writes_by_default(tmp_path):
    """compsched simulate --images reads np.save's float64 and Fortran files."""
    images = _images(4, 12, 16, seed=5)
    for sub, conv in [("f4c", lambda a: a), ("f8", lambda a: a.astype(np.float64)),
                      ("fortran", np.asfortranarray)]:
        d = tmp_path / sub
        d.mkdir()
        for r, a in enumerate(images):
            np.save(d / f"{r}.npy", conv(a))
        out = tmp_path / f"{sub}.npy"
        p = run("simulate", "-a", "2-3-swap", "-n", "4", "-p", "16x12", "--images", str(d),
                "-o", str(out))
        assert ("converted to float32 C order" in p.stdout) == (sub != "f4c")
    ref = np.load(tmp_path / "f4c.npy")
    for sub in ("f8", "fortran"):
        assert np.array_equal(np.load(tmp_path / f"{sub}.npy"), ref)
    s = cs.plan("2-3-swap", 4, (16, 12))
    img, _ = cs.simulate(s, images)
    assert np.array_equal(img, ref)


def test_bad_arguments_raise_with_the_cli_message():
    cases = [
        (lambda: cs.plan("binary-swap", 3, 4), ["plan", "-a", "binary-swap", "-n", "3", "-p", "4"]),
        (lambda: cs.plan("fastest", 3, 4), ["plan", "-a", "fastest", "-n", "3", "-p", "4"]),
        (lambda: cs.plan("radix-k", 8, 64, k=[2, 3]),
         ["plan", "-a", "radix-k", "-n", "8", "-p", "64", "--k", "2,3"]),
        (lambda: cs.Schedule.load("/nonexistent/s.json"), ["validate", "/nonexistent/s.json"]),
    ]
    for call, args in cases:
        with pytest.raises(cs.Error) as e:
            call()
        p = run(*args, ok=False)
        assert p.returncode == 2
        line = p.stderr.strip().splitlines()[-1]
        assert line == f"compsched {args[0]}: {e.value}", (line, str(e.value))
        assert e.value.status and isinstance(e.value.code, int)
    # a pixel outside the premultiplied contract names its image and pixel
    images = _images(3, 5, 6)
    images[2][4, 1, 0] = 2.0
    with pytest.raises(cs.Error, match=r"image 2: pixel \(x 1, y 4\) R = 2 exceeds alpha"):
        cs.simulate(cs.plan("direct-send", 3, (6, 5)), images)
    with pytest.raises(ValueError, match=r"shape"):
        cs.simulate(cs.plan("direct-send", 3, (6, 5)), [np.zeros((5, 6, 3))] * 3)


def test_time_on_a_platform_is_the_cli_time():
    s = cs.plan("2-3-swap", 16, (1024, 1024))
    t, stages = s.time("xt4")
    out = run("time", "-a", "2-3-swap", "-n", "16", "-p", "1024x1024", "--platform", "xt4").stdout
    m = re.search(r"free-running makespan ([\d.e+-]+) s", out) or \
        re.search(r"free running[^\d]*([\d.e+-]+) s", out)
    assert m, out
    assert t == pytest.approx(float(m.group(1)), rel=1e-5)
    assert len(stages) == s.stages and np.all(stages["end"] >= stages["start"])
    with pytest.raises(cs.Error, match="not a preset"):
        s.time("nowhere")


def test_platform_fields_are_the_cli_platform_text():
    """platform_fields: every field `compsched platform NAME` writes, with
    the same value, and the defaults of those it leaves out; overrides as
    --set applies them."""
    for name in ("here", "xt4", "frontier"):
        text = run("platform", name).stdout
        written = dict(line.split(" = ", 1) for line in text.splitlines() if " = " in line)
        got = cs.platform_fields(name)
        assert {k: got[k] for k in written} == written
        assert set(got) - set(written) <= {"torus_block", "loopback_by_ranks",
                                           "loopback_alltoall_by_ranks", "loopback_latency_by_ranks"}
    here = cs.platform_fields("here")
    assert here["loopback_progress"] == "both" and "routing" not in here
    assert float(here["blend_run_cost"]) > 0
    assert cs.platform_fields("here", loopback_progress="async")["loopback_progress"] == "async"
    assert cs.platform_fields("xt4")["torus_block"] == "none"
    with pytest.raises(cs.Error, match="loopback_progress: 'maybe': expected async, calls or both"):
        cs.platform_fields("here", loopback_progress="maybe")


def test_time_budget_stops_and_the_bound_stands():
    """max_visits: a budget the timing stays within changes nothing, one
    below its visits raises STOPPED; Schedule.bound is the CLI's bound
    line and lies below the makespan; choose with a tight budget keeps
    the stopped candidates untimed, their bounds kept."""
    s = cs.plan("radix-k", 64, (4096, 1))
    t = s.time("dragonfly")
    assert t.visits > 64 and t.flows == len(s.messages)
    same = s.time("dragonfly", max_visits=t.visits)
    assert same.makespan == t.makespan and same.visits == t.visits
    with pytest.raises(cs.Error, match="budget") as e:
        s.time("dragonfly", max_visits=t.visits // 2)
    assert e.value.code == cs.STOPPED and e.value.status == "stopped at its budget"
    with pytest.raises(ValueError, match="max_visits"):
        s.time("dragonfly", max_visits=-1)
    b = s.bound("dragonfly")
    assert 0 < b["makespan"] <= t.makespan and b["messages"] == t.flows and b["binding"]
    out = run("time", "-a", "radix-k", "-n", "64", "-p", "4096x1", "--platform",
              "dragonfly").stdout
    m = re.search(r"lower bound \(free running\): ([\d.]+) s", out)
    assert m, out
    assert b["makespan"] == pytest.approx(float(m.group(1)), abs=5e-7)
    lb = s.bound("dragonfly", lockstep=True)
    assert 0 < lb["makespan"] <= s.time("dragonfly", lockstep=True).makespan
    best, full = cs.choose(64, (4096, 1), platform="dragonfly", max_visits=0)
    assert best.algorithm == "radix-k" and not full["untimed"].any()
    # half radix-k's visits: its factorings stop, the others are timed
    best, half = cs.choose(64, (4096, 1), platform="dragonfly", max_visits=t.visits // 2)
    stopped = half[half["untimed"]]
    assert best.algorithm != "radix-k" and len(stopped) > 0
    assert (stopped["bound"] > 0).all() and (stopped["simulated"] == 0).all()
    assert set(stopped["algorithm"]) <= {"radix-k", "direct-send"}
    # every candidate stopped: the least bound chooses, as the CLI's auto
    best, none = cs.choose(64, (4096, 1), platform="dragonfly", max_visits=10)
    assert none["untimed"].all() and none["bound"][0] == none["bound"].min()
    assert best.algorithm == none["algorithm"][0] == "radix-k"
    assert json.loads(best.to_json())["parameters"]["auto"]["by"] == "lower bound"
    with pytest.raises(ValueError, match="max_visits"):
        cs.choose(64, (4096, 1), platform="dragonfly", max_visits=-5)


def test_timing_is_the_cli_report_and_trace(tmp_path):
    """Timing.ranks are `time --report`'s rows, Timing.to_trace writes
    `time --trace`'s file byte for byte, the messages are one per link."""
    s = cs.plan("2-3-swap", 11, (128, 96))
    report, trace = tmp_path / "r.tsv", tmp_path / "t.json"
    run("time", "-a", "2-3-swap", "-n", "11", "-p", "128x96", "--platform", "xt4", "--gather",
        "--report", str(report), "--trace", str(trace))
    t = s.time("xt4", gather=True, messages=True)
    rows = np.loadtxt(report, skiprows=1)
    assert t.ranks.shape == (4, 11)
    for k, f in enumerate(["start", "send_end", "recv_end", "blend_start", "blend_end",
                           "blend_busy", "end"]):
        np.testing.assert_allclose(t.ranks[f].ravel(), rows[:, 2 + k], rtol=1e-8, atol=1e-15)
    ours = tmp_path / "py.json"
    t.to_trace(ours)
    assert ours.read_bytes() == trace.read_bytes()
    m = t.messages
    links = {(st, a, b) for st in range(1, s.stages + 1)
             for _, a, b, *_ in s.messages[s.messages["stage"] == st]} | \
        {(s.stages + 1, r, 0) for r in set(s.final["rank"]) if r != 0}
    assert sorted(zip(m["stage"], m["src"], m["dst"])) == sorted(links)
    assert np.all(m["posted"] <= m["start"]) and np.all(m["end"] <= m["usable"])
    # without messages=True: the same times, no messages
    plain = s.time("xt4", gather=True)
    assert plain.makespan == t.makespan and len(plain.messages) == 0
    makespan, stages = plain
    assert makespan == t.makespan and list(stages["stage"]) == [1, 2, 3, 4]
    html = t._repr_html_()
    assert html.count("<tr>") == 1 + 4 and "busiest link" in html


def test_traffic_is_the_cli_traffic_and_times_as_it(tmp_path):
    """Schedule.traffic is `compsched traffic`'s file (save writes it byte
    for byte but the source line), time(traffic=) is `time --scene`'s
    makespan, Traffic.load reads the file back, in-memory images count as
    the same scene read from .npy files would, and blank images send
    headers alone."""
    n, px = 12, (320, 240)
    s = cs.plan("radix-k", n, px, order=cs.scene_order("bricks", n, px))
    tsv = tmp_path / "t.tsv"
    run("traffic", "-a", "radix-k", "-n", str(n), "-p", "320x240", "--scene", "bricks", "-o",
        str(tsv))
    t = s.traffic(scene="bricks")
    cli = [ln for ln in tsv.read_bytes().splitlines() if not ln.startswith(b"# source")]
    ours = [ln for ln in t.to_tsv().splitlines() if not ln.startswith(b"# source")]
    assert ours == cli
    assert t.links.dtype == cs.LINK_TRAFFIC_DTYPE and len(t.links) == len(
        {(st, a, b) for st, a, b, *_ in s.messages})
    assert np.all(t.links["bytes"] == 8 + 8 * t.links["runs"] + 16 * t.links["pixels"])
    assert t.bytes == t.links["bytes"].sum() and t.bytes < t.dense_bytes
    assert len(t.blends) == len(s.blends) and np.all(t.blends["pixels"] >= 0)
    assert t.blends.dtype == cs.BLEND_TRAFFIC_DTYPE
    assert np.all((t.blends["runs"] >= 0) & (t.blends["runs"] <= t.blends["pixels"]))
    assert t.blends["runs"].sum() > 0
    out = run("time", "-a", "radix-k", "-n", str(n), "-p", "320x240", "--platform", "frontier",
              "--scene", "bricks")
    want = float(re.search(r"makespan: free running ([0-9.e+-]+) s", out.stdout).group(1))
    got = s.time("frontier", traffic=t).makespan
    assert abs(got - want) <= 5e-7 and want > 1e-5  # the CLI prints microseconds
    back = cs.Traffic.load(s, tsv)
    assert np.array_equal(back.links, t.links) and np.array_equal(back.blends, t.blends)
    assert s.time("frontier", traffic=back).makespan == got
    with pytest.raises(cs.Error, match=r"t\.tsv:2: "):
        cs.Traffic.load(cs.plan("radix-k", n + 1, px), tsv)
    # dense and blank images as numpy arrays
    w, h = px
    blank = [np.zeros((h, w, 4), np.float32)] * n
    z = s.traffic(images=blank)
    assert np.all(z.links["bytes"] == 8) and np.all(z.blends["pixels"] == 0)
    assert np.all(z.blends["runs"] == 0)
    full = [np.full((h, w, 4), 0.5, np.float32)] * n
    d = s.traffic(images=full)
    assert d.bytes == d.dense_bytes + 8 * len(d.links) + 8 * len(s.messages)
    assert s.time("frontier", traffic=z).makespan < s.time("frontier").makespan
    # choose on the scene is the CLI's -a auto --platform --scene
    f = tmp_path / "auto.json"
    run("plan", "-a", "auto", "-n", str(n), "-p", "320x240", "--platform", "frontier", "--scene",
        "bricks", "-o", str(f))
    best, cands = cs.choose(n, px, platform="frontier", scene="bricks")
    assert best.to_json() == cs.Schedule.load(f).to_json()
    assert cands["simulated"][0] > 0
    # its simulated time is the chosen schedule's at its own traffic
    assert cands["simulated"][0] == best.time(
        "frontier", traffic=best.traffic(scene="bricks")).makespan
    with pytest.raises(ValueError, match="give platform="):
        cs.choose(n, px, scene="bricks")
    with pytest.raises(ValueError, match="one of scene= and images="):
        s.traffic()
    with pytest.raises(TypeError, match="expected a Traffic"):
        s.time("xt4", traffic="t.tsv")


def test_notebook_pictures_are_the_cli_diagrams(tmp_path):
    """Schedule._repr_svg_ is `compsched dot -T svg`'s picture; dot() gives
    the three formats; a large schedule leaves the notebook its repr."""
    s = cs.plan("2-3-swap", 7, (64, 64))
    cli = run("dot", "-a", "2-3-swap", "-n", "7", "-p", "64x64", "-T", "svg").stdout
    assert s._repr_svg_() == cli
    assert s.dot() == run("dot", "-a", "2-3-swap", "-n", "7", "-p", "64x64").stdout
    assert s.dot("png")[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="gif"):
        s.dot("gif")
    assert cs.plan("binary-swap", 512, (64, 64))._repr_svg_() is None


class _Mallinfo2(ctypes.Structure):
    _fields_ = [(f, ctypes.c_size_t) for f in
                ("arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks", "fsmblks",
                 "uordblks", "fordblks", "keepcost")]


def _c_heap_in_use():
    libc = ctypes.CDLL(None)
    libc.mallinfo2.restype = _Mallinfo2
    m = libc.mallinfo2()
    return m.uordblks + m.hblkhd


def test_no_leak_across_1000_plan_free_cycles():
    def cycle():
        s = cs.plan("2-3-swap", 37, (256, 256))
        s.messages
        s.cost()
        del s
    for _ in range(50):  # warm: caches, first allocations
        cycle()
    tracemalloc.start()
    c0 = _c_heap_in_use()
    p0 = tracemalloc.get_traced_memory()[0]
    for _ in range(1000):
        cycle()
    p1 = tracemalloc.get_traced_memory()[0]
    c1 = _c_heap_in_use()
    tracemalloc.stop()
    # one schedule of N = 37 is about 40 KB: a leak of one per cycle would
    # be 40 MB; the bounds leave room for the allocator's own bookkeeping
    assert c1 - c0 < 256 * 1024, (c0, c1)
    assert p1 - p0 < 256 * 1024, (p0, p1)


def test_bad_python_arguments_are_python_errors():
    """ValueError or TypeError before the library is called; compsched.Error
    is the library's, with its status."""
    s = cs.plan("2-3-swap", 3, (6, 5))
    for call, match in [
        (lambda: s.time("xt4", engine="warp"), "engine: 'warp'"),
        (lambda: cs.simulate(s, _images(3, 5, 6), format="rgba64"), "unknown format 'rgba64'"),
        (lambda: cs.simulate(s, _images(2, 5, 6)), "2 images for a schedule of 3 ranks"),
        (lambda: cs.plan("2-3-swap", 3, (6, 5), order=[0, 1]), "order: 2 ranks, need 3"),
    ]:
        with pytest.raises(ValueError, match=match):
            call()
    with pytest.raises(TypeError):
        cs.choose(3, (6, 5), model=3.5)
    with pytest.raises(cs.Error) as e:
        cs.plan("binary-swap", 3, (6, 5))
    assert e.value.status == "unsupported rank count" and not isinstance(e.value, ValueError)


def test_the_mirror_is_checked_against_the_library(monkeypatch):
    """_lib's structs and constants are the library's (cs_layout); a copy
    that drifted fails the import, naming what differs."""
    from compsched import _lib
    _lib._check_layout()
    assert _lib.lib.cs_layout(b"struct cs_choice") == ctypes.sizeof(_lib.Choice)
    assert _lib.lib.cs_layout(b"no such name") == -1
    monkeypatch.setitem(_lib.CONSTANTS, "CS_CHOOSE_MAX", 95)
    with pytest.raises(ImportError, match="CS_CHOOSE_MAX: 95 here, 96 in the library"):
        _lib._check_layout()
    monkeypatch.setitem(_lib.CONSTANTS, "CS_CHOOSE_MAX", 96)

    class Shifted(ctypes.Structure):
        _c_name_ = "cs_message"
        _fields_ = [("src", ctypes.c_int32), ("dst", ctypes.c_int64),
                    ("begin", ctypes.c_int64), ("end", ctypes.c_int64)]
    monkeypatch.setattr(_lib, "Shifted", Shifted, raising=False)
    with pytest.raises(ImportError, match=r"struct cs_message: 32 bytes here, 24 in the library.*"
                                          r"cs_message.dst: offset 8 here, 4 in the library"):
        _lib._check_layout()
