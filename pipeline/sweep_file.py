"""Sweep files: named points, each a set of case keys over one base case (docs/pipeline.md, "A
sweep of one's own"). A user's (`study FILE.json`) and the built-in sweeps of the paper and
cross-code studies (pipeline/sweep_files/*.json, with their `builtin` identity) are read here
and turned into cases by `cases`, the one reader and expander of the format; the pipeline
writes none.

    {"name": "z0-friction",
     "base": "spreading_smoke.json",
     "points": [{"name": "reference"},
                {"name": "z0-1nm", "set": {"materials.steel.z0": "1.0 nm"}},
                {"name": "z0-1nm-mu0p3", "set": {"materials.steel.z0": "1.0 nm", "materials.steel.friction": 0.3}}]}

`base` is a case file (relative to the sweep file) or a case document; `set` holds dotted keys
as `--set` takes them (pipeline/overrides.py), a value {"per_scale": {SCALE: VALUE}} being the
one of the study's scale; `grid` ({KEY: [VALUE, ...]}) adds a point for every combination of its
values; `seeds`, `scale` and `scales` fix the seeds, fix the scale and limit the scales. Errors
name the file and the JSON path."""
from __future__ import annotations

import json
import re
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path

from . import overrides

SCALES = ("smoke", "quick", "paper")
# the first word of the name of every case of a user's sweep table, "sweep NAME POINT", so that
# the database's readers never take one for the paper's
NAME_WORD = "sweep"
BUILTIN_DIR = Path(__file__).resolve().parent / "sweep_files"  # the built-in sweeps, one file each
STUDY_NAMES = ("paper", "crosscode", "main")  # the built-in studies, of those files (pipeline/sweeps.py, STUDIES)


@dataclass(frozen=True)
class CaseSpec:
    """One case of a sweep: its file name (unique in a study), the sweep it belongs to, the
    value of the swept parameter, the seed, and the case-file document."""

    label: str
    sweep: str
    parameter: str
    value: float | str
    seed: int
    document: dict = field(compare=False)


_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
TOP_KEYS = ("name", "about", "seeds", "scale", "scales", "base", "points", "grid")
POINT_KEYS = ("name", "set")
# a built-in sweep's identity, as the database's readers know its cases (pipeline/sweeps.py,
# sweep_of_canonical): its labels, its cases' names, the swept parameter and each point's value,
# and the unchanged case it is set against; refused in a user's file, whose cases are named
# "sweep NAME POINT"
BUILTIN_KEYS = ("label", "parameter", "values", "case_names", "reference")
REFERENCE_KEYS = ("sweep", "point", "min_seeds")


class SweepFileError(ValueError):
    """A sweep file the pipeline refuses; the message names the file and the JSON path."""


def _reserved() -> set[str]:
    """The names a user's sweep may not take: the built-in studies' and sweeps'."""
    return set(STUDY_NAMES) | {p.stem for p in BUILTIN_DIR.glob("*.json")}


def _fail(path: Path, where: str, what: str):
    raise SweepFileError(f"{path}: {where}: {what}")


def _name(path: Path, where: str, value) -> str:
    if not isinstance(value, str) or not _NAME.match(value):
        _fail(path, where, f"is {value!r}, allowed a name of letters, digits, '_', '.' and '-' (it goes into "
                           "labels and file names)")
    return value


def is_sweep_file(study: str) -> bool:
    """Whether `study`'s positional argument names a sweep file rather than a built-in study."""
    return study not in STUDY_NAMES and (study.endswith(".json") or "/" in study or Path(study).is_file())


@lru_cache(maxsize=None)
def _builtin(name: str) -> dict:
    sweep = read(BUILTIN_DIR / f"{name}.json", builtin=True)
    return dict(sweep, path=f"pipeline/sweep_files/{name}.json")  # as its messages say it


def builtin(name: str) -> dict:
    """A built-in sweep (pipeline/sweep_files/NAME.json), read as a user's file is."""
    return json.loads(json.dumps(_builtin(name)))  # a copy: callers may change it


