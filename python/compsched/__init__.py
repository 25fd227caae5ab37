"""compsched for numpy users: compositing schedules as data.

A thin layer over the installed libcompsched (no second implementation of
anything): plan a schedule, read its records as numpy structured arrays,
evaluate the paper's cost model, sweep N, choose the algorithm (-a auto),
simulate on your own images and time the schedule on a modeled network.

    >>> import compsched
    >>> s = compsched.plan("2-3-swap", 7, (1024, 1024))
    >>> s.stages, len(s.messages)
    (2, 28)
    >>> s.cost().totals["nsendrecv"]
    6

Every failure of the library raises compsched.Error, whose message is the
one line the command-line tool prints after "compsched COMMAND: "; a bad
Python argument (a value out of place, a wrong type) raises ValueError or
TypeError before the library is called.
"""
import ctypes
import os

import numpy as np

from . import _lib
from ._lib import lib

__all__ = ["Error", "Schedule", "Cost", "Timing", "Traffic", "Model", "plan", "choose", "sweep",
           "simulate", "scene_order", "algorithms", "platform_fields", "STOPPED", "VISITS_LIMIT"]
__version__ = _lib._config.VERSION

_C = _lib.CONSTANTS  # the C values, checked against the library at import
#: the tools' budget for the flow engine (CS_TIME_VISITS_LIMIT flow visits)
VISITS_LIMIT = _C["CS_TIME_VISITS_LIMIT"]
_FORMATS = {"rgba32f": _C["CS_RGBA32F"], "rgba16f": _C["CS_RGBA16F"], "rgba8": _C["CS_RGBA8"]}
_EUNSUPPORTED = _C["CS_EUNSUPPORTED"]  # the algorithm cannot plan this N
#: Error.code of a timing stopped at its max_visits budget (CS_ESTOPPED)
STOPPED = _C["CS_ESTOPPED"]


class Error(Exception):
    """A libcompsched failure: .status is its enum cs_status name (as
    cs_status_str() gives it), .code the number, str() the message."""

    def __init__(self, code, message):
        self.code = code
        self.status = lib.cs_status_str(code).decode()
        self.message = message or self.status
        super().__init__(self.message)


def _check(code, err):
    if code != 0:
        raise Error(code, err.msg.decode("utf-8", "replace"))


def algorithms():
    """The planner's algorithm names, in its table's order."""
    return [lib.cs_algorithm_name(i).decode() for i in range(lib.cs_algorithm_count())]


class Model:
    """Equation 10's machine: l_sendrecv (s), B_sendrecv and B_blend (bytes
    per second) and bytes per pixel; the defaults resemble the paper's Cray
    XT4, as the CLI's."""

    def __init__(self, latency=None, bandwidth=None, blend_rate=None, bytes_per_pixel=None):
        d = lib.cs_net_default()
        self.latency = d.latency if latency is None else float(latency)
        self.bandwidth = d.bandwidth if bandwidth is None else float(bandwidth)
        self.blend_rate = d.blend_rate if blend_rate is None else float(blend_rate)
        self.bytes_per_pixel = d.bytes_per_pixel if bytes_per_pixel is None else float(bytes_per_pixel)

    def _net(self):
        return _lib.Net(self.latency, self.bandwidth, self.blend_rate, self.bytes_per_pixel)

    def __repr__(self):
        return (f"Model(latency={self.latency!r}, bandwidth={self.bandwidth!r}, "
                f"blend_rate={self.blend_rate!r}, bytes_per_pixel={self.bytes_per_pixel!r})")


def _model(model):
    if model is None:
        return Model()
    if isinstance(model, Model):
        return model
    if isinstance(model, dict):
        return Model(**model)
    raise TypeError("model: a compsched.Model, a dict of its fields, or None")


_ENGINES = {"flow": _C["CS_ENGINE_FLOW"], "simgrid": _C["CS_ENGINE_SIMGRID"]}


def platform_fields(platform, **fields):
    """Every field of a platform (a preset name or a platform file, fields
    overriding its own as `--set` does) as the text form writes it: a dict
    of strings, in the field list's order (`compsched platform --fields`),
    without the fields of other topologies (routing off a dragonfly)."""
    pf = _platform(platform, fields)
    try:
        out, f, err = {}, _lib.PlatformField(), _lib.Err()
        buf = ctypes.create_string_buffer(4096)
        for i in range(lib.cs_platform_field_count()):
            if not lib.cs_platform_field(i, ctypes.byref(f)):
                raise Error(_C["CS_ENOMEM"], "out of memory listing the platform's fields")
            st = lib.cs_platform_get(pf, f.key, buf, len(buf), ctypes.byref(err))
            if st == _C["CS_EINVAL"] and b"does not apply" in err.msg:
                continue
            _check(st, err)
            out[f.key.decode()] = buf.value.decode()
        return out
    finally:
        lib.cs_platform_free(pf)


def _engine(engine):
    if engine not in _ENGINES:
        raise ValueError(f"engine: '{engine}': expected flow or simgrid")
    return _ENGINES[engine]


def _platform(platform, fields):
    """A platform handle (a preset name or a platform file) with the field
    overrides applied, as `--set` does; the caller frees it with
    lib.cs_platform_free."""
    pf, err = ctypes.c_void_p(), _lib.Err()
    _check(lib.cs_platform_open(str(platform).encode(), ctypes.byref(pf), ctypes.byref(err)), err)
    try:
        for k, v in fields.items():
            _check(lib.cs_platform_set(pf, k.encode(), str(v).encode(), ctypes.byref(err)), err)
    except Error:
        lib.cs_platform_free(pf)
        raise
    return pf


MESSAGE_DTYPE = np.dtype([("stage", "i4"), ("src", "i4"), ("dst", "i4"), ("begin", "i8"),
                          ("end", "i8")])
