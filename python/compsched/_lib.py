"""ctypes declarations of libcompsched's public C API (include/compsched/).

Only what the package uses is declared; each Structure mirrors its C
struct field for field, and each constant its C value.  At import, every
mirror is checked against the library loaded (cs_layout(), layout.h:
sizes, offsets, constants), so a header that changed fails the import
instead of corrupting memory.  The library is found, in order, at
$COMPSCHED_LIBRARY, where `meson install` or the wheel put it
(_config.LIBDIR), then by the loader's own search; libcompsched-diagram
(the pictures: Schedule.dot, _repr_svg_) the same way, through
$COMPSCHED_DIAGRAM_LIBRARY, when first asked for.
"""
import ctypes
import ctypes.util
import os

from . import _config


class Err(ctypes.Structure):
    _c_name_ = "cs_err"
    _fields_ = [("status", ctypes.c_int), ("msg", ctypes.c_char * 512)]  # CS_ERR_MSG_SIZE


class PlanParams(ctypes.Structure):
    _c_name_ = "cs_plan_params"
    _fields_ = [("algorithm", ctypes.c_char_p), ("ranks", ctypes.c_int32),
                ("width", ctypes.c_int64), ("height", ctypes.c_int64),
                ("order", ctypes.POINTER(ctypes.c_int32)),
                ("k", ctypes.POINTER(ctypes.c_int32)), ("nk", ctypes.c_size_t),
                ("k_target", ctypes.c_int32), ("k_rule", ctypes.c_int)]


class Message(ctypes.Structure):
    _c_name_ = "cs_message"
    _fields_ = [("src", ctypes.c_int32), ("dst", ctypes.c_int32),
                ("begin", ctypes.c_int64), ("end", ctypes.c_int64)]


class Blend(ctypes.Structure):
    _c_name_ = "cs_blend"
    _fields_ = [("rank", ctypes.c_int32), ("nsources", ctypes.c_uint32),
                ("begin", ctypes.c_int64), ("end", ctypes.c_int64),
                ("sources", ctypes.POINTER(ctypes.c_int32))]


class Piece(ctypes.Structure):
    _c_name_ = "cs_piece"
    _fields_ = [("rank", ctypes.c_int32), ("begin", ctypes.c_int64), ("end", ctypes.c_int64)]


class StageCost(ctypes.Structure):
    _c_name_ = "cs_stage_cost"
    _fields_ = [("stage", ctypes.c_int32), ("messages", ctypes.c_size_t),
                ("max_nsend", ctypes.c_int32), ("max_nrecv", ctypes.c_int32),
                ("max_partners", ctypes.c_int32),
                ("max_psend", ctypes.c_int64), ("max_precv", ctypes.c_int64),
                ("max_psendrecv", ctypes.c_int64), ("max_pblend", ctypes.c_int64),
                ("pixels_moved", ctypes.c_int64)]


class CostTotals(ctypes.Structure):
    _c_name_ = "cs_cost_totals"
    _fields_ = [("stages", ctypes.c_int32),
                ("nsendrecv", ctypes.c_int64), ("psendrecv", ctypes.c_int64),
                ("pblend", ctypes.c_int64),
                ("rank_nsendrecv", ctypes.c_int64), ("rank_psendrecv", ctypes.c_int64),
                ("rank_pblend", ctypes.c_int64),
                ("pixels_moved", ctypes.c_int64), ("messages", ctypes.c_size_t)]


class Net(ctypes.Structure):
    _c_name_ = "cs_net"
    _fields_ = [("latency", ctypes.c_double), ("bandwidth", ctypes.c_double),
                ("blend_rate", ctypes.c_double), ("bytes_per_pixel", ctypes.c_double)]


class Prediction(ctypes.Structure):
    _c_name_ = "cs_prediction"
    _fields_ = [("t_latency", ctypes.c_double), ("t_transfer", ctypes.c_double),
                ("t_blend", ctypes.c_double), ("t_comp", ctypes.c_double),
                ("t_comp_rank", ctypes.c_double)]


class SimOptions(ctypes.Structure):
    _c_name_ = "cs_sim_options"
    _fields_ = [("format", ctypes.c_int), ("blank_alpha", ctypes.c_double),
                ("opaque_alpha", ctypes.c_double), ("dense", ctypes.c_bool),
                ("sequential", ctypes.c_bool), ("window", ctypes.c_int64),
                ("memory_budget", ctypes.c_int64)]


