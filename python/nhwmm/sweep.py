"""Robustness sweeps on Dask distributed (issue 9, docs/robustness.md).

    python -m nhwmm.sweep STUDY.toml [--scheduler tcp://HOST:8786] [--workers N]
                                     [--out DIR] [--dist DIR] [--serial] [--limit N]

A *study* (a TOML file; the shipped ones are in ``data/studies/``, their format is
docs/robustness.md §1) is a grid or a Monte-Carlo sample over any start values of
the FMUs and the communication step (the sample period, a grid axis
``step``), times the null-space laws, on the plant the study names (``plant``:
ideal or contact), the case, the boards and the stop time.
It expands to *tasks*, each one run of ``nhwmm.run`` with a stable id (a hash of its
inputs), and each task gives one *row*: every input, every metric of
``metrics.json``, ``diverged`` and, if the run failed, ``error``.

The study is checked against the FMUs' modelDescription.xml (``dist/*.fmu``, read
by fmpy) before any task runs: an unknown variable, a variable that is not a
parameter or input, a value of the wrong type or outside ``min``/``max`` is refused
with the study file's line (:class:`StudyError`).

The tasks run on a ``dask.distributed`` cluster: a ``LocalCluster`` (one worker
process per core, one thread each) unless ``--scheduler`` names one. A
:class:`ShipFmus` worker plugin carries the ``.fmu`` files' bytes to every worker,
which writes them once into its local directory and runs from there. The client
writes the rows as they arrive, one Parquet part file per batch
(``OUT/part-*.parquet``, written to a temporary name and renamed, so a killed client
leaves no partial file); it writes each task id once, so a worker that dies
mid-task (Dask reruns its task elsewhere) neither loses nor duplicates a row. A
restarted sweep reads the table and runs only the ids it does not hold.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import math
import os
import pathlib
import re
import sys
import time
import tomllib
import uuid
from typing import Any, Callable, Iterable

import numpy as np

#: the FMUs a study can set start values of, by their modelIdentifier
FMUS = ("NhwmmPlant", "NhwmmContactPlant", "NhwmmController", "NhwmmGateway")
#: the plants a study runs on (``nhwmm.run(plant=...)``) and their modelIdentifier:
#: a run's plant variables are named by the plant it runs (``NhwmmContactPlant.mu``)
PLANTS = {"ideal": "NhwmmPlant", "contact": "NhwmmContactPlant"}
NULL_SPACES = ("kinematic", "dynamic")
BOARDS = ("ideal", "emulated")  # link runs in real time: not for sweeps
SENSINGS = ("ideal", "encoders")
#: the columns every row has besides the set variables and the metrics
INPUT_COLUMNS = ("id", "study", "block", "sample", "case", "plant", "null_space", "boards", "sensing", "stop", "step")
#: the grid axis of the communication step [s] (``nhwmm.run(step=...)``), beside the
#: FMU.variable axes
STEP_AXIS = "step"
#: columns that depend on the machine, not on the inputs (left out of comparisons)
TIMING_COLUMNS = ("run_s", "worker", "run.stepping_s")

#: A run has diverged when it failed, a metric is not finite, or the end-effector
#: is more than this far from its path after the transient [m] (case 1 starts
#: 0.11 m off; docs/robustness.md §1.4)
DIVERGED_EE_MAX = 0.1


def default_dist() -> str:
    """``$NHWMM_DIST``, else ``dist/`` of the current directory (as ``nhwmm.run``)."""
    return os.environ.get("NHWMM_DIST", "dist")


class StudyError(ValueError):
    """A study file that cannot run; the message names the file and line."""


# ---------------------------------------------------------------------------
# the study file


def _key_lines(text: str) -> dict[tuple[int, str], int]:
    """Where each key sits: ``(table number, key) -> line``; table 0 is the top
    level, then every ``[table]`` or ``[[array]]`` header in order. Enough for the
    flat files of data/studies (tomllib keeps no positions)."""
    table = 0
    out: dict[tuple[int, str], int] = {}
    header = re.compile(r"^\s*\[")
    key = re.compile(r'^\s*(?:"([^"]+)"|([A-Za-z0-9_.-]+))\s*=')
    for n, line in enumerate(text.splitlines(), start=1):
        if header.match(line):
            table += 1
            out[(table, "")] = n
            continue
        m = key.match(line)
        if m:
            out.setdefault((table, m.group(1) or m.group(2)), n)
    return out


@dataclasses.dataclass
class Axis:
    """One varied start value of a block."""

    name: str  # FMU.variable, or STEP_AXIS
    spec: Any  # as written
    line: int


@dataclasses.dataclass
class Block:
    """A ``[[grid]]`` (cartesian product of its axes) or a ``[[monte_carlo]]``
    (``samples`` draws of all its axes at once, from ``seed``)."""

    kind: str
    label: str
    axes: list[Axis]
    line: int
    samples: int = 0
    seed: int = 0
    null_space: list[str] | None = None
    fixed: dict[str, Any] = dataclasses.field(default_factory=dict)
    #: the block's own stop time [s] (default: the study's), e.g. one that every
    #: step of a ``step`` axis divides
    stop: float | None = None


@dataclasses.dataclass
class Study:
    path: pathlib.Path
    name: str
    description: str
    case: int
    stop: float | None
    null_space: list[str]
    boards: list[str]
    sensing: str | None
    fixed: dict[str, Any]
    blocks: list[Block]
    lines: dict[tuple[int, str], int]
    step: float | None = None
    plant: str = "ideal"

    def where(self, line: int | None) -> str:
        return f"{self.path}:{line}" if line else f"{self.path}"


_BLOCK_KEYS = {"label", "samples", "seed", "null_space", "set", "stop"}


def load_study(path: str | os.PathLike) -> Study:
    """Parses a study file (no check against the FMUs yet: :func:`validate`)."""
    path = pathlib.Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise StudyError(f"{path}: cannot read the study file: {e.strerror or e}") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise StudyError(f"{path}: not TOML: {e}") from None
    lines = _key_lines(text)
    top = lambda k: lines.get((0, k))  # noqa: E731

    def as_list(v: Any, key: str, line: int | None) -> list[str]:
        v = [v] if isinstance(v, str) else v
        if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
            raise StudyError(f"{path}:{line}: {key} must be a string or a list of strings")
        return v

    known = {"name", "description", "case", "stop", "step", "plant", "null_space", "boards", "sensing", "set", "grid", "monte_carlo"}
    for k in doc:
        if k not in known:
            raise StudyError(f"{path}:{top(k)}: unknown key {k!r} (expected one of {sorted(known)})")
    null_space = as_list(doc.get("null_space", list(NULL_SPACES)), "null_space", top("null_space"))
    for ns in null_space:
        if ns not in NULL_SPACES:
            raise StudyError(f"{path}:{top('null_space')}: null_space {ns!r} is not one of {NULL_SPACES}")
    boards = as_list(doc.get("boards", "ideal"), "boards", top("boards"))
    for b in boards:
        if b not in BOARDS:
            raise StudyError(f"{path}:{top('boards')}: boards {b!r} is not one of {BOARDS}")
    plant = doc.get("plant", "ideal")
    if plant not in PLANTS:
        raise StudyError(f"{path}:{top('plant')}: plant {plant!r} is not one of {tuple(PLANTS)}")
    sensing = doc.get("sensing")
    if sensing is not None and sensing not in SENSINGS:
        raise StudyError(f"{path}:{top('sensing')}: sensing {sensing!r} is not one of {SENSINGS}")
    case = doc.get("case", 1)
    if case not in (1, 2, 3) or isinstance(case, bool):
        raise StudyError(f"{path}:{top('case')}: case must be 1, 2 or 3")
    stop = _check_stop(f"{path}:{top('stop')}", doc.get("stop"))
    step = doc.get("step")
    if step is not None:
        step = _check_step(f"{path}:{top('step')}", step, case, stop)

    # tables in file order, to find each block's table number (for its lines)
    headers = sorted((n, t) for (t, k), n in lines.items() if k == "")
    header_re = re.compile(r"^\s*\[\[?\s*([A-Za-z_.]+)\s*\]\]?")
    text_lines = text.splitlines()
    table_of: dict[str, list[int]] = {}
    for n, t in headers:
        m = header_re.match(text_lines[n - 1])
        table_of.setdefault(m.group(1) if m else "", []).append(t)

    def fixed_of(d: Any, table: int, where_line: int | None) -> dict[str, tuple[Any, int | None]]:
        if not isinstance(d, dict):
            raise StudyError(f"{path}:{where_line}: set must be a table of FMU.variable = value")
        return {k: (v, lines.get((table, k))) for k, v in d.items()}

    fixed = fixed_of(doc.get("set", {}), (table_of.get("set") or [0])[0], top("set"))

    blocks: list[Block] = []
    for kind in ("grid", "monte_carlo"):
        entries = doc.get(kind, [])
        if isinstance(entries, dict):
            raise StudyError(f"{path}:{top(kind)}: write [[{kind}]] (an array of blocks), not [{kind}]")
        tables = iter(table_of.get(kind, []))
        for i, entry in enumerate(entries):
            table = next(tables, 0)
            line = lines.get((table, ""))
            label = entry.get("label", f"{kind}{i + 1}")
            axes = []
            for k, v in entry.items():
                if k in _BLOCK_KEYS:
                    continue
                if k == STEP_AXIS and kind != "grid":
                    raise StudyError(f"{path}:{lines.get((table, k)) or line}: {STEP_AXIS} is a [[grid]] axis, not a [[{kind}]] one")
                if "." not in k and k != STEP_AXIS:
                    raise StudyError(f"{path}:{lines.get((table, k)) or line}: unknown key {k!r} in [[{kind}]] (axes are FMU.variable)")
                axes.append(Axis(k, v, lines.get((table, k)) or line))
            if not axes:
                raise StudyError(f"{path}:{line}: [[{kind}]] {label!r} varies nothing")
            b = Block(kind, label, axes, line, stop=_check_stop(f"{path}:{lines.get((table, 'stop')) or line}", entry.get("stop")))
            if "null_space" in entry:
                b.null_space = as_list(entry["null_space"], "null_space", lines.get((table, "null_space")))
                for ns in b.null_space:
                    if ns not in NULL_SPACES:
                        raise StudyError(f"{path}:{lines.get((table, 'null_space'))}: null_space {ns!r} is not one of {NULL_SPACES}")
            if "set" in entry:  # an inline table on one line: set = { "FMU.name" = value, ... }
                set_line = lines.get((table, "set")) or line
                if not isinstance(entry["set"], dict):
                    raise StudyError(f"{path}:{set_line}: set must be a table of FMU.variable = value")
                b.fixed = {k: (v, set_line) for k, v in entry["set"].items()}
            if kind == "monte_carlo":
                b.samples = entry.get("samples", 0)
                b.seed = entry.get("seed")
                if not isinstance(b.samples, int) or b.samples < 1:
                    raise StudyError(f"{path}:{lines.get((table, 'samples')) or line}: [[monte_carlo]] needs samples >= 1")
                if not isinstance(b.seed, int):
                    raise StudyError(f"{path}:{lines.get((table, 'seed')) or line}: [[monte_carlo]] needs an integer seed (reproducible samples)")
            blocks.append(b)
    if not blocks:
        raise StudyError(f"{path}: no [[grid]] or [[monte_carlo]] block: nothing to run")
    return Study(
        path=path,
        name=doc.get("name", path.stem),
        description=doc.get("description", ""),
        case=case,
        stop=stop,
        null_space=null_space,
        boards=boards,
        sensing=sensing,
        fixed=fixed,
        blocks=blocks,
        lines=lines,
        step=step,
        plant=plant,
    )


def _check_stop(where: str, stop: Any) -> float | None:
    """A stop time [s] as a float (None: the case's), or a StudyError at `where`."""
    if stop is not None and (not isinstance(stop, (int, float)) or isinstance(stop, bool) or stop <= 0):
        raise StudyError(f"{where}: stop must be a positive number of seconds")
    return None if stop is None else float(stop)


def _check_step(where: str, step: Any, case: int, stop: Any) -> float:
    """The communication step [s] as a float, or a StudyError at `where`: a number,
    refused by nhwmm's own check (positive, at most 0.1 s, a whole number of steps
    in the stop time, the case's if `stop` is None) with its reason."""
    if isinstance(step, bool) or not isinstance(step, (int, float, np.integer, np.floating)):
        raise StudyError(f"{where}: step = {step!r}: the step is a number of seconds")
    from nhwmm import _native  # the rule is the Rust runs' (nhwmm_studies::scenario::check_step)

    why = _native.step_refused(case, None if stop is None else float(stop), float(step))
    if why:
        raise StudyError(f"{where}: step = {step!r}: {why}")
    return float(step)


# ---------------------------------------------------------------------------
# the FMUs' variables


@dataclasses.dataclass(frozen=True)
class Variable:
    fmu: str
    name: str
    type: str  # Real, Integer, Boolean, String, Enumeration
    causality: str
    variability: str
    start: Any
    min: float | None
    max: float | None


def _number(x: Any) -> float | None:
    return None if x is None or x == "" else float(x)


def read_variables(dist: str | os.PathLike) -> dict[str, Variable]:
    """``FMU.name -> Variable`` from ``dist/<FMU>.fmu`` (fmpy reads the XML)."""
    from fmpy import read_model_description

    out: dict[str, Variable] = {}
    for fmu in FMUS:
        path = pathlib.Path(dist) / f"{fmu}.fmu"
        if not path.is_file():
            raise StudyError(f"{path} is missing: run `nhwmm package` first")
        md = read_model_description(str(path), validate=False)
        for v in md.modelVariables:
            start = v.start
            if start is not None:
                start = {"Real": float, "Integer": int, "Enumeration": int}.get(v.type, lambda s: s)(start)
                if v.type == "Boolean":
                    start = str(start).lower() in ("true", "1")
            out[f"{fmu}.{v.name}"] = Variable(
                fmu, v.name, v.type, v.causality, v.variability, start, _number(v.min), _number(v.max)
            )
    return out


# ---------------------------------------------------------------------------
# expansion


@dataclasses.dataclass
class Task:
    """One run: the study's inputs, with a stable id."""

    id: str
    study: str
    block: str
    sample: int
    case: int
    null_space: str
    boards: str
    sensing: str | None
    stop: float | None
    set: dict[str, Any]
    step: float | None = None
    plant: str = "ideal"

    def inputs(self) -> dict[str, Any]:
        d = {
            "case": self.case,
            "null_space": self.null_space,
            "boards": self.boards,
            "sensing": self.sensing,
            "stop": self.stop,
            "set": dict(sorted(self.set.items())),
        }
        if self.step is not None:  # absent at the default step: the ids from before the step axis hold
            d["step"] = self.step
        if self.plant != "ideal":  # likewise absent on the ideal plant
            d["plant"] = self.plant
        return d


def task_id(inputs: dict[str, Any]) -> str:
    """A hash of the inputs (their canonical JSON; floats as their shortest
    round-trip text), so the same run has the same id in every study and sweep."""
    text = json.dumps(inputs, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


_GRID_FORMS = ("values", "linspace", "logspace")
_MC_FORMS = ("values", "uniform", "normal", "loguniform")


def _axis_values(ax: Axis, kind: str, where: str) -> tuple[str, Any, str]:
    """``(form, argument, mode)``: mode is 'absolute', 'relative' (fraction of the
    default: value = default (1 + x)) or 'offset' (value = default + x)."""
    spec = ax.spec
    if not isinstance(spec, dict):
        spec = {"values": spec if isinstance(spec, list) else [spec]}
    spec = dict(spec)
    mode = "absolute"
    for m in ("relative", "offset"):
        if spec.pop(m, False) is True:
            if mode != "absolute":
                raise StudyError(f"{where}: {ax.name}: relative and offset exclude each other")
            mode = m
    forms = _GRID_FORMS if kind == "grid" else _MC_FORMS
    given = [k for k in spec if k in forms]
    other = [k for k in spec if k not in forms]
    if other or len(given) != 1:
        raise StudyError(
            f"{where}: {ax.name}: expected one of {', '.join(forms)} (and optionally relative = true or offset = true), got {sorted(spec)}"
        )
    form = given[0]
    arg = spec[form]
    if form in ("linspace", "logspace"):
        if not (isinstance(arg, list) and len(arg) == 3 and isinstance(arg[2], int) and arg[2] >= 1):
            raise StudyError(f"{where}: {ax.name}: {form} = [from, to, count]")
    elif form in ("uniform", "normal", "loguniform"):
        if not (isinstance(arg, list) and len(arg) == 2 and all(isinstance(x, (int, float)) for x in arg)):
            raise StudyError(f"{where}: {ax.name}: {form} = [a, b]")
    elif not isinstance(arg, list) or not arg:
        raise StudyError(f"{where}: {ax.name}: values must be a non-empty list")
    return form, arg, mode


def _apply(mode: str, default: Any, x: Any) -> Any:
    if mode == "absolute":
        return x
    if mode == "relative":
        return default * (1.0 + x)
    return default + x


def _check_value(study: Study, line: int | None, var: Variable, value: Any, how: str = "") -> Any:
    """The value as the FMU's type, or a StudyError naming the line."""
    where = study.where(line)
    name = f"{var.fmu}.{var.name}"
    shown = f"{name} = {value!r}{how}"
    if var.type == "Boolean":
        if not isinstance(value, bool):
            raise StudyError(f"{where}: {shown}: {name} is a Boolean (true or false)")
        return value
    if var.type == "String":
        if not isinstance(value, str):
            raise StudyError(f"{where}: {shown}: {name} is a String")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise StudyError(f"{where}: {shown}: {name} is a{'n' if var.type[0] in 'IE' else ''} {var.type}")
    if var.type in ("Integer", "Enumeration"):
        if float(value) != math.floor(float(value)):
            raise StudyError(f"{where}: {shown}: {name} is an Integer")
        value = int(value)
    else:
        value = float(value)
        if not math.isfinite(value):
            raise StudyError(f"{where}: {shown}: not a finite number")
    if var.min is not None and value < var.min:
        raise StudyError(f"{where}: {shown} is below the minimum {var.min:g} of {name} (modelDescription.xml)")
    if var.max is not None and value > var.max:
        raise StudyError(f"{where}: {shown} is above the maximum {var.max:g} of {name} (modelDescription.xml)")
    return value


def _check_name(study: Study, line: int | None, name: str, variables: dict[str, Variable], boards: list[str]) -> Variable:
    where = study.where(line)
    fmu = name.split(".", 1)[0]
    plant = PLANTS[study.plant]
    runs = [f for f in FMUS if f not in PLANTS.values() or f == plant]
    if fmu not in runs:
        other = f" ({fmu} is the plant of plant = \"{k}\"; this study runs plant = \"{study.plant}\")" if (k := next((k for k, v in PLANTS.items() if v == fmu), None)) else ""
        raise StudyError(f"{where}: {name}: {fmu!r} is not one of {', '.join(runs)}{other}")
    var = variables.get(name)
    if var is None:
        raise StudyError(f"{where}: {name}: no such variable in {fmu} (its modelDescription.xml)")
    if var.causality not in ("parameter", "input") or var.variability == "constant":
        raise StudyError(f"{where}: {name} is a{'n' if var.causality[0] in 'aeiou' else ''} {var.causality}: only parameters and inputs take start values")
    if fmu == "NhwmmGateway" and "ideal" in boards:
        raise StudyError(f"{where}: {name}: the gateway runs only with boards = \"emulated\"")
    return var


def expand(study: Study, variables: dict[str, Variable]) -> list[Task]:
    """Every task of the study, each value checked (type, min, max) against the
    FMUs' variables: a :class:`StudyError` names the study file's line."""
    fixed: dict[str, Any] = {}
    for name, (value, line) in study.fixed.items():
        var = _check_name(study, line, name, variables, study.boards)
        fixed[name] = _check_value(study, line, var, value)
    tasks: list[Task] = []
    seen: set[str] = set()
    for block in study.blocks:
        stop = study.stop if block.stop is None else block.stop
        if study.step is not None and block.stop is not None:
            _check_step(study.where(study.lines.get((0, "step"))), study.step, study.case, stop)
        bfixed = dict(fixed)
        for name, (value, line) in block.fixed.items():
            var = _check_name(study, line, name, variables, study.boards)
            bfixed[name] = _check_value(study, line, var, value)
        columns: list[tuple[str, list[Any]]] = []
        specs = []
        for ax in block.axes:
            if ax.name == STEP_AXIS:
                columns.append((STEP_AXIS, _step_values(study, ax, stop)))
                continue
            var = _check_name(study, ax.line, ax.name, variables, study.boards)
            form, arg, mode = _axis_values(ax, block.kind, study.where(ax.line))
            if mode != "absolute" and (var.type not in ("Real", "Integer") or var.start is None):
                raise StudyError(f"{study.where(ax.line)}: {ax.name}: {mode} needs a numeric variable with a start value")
            specs.append((ax, var, form, arg, mode))
        if block.kind == "grid":
            for ax, var, form, arg, mode in specs:
                xs = _grid_values(form, arg)
                columns.append((ax.name, [_check_value(study, ax.line, var, _apply(mode, var.start, x), _how(mode, x, var)) for x in xs]))
            points = [dict()]
            for name, vals in columns:
                points = [{**p, name: v} for p in points for v in vals]
        else:
            rng = np.random.default_rng(block.seed)
            n = block.samples
            for ax, var, form, arg, mode in specs:  # one column after the other, in file order
                if form == "values":
                    xs = [arg[i] for i in rng.integers(0, len(arg), size=n)]
                elif form == "uniform":
                    xs = rng.uniform(arg[0], arg[1], size=n).tolist()
                elif form == "loguniform":
                    xs = np.exp(rng.uniform(math.log(arg[0]), math.log(arg[1]), size=n)).tolist()
                else:
                    xs = rng.normal(arg[0], arg[1], size=n).tolist()
                if var.type == "Integer" and form != "values":
                    xs = [round(x) for x in xs]
                columns.append((ax.name, [_check_value(study, ax.line, var, _apply(mode, var.start, x), _how(mode, x, var)) for x in xs]))
            points = [{name: vals[i] for name, vals in columns} for i in range(n)]
        for boards in study.boards:
            for i, point in enumerate(points):
                for ns in block.null_space or study.null_space:
                    values = {**bfixed, **point}
                    step = values.pop(STEP_AXIS, study.step)
                    t = Task("", study.name, block.label, i, study.case, ns, boards, study.sensing, stop, values, step, study.plant)
                    t.id = task_id(t.inputs())
                    if t.id not in seen:  # the same run twice in one study runs once
                        seen.add(t.id)
                        tasks.append(t)
    return tasks


def _step_values(study: Study, ax: Axis, stop: float | None) -> list[float]:
    """The values of a grid's ``step`` axis [s], each checked (:func:`_check_step`)
    for the block's stop time; absolute values only (``values``, ``linspace``,
    ``logspace``)."""
    where = study.where(ax.line)
    form, arg, mode = _axis_values(ax, "grid", where)
    if mode != "absolute":
        raise StudyError(f"{where}: {STEP_AXIS}: {mode} is not offered for the step: give the steps in seconds")
    return [_check_step(where, x, study.case, stop) for x in _grid_values(form, arg)]


def _grid_values(form: str, arg: Any) -> list[Any]:
    """A grid axis's values from its form (:func:`_axis_values`)."""
    if form == "values":
        return list(arg)
    if form == "linspace":
        return [float(x) for x in np.linspace(arg[0], arg[1], arg[2])]
    return [float(x) for x in np.logspace(math.log10(arg[0]), math.log10(arg[1]), arg[2])]


def _how(mode: str, x: Any, var: Variable) -> str:
    if mode == "relative":
        return f" (relative {x:+g} of the default {var.start:g})"
    if mode == "offset":
        return f" (offset {x:+g} from the default {var.start:g})"
    return ""


# ---------------------------------------------------------------------------
# one task


def flatten(metrics: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """metrics.json's nested entry as flat columns: ``tracking.ee_rms_after_transient``,
    ``torques.whole_run.R.peak``, ``tracking.la_at.5``; None (never settled) -> NaN."""
    out: dict[str, Any] = {}
    for k, v in metrics.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, key + "."))
        elif isinstance(v, list) and k in ("whole_run", "after_transient") and len(v) == 4:
            for joint, stats in zip(("R", "L", "1", "2"), v):
                out.update(flatten(stats, f"{key}.{joint}."))
        elif isinstance(v, list) and k == "la_at":
            for c in v:
                out[f"{key}.{c['t']:g}"] = float(c["error"])
        elif v is None:
            out[key] = math.nan
        elif isinstance(v, bool):
            out[key] = v
        elif isinstance(v, (int, float)):
            out[key] = float(v)
        else:
            out[key] = v
    return out


def diverged(row: dict[str, Any]) -> bool:
    """Failed, a non-finite metric, or the end-effector lost (:data:`DIVERGED_EE_MAX`).
    NaN for a metric after the transient means the run ended before it (metrics.json
    ``null``: no such window, so no verdict from it); a run that fails has ``error``."""
    if row.get("error"):
        return True
    for k, v in row.items():
        if (k.startswith("tracking.") or k.startswith("torques.")) and isinstance(v, float):
            no_window = "after_transient" in k and math.isnan(v)
            if math.isinf(v) or (math.isnan(v) and "settles" not in k and not no_window):
                return True
    ee = row.get("tracking.ee_max_after_transient", math.nan)
    return ee > DIVERGED_EE_MAX


def default_runner(task: Task, dist: str | None) -> dict[str, Any]:
    """One run through the Python package (``nhwmm.run``): its metrics entry, and
    under ``run`` what the recording adds: the controller's ``faults``, the steps
    on which a torque limit clipped (``limit_steps``), the end-effector error at the
    stop time (``ee_final``) and the master's own timing (``stepping_s``)."""
    import nhwmm

    r = nhwmm.run(
        case=task.case,
        null_space=task.null_space,
        boards=task.boards,
        sensing=task.sensing,
        set=task.set,
        stop=task.stop,
        dist=dist,
        step=task.step,
        plant=task.plant,
    )
    s = r.signals
    extra: dict[str, Any] = {"faults": float(r.faults), "stepping_s": float(r.timing["stepping_s"])}
    try:
        plant = PLANTS[task.plant]
        ex = s["NhwmmController.x_e_d"][-1] - s[f"{plant}.x_e"][-1]
        ey = s["NhwmmController.y_e_d"][-1] - s[f"{plant}.y_e"][-1]
        extra["ee_final"] = float(math.hypot(ex, ey))
    except KeyError:
        pass
    limits = [s[k] for k in ("NhwmmController.limit_R", "NhwmmController.limit_L", "NhwmmController.limit_1", "NhwmmController.limit_2") if k in s]
    if limits:
        extra["limit_steps"] = float(np.count_nonzero(np.any(np.array(limits) != 0, axis=0)))
    return {**r.metrics, "run": extra}


def run_task(task: Task, dist: str | None = None, runner: Callable | None = None) -> dict[str, Any]:
    """One row: the task's inputs, its metrics, ``diverged``, ``error``, the run's
    wall time ``run_s`` and the ``worker`` (pid@host) that ran it. Never raises
    for a failed run: the error text goes into the row."""
    runner = runner or default_runner
    row: dict[str, Any] = {
        "id": task.id,
        "study": task.study,
        "block": task.block,
        "sample": task.sample,
        "case": task.case,
        "plant": task.plant,
        "null_space": task.null_space,
        "boards": task.boards,
        "sensing": task.sensing or "",
        "stop": math.nan if task.stop is None else task.stop,
        "step": math.nan if task.step is None else task.step,
    }
    row.update(task.set)
    t0 = time.perf_counter()
    try:
        row.update(flatten(runner(task, dist)))
        row["error"] = ""
    except Exception as e:  # a failed run is a result, not a crash of the sweep
        row["error"] = f"{type(e).__name__}: {e}"
    row["run_s"] = time.perf_counter() - t0
    row["worker"] = f"{os.getpid()}@{os.uname().nodename}"
    row["diverged"] = diverged(row)
    return row


# ---------------------------------------------------------------------------
# the table


class Table:
    """A directory of Parquet part files, one per batch of rows."""

    def __init__(self, path: str | os.PathLike):
        self.path = pathlib.Path(path)

    def parts(self) -> list[pathlib.Path]:
        return sorted(self.path.glob("part-*.parquet")) if self.path.is_dir() else []

    def read(self):
        """All rows (pandas DataFrame; empty if none)."""
        import pandas as pd
        import pyarrow.parquet as pq

        frames = [pq.read_table(p).to_pandas() for p in self.parts()]
        return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=["id"])

    def ids(self) -> set[str]:
        import pyarrow.parquet as pq

        out: set[str] = set()
        for p in self.parts():
            out.update(pq.read_table(p, columns=["id"]).column("id").to_pylist())
        return out

    def append(self, rows: list[dict[str, Any]]) -> None:
        """Writes one part file, atomically (temporary name, fsync, rename)."""
        if not rows:
            return
        import pyarrow as pa
        import pyarrow.parquet as pq

        self.path.mkdir(parents=True, exist_ok=True)
        columns: dict[str, None] = {}
        for r in rows:
            columns.update(dict.fromkeys(r))
        table = pa.Table.from_pylist([{c: r.get(c) for c in columns} for r in rows])
        name = f"part-{time.time_ns():020d}-{uuid.uuid4().hex[:8]}.parquet"
        tmp = self.path / f".{name}.tmp"
        pq.write_table(table, tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, self.path / name)