BLEND_DTYPE = np.dtype([("stage", "i4"), ("rank", "i4"), ("begin", "i8"), ("end", "i8"),
                        ("sources", "O")])
# struct cs_message as it lies in memory (no padding: 4 + 4 + 8 + 8)
_RAW_MESSAGE = np.dtype([("src", "<i4"), ("dst", "<i4"), ("begin", "<i8"), ("end", "<i8")])
PIECE_DTYPE = np.dtype([("rank", "i4"), ("begin", "i8"), ("end", "i8")])
STAGE_COST_DTYPE = np.dtype([("stage", "i4"), ("messages", "i8"), ("max_nsend", "i4"),
                             ("max_nrecv", "i4"), ("max_partners", "i4"), ("max_psend", "i8"),
                             ("max_precv", "i8"), ("max_psendrecv", "i8"), ("max_pblend", "i8"),
                             ("pixels_moved", "i8"), ("time", "f8")])
STAGE_TIME_DTYPE = np.dtype([("stage", "i4"), ("start", "f8"), ("end", "f8"), ("exchange", "f8"),
                             ("blend", "f8"), ("slowest", "f8"),
                             ("link", "U64"), ("link_bytes", "f8"), ("link_util", "f8"),
                             ("nic", "U64"), ("nic_bytes", "f8"), ("nic_util", "f8")])
# struct cs_rank_time, field for field (seven doubles, network.h)
RANK_TIME_DTYPE = np.dtype([("start", "f8"), ("send_end", "f8"), ("recv_end", "f8"),
                            ("blend_start", "f8"), ("blend_end", "f8"), ("blend_busy", "f8"),
                            ("end", "f8")])
P_DOUBLE = ctypes.POINTER(ctypes.c_double)
# struct cs_link_traffic and struct cs_blend_traffic (traffic.h); a record's
# runs (cs_traffic_blend_runs, beside the struct) follow its pixels
LINK_TRAFFIC_DTYPE = np.dtype({"names": ["stage", "src", "dst", "begin", "end", "runs", "pixels",
                                         "bytes"],
                               "formats": ["i4", "i4", "i4", "i8", "i8", "i8", "i8", "i8"],
                               "offsets": [0, 4, 8, 16, 24, 32, 40, 48], "itemsize": 56})
_BLEND_STRUCT_DTYPE = np.dtype({"names": ["stage", "rank", "begin", "end", "pixels"],
                                "formats": ["i4", "i4", "i8", "i8", "i8"],
                                "offsets": [0, 4, 8, 16, 24], "itemsize": 32})
BLEND_TRAFFIC_DTYPE = np.dtype([("stage", "i4"), ("rank", "i4"), ("begin", "i8"), ("end", "i8"),
                                ("pixels", "i8"), ("runs", "i8")])
# struct cs_message_time (network.h)
MESSAGE_TIME_DTYPE = np.dtype({"names": ["stage", "src", "dst", "bytes", "posted", "start", "end",
                                         "usable"],
                               "formats": ["i4", "i4", "i4", "f8", "f8", "f8", "f8", "f8"],
                               "offsets": [0, 4, 8, 16, 24, 32, 40, 48], "itemsize": 56})