class SceneParams(ctypes.Structure):
    _c_name_ = "cs_scene_params"
    _fields_ = [("name", ctypes.c_char_p), ("ranks", ctypes.c_int32), ("width", ctypes.c_int64),
                ("height", ctypes.c_int64), ("seed", ctypes.c_uint64), ("coverage", ctypes.c_double),
                ("order", ctypes.POINTER(ctypes.c_int32))]


class SimError(ctypes.Structure):
    _c_name_ = "cs_sim_error"
    _fields_ = [("max_abs", ctypes.c_double), ("rmse", ctypes.c_double),
                ("psnr", ctypes.c_double), ("max_pixel", ctypes.c_int64)]


class TimeOptions(ctypes.Structure):
    _c_name_ = "cs_time_options"
    _fields_ = [("bytes_per_pixel", ctypes.c_double), ("lockstep", ctypes.c_bool),
                ("gather", ctypes.c_bool), ("order", ctypes.c_int), ("engine", ctypes.c_int),
                ("messages", ctypes.c_bool), ("traffic", ctypes.c_void_p),
                ("layers", ctypes.c_void_p), ("sim", ctypes.c_void_p),
                ("max_visits", ctypes.c_int64)]


class ResourceLoad(ctypes.Structure):
    _c_name_ = "cs_resource_load"
    _fields_ = [("id", ctypes.c_int64), ("bytes", ctypes.c_double),
                ("utilisation", ctypes.c_double)]


class MessageTime(ctypes.Structure):
    _c_name_ = "cs_message_time"
    _fields_ = [("stage", ctypes.c_int32), ("src", ctypes.c_int32), ("dst", ctypes.c_int32),
                ("bytes", ctypes.c_double), ("posted", ctypes.c_double), ("start", ctypes.c_double),
                ("end", ctypes.c_double), ("usable", ctypes.c_double)]


class LinkTraffic(ctypes.Structure):
    _c_name_ = "cs_link_traffic"
    _fields_ = [("stage", ctypes.c_int32), ("src", ctypes.c_int32), ("dst", ctypes.c_int32),
                ("begin", ctypes.c_int64), ("end", ctypes.c_int64), ("runs", ctypes.c_int64),
                ("pixels", ctypes.c_int64), ("bytes", ctypes.c_int64)]


class BlendTraffic(ctypes.Structure):
    _c_name_ = "cs_blend_traffic"
    _fields_ = [("stage", ctypes.c_int32), ("rank", ctypes.c_int32), ("begin", ctypes.c_int64),
                ("end", ctypes.c_int64), ("pixels", ctypes.c_int64)]


class RankTime(ctypes.Structure):
    _c_name_ = "cs_rank_time"
    _fields_ = [(f, ctypes.c_double) for f in
                ("start", "send_end", "recv_end", "blend_start", "blend_end", "blend_busy", "end")]


class StageTime(ctypes.Structure):
    _c_name_ = "cs_stage_time"
    _fields_ = [("stage", ctypes.c_int32), ("start", ctypes.c_double), ("end", ctypes.c_double),
                ("exchange", ctypes.c_double), ("blend", ctypes.c_double),
                ("slowest", ctypes.c_double), ("link", ResourceLoad), ("nic", ResourceLoad)]


# The C constants the package uses, by their C names (checked at import).
CONSTANTS = {
    "CS_ERR_MSG_SIZE": 512,
    "CS_RADIX_K_MAX_FACTORS": 32,
    "CS_CHOOSE_MAX": 96,
    "CS_EINVAL": 1,
    "CS_EUNSUPPORTED": 2,
    "CS_ENOMEM": 3,
    "CS_ESTOPPED": 11,
    "CS_RGBA32F": 0, "CS_RGBA16F": 1, "CS_RGBA8": 2,
    "CS_ORDER_PLATFORM": 0,
    "CS_ENGINE_FLOW": 0, "CS_ENGINE_SIMGRID": 1,
    "CS_SWEEP_MAX_STAGES": 64,
    "CS_LAYERS_KEEP_DEFAULT": 1 << 30,
    "CS_TIME_VISITS_LIMIT": 1 << 30,
}
RADIX_K_MAX_FACTORS = CONSTANTS["CS_RADIX_K_MAX_FACTORS"]
CHOOSE_MAX = CONSTANTS["CS_CHOOSE_MAX"]


