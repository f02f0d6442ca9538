"""A campaign file (YAML): validation with file:line errors, and its expansion into scenarios.

Expansion is a pure function of the file: the cartesian product of the matrix axes in the order
written, minus `exclude`, then `sample.n` seeded draws per matrix cell
(`numpy.random.SeedSequence([seed, sha256(cell)..., draw])`, never global state). A scenario's
`run_id` is a hash of its content (not its position), so editing one axis keeps the other
runs' ids and `run` on an existing results folder resumes. Schema: docs/campaigns.md.
"""
from __future__ import annotations

import ast
import copy
import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import yaml

RUNNERS = ("sitl", "offline")
KEEP_LOGS = ("failed", "all", "none")
AXES = ("airframe", "params", "wind", "fault", "seed")
SAMPLE_DISTS = ("uniform", "normal", "choice")
SAMPLE_AXES = ("wind_n", "wind_e", "wind_d")         # and params.NAME
ACTIONS = {"guided": (), "arm": (), "disarm": (), "takeoff": ("alt",), "goto": ("pos",),
           "land": (), "mode": ("name",)}
FLIGHT_FNS = {"max_norm": ("a", "b"), "rms_norm": ("a", "b"), "final_norm": ("a", "b"),
              "mean": ("field",), "max": ("field",), "min": ("field",), "final": ("field",),
              "duration": ()}
TOP = {"name": str, "description": str, "seed": int, "runner": str, "speedup": (int, float),
       "timeout_s": (int, float), "retries": int, "cpus_per_run": (int, float),
       "keep_logs": str, "matrix": dict, "sample": dict, "exclude": list, "script": dict,
       "offline": dict, "figures": dict, "pass_if": str}
SUBSTITUTIONS = ("run_dir", "gcs_url", "instance", "seed")


class CampaignError(ValueError):
    """A campaign file that does not follow the schema; the message starts with file:line."""


# -- YAML with line numbers -----------------------------------------------------------------------
def _load_with_lines(text: str, name: str):
    """(data, lines): plain Python data and {path tuple: 1-based line} for every node."""
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
    except yaml.YAMLError as exc:
        raise CampaignError(f"{name}: {exc}") from None
    finally:
        loader.dispose()
    lines: dict[tuple, int] = {}
    builder = yaml.SafeLoader("")

    def walk(n, path):
        lines[path] = n.start_mark.line + 1
        if isinstance(n, yaml.MappingNode):
            out = {}
            for k, v in n.value:
                key = builder.construct_object(k, deep=True)
                if key in out:
                    raise CampaignError(f"{name}:{k.start_mark.line + 1}: duplicate key {key!r}")
                lines[path + (key,)] = k.start_mark.line + 1
                out[key] = walk(v, path + (key,))
                lines[path + (key,)] = k.start_mark.line + 1
            return out
        if isinstance(n, yaml.SequenceNode):
            return [walk(v, path + (i,)) for i, v in enumerate(n.value)]
        return builder.construct_object(n, deep=True)
    if node is None:
        raise CampaignError(f"{name}:1: empty campaign file")
    return walk(node, ()), lines


# -- the validated campaign -------------------------------------------------------------------------
@dataclass
class Campaign:
    name: str
    path: Path | None
    raw: dict
    seed: int = 0
    runner: str = "sitl"
    speedup: float = 0.0
    timeout_s: float = 300.0
    retries: int = 2
    cpus_per_run: float = 1.0
    keep_logs: str = "failed"
    matrix: dict = field(default_factory=dict)
    sample: dict = field(default_factory=dict)
    exclude: list = field(default_factory=list)
    script: dict | None = None
    offline: dict | None = None
    figures: dict = field(default_factory=dict)
    pass_if: str | None = None

    def scenarios(self) -> list[dict]:
        return expand(self)