class Schedule:
    """A compositing schedule (the library's cs_schedule, freed with the
    object).  Make one with plan(), Schedule.load() or Schedule.from_json()."""

    def __init__(self, handle):
        if not handle:
            raise ValueError("Schedule() takes a library handle; use compsched.plan()")
        self._h = ctypes.c_void_p(handle)
        self._messages = self._blends = None

    def __del__(self):
        h = getattr(self, "_h", None)
        if h:
            lib.cs_schedule_free(h)
            self._h = None

    # -- making and storing ---------------------------------------------
    @classmethod
    def load(cls, path):
        """Read and validate a schedule file (the JSON format, streamed)."""
        out, err = ctypes.c_void_p(), _lib.Err()
        _check(lib.cs_schedule_load(str(path).encode(), ctypes.byref(out), ctypes.byref(err)), err)
        return cls(out.value)

    @classmethod
    def from_json(cls, text):
        data = text.encode() if isinstance(text, str) else bytes(text)
        out, err = ctypes.c_void_p(), _lib.Err()
        _check(lib.cs_schedule_from_json(data, len(data), ctypes.byref(out), ctypes.byref(err)), err)
        return cls(out.value)

    def to_json(self):
        """The schedule as the JSON text `compsched plan -o` writes."""
        text, n, err = ctypes.c_void_p(), ctypes.c_size_t(), _lib.Err()
        _check(lib.cs_schedule_to_json(self._h, ctypes.byref(text), ctypes.byref(n),
                                       ctypes.byref(err)), err)
        try:
            return ctypes.string_at(text.value, n.value).decode()
        finally:
            lib.cs_free(text)

    def save(self, path):
        """Write the JSON to path, whole or not at all (a temporary file
        beside it, renamed)."""
        import os
        import tempfile
        data = self.to_json().encode()
        path = os.fspath(path)
        fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(path)), prefix=".compsched-")
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(data)
            os.replace(tmp, path)
        except BaseException:
            os.unlink(tmp)
            raise

    def validate(self):
        """Raise Error if the schedule breaks a rule (docs: the schedule
        format); return self otherwise."""
        err = _lib.Err()
        _check(lib.cs_schedule_validate(self._h, ctypes.byref(err)), err)
        return self

    # -- the header -------------------------------------------------------
    algorithm = property(lambda self: lib.cs_schedule_algorithm(self._h).decode())
    ranks = property(lambda self: lib.cs_schedule_ranks(self._h))
    width = property(lambda self: lib.cs_schedule_width(self._h))
    height = property(lambda self: lib.cs_schedule_height(self._h))
    pixels = property(lambda self: lib.cs_schedule_pixels(self._h))
    stages = property(lambda self: lib.cs_schedule_stages(self._h))

    @property
    def order(self):
        """The visibility order, front to back."""
        p = lib.cs_schedule_order(self._h)
        return np.ctypeslib.as_array(p, shape=(self.ranks,)).copy()

    def __repr__(self):
        return (f"<compsched.Schedule {self.algorithm} N={self.ranks} "
                f"{self.width}x{self.height}, {self.stages} stages>")

    def dot(self, format="dot"):
        """The compositing tree as `compsched dot` draws it (Graphviz):
        format "dot" (the graph's text, a str), "svg" (a str) or "png"
        (bytes).  Leaves are "r<rank>", groups "s<stage>g<group>"."""
        if format not in _lib.DIAGRAM_FORMATS:
            raise ValueError(f"format: {format!r} is not one of dot, svg, png")
        d, err = _lib.diagram(), _lib.Err()
        code, out = _lib.to_bytes(lambda f: d.cs_draw_tree(self._h, _lib.DIAGRAM_FORMATS[format], f,
                                                           ctypes.byref(err)))
        _check(code, err)
        return out if format == "png" else out.decode()

    # A notebook draws the tree inline; past this many ranks Graphviz's
    # layout takes seconds and the picture is unreadable, so the notebook
    # shows the repr (dot("svg") still draws any size).
    SVG_MAX_RANKS = 256

    def _repr_svg_(self):
        return self.dot("svg") if self.ranks <= self.SVG_MAX_RANKS else None

    # -- the records as numpy arrays ----------------------------------------
    @property
    def messages(self):
        """Every message, stage by stage in the file's order: a structured
        array (stage, src, dst, begin, end); [begin, end) are pixels."""
        if self._messages is None:
            parts = []
            for st in range(1, self.stages + 1):
                n = ctypes.c_size_t()
                p = lib.cs_schedule_messages(self._h, st, ctypes.byref(n))
                a = np.zeros(n.value, MESSAGE_DTYPE)
                if n.value:
                    raw = np.frombuffer(ctypes.string_at(p, n.value * ctypes.sizeof(_lib.Message)),
                                        _RAW_MESSAGE)
                    for f in ("src", "dst", "begin", "end"):
                        a[f] = raw[f]
                a["stage"] = st
                parts.append(a)
            self._messages = np.concatenate(parts) if parts else np.zeros(0, MESSAGE_DTYPE)
        return self._messages

    @property
    def blends(self):
        """Every blend record: (stage, rank, begin, end, sources), sources
        an int32 array of ranks front to back."""
        if self._blends is None:
            rows = []
            for st in range(1, self.stages + 1):
                n = ctypes.c_size_t()
                p = lib.cs_schedule_blends(self._h, st, ctypes.byref(n))
                for i in range(n.value):
                    b = p[i]
                    src = np.ctypeslib.as_array(b.sources, shape=(b.nsources,)).copy() \
                        if b.nsources else np.zeros(0, np.int32)
                    rows.append((st, b.rank, b.begin, b.end, src))
            a = np.empty(len(rows), BLEND_DTYPE)
            for i, r in enumerate(rows):
                a[i] = r
            self._blends = a
        return self._blends

    @property
    def final(self):
        """Where the composite ends: (rank, begin, end) pieces."""
        n = ctypes.c_size_t()
        p = lib.cs_schedule_final(self._h, ctypes.byref(n))
        return np.array([(p[i].rank, p[i].begin, p[i].end) for i in range(n.value)], PIECE_DTYPE)

    # -- models -------------------------------------------------------------
    def cost(self, model=None):
        """The paper's cost model: per-stage maxima (equation 9's terms and
        equation 8's stage time under model), totals and equation 10."""
        return Cost(self, _model(model))

    def traffic(self, scene=None, images=None, seed=1, coverage=1.0, format="rgba32f",
                blank_alpha=0.0, opaque_alpha=0.0, dense=False, clamp=False):
        """What the schedule sends for a set of images (`compsched traffic`):
        a built-in scene by name (full, bricks, thin, opaque, denormal,
        mixed; seed and coverage as `simulate` takes them) or images, a
        folder of 0.npy .. N-1.npy or a sequence of N (H, W, 4) arrays;
        format and the thresholds as simulate's.  For a scene with geometry
        (bricks) plan the schedule in cs_scene_order's view order
        (compsched.scene_order) as `compsched traffic -a` does.  Returns a
        Traffic: .links and .blends as structured arrays."""
        if (scene is None) == (images is None):
            raise ValueError("give one of scene= and images=")
        o = _sim_options(format, blank_alpha, opaque_alpha, dense)
        layers, keep = _layers(self, scene, images, seed, coverage, clamp)
        err, t = _lib.Err(), ctypes.c_void_p()
        try:
            _check(lib.cs_traffic_compute(self._h, layers, ctypes.byref(o), ctypes.byref(t),
                                          ctypes.byref(err)), err)
        finally:
            lib.cs_layers_free(layers)
            del keep
        return Traffic(self, t.value)

    def time(self, platform, engine="flow", lockstep=False, gather=False, bytes_per_pixel=None,
             messages=False, traffic=None, max_visits=0, **fields):
        """The schedule on a modeled network (`compsched time`): platform a
        preset name (xt4, fat-tree, dragonfly, frontier, aurora, bgp, crossbar, here) or a platform
        file, fields overrides of its fields (ranks_per_node=4, ...);
        messages=True keeps every message's times (Timing.messages, and the
        arrows of Timing.to_trace); traffic (Schedule.traffic(), this
        schedule's) times each message at its bytes on the wire and each
        blend at its pixels, in the traffic's format (bytes_per_pixel
        defaults to 16, or the traffic's); max_visits the flow engine's
        budget (0, the default: none; VISITS_LIMIT is the CLI's): past it
        the timing raises Error with .code STOPPED, and Schedule.bound
        answers instead.  Returns a Timing, which also unpacks as
        (makespan in seconds, per-stage structured array)."""
        err = _lib.Err()
        o = _time_options(engine, lockstep, gather, bytes_per_pixel, messages, traffic, max_visits)
        pf = _platform(platform, fields)
        t = ctypes.c_void_p()
        try:
            _check(lib.cs_time_schedule(self._h, pf, ctypes.byref(o), ctypes.byref(t),
                                        ctypes.byref(err)), err)
            timing = Timing(self, t.value, lib.cs_platform_name(pf).decode(), lockstep)
            t = None  # the Timing owns it now
            return timing
        finally:
            if t:
                lib.cs_timing_free(t)
            lib.cs_platform_free(pf)

    def bound(self, platform, lockstep=False, gather=False, bytes_per_pixel=None, traffic=None,
              **fields):
        """A lower bound on what time() gives with the same arguments, from
        the schedule's bytes alone, none of the engine's events (`compsched
        time` prints it; network/bound.c): a dict of makespan (the bound,
        seconds), ranks (the ranks' stages one after another), resource (the
        busiest resource or cut), binding (the term that gives it, in words)
        and messages (the flows the engine would time).  What stands for a
        timing that stopped at its max_visits budget."""
        err = _lib.Err()
        o = _time_options("flow", lockstep, gather, bytes_per_pixel, False, traffic, 0)
        pf = _platform(platform, fields)
        b = _lib.TimeBound()
        try:
            _check(lib.cs_time_bound(self._h, pf, ctypes.byref(o), ctypes.byref(b),
                                     ctypes.byref(err)), err)
        finally:
            lib.cs_platform_free(pf)
        return {"makespan": b.makespan, "ranks": b.ranks, "resource": b.resource,
                "binding": b.binding.decode(), "messages": b.messages}