# ---------------------------------------------------------------------------
# Dask


class ShipFmus:
    """A worker plugin that carries the ``.fmu`` files' bytes and writes them once
    into each worker's local directory (a restarted worker gets them again)."""

    name = "nhwmm-ship-fmus"

    def __init__(self, dist: str | os.PathLike):
        self.files = {p.name: p.read_bytes() for p in sorted(pathlib.Path(dist).glob("*.fmu"))}
        self.digest = hashlib.sha256(b"".join(self.files[k] for k in sorted(self.files))).hexdigest()[:12]

    def setup(self, worker):
        d = pathlib.Path(worker.local_directory) / f"nhwmm-dist-{self.digest}"
        d.mkdir(parents=True, exist_ok=True)
        for name, data in self.files.items():
            target = d / name
            if not target.is_file() or target.stat().st_size != len(data):
                tmp = d / f".{name}.{os.getpid()}.tmp"
                tmp.write_bytes(data)
                os.replace(tmp, target)
        # the module's own global, not a copy pickled along with this plugin
        from nhwmm import sweep as module

        module._WORKER_DIST[0] = str(d)

    def teardown(self, worker):
        pass


#: the worker's copy of dist/ (set by ShipFmus.setup in each worker process)
_WORKER_DIST: list[str | None] = [None]


