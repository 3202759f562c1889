"""Study specifications: a model family, fixed parameters, a grid, run settings, KPIs.

A study is written in TOML (or given as the same plain data)::

    name = "ch5_tuning"
    family = "chapter5"            # chapter2 | chapter4 | chapter5 (drillcosim.presets)
    solver = "monolithic"          # or "cosim" (FMU co-simulation, chapter 5)
    kpis = ["efficiency", "rop"]   # kept in the store (default: all of the family's)

    [fixed]                        # any parameter, fixed for every run
    model = "AST"
    H_0 = 56.6e3

    [run]                          # run settings (defaults: RUN_DEFAULTS[family])
    t_end = 80.0
    t_start = 40.0

    [grid.product]                 # axes combined as a Cartesian product
    "bha.K_b" = [456.7e3, 1979.2e3]
    "bha.beta_deg" = [15.0, 30.0]

    [[grid.zip]]                   # axes varied together (equal lengths); each zip
    L = [700.0, 1500.0]            # group is one more factor of the product
    rock = [60e6, 120e6]

    [series]                       # time series to keep (optional)
    every = 0.01                   # s between kept samples
    where = [{ L = 700.0 }]        # runs matching any of these; or all = true

Parameter names (in ``fixed`` and the grid) are the keywords of the family's preset
(``chapter5(model, L, rock, H_0, rpm)`` ...), dotted fields of its :class:`SystemParams`
(``pipe.k_a``, ``bha.K_b``, ``bitrock.bit.l_n``, ``rig.H_0``, ``stabilizer.mu_w``,
``rock.mu`` for every rock layer), the degree forms ``bha.beta_deg`` and
``stabilizer.Theta_deg``, or run settings (``t_end`` ...; then they vary per run).
Names starting with ``tag.`` are labels for figures (e.g. ``tag.design``), not parameters.
Values are SI (N, m, Pa, rad, s) apart from the names saying otherwise (rpm, *_deg).

:func:`load_spec` / :func:`parse_spec` check everything before any run starts: unknown
names, empty or ragged axes, and every grid point is built (each parameter range-checked
by its dataclass) and its steady state computed, so an infeasible point (a hook-load that
lifts the bit off bottom) is rejected too.  Every error is a ParameterError naming the
field.
"""
from __future__ import annotations

import dataclasses
import hashlib
import inspect
import itertools
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from drillcosim.analysis.layer_kpis import TYPE_KPI_NAMES
from drillcosim.fmus.common.validation import ParameterError, check_choice, check_range
from drillcosim.presets import PRESETS, SystemParams

FAMILIES = tuple(PRESETS)
SOLVERS = ("monolithic", "cosim")

RUN_DEFAULTS = {
    # chapter 2: Sec. 2.3; limit cycles settle by ~30 s (tests/lumped/test_lumped_performance.py)
    "chapter2": dict(t_end=100.0, t_start=40.0, dt=2e-3),
    # chapter 4: 30 s settling in the first (soft) layer before the layers (Sec. 4.3.1);
    # backward: what the lumped solver does when the bit turns backwards (drillcosim.solvers.lumped)
    "chapter4": dict(t_end=160.0, settle=30.0, dt=2e-3, backward="stop"),
    # chapter 5: drillcosim.analysis.operating_point (T_END, T_START); KPIs sampled every PDE step
    "chapter5": dict(t_end=80.0, t_start=40.0, dt_out=1e-3),
}

# Run settings a family accepts without a default (absent: the behaviour of the thesis),
# kept out of the settings, and so out of the run keys of the studies that do not set them.
# topdrive: the rig's speed control of chapter 5, "prescribed" Omega_0 (5.5b) or a
# TopDrive controller in the loop (drillcosim.fmus.rig.params.CONTROLLERS).
# dV_b: the axial velocity perturbation [m/s] of the start from the steady state
# (drillcosim.solvers.chapter5.initial_model, whose default applies when it is absent).
TOPDRIVES = ("prescribed", "stiff", "softtorque", "ztorque")
RUN_OPTIONAL = {"chapter2": (), "chapter4": (), "chapter5": ("topdrive", "bha", "dV_b")}
DV_B_MAX = 1.0
"""|dV_b| bound [m/s] (chosen: a perturbation of the steady state, not a new state; 1 m/s is
~140 times the nominal V_0 and far above any value the calibration uses)."""
BHAS = ("ast", "lumped")   # the chapter-5 run's BHA (systems.chapter5.system_description)