def _budget(max_visits):
    """A max_visits argument checked: the flow engine's budget, 0 for none."""
    if int(max_visits) < 0:
        raise ValueError("max_visits: expected 0 (no budget) or a positive count")
    return int(max_visits)


def _time_options(engine, lockstep, gather, bytes_per_pixel, messages, traffic, max_visits):
    """The struct cs_time_options of Schedule.time, Schedule.bound and sweep."""
    if traffic is not None and not isinstance(traffic, Traffic):
        raise TypeError("traffic: expected a Traffic (Schedule.traffic, Traffic.load)")
    bpp = float(bytes_per_pixel) if bytes_per_pixel is not None else (
        0.0 if traffic is not None else 16.0)
    return _lib.TimeOptions(bpp, bool(lockstep), bool(gather), _C["CS_ORDER_PLATFORM"],
                            _engine(engine), bool(messages),
                            traffic._t if traffic is not None else None, None, None,
                            _budget(max_visits))


class Traffic:
    """Schedule.traffic(): what one schedule sends for one set of images.
    .links: a row per link (a stage's messages from one rank to another,
    one message on the wire) of LINK_TRAFFIC_DTYPE: stage, src, dst, begin,
    end (its first range's begin and last range's end), runs, pixels
    (active pixels sent) and bytes (on the wire: 8 + 8 runs + pixels x
    bytes per pixel, as compsched-mpi sends them).  .blends: a row per blend
    record of BLEND_TRAFFIC_DTYPE: stage, rank, begin, end, pixels (entering
    it) and runs (its sources' runs in its range: what a platform's
    blend_run_cost charges; -1 read from a file written before the count).  .bytes, .dense_bytes (every pixel active, no header),
    .bytes_per_pixel.  save() writes `compsched traffic`'s TSV, load() reads
    one for a schedule; Schedule.time(platform, traffic=...) times it."""

    def __init__(self, schedule, t):
        self._t = None
        n = ctypes.c_size_t()
        links = lib.cs_traffic_links(t, ctypes.byref(n))
        self.links = np.frombuffer(ctypes.string_at(links, n.value * LINK_TRAFFIC_DTYPE.itemsize),
                                   LINK_TRAFFIC_DTYPE).copy()
        blends = lib.cs_traffic_blends(t, ctypes.byref(n))
        raw = np.frombuffer(ctypes.string_at(blends, n.value * _BLEND_STRUCT_DTYPE.itemsize),
                            _BLEND_STRUCT_DTYPE)
        self.blends = np.zeros(n.value, BLEND_TRAFFIC_DTYPE)
        for name in _BLEND_STRUCT_DTYPE.names:
            self.blends[name] = raw[name]
        runs = lib.cs_traffic_blend_runs(t, ctypes.byref(n))
        self.blends["runs"] = np.frombuffer(ctypes.string_at(runs, n.value * 8), np.int64)
        self.bytes = lib.cs_traffic_total_bytes(t)
        self.dense_bytes = lib.cs_traffic_dense_bytes(t)
        self.bytes_per_pixel = lib.cs_traffic_bytes_per_pixel(t)
        self.algorithm, self.n = schedule.algorithm, schedule.ranks
        self._t = t

    def __del__(self):
        if getattr(self, "_t", None):
            lib.cs_traffic_free(self._t)
            self._t = None

    @classmethod
    def load(cls, schedule, path):
        """A traffic file (`compsched traffic -o`) for schedule; a file of
        another schedule raises Error naming the file and line."""
        err, t = _lib.Err(), ctypes.c_void_p()
        _check(lib.cs_traffic_read(schedule._h, os.fsencode(path), ctypes.byref(t),
                                   ctypes.byref(err)), err)
        return cls(schedule, t.value)

    def to_tsv(self, source=None):
        """The TSV `compsched traffic` writes, as bytes."""
        ok, data = _lib.to_bytes(lambda f: lib.cs_traffic_write(
            self._t, source.encode() if source else None, f))
        if not ok:
            raise Error(_C["CS_EINVAL"], "cannot write the traffic")
        return data

    def save(self, path, source=None):
        """Write the TSV to path."""
        with open(path, "wb") as f:
            f.write(self.to_tsv(source))

    def __repr__(self):
        blank = int((self.links["pixels"] == 0).sum())
        return (f"<Traffic {self.algorithm} N={self.n}: {len(self.links)} links ({blank} blank), "
                f"{self.bytes} bytes on the wire of {self.dense_bytes} dense, "
                f"{len(self.blends)} blend records>")