class PlatformField(ctypes.Structure):
    _c_name_ = "cs_platform_field"
    _fields_ = [("key", ctypes.c_char_p), ("values", ctypes.c_char * 96),
                ("fallback", ctypes.c_char * 32), ("what", ctypes.c_char_p)]


class TimeBound(ctypes.Structure):
    _c_name_ = "cs_time_bound"
    _fields_ = [("makespan", ctypes.c_double), ("ranks", ctypes.c_double),
                ("resource", ctypes.c_double), ("binding", ctypes.c_char * 160),
                ("messages", ctypes.c_int64), ("streamed", ctypes.c_bool)]


class SweepRow(ctypes.Structure):
    _c_name_ = "cs_sweep_row"
    _fields_ = [("planned", ctypes.c_bool), ("timed", ctypes.c_bool), ("bounded", ctypes.c_bool),
                ("messages", ctypes.c_int64), ("totals", CostTotals),
                ("max_partners", ctypes.c_int32 * CONSTANTS["CS_SWEEP_MAX_STAGES"]),
                ("predicted", Prediction), ("t_sim", ctypes.c_double), ("bound", TimeBound),
                ("stopped", ctypes.c_bool)]


class Candidate(ctypes.Structure):
    _c_name_ = "cs_candidate"
    _fields_ = [("algorithm", ctypes.c_char_p), ("k", ctypes.c_int32 * RADIX_K_MAX_FACTORS),
                ("nk", ctypes.c_size_t), ("skipped", ctypes.c_bool),
                ("messages", ctypes.c_int64), ("stages", ctypes.c_int32),
                ("nsendrecv", ctypes.c_int64), ("psendrecv", ctypes.c_int64),
                ("pblend", ctypes.c_int64), ("pixels_moved", ctypes.c_int64),
                ("predicted", Prediction), ("simulated", ctypes.c_double),
                ("bound", ctypes.c_double), ("pruned", ctypes.c_bool),
                ("untimed", ctypes.c_bool)]


class Choice(ctypes.Structure):
    _c_name_ = "cs_choice"
    _fields_ = [("by_simulation", ctypes.c_bool), ("count", ctypes.c_size_t),
                ("c", Candidate * CHOOSE_MAX)]


def _libdir():
    d = _config.LIBDIR
    return d if os.path.isabs(d) else os.path.normpath(
        os.path.join(os.path.dirname(os.path.abspath(__file__)), d))


def _open(name, env):
    tried = []
    for path in (os.environ.get(env), os.path.join(_libdir(), f"lib{name}{_config.SUFFIX}"),
                 ctypes.util.find_library(name)):
        if not path:
            continue
        try:
            return ctypes.CDLL(path)
        except OSError as e:
            tried.append(f"{path}: {e}")
    raise ImportError(f"cannot load lib{name} (set {env}): " + "; ".join(tried))


lib = _open("compsched", "COMPSCHED_LIBRARY")

P = ctypes.POINTER
vp = ctypes.c_void_p
i32, i64, sz = ctypes.c_int32, ctypes.c_int64, ctypes.c_size_t
ERR = P(Err)


def _decl(name, restype, *argtypes):
    f = getattr(lib, name)
    f.restype = restype
    f.argtypes = list(argtypes)