def read(path: Path, builtin: bool = False) -> dict:
    """The sweep file checked: {"name", "base" (a case document), "points": [{"name", "set", "at"}],
    "seeds", "scale", "scales", "builtin", "path"}, the listed points first, then the grid's; "at"
    is the JSON path of the point's keys. `builtin`: one of pipeline/sweep_files/, whose names are
    the built-in sweeps' and which has its `builtin` identity."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except OSError as e:
        raise SweepFileError(f"{path}: cannot read it ({e.strerror or e})") from None
    except ValueError as e:
        raise SweepFileError(f"{path}: not JSON ({e})") from None
    if not isinstance(doc, dict):
        _fail(path, "$", "a sweep file is one JSON object with name, base and points (or grid)")
    for key in doc:
        if key == "builtin" and not builtin:
            _fail(path, "$.builtin", "only the built-in sweeps (pipeline/sweep_files/) have it: it names their "
                                     "cases and labels as the paper's and the cross-code study's; a sweep of "
                                     "one's own names its cases 'sweep NAME POINT': delete it")
        if key not in TOP_KEYS and not (builtin and key == "builtin"):
            _fail(path, f"$.{key}", f"unknown key (allowed: {', '.join(TOP_KEYS)})")
    name = _name(path, "$.name", doc.get("name", path.stem))
    # a built-in sweep's name would make its cases that sweep's points for the database's readers;
    # a study name beginning with "paper-" is compared with the paper (pipeline/__main__.py)
    if not builtin and (name in _reserved() or name.split("-")[0] in STUDY_NAMES):
        _fail(path, "$.name", f"{name!r} is, or begins with, the name of a built-in study or sweep "
                              f"({', '.join(sorted(_reserved()))}); choose another")
    base = doc.get("base")
    if isinstance(base, str):
        base_path = (path.parent / base)
        try:
            base = json.loads(base_path.read_text())
        except OSError as e:
            _fail(path, "$.base", f"cannot read the case file {base_path} ({e.strerror or e})")
        except ValueError as e:
            _fail(path, "$.base", f"the case file {base_path} is not JSON ({e})")
    if not isinstance(base, dict) or "case_type" not in base:
        _fail(path, "$.base", "required: a case file (its path, relative to the sweep file) or a case document "
                              "with its case_type (docs/case_files.md)")
    points = doc.get("points", [] if "grid" in doc else None)
    if not isinstance(points, list) or not (points or "grid" in doc):
        _fail(path, "$.points", "required unless $.grid gives the points: a list of points, each "
                                "{\"name\": ..., \"set\": {KEY: VALUE, ...}}")
    out, seen = [], set()
    for i, point in enumerate(points):
        where = f"$.points[{i}]"
        if not isinstance(point, dict):
            _fail(path, where, "a point is an object {\"name\": ..., \"set\": {...}}")
        for key in point:
            if key not in POINT_KEYS:
                _fail(path, f"{where}.{key}", f"unknown key (allowed: {', '.join(POINT_KEYS)})")
        pname = _name(path, f"{where}.name", point.get("name"))
        if pname in seen:
            _fail(path, f"{where}.name", f"{pname!r} names an earlier point too")
        seen.add(pname)
        keys = point.get("set", {})
        if not isinstance(keys, dict):
            _fail(path, f"{where}.set", "an object of case keys, e.g. {\"materials.steel.z0\": \"1.0 nm\"}")
        _check_keys(path, f"{where}.set", keys)
        out.append({"name": pname, "set": dict(keys), "at": f"{where}.set"})
    if "grid" in doc:
        out += _grid(path, doc["grid"], seen)
    if not isinstance(doc.get("about", ""), str):
        _fail(path, "$.about", "text: what the sweep is and why (the file's comment; nothing reads it)")
    seeds = doc.get("seeds")
    if seeds is not None and (not isinstance(seeds, int) or isinstance(seeds, bool) or seeds < 1):
        _fail(path, "$.seeds", f"is {seeds!r}, allowed a whole number >= 1 (the seeds 1..N of every point, "
                               "whatever --seeds)")
    scale = doc.get("scale")
    if scale is not None and scale not in SCALES:
        _fail(path, "$.scale", f"is {scale!r}, allowed {', '.join(SCALES)} (every case's scale, whatever --scale)")
    scales = doc.get("scales")
    if scales is not None and (not isinstance(scales, list) or not scales or any(s not in SCALES for s in scales)):
        _fail(path, "$.scales", f"is {scales!r}, allowed a list of the scales the sweep runs at, of "
                                f"{', '.join(SCALES)}")
    for p in out:
        for key, value in p["set"].items():
            _check_per_scale(path, f"{p['at']}.{key}", value)
    sweep = {"name": name, "base": base, "points": out, "seeds": seeds, "scale": scale, "scales": scales,
             "path": str(path)}
    if builtin:
        sweep["builtin"] = _builtin_identity(path, doc.get("builtin"), [p["name"] for p in out])
    return sweep


def _check_per_scale(path: Path, where: str, value) -> None:
    if isinstance(value, dict) and "per_scale" in value:
        values = value["per_scale"]
        if len(value) != 1 or not isinstance(values, dict) or not values or any(s not in SCALES for s in values):
            _fail(path, where, "a value per scale is {\"per_scale\": {SCALE: VALUE, ...}}, of the scales "
                               f"{', '.join(SCALES)}")


def _builtin_identity(path: Path, identity, points: list[str]) -> dict:
    if not isinstance(identity, dict):
        _fail(path, "$.builtin", f"required in a built-in sweep: an object of {', '.join(BUILTIN_KEYS)}")
    for key in identity:
        if key not in BUILTIN_KEYS:
            _fail(path, f"$.builtin.{key}", f"unknown key (allowed: {', '.join(BUILTIN_KEYS)})")
    if not isinstance(identity.get("label"), str) or "{scale}" not in identity["label"]:
        _fail(path, "$.builtin.label", "required: the label of each case, with {scale} and, where needed, "
                                       "{point} and {seed}")
    if not isinstance(identity.get("parameter"), str):
        _fail(path, "$.builtin.parameter", "required: the name of the swept parameter")
    for key in ("case_names", "values"):
        given = identity.get(key, {} if key == "values" else None)
        if not isinstance(given, dict) or (key == "case_names" and set(given) != set(points)) \
                or not set(given) <= set(points):
            _fail(path, f"$.builtin.{key}", f"{'required: ' if key == 'case_names' else ''}an object of "
                                            f"{'every' if key == 'case_names' else 'some'} point's name "
                                            f"({', '.join(points)}) to its {key[:-1].replace('_', ' ')}")
    reference = identity.get("reference")
    if reference is not None and (not isinstance(reference, dict) or set(reference) != set(REFERENCE_KEYS)):
        _fail(path, "$.builtin.reference", f"an object of {', '.join(REFERENCE_KEYS)}: the point of another "
                                           "built-in sweep that every point is set against")
    return identity


def _check_keys(path: Path, where: str, keys: dict) -> None:
    for key in keys:
        try:
            overrides.check_key(key, f"{where}.{key}")
        except overrides.OverrideError as e:
            raise SweepFileError(f"{path}: {e}") from None
    for key in keys:
        for other in keys:
            if other.startswith(key + "."):
                _fail(path, f"{where}.{other}", f"lies inside {key}, set in the same point")


def _value_name(value) -> str:
    """A value as a point's name says it: `0.5 nm` -> 0p5nm, 0.2 -> 0p2, true -> true."""
    text = value if isinstance(value, str) else json.dumps(value)
    return re.sub(r"[^A-Za-z0-9_-]", "", text.replace(".", "p"))