class Timing:
    """Schedule.time(): .makespan (seconds), .stages (one row per stage:
    start, end, exchange, blend and slowest rank in seconds, the busiest link
    and NIC with their bytes and utilisation, as `compsched time` prints
    them), .ranks (per stage and rank, the engine's times: shape (stages, N)
    of RANK_TIME_DTYPE, the rows of `compsched time --report`) and
    .messages (each message's times, MESSAGE_TIME_DTYPE, when timed with
    messages=True; else empty); .flows and .visits the flow engine's flows
    and flows refilled (what max_visits budgets).  Unpacks as (makespan, stages); a notebook
    shows the per-stage table; to_trace() writes `compsched time --trace`'s
    file.  Holds the library's timing until it is freed with the object."""

    def __init__(self, schedule, t, platform, lockstep):
        self._t = None  # owned once everything below is read (else time() frees it)
        self.platform, self.lockstep = platform, lockstep
        self.algorithm, self.n = schedule.algorithm, schedule.ranks
        self.width, self.height = schedule.width, schedule.height
        self.makespan = lib.cs_timing_makespan(t)
        # the engine's work: what max_visits budgets (0 with SimGrid)
        self.flows, self.visits = lib.cs_timing_flows(t), lib.cs_timing_visits(t)
        name = ctypes.create_string_buffer(128)

        def resource(r):
            if r.id < 0:
                return ("", 0.0, 0.0)
            lib.cs_timing_resource_name(t, r.id, name, len(name))
            return (name.value.decode(), r.bytes, r.utilisation)

        rows, ranks = [], []
        for i in range(1, lib.cs_timing_stages(t) + 1):
            st = lib.cs_timing_stage(t, i).contents
            rows.append((st.stage, st.start, st.end, st.exchange, st.blend, st.slowest) +
                        resource(st.link) + resource(st.nic))
            r = lib.cs_timing_ranks(t, i)
            ranks.append(np.ctypeslib.as_array(ctypes.cast(r, P_DOUBLE), shape=(self.n * 7,))
                         .copy().view(RANK_TIME_DTYPE))
        self.stages = np.array(rows, STAGE_TIME_DTYPE)
        self.ranks = np.array(ranks, RANK_TIME_DTYPE).reshape(len(rows), self.n)
        count = ctypes.c_int64()
        m = lib.cs_timing_messages(t, ctypes.byref(count))
        self.messages = np.zeros(0, MESSAGE_TIME_DTYPE)
        if count.value:
            self.messages = np.frombuffer(
                ctypes.string_at(m, count.value * MESSAGE_TIME_DTYPE.itemsize),
                MESSAGE_TIME_DTYPE).copy()
        self._t = t

    def __del__(self):
        if getattr(self, "_t", None):
            lib.cs_timing_free(self._t)
            self._t = None

    def to_trace(self, path):
        """The timeline as trace-event JSON (Perfetto, chrome://tracing), as
        `compsched time --trace` writes it; arrows for the messages when
        timed with messages=True."""
        mode = "lockstep" if self.lockstep else "free running"
        title = (f"{self.algorithm}, {self.n} ranks, {self.width}x{self.height} on "
                 f"{self.platform}, {mode}")
        err = _lib.Err()
        code, out = _lib.to_bytes(lambda f: lib.cs_timing_write_trace(self._t, title.encode(), f,
                                                                      ctypes.byref(err)))
        _check(code, err)
        with open(path, "wb") as f:
            f.write(out)

    def __iter__(self):
        return iter((self.makespan, self.stages))

    def __repr__(self):
        mode = "lockstep" if self.lockstep else "free running"
        return (f"<compsched.Timing {self.algorithm} N={self.n} on {self.platform}, {mode}: "
                f"{self.makespan:.6g} s, {len(self.stages)} stages>")

    def _repr_html_(self):
        from html import escape
        head = ("stage", "start ms", "end ms", "exchange", "blend", "slowest",
                "busiest link", "MiB", "util", "busiest NIC", "MiB", "util")
        out = [f"<p>{escape(repr(self))}; times in ms</p><table><thead><tr>"]
        out += [f"<th>{escape(h)}</th>" for h in head]
        out.append("</tr></thead><tbody>")
        for r in self.stages:
            cells = [str(r["stage"])] + [f"{r[k] * 1e3:.4f}" for k in
                                         ("start", "end", "exchange", "blend", "slowest")]
            for k in ("link", "nic"):
                cells += [escape(str(r[k])), f"{r[k + '_bytes'] / 2**20:.3f}", f"{r[k + '_util']:.2f}"]
            out.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
        out.append("</tbody></table>")
        return "".join(out)