class _Checker:
    def __init__(self, name: str, lines: dict):
        self.name, self.lines = name, lines

    def where(self, path) -> str:
        path = tuple(path)
        while path and path not in self.lines:
            path = path[:-1]
        return f"{self.name}:{self.lines.get(path, 1)}"

    def fail(self, path, msg):
        dotted = ".".join(str(p) for p in path) or "(top)"
        raise CampaignError(f"{self.where(path)}: {dotted}: {msg}")

    def keys(self, d, path, allowed, required=()):
        if not isinstance(d, dict):
            self.fail(path, f"must be a mapping, not {type(d).__name__}")
        for k in d:
            if k not in allowed:
                self.fail(tuple(path) + (k,), f"unknown key (allowed: {', '.join(sorted(allowed))})")
        for k in required:
            if k not in d:
                self.fail(path, f"missing key {k!r}")

    def type(self, v, path, types, what=None):
        if isinstance(v, bool) and bool not in (types if isinstance(types, tuple) else (types,)):
            self.fail(path, f"must be {what or _tname(types)}, not a boolean")
        if not isinstance(v, types):
            self.fail(path, f"must be {what or _tname(types)}, not {type(v).__name__}")
        return v

    def number(self, v, path, lo=-math.inf, hi=math.inf):
        self.type(v, path, (int, float), "a number")
        if not (lo <= v <= hi) or v != v:
            self.fail(path, f"must be in [{lo:g}, {hi:g}], got {v!r}")
        return float(v)


def _tname(types) -> str:
    types = types if isinstance(types, tuple) else (types,)
    names = {str: "a string", int: "an integer", float: "a number", dict: "a mapping",
             list: "a list", bool: "a boolean"}
    return " or ".join(names.get(t, t.__name__) for t in types)


def load_campaign(path) -> Campaign:
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise CampaignError(f"{path}: {exc.strerror}") from None
    return parse_campaign(text, str(path), path)


def parse_campaign(text: str, name: str = "<campaign>", path: Path | None = None) -> Campaign:
    data, lines = _load_with_lines(text, name)
    c = _Checker(name, lines)
    c.keys(data, (), TOP, required=("name", "figures"))
    for k, t in TOP.items():
        if k in data:
            c.type(data[k], (k,), t)
    camp = Campaign(name=data["name"], path=path, raw=copy.deepcopy(data))
    camp.seed = data.get("seed", 0)
    camp.runner = data.get("runner", "sitl")
    if camp.runner not in RUNNERS:
        c.fail(("runner",), f"must be one of {', '.join(RUNNERS)}")
    camp.speedup = c.number(data.get("speedup", 0), ("speedup",), 0)
    camp.timeout_s = c.number(data.get("timeout_s", 300), ("timeout_s",), 0.1)
    camp.retries = int(c.number(data.get("retries", 2), ("retries",), 0, 20))
    camp.cpus_per_run = c.number(data.get("cpus_per_run", 1), ("cpus_per_run",), 0.01, 64)
    camp.keep_logs = data.get("keep_logs", "failed")
    if camp.keep_logs not in KEEP_LOGS:
        c.fail(("keep_logs",), f"must be one of {', '.join(KEEP_LOGS)}")
    camp.matrix = _check_matrix(c, data.get("matrix", {}))
    camp.sample = _check_sample(c, data.get("sample", {}))
    camp.exclude = _check_exclude(c, data.get("exclude", []))
    if camp.runner == "sitl":
        if "script" not in data:
            c.fail((), "runner sitl needs a `script`")
        if "offline" in data:
            c.fail(("offline",), "only for runner: offline")
        camp.script = _check_script(c, data["script"])
    else:
        if "offline" not in data:
            c.fail((), "runner offline needs an `offline` section (duration_s, actions)")
        if "script" in data:
            c.fail(("script",), "only for runner: sitl (runner offline flies `offline.actions`)")
        camp.offline = _check_offline(c, data["offline"])
    camp.figures = _check_figures(c, data["figures"])
    if "pass_if" in data:
        names = set(camp.figures) | {"airframe", "params_set", "seed", "wind_n", "wind_e",
                                     "wind_d", "script_rc"}
        try:
            check_expression(data["pass_if"], names)
        except ValueError as exc:
            c.fail(("pass_if",), str(exc))
        camp.pass_if = data["pass_if"]
    return camp


def _as_list(c, v, path, what):
    if isinstance(v, dict) and set(v) == {"range"}:
        r = v["range"]
        if not (isinstance(r, list) and len(r) in (2, 3) and all(isinstance(x, int) for x in r)):
            c.fail(tuple(path) + ("range",), "must be [start, stop] or [start, stop, step] integers")
        return list(range(*r))
    if not isinstance(v, list) or not v:
        c.fail(path, f"must be a non-empty list of {what}")
    return v