for _name, _res, _args in [
    ("cs_layout", i64, [ctypes.c_char_p]),
    ("cs_free", None, [vp]),
    ("cs_status_str", ctypes.c_char_p, [ctypes.c_int]),
    ("cs_plan", ctypes.c_int, [P(PlanParams), P(vp), ERR]),
    ("cs_plan_auto", ctypes.c_int, [P(PlanParams), P(Net), P(Choice), P(vp), ERR]),
    ("cs_sweep_row", ctypes.c_int,
     [P(PlanParams), P(Net), vp, P(TimeOptions), ctypes.c_bool, P(SweepRow), P(vp), ERR]),
    ("cs_plan_auto_on", ctypes.c_int,
     [P(PlanParams), P(Net), vp, P(TimeOptions), P(Choice), P(vp), ERR]),
    ("cs_algorithm_count", sz, []),
    ("cs_algorithm_name", ctypes.c_char_p, [sz]),
    ("cs_algorithm_supports", ctypes.c_int, [ctypes.c_char_p, i32, ERR]),
    ("cs_k_rule_from_name", ctypes.c_int, [ctypes.c_char_p, P(ctypes.c_int), ERR]),
    ("cs_schedule_free", None, [vp]),
    ("cs_schedule_algorithm", ctypes.c_char_p, [vp]),
    ("cs_schedule_ranks", i32, [vp]),
    ("cs_schedule_width", i64, [vp]),
    ("cs_schedule_height", i64, [vp]),
    ("cs_schedule_pixels", i64, [vp]),
    ("cs_schedule_order", P(i32), [vp]),
    ("cs_schedule_stages", i32, [vp]),
    ("cs_schedule_messages", P(Message), [vp, i32, P(sz)]),
    ("cs_schedule_blends", P(Blend), [vp, i32, P(sz)]),
    ("cs_schedule_final", P(Piece), [vp, P(sz)]),
    ("cs_schedule_validate", ctypes.c_int, [vp, ERR]),
    ("cs_schedule_to_json", ctypes.c_int, [vp, P(vp), P(sz), ERR]),
    ("cs_schedule_from_json", ctypes.c_int, [ctypes.c_char_p, sz, P(vp), ERR]),
    ("cs_schedule_load", ctypes.c_int, [ctypes.c_char_p, P(vp), ERR]),
    ("cs_cost_create", ctypes.c_int, [vp, P(vp), ERR]),
    ("cs_cost_free", None, [vp]),
    ("cs_cost_totals", P(CostTotals), [vp]),
    ("cs_cost_stage", P(StageCost), [vp, i32]),
    ("cs_cost_predict", ctypes.c_int, [vp, P(Net), P(Prediction), ERR]),
    ("cs_cost_stage_time", ctypes.c_double, [vp, i32, P(Net)]),
    ("cs_net_default", Net, []),
    ("cs_format_parse", ctypes.c_int, [ctypes.c_char_p, P(ctypes.c_int), ERR]),
    ("cs_sim_options_default", SimOptions, []),
    ("cs_layers_memory", ctypes.c_int, [i32, i64, i64, P(P(ctypes.c_float)), ctypes.c_bool,
                                        P(vp), ERR]),
    ("cs_layers_free", None, [vp]),
    ("cs_layers_keep", ctypes.c_int, [vp, i64, ERR]),
    ("cs_layers_kept", i64, [vp]),
    ("cs_simulate", ctypes.c_int, [vp, vp, P(SimOptions), P(vp), ERR]),
    ("cs_sim_result_free", None, [vp]),
    ("cs_sim_image", P(ctypes.c_float), [vp]),
    ("cs_sim_error_of", P(SimError), [vp, ctypes.c_int]),
    ("cs_sim_bound_ratio", ctypes.c_double, [vp]),
    ("cs_sim_bound", ctypes.c_double, [vp]),
    ("cs_sim_depth", i64, [vp]),
    ("cs_sim_levels", i32, [vp]),
    ("cs_platform_open", ctypes.c_int, [ctypes.c_char_p, P(vp), ERR]),
    ("cs_platform_free", None, [vp]),
    ("cs_platform_set", ctypes.c_int, [vp, ctypes.c_char_p, ctypes.c_char_p, ERR]),
    ("cs_platform_get", ctypes.c_int, [vp, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_size_t, ERR]),
    ("cs_platform_field_count", ctypes.c_size_t, []),
    ("cs_platform_field", ctypes.c_bool, [ctypes.c_size_t, P(PlatformField)]),
    ("cs_time_schedule", ctypes.c_int, [vp, vp, P(TimeOptions), P(vp), ERR]),
    ("cs_time_bound", ctypes.c_int, [vp, vp, P(TimeOptions), P(TimeBound), ERR]),
    ("cs_timing_free", None, [vp]),
    ("cs_timing_makespan", ctypes.c_double, [vp]),
    ("cs_timing_stages", i32, [vp]),
    ("cs_timing_flows", i64, [vp]),
    ("cs_timing_visits", i64, [vp]),
    ("cs_timing_stage", P(StageTime), [vp, i32]),
    ("cs_timing_ranks", P(RankTime), [vp, i32]),
    ("cs_timing_resource_name", None, [vp, i64, ctypes.c_char_p, sz]),
    ("cs_platform_name", ctypes.c_char_p, [vp]),
    ("cs_timing_messages", P(MessageTime), [vp, P(i64)]),
    ("cs_timing_write_trace", ctypes.c_int, [vp, ctypes.c_char_p, vp, ERR]),
    ("cs_traffic_compute", ctypes.c_int, [vp, vp, P(SimOptions), P(vp), ERR]),
    ("cs_traffic_read", ctypes.c_int, [vp, ctypes.c_char_p, P(vp), ERR]),
    ("cs_traffic_free", None, [vp]),
    ("cs_traffic_links", P(LinkTraffic), [vp, P(sz)]),
    ("cs_traffic_blends", P(BlendTraffic), [vp, P(sz)]),
    ("cs_traffic_blend_runs", P(i64), [vp, P(sz)]),
    ("cs_traffic_bytes_per_pixel", sz, [vp]),
    ("cs_traffic_total_bytes", i64, [vp]),
    ("cs_traffic_dense_bytes", i64, [vp]),
    ("cs_traffic_write", ctypes.c_bool, [vp, ctypes.c_char_p, vp]),
    ("cs_scene_order", ctypes.c_int, [P(SceneParams), P(i32), ERR]),
    ("cs_layers_scene", ctypes.c_int, [P(SceneParams), P(vp), ERR]),
    ("cs_layers_npy", ctypes.c_int, [ctypes.c_char_p, i32, i64, i64, ctypes.c_bool, P(vp), ERR]),
]:
    _decl(_name, _res, *_args)