class Cost:
    """Schedule.cost(): .stages (structured array, one row per stage: the
    maxima over ranks, pixels, and `time`, equation 8's stage time),
    .totals (equation 9: per-stage maxima summed; the busiest rank's own
    sums) and .prediction (equation 10's T_comp and its terms; t_comp_rank
    is equation 8 summed for the slowest rank), all under .model."""

    def __init__(self, schedule, model):
        self.model = model
        h, err = ctypes.c_void_p(), _lib.Err()
        _check(lib.cs_cost_create(schedule._h, ctypes.byref(h), ctypes.byref(err)), err)
        try:
            net = model._net()
            t = lib.cs_cost_totals(h).contents
            self.totals = {f: getattr(t, f) for f, _ in _lib.CostTotals._fields_}
            rows = []
            for i in range(1, t.stages + 1):
                c = lib.cs_cost_stage(h, i).contents
                rows.append(tuple(getattr(c, f) for f, _ in _lib.StageCost._fields_) +
                            (lib.cs_cost_stage_time(h, i, ctypes.byref(net)),))
            self.stages = np.array(rows, STAGE_COST_DTYPE)
            p = _lib.Prediction()
            _check(lib.cs_cost_predict(h, ctypes.byref(net), ctypes.byref(p), ctypes.byref(err)), err)
            self.prediction = {f: getattr(p, f) for f, _ in _lib.Prediction._fields_}
        finally:
            lib.cs_cost_free(h)

    def __repr__(self):
        return (f"<compsched.Cost {len(self.stages)} stages, T_comp "
                f"{self.prediction['t_comp']:.6g} s>")


def _params(algorithm, n, pixels, order, keep):
    if isinstance(pixels, (tuple, list)):
        w, h = (int(x) for x in pixels)
    else:
        w, h = int(pixels), 1
    p = _lib.PlanParams(algorithm=str(algorithm).encode(), ranks=int(n), width=w, height=h)
    if order is not None:
        o = np.ascontiguousarray(order, dtype=np.int32)
        if o.shape != (int(n),):
            raise ValueError(f"order: {o.size} ranks, need {int(n)}")
        keep.append(o)
        p.order = o.ctypes.data_as(ctypes.POINTER(ctypes.c_int32))
    return p


def plan(algorithm, n, pixels, order=None, k=None, k_target=None, k_rule=None, model=None,
         platform=None, engine="flow", **fields):
    """Plan `algorithm` (see algorithms(), or "auto": choose()'s pick) for n
    ranks over pixels = (width, height) or a pixel count; order the
    visibility order front to back (default 0..n-1); k radix-k's factors,
    or k_target and k_rule ("minigraphics", "icet") to choose them.  model,
    platform, engine and the platform's field overrides go with "auto"
    only (see choose())."""
    if str(algorithm) == "auto":
        if k is not None or k_target is not None or k_rule is not None:
            raise ValueError("plan: k, k_target and k_rule go with radix-k, not with 'auto'")
        return choose(n, pixels, order=order, model=model, platform=platform, engine=engine,
                      **fields)[0]
    if model is not None or platform is not None or fields:
        raise ValueError("plan: model, platform and platform fields apply to 'auto' only")
    err = _lib.Err()
    keep = []
    p = _params(algorithm, n, pixels, order, keep)
    if k is not None:
        kk = np.ascontiguousarray(k, dtype=np.int32)
        keep.append(kk)
        p.k = kk.ctypes.data_as(ctypes.POINTER(ctypes.c_int32))
        p.nk = kk.size
    if k_target is not None:
        p.k_target = int(k_target)
    if k_rule is not None:
        r = ctypes.c_int()
        _check(lib.cs_k_rule_from_name(str(k_rule).encode(), ctypes.byref(r), ctypes.byref(err)), err)
        p.k_rule = r.value
    out = ctypes.c_void_p()
    _check(lib.cs_plan(ctypes.byref(p), ctypes.byref(out), ctypes.byref(err)), err)
    return Schedule(out.value)


CANDIDATE_DTYPE = np.dtype([("algorithm", "U32"), ("k", "O"), ("skipped", "?"),
                            ("messages", "i8"), ("stages", "i4"), ("nsendrecv", "i8"),
                            ("psendrecv", "i8"), ("pblend", "i8"), ("pixels_moved", "i8"),
                            ("t_comp", "f8"), ("t_comp_rank", "f8"), ("simulated", "f8"),
                            ("bound", "f8"), ("pruned", "?"), ("untimed", "?")])