def _dask_task(task: Task, runner: Callable | None = None) -> dict[str, Any]:
    from nhwmm import sweep as module  # where ShipFmus.setup wrote the worker's dist

    dist = module._WORKER_DIST[0]
    if dist is None:
        raise RuntimeError(f"worker {os.getpid()}: the FMUs were not shipped to it (no {ShipFmus.name} plugin)")
    return module.run_task(task, dist, runner)


def _plugin_class():
    from distributed.diagnostics.plugin import WorkerPlugin

    class _Ship(ShipFmus, WorkerPlugin):
        pass

    return _Ship


def run_sweep(
    tasks: list[Task],
    table: Table,
    dist: str | os.PathLike,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    batch: int = 64,
    flush_s: float = 30.0,
    runner: Callable | None = None,
    progress: bool = True,
    on_row: Callable[[dict[str, Any]], None] | None = None,
    client=None,
) -> dict[str, int]:
    """Runs the tasks the table does not hold yet on Dask and appends their rows.
    Returns counts: ``total``, ``skipped`` (already in the table), ``ran``."""
    from distributed import Client, LocalCluster, as_completed
    from tqdm import tqdm

    done = table.ids()
    todo = [t for t in tasks if t.id not in done]
    counts = {"total": len(tasks), "skipped": len(tasks) - len(todo), "ran": 0}
    if not todo:
        return counts
    own = client is None
    cluster = None
    if own:
        if scheduler:
            client = Client(scheduler)
        else:
            n = workers or os.cpu_count() or 1
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0")
            client = Client(cluster)
    try:
        client.register_plugin(_plugin_class()(dist), name=ShipFmus.name)
        futures = client.map(_dask_task, todo, runner=runner, key=[f"nhwmm-{t.id}" for t in todo], pure=False)
        pending: list[dict[str, Any]] = []
        last = time.monotonic()
        bar = tqdm(total=len(todo), desc=tasks[0].study, unit="run", disable=not progress)
        for fut in as_completed(futures):
            row = fut.result()
            fut.release()
            if row["id"] in done:  # each id once, whatever happened to the workers
                continue
            done.add(row["id"])
            pending.append(row)
            counts["ran"] += 1
            bar.update(1)
            if on_row:
                on_row(row)
            if len(pending) >= batch or time.monotonic() - last > flush_s:
                table.append(pending)
                pending, last = [], time.monotonic()
        table.append(pending)
        bar.close()
    finally:
        if own:
            client.close()
            if cluster is not None:
                cluster.close()
    return counts