def _check_matrix(c, m) -> dict:
    c.keys(m, ("matrix",), AXES)
    out = {}
    for axis, v in m.items():
        p = ("matrix", axis)
        vals = _as_list(c, v, p, axis)
        if axis == "airframe":
            from sitl.airframe import AirframeError, load_airframe
            for i, a in enumerate(vals):
                c.type(a, p + (i,), str)
                try:
                    load_airframe(a)
                except AirframeError as exc:
                    c.fail(p + (i,), str(exc).splitlines()[0])
        elif axis == "params":
            names = set()
            for i, s in enumerate(vals):
                c.type(s, p + (i,), dict)
                if "name" not in s:
                    c.fail(p + (i,), "a parameter set needs a `name`")
                c.type(s["name"], p + (i, "name"), str)
                if s["name"] in names:
                    c.fail(p + (i, "name"), f"duplicate parameter set name {s['name']!r}")
                names.add(s["name"])
                for k, x in s.items():
                    if k != "name":
                        if not (isinstance(k, str) and k.isupper()):
                            c.fail(p + (i, k), "parameter names are upper case (e.g. WPNAV_SPEED)")
                        c.number(x, p + (i, k))
        elif axis == "wind":
            for i, w in enumerate(vals):
                if not (isinstance(w, list) and len(w) == 3):
                    c.fail(p + (i,), "a wind is [north, east, down] in m/s")
                for j, x in enumerate(w):
                    c.number(x, p + (i, j), -100, 100)
            vals = [[float(x) for x in w] for w in vals]
        elif axis == "fault":
            from simbridge.faults import FaultError, parse_fault_arg
            for i, f in enumerate(vals):
                if not isinstance(f, list):
                    c.fail(p + (i,), "a fault entry is a list of specs ([] = none), e.g. "
                                     "[\"gps.mode=lost@30\"]")
                for j, spec in enumerate(f):
                    c.type(spec, p + (i, j), str)
                    try:
                        parse_fault_arg(spec)
                    except FaultError as exc:
                        c.fail(p + (i, j), str(exc))
        elif axis == "seed":
            for i, s in enumerate(vals):
                c.type(s, p + (i,), int)
        out[axis] = vals
    return out


def _check_sample(c, s) -> dict:
    if not s:
        return {}
    c.type(s, ("sample",), dict)
    out = {"n": 0, "axes": {}}
    for k, v in s.items():
        p = ("sample", k)
        if k == "n":
            out["n"] = int(c.number(v, p, 0, 1e6))
            continue
        if not (k in SAMPLE_AXES or (k.startswith("params.") and k[7:].isupper())):
            c.fail(p, f"unknown sampled axis (allowed: n, {', '.join(SAMPLE_AXES)}, params.NAME)")
        c.keys(v, p, SAMPLE_DISTS)
        if len(v) != 1:
            c.fail(p, f"give one distribution of {', '.join(SAMPLE_DISTS)}")
        (dist, args), = v.items()
        if dist in ("uniform", "normal"):
            if not (isinstance(args, list) and len(args) == 2):
                c.fail(p + (dist,), "takes [a, b] (uniform) or [mean, std] (normal)")
            for j, x in enumerate(args):
                c.number(x, p + (dist, j))
        else:
            if not (isinstance(args, list) and args):
                c.fail(p + (dist,), "takes a non-empty list")
            for j, x in enumerate(args):
                c.number(x, p + (dist, j))
        out["axes"][k] = (dist, [float(x) for x in args])
    return out


def _check_exclude(c, ex) -> list:
    for i, e in enumerate(ex):
        c.keys(e, ("exclude", i), AXES)
    return ex


def _check_script(c, s) -> dict:
    c.keys(s, ("script",), {"module", "path", "args"})
    if ("module" in s) == ("path" in s):
        c.fail(("script",), "give exactly one of `module` (gcs_scripts.takeoff_land) or `path`")
    for k in ("module", "path"):
        if k in s:
            c.type(s[k], ("script", k), str)
    args = s.get("args", [])
    c.type(args, ("script", "args"), list)
    for i, a in enumerate(args):
        c.type(a, ("script", "args", i), (str, int, float))
        if isinstance(a, str):
            try:
                a.format(**{k: "" for k in SUBSTITUTIONS})
            except (KeyError, IndexError, ValueError) as exc:
                c.fail(("script", "args", i), f"unknown substitution {exc} (have: "
                                              f"{', '.join('{' + k + '}' for k in SUBSTITUTIONS)})")
    return {"module": s.get("module"), "path": s.get("path"), "args": [str(a) for a in args]}