def choose(n, pixels, order=None, model=None, platform=None, engine="flow", scene=None,
           images=None, seed=1, coverage=1.0, format="rgba32f", blank_alpha=0.0,
           opaque_alpha=0.0, max_visits=VISITS_LIMIT, **fields):
    """The CLI's -a auto: every algorithm that takes n (radix-k once per
    factor list its rules give) ranked by equation 10 under model, or, with
    platform (a preset name or a platform file; fields override its
    fields, as `--set` does), by the simulated makespan on it.  Returns
    (the fastest's Schedule, the candidates fastest first as a structured
    array: k radix-k's factors (a tuple, empty otherwise), skipped those
    with too many messages to plan, equation 10's t_comp and equation 8's
    t_comp_rank in seconds, simulated the makespan (0 without platform);
    on a platform, bound the lower bound on it, pruned the candidates not
    timed because that bound was above the best time found, untimed those
    of too many messages to time or whose timing reached the flow engine's
    budget (max_visits flow visits, VISITS_LIMIT as the CLI's unless given;
    0: none), given their bound only; when none is timed, the least bound
    chooses, and the schedule's parameters say "by": "lower bound").  With scene=
    or images= (Schedule.traffic's), on a platform, each candidate is
    timed at what it sends for those images, planned in the scene's view
    order unless order is given."""
    err = _lib.Err()
    keep = []
    sparse = scene is not None or images is not None
    if sparse and platform is None:
        raise ValueError("choose: scene= and images= time on a platform: give platform=")
    max_visits = _budget(max_visits)
    if scene is not None and images is not None:
        raise ValueError("give one of scene= and images=")
    if scene is not None and order is None:
        order = scene_order(scene, n, pixels, seed)
    p = _params("auto", n, pixels, order, keep)
    net = _model(model)._net()
    why = _lib.Choice()
    out = ctypes.c_void_p()
    if platform is None:
        if fields or engine != "flow":
            raise ValueError("choose: engine and platform fields need a platform")
        _check(lib.cs_plan_auto(ctypes.byref(p), ctypes.byref(net), ctypes.byref(why),
                                ctypes.byref(out), ctypes.byref(err)), err)
    else:
        code = _engine(engine)
        layers, held = None, None
        if sparse:
            so = _sim_options(format, blank_alpha, opaque_alpha, False)
            layers, held = _layers_for(int(n), p.width, p.height, p.order, scene, images, seed,
                                       coverage, False)
        pf = _platform(platform, fields)
        try:
            if sparse:
                # every candidate reads the same bricks: rendered once (as
                # the CLI's auto does; results unchanged)
                _check(lib.cs_layers_keep(layers, _C["CS_LAYERS_KEEP_DEFAULT"], ctypes.byref(err)),
                       err)
            o = _lib.TimeOptions(0.0 if sparse else net.bytes_per_pixel, False, False,
                                 _C["CS_ORDER_PLATFORM"], code, False, None,
                                 layers.value if sparse else None,
                                 ctypes.cast(ctypes.byref(so), ctypes.c_void_p) if sparse else None,
                                 # the engine's budget: past it a candidate
                                 # is untimed, its bound kept
                                 max_visits)
            _check(lib.cs_plan_auto_on(ctypes.byref(p), ctypes.byref(net), pf, ctypes.byref(o),
                                       ctypes.byref(why), ctypes.byref(out), ctypes.byref(err)),
                   err)
        finally:
            lib.cs_platform_free(pf)
            if layers is not None:
                lib.cs_layers_free(layers)
            del held
    rows = []
    for i in range(why.count):
        c = why.c[i]
        rows.append((c.algorithm.decode(), tuple(c.k[:c.nk]), c.skipped, c.messages, c.stages,
                     c.nsendrecv, c.psendrecv, c.pblend, c.pixels_moved, c.predicted.t_comp,
                     c.predicted.t_comp_rank, c.simulated, c.bound, c.pruned, c.untimed))
    return Schedule(out.value), np.array(rows, CANDIDATE_DTYPE)


SWEEP_DTYPE = np.dtype([("algorithm", "U32"), ("ranks", "i4"), ("stages", "i4"),
                        ("max_partners_per_stage", "O"), ("nsendrecv", "i8"),
                        ("psendrecv", "f8"), ("pblend", "f8"), ("rank_nsendrecv", "i8"),
                        ("rank_psendrecv", "f8"), ("rank_pblend", "f8"), ("messages", "i8"),
                        ("pixels_moved", "f8"), ("t_comp", "f8"), ("t_comp_rank", "f8")])
# with a platform, as `compsched sweep --platform P` adds them: the engine's
# makespan (NaN: not timed) and the lower bound (NaN: none)
SWEEP_PLATFORM_DTYPE = np.dtype(SWEEP_DTYPE.descr + [("t_sim", "f8"), ("t_bound", "f8")])


def sweep(algorithms, ranks, pixels, model=None, frame=None, platform=None, engine="flow",
          max_visits=VISITS_LIMIT, **fields):
    """One row per algorithm and N, as `compsched sweep` prints them, from
    the same measurement (cs_sweep_row): psendrecv, pblend and pixels_moved
    in units of P; times by equation 10 and 8 under model;
    max_partners_per_stage the comma list of each stage's largest partner
    count.  An N an algorithm cannot plan is skipped; a schedule past
    CS_CHOOSE_MESSAGE_LIMIT messages is not planned (the CLI's "-"): its row
    has the planner's message estimate, -1 for the counts, NaN for the
    rest.
    ranks is an iterable of N (range(1, 1025)); algorithms a name or a
    list.  With platform (a preset name or a platform file, fields its
    overrides), each schedule is also timed on it free running, as `sweep
    --platform` does: t_sim the makespan (NaN when not timed: more than
    CS_CHOOSE_TIME_LIMIT messages, or the engine stopped at max_visits flow
    visits, VISITS_LIMIT unless given, 0: none) and t_bound its lower bound
    (NaN when there is none).  Returns a structured array, or a pandas
    DataFrame when pandas is importable and frame is not False."""
    if isinstance(algorithms, str):
        algorithms = [algorithms]
    m = _model(model)._net()
    if platform is None and (fields or engine != "flow"):
        raise ValueError("sweep: engine and platform fields need a platform")
    o = _time_options(engine, False, False, m.bytes_per_pixel, False, None, max_visits)
    pf = _platform(platform, fields) if platform is not None else None
    try:
        rows = _sweep_rows(algorithms, ranks, pixels, m, pf, o)
    finally:
        if pf is not None:
            lib.cs_platform_free(pf)
    out = np.array(rows, SWEEP_DTYPE if pf is None else SWEEP_PLATFORM_DTYPE)
    if frame is not False:
        try:
            import pandas
        except ImportError:
            if frame:
                raise
            return out
        return pandas.DataFrame(out)
    return out


def _sweep_rows(algorithms, ranks, pixels, m, pf, o):
    """sweep()'s rows, each from one cs_sweep_row (timed on pf when given)."""
    nan = float("nan")
    rows = []
    for a in algorithms:
        for n in ranks:
            err = _lib.Err()
            code = lib.cs_algorithm_supports(str(a).encode(), int(n), ctypes.byref(err))
            if code == _EUNSUPPORTED:
                continue  # this N, not the name: skipped, as the CLI does in a range
            _check(code, err)
            keep = []
            p = _params(a, n, pixels, None, keep)
            r = _lib.SweepRow()
            _check(lib.cs_sweep_row(ctypes.byref(p), ctypes.byref(m), pf,
                                    ctypes.byref(o) if pf is not None else None, pf is not None,
                                    ctypes.byref(r), None, ctypes.byref(err)), err)
            timing = () if pf is None else (r.t_sim if r.timed else nan,
                                            r.bound.makespan if r.bounded else nan)
            if not r.planned:
                rows.append((a, int(n), -1, "", -1, nan, nan, -1, nan, nan, r.messages, nan,
                             nan, nan) + timing)
                continue
            t, pr, P = r.totals, r.predicted, float(p.width * p.height)
            # the CLI's column: each stage's largest partner count, in order
            most = ",".join(str(int(r.max_partners[i])) for i in range(t.stages))
            rows.append((a, int(n), t.stages, most, t.nsendrecv, t.psendrecv / P, t.pblend / P,
                         t.rank_nsendrecv, t.rank_psendrecv / P, t.rank_pblend / P, t.messages,
                         t.pixels_moved / P, pr.t_comp, pr.t_comp_rank) + timing)
    return rows