_diagram = None


def diagram():
    """libcompsched-diagram (compsched/diagram.h), loaded on first use so
    that importing the package does not load Graphviz and libpng."""
    global _diagram
    if _diagram is None:
        d = _open("compsched-diagram", "COMPSCHED_DIAGRAM_LIBRARY")
        d.cs_draw_tree.restype = ctypes.c_int
        d.cs_draw_tree.argtypes = [vp, ctypes.c_int, vp, ERR]
        _diagram = d
    return _diagram


# The diagram functions write to a FILE *: glibc's open_memstream gives one
# over a buffer that fclose hands back.
_libc = ctypes.CDLL(None)
_libc.open_memstream.restype = vp
_libc.open_memstream.argtypes = [P(ctypes.c_char_p), P(sz)]
_libc.fclose.restype = ctypes.c_int
_libc.fclose.argtypes = [vp]
_libc.free.restype = None
_libc.free.argtypes = [vp]


def to_bytes(write):
    """What write(FILE *) writes, as bytes; write returns a cs_status, and
    the bytes are returned with it: (status, bytes)."""
    buf, n = ctypes.c_char_p(), sz()
    f = _libc.open_memstream(ctypes.byref(buf), ctypes.byref(n))
    if not f:
        raise MemoryError("open_memstream")
    try:
        status = write(f)
    finally:
        _libc.fclose(f)
    try:
        return status, ctypes.string_at(buf, n.value)
    finally:
        _libc.free(buf)


# cs_diagram_format's values (diagram.h); the diagram library has no
# cs_layout of its own, so these are checked by the tests' drawing.
DIAGRAM_FORMATS = {"dot": 0, "svg": 1, "png": 2}


def _check_layout():
    """Every mirror against the library's own layout; ImportError names
    the first that differs."""
    def c(name):
        return lib.cs_layout(name.encode())
    wrong = []
    for cls in [v for v in globals().values()
                if isinstance(v, type) and issubclass(v, ctypes.Structure) and hasattr(v, "_c_name_")]:
        n = cls._c_name_
        if c("struct " + n) != ctypes.sizeof(cls):
            wrong.append(f"struct {n}: {ctypes.sizeof(cls)} bytes here, {c('struct ' + n)} in the library")
        for f in cls._fields_:
            if c(f"{n}.{f[0]}") != getattr(cls, f[0]).offset:
                wrong.append(f"{n}.{f[0]}: offset {getattr(cls, f[0]).offset} here, "
                             f"{c(n + '.' + f[0])} in the library")
    for k, v in CONSTANTS.items():
        if c(k) != v:
            wrong.append(f"{k}: {v} here, {c(k)} in the library")
    if wrong:
        raise ImportError(f"compsched's Python mirror does not match {lib._name}: " + "; ".join(wrong))


_check_layout()