def _grid(path: Path, grid, seen: set) -> list[dict]:
    """Every combination of the grid's values (the first key outermost), each point named by its
    keys' last parts and values: {"materials.steel.z0": ["0.5 nm", "1.0 nm"], "blade.speed":
    ["10 mm/s"]} gives z0-0p5nm_speed-10mms and z0-1p0nm_speed-10mms."""
    if not isinstance(grid, dict) or not grid:
        _fail(path, "$.grid", "an object of case keys, each with a list of its values, e.g. "
                              "{\"materials.steel.z0\": [\"0.5 nm\", \"1.0 nm\"]}")
    _check_keys(path, "$.grid", grid)
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            _fail(path, f"$.grid.{key}", "a non-empty list of the key's values")
    combos = [{}]
    for key, values in grid.items():
        combos = [dict(c, **{key: v}) for c in combos for v in values]
    out = []
    for keys in combos:
        name = "_".join(f"{k.split('.')[-1]}-{_value_name(v)}" for k, v in keys.items())
        if not _NAME.match(name) or name in seen:
            _fail(path, "$.grid", f"the grid point {overrides.describe(keys)} would be named {name!r}, "
                                  + ("which names another point too" if name in seen else "which is not a name"))
        seen.add(name)
        out.append({"name": name, "set": keys, "at": "$.grid"})
    return out