KPI_NAMES = {
    "chapter2": ("rop", "efficiency", "efficiency_wf", "T_c", "T_f", "T_T", "n_cycles"),
    "chapter4": ("rop", "efficiency", "E", "S", "Tf_ratio", "P_f", "Wc_ratio", "Wf_ratio",
                 "n_layers", "rop_soft", "rop_hard", "efficiency_soft", "efficiency_hard"),
    "chapter5": ("rop", "doc", "efficiency", "contact_ratio", "toi_ratio", "mse", "omega_b",
                 "stick_fraction", "torsional_stick", "omega_b_peak", "t0_fluctuation"),
}
# KPIs a study may ask for beyond its family's default set (runner: computed for every run;
# the per-layer ones, <kpi>_soft / <kpi>_hard of drillcosim.analysis.layer_kpis, for runs
# through an interbedded formation, NaN otherwise)
KPI_OPTIONAL = {"chapter2": (), "chapter4": (),
                "chapter5": ("t0_mean", "hook_load") + TYPE_KPI_NAMES}

_SECTIONS = ("pipe", "bha", "bitrock.bit", "bitrock", "rig", "stabilizer", "rock")
_DEGREES = {"bha.beta_deg": "bha.beta", "stabilizer.Theta_deg": "stabilizer.Theta"}
_TOP_KEYS = {"name", "family", "solver", "description", "kpis", "fixed", "run", "grid",
             "series"}


@dataclass(frozen=True)
class RunTask:
    """Everything one run needs: a pure function of this (see runner.execute)."""

    family: str
    solver: str
    system: SystemParams
    settings: dict
    kpis: tuple
    series_every: float | None
    point: dict          # the grid values of this run (axis name -> value)
    index: int           # position in the grid
    fmu_dir: str | None = None

    @property
    def key(self) -> str:
        """Hash of the full parameter set: system, solver, run settings, kept series."""
        return run_key(self.family, self.solver, self.system, self.settings, self.series_every)


def run_key(family, solver, system, settings, series_every) -> str:
    """sha256 (first 20 hex digits) of the canonical JSON of a run's full parameter set."""
    blob = json.dumps(dict(family=family, solver=solver, system=dataclasses.asdict(system),
                           settings=settings, series_every=series_every),
                      sort_keys=True, default=repr)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


@dataclass(frozen=True)
class StudySpec:
    """A validated study (see the module doc)."""

    name: str
    family: str
    solver: str = "monolithic"
    description: str = ""
    fixed: dict = field(default_factory=dict)
    run: dict = field(default_factory=dict)
    product: dict = field(default_factory=dict)
    zips: tuple = ()
    kpis: tuple = ()
    series_every: float | None = None
    series_where: tuple = ()
    series_all: bool = False

    @property
    def axes(self) -> tuple:
        """Names of the grid axes, in grid order."""
        return tuple(self.product) + tuple(k for z in self.zips for k in z)

    def points(self) -> list[dict]:
        """The grid: one dict (axis -> value) per run, product axes outermost."""
        factors = [[{k: v} for v in vals] for k, vals in self.product.items()]
        factors += [[dict(zip(z, vals)) for vals in zip(*z.values())] for z in self.zips]
        return [dict(kv for d in combo for kv in d.items()) for combo in itertools.product(*factors)]

    def keeps_series(self, point: dict) -> bool:
        if self.series_every is None:
            return False
        return self.series_all or any(all(_same(point.get(k, self.fixed.get(k)), v)
                                          for k, v in w.items()) for w in self.series_where)

    def tasks(self, fmu_dir: str | None = None) -> list[RunTask]:
        """One RunTask per grid point (builds and checks each point's system)."""
        out = []
        for i, point in enumerate(self.points()):
            values = {**self.fixed, **point}
            try:
                system, settings = build_point(self.family, values, self.run)
            except ParameterError as err:
                given = ", ".join(f"{k} = {v!r}" for k, v in point.items()) or "fixed values"
                raise ParameterError(f"grid point {i} ({given}): {err}") from None
            every = self.series_every if self.keeps_series(point) else None
            out.append(RunTask(self.family, self.solver, system, settings, self.kpis, every,
                               point, i, fmu_dir))
        return out

    def to_dict(self) -> dict:
        """Plain data that :func:`parse_spec` turns back into this spec."""
        grid = {"product": {k: list(v) for k, v in self.product.items()},
                "zip": [{k: list(v) for k, v in z.items()} for z in self.zips]}
        d = dict(name=self.name, family=self.family, solver=self.solver,
                 description=self.description, kpis=list(self.kpis), fixed=dict(self.fixed),
                 run=dict(self.run), grid=grid)
        if self.series_every is not None:
            d["series"] = dict(every=self.series_every, where=[dict(w) for w in self.series_where],
                               all=self.series_all)
        return d


def _same(a, b) -> bool:
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return math.isclose(a, b, rel_tol=1e-12)
    return a == b


def parameter_names(family: str) -> set[str]:
    """Preset keywords and run settings of a family (dotted field names are checked apart)."""
    return set(inspect.signature(PRESETS[family]).parameters) | set(RUN_DEFAULTS[family])