def _sim_options(format, blank_alpha, opaque_alpha, dense):
    if format not in _FORMATS:
        raise ValueError(f"unknown format '{format}' (rgba32f, rgba16f, rgba8)")
    o = lib.cs_sim_options_default()
    o.format = _FORMATS[format]
    o.blank_alpha, o.opaque_alpha, o.dense = float(blank_alpha), float(opaque_alpha), bool(dense)
    return o


def scene_order(scene, n, pixels, seed=1):
    """The visibility order a scene's geometry implies when rank r renders
    its r-th piece (bricks: the view's order of the grid), as an int32
    array to plan in (plan(..., order=...)); the identity for the hash
    scenes."""
    w, h = (int(x) for x in pixels) if isinstance(pixels, (tuple, list)) else (int(pixels), 1)
    order = (ctypes.c_int32 * n)()
    p = _lib.SceneParams(str(scene).encode(), int(n), int(w), int(h), int(seed), 1.0, None)
    err = _lib.Err()
    _check(lib.cs_scene_order(ctypes.byref(p), order, ctypes.byref(err)), err)
    return np.array(order, np.int32)


def _layers(schedule, scene, images, seed, coverage, clamp):
    """The layers of a scene, a folder of .npy or in-memory images, for
    schedule; with the arrays they read kept alive (and the count
    converted to float32 C order)."""
    return _layers_for(schedule.ranks, schedule.width, schedule.height,
                       lib.cs_schedule_order(schedule._h), scene, images, seed, coverage, clamp)


def _layers_for(n, w, h, order, scene, images, seed, coverage, clamp):
    """The same for n ranks of w x h planned in order (a ctypes int32
    pointer, or None for rank order)."""
    err, layers = _lib.Err(), ctypes.c_void_p()
    if scene is not None:
        p = _lib.SceneParams(str(scene).encode(), n, w, h, int(seed), float(coverage), order)
        _check(lib.cs_layers_scene(ctypes.byref(p), ctypes.byref(layers), ctypes.byref(err)), err)
        return layers, ([], 0)
    if isinstance(images, (str, os.PathLike)):
        _check(lib.cs_layers_npy(os.fsencode(images), n, w, h, bool(clamp), ctypes.byref(layers),
                                 ctypes.byref(err)), err)
        return layers, ([], 0)
    if len(images) != n:
        raise ValueError(f"{len(images)} images for a schedule of {n} ranks")
    arrays, converted = [], 0
    for r, im in enumerate(images):
        a = np.asarray(im)
        if a.shape != (h, w, 4):
            raise ValueError(f"image {r}: shape {a.shape}, the schedule's is ({h}, {w}, 4)")
        c = np.ascontiguousarray(a, dtype=np.float32)
        converted += c is not a and not (a.dtype == np.float32 and a.flags.c_contiguous)
        arrays.append(c)
    ptrs = (ctypes.POINTER(ctypes.c_float) * n)(
        *[a.ctypes.data_as(ctypes.POINTER(ctypes.c_float)) for a in arrays])
    _check(lib.cs_layers_memory(n, w, h, ptrs, bool(clamp), ctypes.byref(layers), ctypes.byref(err)),
           err)
    return layers, (arrays, converted)


def simulate(schedule, images, format="rgba32f", blank_alpha=0.0, opaque_alpha=0.0,
             dense=False, clamp=False):
    """Execute schedule on images, one (H, W, 4) premultiplied RGBA array
    per rank (float32 or float64, C or Fortran order: converted to float32
    C order once).  Returns (composite, report): the composite an (H, W, 4)
    float32 array; the report a dict with the error against the float64
    serial composite (max_abs, rmse, psnr), the a-priori bound, the worst
    error / bound ratio (within when <= 1), the over depth D and rounding
    levels R of the bound, and the images converted."""
    o = _sim_options(format, blank_alpha, opaque_alpha, dense)
    h, w = schedule.height, schedule.width
    layers, (arrays, converted) = _layers(schedule, None, images, 1, 1.0, clamp)
    err, res = _lib.Err(), ctypes.c_void_p()
    try:
        _check(lib.cs_simulate(schedule._h, layers, ctypes.byref(o), ctypes.byref(res),
                               ctypes.byref(err)), err)
        try:
            img = np.ctypeslib.as_array(lib.cs_sim_image(res), shape=(h, w, 4)).copy()
            e = lib.cs_sim_error_of(res, 0).contents
            ratio = lib.cs_sim_bound_ratio(res)
            report = {"max_abs": e.max_abs, "rmse": e.rmse, "psnr": e.psnr,
                      "max_pixel": e.max_pixel, "bound": lib.cs_sim_bound(res),
                      "bound_ratio": ratio, "within": ratio <= 1.0,
                      "depth": lib.cs_sim_depth(res), "levels": lib.cs_sim_levels(res),
                      "converted": converted}
        finally:
            lib.cs_sim_result_free(res)
    finally:
        lib.cs_layers_free(layers)
        del arrays
    return img, report