def _check_offline(c, o) -> dict:
    c.keys(o, ("offline",), {"duration_s", "actions"}, required=("duration_s", "actions"))
    dur = c.number(o["duration_s"], ("offline", "duration_s"), 0.01, 3600)
    acts = []
    c.type(o["actions"], ("offline", "actions"), list)
    for i, a in enumerate(o["actions"]):
        p = ("offline", "actions", i)
        c.type(a, p, dict)
        if "do" not in a or "t" not in a:
            c.fail(p, "an action is {t: SIM_S, do: ACTION, ...}")
        if a["do"] not in ACTIONS:
            c.fail(p + ("do",), f"unknown action (have: {', '.join(ACTIONS)})")
        c.keys(a, p, {"t", "do", *ACTIONS[a["do"]]}, required=ACTIONS[a["do"]])
        c.number(a["t"], p + ("t",), 0, dur)
        if "alt" in a:
            c.number(a["alt"], p + ("alt",), 0.1, 1000)
        if "pos" in a:
            if not (isinstance(a["pos"], list) and len(a["pos"]) == 3):
                c.fail(p + ("pos",), "is [north, east, down] in m from home")
            for j, x in enumerate(a["pos"]):
                c.number(x, p + ("pos", j))
        if "name" in a:
            c.type(a["name"], p + ("name",), str)
        acts.append(dict(a))
    if [a["t"] for a in acts] != sorted(a["t"] for a in acts):
        c.fail(("offline", "actions"), "actions must be in time order")
    return {"duration_s": dur, "actions": acts}


def _check_figures(c, figs) -> dict:
    if not figs:
        c.fail(("figures",), "name at least one figure")
    for name, f in figs.items():
        p = ("figures", name)
        if not (isinstance(name, str) and name.isidentifier()):
            c.fail(p, "a figure name is an identifier (letters, digits, _)")
        c.type(f, p, dict)
        src = f.get("from")
        if src == "script":
            c.keys(f, p, {"from", "key"}, required=("key",))
            c.type(f["key"], p + ("key",), str)
        elif src == "flight":
            fn = f.get("fn")
            if fn not in FLIGHT_FNS:
                c.fail(p + ("fn",), f"unknown flight-log function (have: {', '.join(FLIGHT_FNS)})")
            c.keys(f, p, {"from", "fn", "when", "index", *FLIGHT_FNS[fn]},
                   required=FLIGHT_FNS[fn])
            from autopilot.logs.flight_log import FIELDS
            fields = {x[0]: x[2] for x in FIELDS}
            for k in ("a", "b", "field"):
                if k in f and f[k] not in fields:
                    c.fail(p + (k,), f"no flight-log field {f[k]!r} (docs/logs.md)")
            if "index" in f:
                c.type(f["index"], p + ("index",), int)
            if "when" in f:
                c.type(f["when"], p + ("when",), dict)
                for k in f["when"]:
                    if k not in fields or fields[k] != 1:
                        c.fail(p + ("when", k), "must be a scalar flight-log field")
        else:
            c.fail(p + ("from",), "must be `script` (the script's --json-out) or `flight` (the "
                                  "flight log)")
    return figs


# -- pass_if: a small, safe expression language -------------------------------------------------------
_OK_NODES = (ast.Expression, ast.BoolOp, ast.And, ast.Or, ast.UnaryOp, ast.Not, ast.USub,
             ast.UAdd, ast.BinOp, ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Compare, ast.Eq,
             ast.NotEq, ast.Lt, ast.LtE, ast.Gt, ast.GtE, ast.In, ast.NotIn, ast.Name, ast.Load,
             ast.Constant, ast.Call, ast.Tuple, ast.List)
_FUNCS = {"abs": abs, "min": min, "max": max}


def check_expression(text: str, names) -> ast.Expression:
    """Parse `text` as a pass condition: figures and axes by name, numbers, strings, and/or/not,
    comparisons, + - * /, abs/min/max. ValueError names what is not allowed."""
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        raise ValueError(f"not an expression: {exc.msg}") from None
    for node in ast.walk(tree):
        if not isinstance(node, _OK_NODES):
            raise ValueError(f"{type(node).__name__} not allowed in pass_if")
        if isinstance(node, ast.Call) and not (isinstance(node.func, ast.Name)
                                               and node.func.id in _FUNCS and not node.keywords):
            raise ValueError("only abs(), min(), max() may be called")
        if isinstance(node, ast.Name) and node.id not in names and node.id not in _FUNCS \
                and node.id not in ("True", "False", "None"):
            raise ValueError(f"unknown name {node.id!r} (figures: {', '.join(sorted(names))})")
    return tree


def evaluate(text: str, values: dict) -> bool:
    """The pass condition's truth for one run; a figure that is None (not computed) makes any
    comparison with it False rather than raise."""
    tree = check_expression(text, set(values))
    env = {k: (_Missing() if v is None else v) for k, v in values.items()}
    env.update(_FUNCS)
    try:
        return bool(eval(compile(tree, "<pass_if>", "eval"), {"__builtins__": {}}, env))
    except (TypeError, ZeroDivisionError):
        return False