def _resolve_field(system: SystemParams, name: str, value) -> SystemParams:
    """``system`` with the dotted field ``name`` set to ``value`` (range-checked)."""
    target = _DEGREES.get(name, name)
    if name in _DEGREES:
        value = math.radians(check_range(name, value))
    section, _, attr = target.rpartition(".")
    if section == "rock":
        layers = system.bitrock.layers
        _check_field(name, layers[0], attr)
        layers = tuple(dataclasses.replace(x, **{attr: value}) for x in layers)
        return dataclasses.replace(system, bitrock=dataclasses.replace(system.bitrock, layers=layers))
    if section == "bitrock.bit":
        bit = system.bitrock.bit
        _check_field(name, bit, attr)
        return dataclasses.replace(system, bitrock=dataclasses.replace(
            system.bitrock, bit=dataclasses.replace(bit, **{attr: value})))
    obj = getattr(system, section)
    _check_field(name, obj, attr)
    return dataclasses.replace(system, **{section: dataclasses.replace(obj, **{attr: value})})


def _check_field(name: str, obj, attr: str) -> None:
    names = [f.name for f in dataclasses.fields(obj) if f.metadata]
    if attr not in names:
        raise ParameterError(f"{name}: {type(obj).__name__} has no parameter {attr!r}; "
                             f"choose one of {sorted(names)}")


def _is_field(name: str) -> bool:
    section = _DEGREES.get(name, name).rpartition(".")[0]
    return section in _SECTIONS


def build_point(family: str, values: dict, run: dict) -> tuple[SystemParams, dict]:
    """(system, run settings) of one grid point; ParameterError naming the field if bad.

    Preset keywords build the system, dotted fields then replace its parameters, run
    settings override the family's defaults; the steady state is computed as a check.
    """
    preset = PRESETS[family]
    kw_names = set(inspect.signature(preset).parameters)
    settings = {**RUN_DEFAULTS[family], **run}
    kw, fields = {}, {}
    for name, value in values.items():
        if name.startswith("tag."):
            continue
        if name in kw_names:
            kw[name] = value
        elif name in RUN_DEFAULTS[family] or name in RUN_OPTIONAL[family]:
            settings[name] = value
        elif _is_field(name):
            fields[name] = value
        else:
            raise ParameterError(f"{name} = {value!r}: unknown parameter for family {family!r}; "
                                 f"allowed: {sorted(parameter_names(family))} or a field "
                                 f"'<section>.<name>' with section in {list(_SECTIONS)}")
    if "model" in kw:
        check_choice("model", kw["model"], ("BM", "AST"))
    try:
        system = preset(**kw)
    except TypeError as err:
        raise ParameterError(f"{family} preset: {err}") from None
    for name, value in fields.items():
        system = _resolve_field(system, name, value)
    _check_settings(family, settings)
    _check_feasible(family, system)
    return system, settings


def _check_settings(family: str, s: dict) -> None:
    allowed = set(RUN_DEFAULTS[family]) | set(RUN_OPTIONAL[family])
    unknown = set(s) - allowed
    if unknown:
        raise ParameterError(f"run.{sorted(unknown)[0]}: unknown run setting for {family!r}; "
                             f"allowed: {sorted(allowed)}")
    check_range("run.t_end", s["t_end"], 0.0, lo_open=True)
    if "t_start" in s:
        check_range("run.t_start", s["t_start"], 0.0, s["t_end"], hi_open=True)
    if "settle" in s:
        check_range("run.settle", s["settle"], 0.0, s["t_end"], hi_open=True)
    for name in ("dt", "dt_out"):
        if name in s:
            check_range(f"run.{name}", s[name], 0.0, s["t_end"], lo_open=True)
    if "topdrive" in s:
        check_choice("run.topdrive", s["topdrive"], TOPDRIVES)
    if "dV_b" in s:
        check_range("run.dV_b", s["dV_b"], -DV_B_MAX, DV_B_MAX)
    if "backward" in s:
        check_choice("run.backward", s["backward"], ("stop", "no_cut"))
    if "bha" in s:
        check_choice("run.bha", s["bha"], BHAS)


def _check_feasible(family: str, system: SystemParams) -> None:
    """The steady state exists (raises ParameterError naming H_0 otherwise).

    Other errors of the steady-state solvers are not the spec's fault: the run reports
    them (status "error").
    """
    try:
        if family == "chapter5":
            from drillcosim.solvers.steady_state import steady_state
            steady_state(system.pipe, system.bha, system.bitrock, system.rig)
        else:
            from drillcosim.solvers.lumped import nominal_state
            nominal_state(system)
    except ParameterError:
        raise
    except (ValueError, ArithmeticError):
        pass