def _at_scale(sweep: dict, where: str, value, scale: str | None):
    """A point's value at the study's scale: {"per_scale": {...}}'s, else the value itself."""
    if not (isinstance(value, dict) and "per_scale" in value):
        return value
    if scale is None:
        raise SweepFileError(f"{sweep['path']}: {where}: a value per scale needs the study's scale: give --scale, "
                             "or a scale in the base case")
    if scale not in value["per_scale"]:
        raise SweepFileError(f"{sweep['path']}: {where}: no value for the scale {scale} (given for "
                             f"{', '.join(value['per_scale'])})")
    return value["per_scale"][scale]


def cases(sweep: dict, scale: str | None, seeds: int, only: list[str] | None = None) -> list[CaseSpec]:
    """The sweep's cases: each point (those `only` names, if given) over the base, seeds 1..seeds
    (the sweep's own `seeds` if it fixes them), at `scale` when given (the sweep's own `scale` if it
    fixes one, else the base's, if it has one). A built-in sweep names and labels its cases by its
    `builtin` identity, and lists first its reference point's cases (another built-in sweep's)."""
    if scale is not None and scale not in SCALES:
        raise SweepFileError(f"--scale: is {scale!r}, allowed {', '.join(SCALES)}")
    if seeds < 1:
        raise SweepFileError(f"--seeds: is {seeds}, allowed >= 1")
    names = [p["name"] for p in sweep["points"]]
    for name in only or []:
        if name not in names:
            raise SweepFileError(f"--only: is {name!r}, allowed the sweep's points: {', '.join(names)}")
    scale = sweep.get("scale") or scale
    if sweep.get("scales") and (scale or sweep["base"].get("scale")) not in sweep["scales"]:
        raise SweepFileError(f"{sweep['path']}: $.scales: the sweep {sweep['name']} runs at --scale "
                             f"{' or '.join(sweep['scales'])} only, not {scale or sweep['base'].get('scale')}")
    identity = sweep.get("builtin")
    out = []
    if identity and identity.get("reference"):
        ref = identity["reference"]
        out += [replace(c, sweep=sweep["name"], parameter=identity["parameter"], value="default")
                for c in cases(builtin(ref["sweep"]), scale, max(seeds, ref["min_seeds"]), [ref["point"]])]
    for p in sweep["points"]:
        point = p["name"]
        if only and point not in only:
            continue
        keys = {k: _at_scale(sweep, f"{p['at']}.{k}", v, scale or sweep["base"].get("scale")) for k, v in p["set"].items()}
        for seed in range(1, (sweep.get("seeds") or seeds) + 1):
            doc = overrides.with_keys(sweep["base"], keys)
            doc.update(name=identity["case_names"][point] if identity else f"{NAME_WORD} {sweep['name']} {point}",
                       seed=seed)
            if scale is not None:
                doc["scale"] = scale
            if identity:
                label = identity["label"].format(name=sweep["name"], point=point, scale=doc["scale"], seed=seed)
                out.append(CaseSpec(label, sweep["name"], identity["parameter"], identity.get("values", {}).get(point, point),
                                    seed, doc))
                continue
            at = f"-{doc['scale']}" if isinstance(doc.get("scale"), str) else ""
            out.append(CaseSpec(f"{sweep['name']}-{point}{at}-s{seed}", sweep["name"], "point", point, seed, doc))
    return out


def study_name(sweep: dict, specs: list[CaseSpec]) -> str:
    scales = sorted({s.document["scale"] for s in specs if isinstance(s.document.get("scale"), str)})
    return sweep["name"] + (f"-{scales[0]}" if len(scales) == 1 else "")


def refusal(path: Path, sweep: dict, point: str, error: str) -> str:
    """`fineflow case`'s refusal of a point's case, said at the sweep file's JSON path: the
    point's key it names (`$.points[1].set.materials.steel.z0`), else the base."""
    p = next(p for p in sweep["points"] if p["name"] == point)
    what = error[error.index("$."):] if "$." in error else error
    key = overrides.refusal(error, p["set"])
    where = f"{p['at']}.{key}" if key is not None else "$.base"
    return f"{path}: {where}: refused by fineflow case for the point {point!r}: {what}"