def run_serial(tasks: Iterable[Task], table: Table | None, dist: str | os.PathLike, runner: Callable | None = None, batch: int = 64) -> list[dict[str, Any]]:
    """The same tasks in this process, in order (the reference of the Dask runs)."""
    done = table.ids() if table else set()
    rows, pending = [], []
    for t in tasks:
        if t.id in done:
            continue
        row = run_task(t, str(dist), runner)
        rows.append(row)
        pending.append(row)
        if table and len(pending) >= batch:
            table.append(pending)
            pending = []
    if table:
        table.append(pending)
    return rows


# ---------------------------------------------------------------------------
# the command


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m nhwmm.sweep", description=__doc__.split("\n\n")[0])
    p.add_argument("study", help="a study file (data/studies/*.toml)")
    p.add_argument("--scheduler", help="an existing Dask scheduler, e.g. tcp://HOST:8786 [default: a LocalCluster]")
    p.add_argument("--workers", type=int, help="LocalCluster workers [default: one per core]")
    p.add_argument("--out", help="the table: a directory of Parquet parts [default: ./results/sweeps/<study name>]")
    p.add_argument("--dist", default=default_dist(), help="the .fmu files [default: $NHWMM_DIST, else ./dist]")
    p.add_argument("--serial", action="store_true", help="run in this process, no Dask")
    p.add_argument("--limit", type=int, help="only the first N tasks (a quick look)")
    p.add_argument("--check", action="store_true", help="validate and expand only: print the task count")
    p.add_argument("--batch", type=int, default=64, help="rows per Parquet part file [default: 64; also every 30 s]")
    p.add_argument("--no-progress", action="store_true")
    a = p.parse_args(argv)
    try:
        study = load_study(a.study)
        tasks = expand(study, read_variables(a.dist))
    except StudyError as e:
        print(f"nhwmm.sweep: {e}", file=sys.stderr)
        return 2
    if a.limit:
        tasks = tasks[: a.limit]
    if a.check:
        print(f"{study.path}: {len(tasks)} tasks")
        return 0
    table = Table(a.out or pathlib.Path("results") / "sweeps" / study.name)
    t0 = time.perf_counter()
    if a.serial:
        rows = run_serial(tasks, table, a.dist, batch=a.batch)
        counts = {"total": len(tasks), "skipped": len(tasks) - len(rows), "ran": len(rows)}
    else:
        counts = run_sweep(tasks, table, a.dist, scheduler=a.scheduler, workers=a.workers, batch=a.batch, progress=not a.no_progress)
    wall = time.perf_counter() - t0
    print(
        f"nhwmm.sweep: {study.name}: {counts['total']} tasks, {counts['skipped']} already in {table.path}, "
        f"{counts['ran']} ran in {wall:.1f} s"
    )
    return 0


if __name__ == "__main__":
    # run as nhwmm.sweep, not __main__, so that what Dask pickles refers to the module
    from nhwmm import sweep as _module

    sys.exit(_module.main())