def _axis(where: str, name: str, values) -> list:
    if not isinstance(values, list):
        raise ParameterError(f"{where}.{name} = {values!r}: give a list of values")
    if not values:
        raise ParameterError(f"{where}.{name} = []: an axis needs at least one value")
    return list(values)


def _table(where: str, value, default=None) -> dict:
    """``value`` if it is a table (dict) with string keys, ``default`` (or {}) if absent."""
    if value is None:
        return {} if default is None else default
    if not isinstance(value, dict):
        raise ParameterError(f"{where} = {value!r}: give a table (name = value pairs)")
    for k in value:
        if not isinstance(k, str) or not k:
            raise ParameterError(f"{where}: key {k!r} is not a parameter name")
    return value


def _text(where: str, value, default: str) -> str:
    if value is None:
        return default
    if not isinstance(value, str):
        raise ParameterError(f"{where} = {value!r}: give a string")
    return value


def parse_spec(data: dict, source: str = "<dict>") -> StudySpec:
    """Validate study data (see the module doc); every grid point is built and checked."""
    data = _table(source, data)
    unknown = set(data) - _TOP_KEYS
    if unknown:
        raise ParameterError(f"{sorted(unknown)[0]}: unknown key in {source}; "
                             f"allowed: {sorted(_TOP_KEYS)}")
    name = _text("name", data.get("name"), "") or Path(source).stem
    family = check_choice("family", data.get("family"), FAMILIES)
    solver = check_choice("solver", data.get("solver", "monolithic"), SOLVERS)
    if solver == "cosim" and family != "chapter5":
        raise ParameterError(f"solver = 'cosim' is available for family 'chapter5' only, "
                             f"not {family!r}")
    kpis = data.get("kpis") or KPI_NAMES[family]
    if not isinstance(kpis, (list, tuple)):
        raise ParameterError(f"kpis = {kpis!r}: give a list of names from "
                             f"{list(KPI_NAMES[family])}")
    kpis = tuple(check_choice("kpis", k, KPI_NAMES[family] + KPI_OPTIONAL[family])
                 for k in kpis)
    grid = _table("grid", data.get("grid"))
    bad = set(grid) - {"product", "zip"}
    if bad:
        raise ParameterError(f"grid.{sorted(bad)[0]}: unknown grid key; use grid.product and grid.zip")
    product = {k: _axis("grid.product", k, v)
               for k, v in _table("grid.product", grid.get("product")).items()}
    zip_groups = grid.get("zip", [])
    if not isinstance(zip_groups, list):
        raise ParameterError(f"grid.zip = {zip_groups!r}: give a list of tables ([[grid.zip]])")
    zips = []
    for i, z in enumerate(zip_groups):
        z = _table(f"grid.zip[{i}]", z, default={})
        if not z:
            raise ParameterError(f"grid.zip[{i}] is empty; give at least one axis")
        z = {k: _axis(f"grid.zip[{i}]", k, v) for k, v in z.items()}
        n = {len(v) for v in z.values()}
        if len(n) != 1:
            raise ParameterError(f"grid.zip[{i}]: axes {list(z)} have lengths "
                                 f"{[len(v) for v in z.values()]}; zipped axes need equal lengths")
        zips.append(z)
    axes = list(product) + [k for z in zips for k in z]
    dup = {a for a in axes if axes.count(a) > 1}
    if dup:
        raise ParameterError(f"grid.{sorted(dup)[0]} appears on more than one axis")
    series = _table("series", data.get("series") or None)
    every = series.get("every")
    if every is not None:
        every = check_range("series.every", every, 0.0, lo_open=True)
    where = series.get("where", [])
    if not isinstance(where, list):
        raise ParameterError(f"series.where = {where!r}: give a list of tables")
    where = tuple(_table(f"series.where[{i}]", w, default={}) for i, w in enumerate(where))
    keep_all = series.get("all", False)
    if not isinstance(keep_all, bool):
        raise ParameterError(f"series.all = {keep_all!r}: give true or false")
    spec = StudySpec(name=name, family=family, solver=solver,
                     description=_text("description", data.get("description"), ""),
                     fixed=dict(_table("fixed", data.get("fixed"))),
                     run=dict(_table("run", data.get("run"))), product=product,
                     zips=tuple(zips), kpis=kpis, series_every=every, series_where=where,
                     series_all=keep_all)
    if solver == "monolithic" and spec.run.get("bha", "ast") != "ast":
        raise ParameterError(f"run.bha = {spec.run['bha']!r} needs solver = 'cosim': the "
                             f"monolithic chapter-5 solver has the chapter-5 BHA only")
    spec.tasks()   # build and check every point before any run starts
    return spec


def load_spec(path) -> StudySpec:
    """Read and validate a TOML study file."""
    path = Path(path)
    with open(path, "rb") as f:
        data = tomllib.load(f)
    return parse_spec(data, source=str(path))