class _Missing:
    """A figure with no value: every comparison is False, arithmetic stays missing."""
    def _f(self, *a):
        return False
    __lt__ = __le__ = __gt__ = __ge__ = __eq__ = _f

    def __ne__(self, other):
        return True

    def __bool__(self):
        return False

    def _m(self, *a):
        return self
    __add__ = __radd__ = __sub__ = __rsub__ = __mul__ = __rmul__ = __truediv__ = _m
    __rtruediv__ = __neg__ = __pos__ = __abs__ = _m
    __hash__ = object.__hash__


# -- expansion -------------------------------------------------------------------------------------------
def canonical(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _digest(obj) -> bytes:
    return hashlib.sha256(canonical(obj).encode()).digest()


def _matches(scn: dict, ex: dict) -> bool:
    for k, v in ex.items():
        have = scn["params_set"] if k == "params" else scn[k]
        if k == "params" and isinstance(v, dict):
            v = v.get("name")
        if k == "wind":
            v = [float(x) for x in v]
        if have != v:
            return False
    return True


def _draw(rng, dist: str, args: list[float]) -> float:
    if dist == "uniform":
        return float(rng.uniform(args[0], args[1]))
    if dist == "normal":
        return float(rng.normal(args[0], args[1]))
    return float(args[int(rng.integers(len(args)))])


def expand(camp: Campaign) -> list[dict]:
    """Every scenario of the campaign, in order, each with its `run_id` and `index`."""
    import numpy as np
    m = camp.matrix
    axes = {"airframe": m.get("airframe", ["os4"]), "params": m.get("params", [{"name": "default"}]),
            "wind": m.get("wind", [[0.0, 0.0, 0.0]]), "fault": m.get("fault", [[]]),
            "seed": m.get("seed", [0])}
    order = [a for a in camp.raw.get("matrix", {}) if a in axes] + \
            [a for a in AXES if a not in camp.raw.get("matrix", {})]
    what = {"runner": camp.runner, "speedup": camp.speedup,
            "script": camp.script, "offline": camp.offline}
    out, n_draws = [], camp.sample.get("n", 0) if camp.sample else 0
    for combo in itertools.product(*(axes[a] for a in order)):
        cell = dict(zip(order, combo))
        pset = dict(cell["params"])
        scn = {"airframe": cell["airframe"], "params_set": pset.pop("name"),
               "params": {k: float(v) for k, v in sorted(pset.items())},
               "wind": [float(x) for x in cell["wind"]], "fault": list(cell["fault"]),
               "seed": int(cell["seed"]), "draw": None}
        if any(_matches(scn, ex) for ex in camp.exclude):
            continue
        if not n_draws:
            out.append(scn)
            continue
        key = np.frombuffer(_digest(scn), dtype=np.uint32).tolist()
        for d in range(n_draws):
            rng = np.random.default_rng(np.random.SeedSequence([camp.seed, *key, d]))
            s = copy.deepcopy(scn)
            s["draw"] = d
            for axis in sorted(camp.sample["axes"]):
                dist, args = camp.sample["axes"][axis]
                v = _draw(rng, dist, args)
                if axis.startswith("wind_"):
                    s["wind"]["ned".index(axis[-1])] = v
                else:
                    s["params"][axis[7:]] = v
            s["params"] = dict(sorted(s["params"].items()))
            out.append(s)
    for i, s in enumerate(out):
        s["run_id"] = hashlib.sha256(canonical({**s, **what}).encode()).hexdigest()[:12]
        s["index"] = i
    ids = [s["run_id"] for s in out]
    if len(set(ids)) != len(ids):
        raise CampaignError(f"{camp.path or camp.name}: the matrix has duplicate scenarios")
    return out


def describe(scn: dict) -> str:
    """One short human label: `os4 default wind=-3,0,0 gps.mode=lost@30 seed=7`."""
    w = ",".join(f"{x:g}" for x in scn["wind"])
    f = "+".join(scn["fault"]) or "nofault"
    d = f" draw={scn['draw']}" if scn.get("draw") is not None else ""
    return f"{scn['airframe']} {scn['params_set']} wind={w} {f} seed={scn['seed']}{d}"


__all__ = ["Campaign", "CampaignError", "check_expression", "describe", "evaluate", "expand",
           "load_campaign", "parse_campaign"]
