"""Campaign files: many runs of one base scenario described as typed, frozen data.

A :class:`Campaign` names a base scenario (a shipped name or a file, plus ``key=value``
overrides), the controllers to compare, sampled variations of any scenario field (uniform,
normal, log-uniform) and grids (every combination of listed values), a number of samples
and a seed. :func:`expand_runs` turns it into the list of :class:`RunSpec`, one per
(sample, grid point, controller), each with the ``--set`` overrides that reproduce it alone.

Reproducibility. The values of sample ``i`` come from
``numpy.random.SeedSequence(seed, spawn_key=(i, crc32(key)))``: one independent stream per
sample and per varied key, in the spawn tree of the campaign seed (the ``crc32(key)``-th child
of ``SeedSequence(seed).spawn(n)[i]``, for any ``n > i``). So the same file gives the same values on any machine and with any number of workers, adding
samples keeps the earlier ones, and adding, removing or reordering a variation does not change
the values of the others. Every controller and every grid point of a sample sees the same
sampled conditions (paired comparison). When a run draws random numbers (tether gusts) and the
campaign neither varies nor fixes ``random_seed``, each sample also gets its own scenario
``random_seed``, from the stream of the key ``random_seed`` (:func:`sample_seed`).

Units are the scenario's (SI, radians; docs/conventions.md). Two derived keys are understood
besides the scenario's dotted fields: ``current.speed`` (m/s, horizontal speed of the water)
and ``current.direction`` (rad, the direction the water flows toward, from north toward
east); they set ``current_N``, the other one and the vertical part taken from the base.

Examples
--------
>>> c = campaign_from_dict({"scenario": "paper", "overrides": ["duration=1"], "controllers": ["none"],
...     "samples": 2, "seed": 1, "vary": {"model_error.damping": {"distribution": "uniform", "low": 0, "high": 0.4}}})
>>> runs = expand_runs(c)
>>> len(runs), runs[0].overrides[0]
(2, 'duration=1')
>>> 0.0 <= runs[0].params["model_error.damping"] <= 0.4
True
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from urvm.errors import ScenarioError
from urvm.sim.scenario import Scenario, apply_overrides, load_scenario, load_yaml, parse_controller_name, read_mapping, resolve_named_file, scenario_to_dict

__all__ = [
    "Campaign",
    "GridAxis",
    "RunSpec",
    "Variation",
    "DERIVED_KEYS",
    "DISTRIBUTIONS",
    "ENGINES",
    "CAMPAIGN_SET_KEYS",
    "campaign_from_dict",
    "campaign_to_dict",
    "campaigns_dir",
    "expand_runs",
    "list_campaigns",
    "load_campaign",
    "reproduce_command",
    "run_id",
    "sample_seed",
    "sample_values",
    "split_overrides",
    "uses_randomness",
    "yaml_value",
]

#: Distributions a variation may follow.
DISTRIBUTIONS = ("uniform", "normal", "log-uniform")
#: The simulator's loops a campaign may run on (:func:`urvm.sim.simulator.simulate`'s ``engine``);
#: the first is the default: a campaign is throughput, and the compiled engine gives the Python
#: loop's numbers to 1e-9 about five times faster (docs/campaigns.md, "Engine").
ENGINES = ("compiled", "python")
#: Keys that are not scenario fields but set one (``current_N``).
DERIVED_KEYS = ("current.speed", "current.direction")

_SUFFIXES = (".yaml", ".yml", ".toml")
_MAX_REJECTIONS = 10_000


# ------------------------------------------------------------------------------ parts
@dataclass(frozen=True)
class Variation:
    """One scenario field drawn at random for each sample.

    ``uniform``: on ``[low, high]``. ``log-uniform``: ``exp`` of a uniform on
    ``[log low, log high]`` (``0 < low < high``). ``normal``: mean ``mean``, standard
    deviation ``std``, truncated to ``[low, high]`` when given (redrawn, not clipped).
    """

    key: str  # a dotted scenario key (e.g. model_error.added_mass, pilot.0.torque.0) or a DERIVED_KEYS entry
    distribution: str = "uniform"  # one of DISTRIBUTIONS
    low: float | None = None  # the field's unit; lower bound (uniform, log-uniform) or truncation (normal)
    high: float | None = None  # the field's unit; upper bound (uniform, log-uniform) or truncation (normal)
    mean: float | None = None  # the field's unit (normal only)
    std: float | None = None  # the field's unit (normal only), >= 0

    def __post_init__(self):
        where = f"vary.{self.key}"
        if self.distribution not in DISTRIBUTIONS:
            raise ScenarioError(f"{where}.distribution must be one of {', '.join(DISTRIBUTIONS)}, got '{self.distribution}'")
        for name in ("low", "high", "mean", "std"):
            v = getattr(self, name)
            if v is not None and not math.isfinite(v):
                raise ScenarioError(f"{where}.{name} must be a finite number, got {v}")
        if self.distribution in ("uniform", "log-uniform"):
            if self.low is None or self.high is None:
                raise ScenarioError(f"{where}: a {self.distribution} distribution needs low and high")
            if self.mean is not None or self.std is not None:
                raise ScenarioError(f"{where}: mean and std are for a normal distribution, not {self.distribution}")
            if not self.low <= self.high:
                raise ScenarioError(f"{where}: low ({self.low}) must not exceed high ({self.high})")
            if self.distribution == "log-uniform" and not self.low > 0:
                raise ScenarioError(f"{where}: a log-uniform distribution needs 0 < low, got low = {self.low}")
        else:
            if self.mean is None or self.std is None:
                raise ScenarioError(f"{where}: a normal distribution needs mean and std")
            if self.std < 0:
                raise ScenarioError(f"{where}.std must be >= 0, got {self.std}")
            if self.low is not None and self.high is not None and not self.low < self.high:
                raise ScenarioError(f"{where}: truncation low ({self.low}) must be below high ({self.high})")

    def draw(self, rng: np.random.Generator) -> float:
        """One value from ``rng`` (a Generator on this variation's own stream)."""
        if self.distribution == "uniform":
            return float(rng.uniform(self.low, self.high))
        if self.distribution == "log-uniform":
            return float(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))
        lo = -math.inf if self.low is None else self.low
        hi = math.inf if self.high is None else self.high
        for _ in range(_MAX_REJECTIONS):
            x = float(rng.normal(self.mean, self.std))
            if lo <= x <= hi:
                return x
        raise ScenarioError(
            f"vary.{self.key}: no draw of normal({self.mean}, {self.std}) fell in [{self.low}, {self.high}] "
            f"in {_MAX_REJECTIONS} tries; widen the truncation"
        )

    def midpoint(self) -> float:
        """A representative value (to check the key against the base scenario)."""
        if self.distribution == "normal":
            return float(min(max(self.mean, self.low if self.low is not None else -math.inf),
                             self.high if self.high is not None else math.inf))
        if self.distribution == "log-uniform":
            return math.sqrt(self.low * self.high)
        return 0.5 * (self.low + self.high)


@dataclass(frozen=True)
class GridAxis:
    """One scenario field taking each of ``values`` in turn (every combination of the axes runs)."""

    key: str  # a dotted scenario key (e.g. gains.smc.K_D) or a DERIVED_KEYS entry
    values: tuple[Any, ...] = ()  # the field's unit and type (numbers, lists, strings)

    def __post_init__(self):
        if not self.values:
            raise ScenarioError(f"grid.{self.key}: give at least one value")


@dataclass(frozen=True)
class Campaign:
    """Many runs of one base scenario (STYLE.md item 6: typed data, units in comments)."""

    name: str = "campaign"  # identifier (the file's stem when the file does not say)
    description: str = ""  # one line, for the report
    scenario: str = "paper"  # base: a shipped scenario name or a YAML/TOML file (relative to the campaign file)
    overrides: tuple[str, ...] = ()  # key=value applied to the base scenario before any variation
    controllers: tuple[str, ...] = ()  # runs to compare per case (empty: the base scenario's controllers)
    samples: int = 1  # 1, number of random draws of the variations
    seed: int = 0  # 1, campaign seed: every sampled value and per-sample random_seed derive from it
    vary: tuple[Variation, ...] = ()  # sampled fields
    grid: tuple[GridAxis, ...] = ()  # gridded fields (full factorial, crossed with the samples)
    worst_cases: int = 5  # 1, how many worst runs per controller the report lists
    run_timeout_s: float | None = None  # s of wall clock a run's simulation may take (None: no limit); past it the run fails
    engine: str = "compiled"  # the simulator's loop: "compiled" (batched runs, about 5x faster) or "python" (ENGINES)
    source: str | None = None  # the file the campaign was read from (set by load_campaign)

    def __post_init__(self):
        if self.samples < 1:
            raise ScenarioError(f"samples must be >= 1, got {self.samples}")
        if self.seed < 0:
            raise ScenarioError(f"seed must be a non-negative integer, got {self.seed}")
        if self.worst_cases < 0:
            raise ScenarioError(f"worst_cases must be >= 0, got {self.worst_cases}")
        if self.run_timeout_s is not None and not (math.isfinite(self.run_timeout_s) and self.run_timeout_s > 0):
            raise ScenarioError(f"run_timeout_s must be a positive number of seconds or null, got {self.run_timeout_s}")
        if self.engine not in ENGINES:
            raise ScenarioError(f"engine must be one of {', '.join(ENGINES)}, got {self.engine!r}")
        for name in self.controllers:
            parse_controller_name(name)
        if len(set(self.controllers)) != len(self.controllers):
            raise ScenarioError(f"controllers: a name is repeated in {list(self.controllers)}")
        keys = [v.key for v in self.vary] + [g.key for g in self.grid]
        seen = set()
        for key in keys:
            if key in seen:
                raise ScenarioError(f"the key '{key}' is varied twice (in vary or grid)")
            seen.add(key)
            if key in ("controllers", "name", "description", "reference_controller"):
                raise ScenarioError(f"'{key}' cannot be varied: it does not change a run")
        for item in self.overrides:
            if "=" not in item:
                raise ScenarioError(f"overrides: expected key=value, got '{item}'")

    @property
    def keys(self) -> list[str]:
        """The varied keys, sampled first then gridded, in the file's order."""
        return [v.key for v in self.vary] + [g.key for g in self.grid]

    @property
    def n_cases(self) -> int:
        """Number of (sample, grid point) pairs."""
        return self.samples * math.prod(len(g.values) for g in self.grid)

    def base_scenario(self) -> Scenario:
        """The base scenario with the campaign's overrides."""
        return load_scenario(self.scenario_path(), list(self.overrides))

    def scenario_path(self) -> str:
        """The base scenario as ``load_scenario`` takes it (a path made absolute if relative to the file)."""
        s = self.scenario
        if (s.endswith(_SUFFIXES) or "/" in s) and self.source is not None and not Path(s).is_absolute():
            candidate = Path(self.source).parent / s
            if candidate.is_file():
                return str(candidate.resolve())
        return s

    def run_controllers(self) -> tuple[str, ...]:
        return self.controllers or self.base_scenario().controllers


@dataclass(frozen=True)
class RunSpec:
    """One run of a campaign: what to simulate and how to reproduce it alone."""

    index: int  # 1, position in the campaign's run list
    run_id: str  # stable hash of the run's scenario and controller (the resume key)
    sample: int  # 1, index of the sample
    grid_index: int  # 1, index of the grid point (0 without a grid)
    controller: str  # registry name, optionally with +ff
    params: dict  # varied key -> value (plus random_seed when the campaign derives it)
    overrides: tuple[str, ...]  # --set strings: the campaign's, then the run's
    scenario: Scenario  # the resolved scenario of the run

    def command(self, scenario_arg: str) -> str:
        """The ``urvm simulate`` command that reproduces this run alone."""
        return reproduce_command(scenario_arg, self.controller, self.overrides)


def reproduce_command(scenario_arg: str, controller: str, overrides) -> str:
    """``urvm simulate --scenario BASE --controller NAME --set k=v ...`` (shell-quoted)."""
    sets = " ".join(f"--set {_shell_quote(o)}" for o in overrides)
    return f"urvm simulate --scenario {_shell_quote(scenario_arg)} --controller {_shell_quote(controller)} {sets}".rstrip()


# ------------------------------------------------------------------------------ values
def yaml_value(value) -> str:
    """``value`` as a YAML flow scalar that ``yaml.safe_load`` reads back exactly (``1e-05`` -> ``1.0e-05``)."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, tuple):
        value = list(value)
    text = yaml.safe_dump(value, default_flow_style=True, width=10_000).strip()
    if text.endswith("\n..."):
        text = text[: -len("\n...")].strip()
    elif text.endswith("..."):
        text = text[:-3].strip()
    return text


def _shell_quote(s: str) -> str:
    import shlex

    return shlex.quote(s)


def _key_stream(seed: int, sample: int, key: str) -> np.random.Generator:
    ss = np.random.SeedSequence(seed, spawn_key=(sample, zlib.crc32(key.encode())))
    return np.random.default_rng(ss)


def sample_values(campaign: Campaign, sample: int) -> dict:
    """The sampled values of sample ``sample`` (varied key -> float).

    Deterministic in ``(campaign.seed, sample, key)`` only (module docstring).
    """
    return {v.key: v.draw(_key_stream(campaign.seed, sample, v.key)) for v in campaign.vary}


def sample_seed(campaign: Campaign, sample: int) -> int:
    """The scenario ``random_seed`` of sample ``sample`` (0 <= seed < 2**31 - 1)."""
    return int(_key_stream(campaign.seed, sample, "random_seed").integers(0, 2**31 - 1))


def uses_randomness(scenario: Scenario) -> bool:
    """Whether a run of ``scenario`` draws random numbers (today: tether gusts)."""
    return scenario.tether is not None and scenario.tether.gust_std > 0


def _fixes_random_seed(campaign: Campaign) -> bool:
    return "random_seed" in campaign.keys or any(o.split("=", 1)[0].strip() == "random_seed" for o in campaign.overrides)


def _param_overrides(params: dict, base: Scenario) -> list[str]:
    """``--set`` strings for the run's values; the derived current keys become one ``current_N``."""
    out = []
    if "current.speed" in params or "current.direction" in params:
        cx, cy, cz = base.current_N
        speed = float(params.get("current.speed", math.hypot(cx, cy)))
        direction = float(params.get("current.direction", math.atan2(cy, cx)))
        out.append(f"current_N={yaml_value([speed * math.cos(direction), speed * math.sin(direction), float(cz)])}")
    for key, value in params.items():
        if key not in DERIVED_KEYS:
            out.append(f"{key}={yaml_value(value)}")
    return out


_NOT_RUN_FIELDS = ("name", "description", "controllers", "reference_controller")


def run_id(scenario: Scenario, controller: str) -> str:
    """Stable hash (16 hex digits) of what a run computes: its scenario's fields and controller.

    Fields that do not change a run (name, description, controllers, reference_controller)
    are left out, so renaming the base scenario keeps the results.
    """
    data = {k: v for k, v in scenario_to_dict(scenario).items() if k not in _NOT_RUN_FIELDS}
    text = json.dumps({"scenario": data, "controller": controller}, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def expand_runs(campaign: Campaign) -> list[RunSpec]:
    """Every run of the campaign: samples x grid points x controllers, in that nesting.

    Raises
    ------
    ScenarioError
        An unknown or invalid key (named), or a sampled value the scenario refuses (the run's
        overrides are named).
    """
    base = campaign.base_scenario()
    controllers = campaign.run_controllers()
    grid_points = list(itertools.product(*[g.values for g in campaign.grid])) if campaign.grid else [()]
    runs = []
    for sample in range(campaign.samples):
        drawn = sample_values(campaign, sample)
        for gi, point in enumerate(grid_points):
            params = dict(drawn)
            params.update({g.key: v for g, v in zip(campaign.grid, point)})
            sets = _param_overrides(params, base)
            try:
                scenario = apply_overrides(base, sets)
                if not _fixes_random_seed(campaign) and uses_randomness(scenario):
                    params["random_seed"] = sample_seed(campaign, sample)
                    sets.append(f"random_seed={params['random_seed']}")
                    scenario = apply_overrides(base, sets)
            except ScenarioError as exc:
                raise ScenarioError(f"campaign '{campaign.name}', sample {sample}, grid point {gi} ({', '.join(sets)}): {exc}") from None
            for name in controllers:
                runs.append(RunSpec(index=len(runs), run_id=run_id(scenario, name), sample=sample, grid_index=gi,
                                    controller=name, params=params, overrides=tuple(campaign.overrides) + tuple(sets),
                                    scenario=scenario))
    return runs


# ------------------------------------------------------------------------------ parsing
_TOP_KEYS = {f.name for f in dataclasses.fields(Campaign)} - {"source"}
_VARY_KEYS = {f.name for f in dataclasses.fields(Variation)}


def _number(value, where: str, *, integer: bool = False, optional: bool = False):
    if value is None and optional:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"'{where}' must be {'an integer' if integer else 'a number'}, got {value!r}")
    if integer:
        if isinstance(value, float) and not value.is_integer():
            raise ScenarioError(f"'{where}' must be an integer, got {value!r}")
        return int(value)
    return float(value)


def _string(value, where: str) -> str:
    if not isinstance(value, str):
        raise ScenarioError(f"'{where}' must be a string, got {value!r}")
    return value


def _variation(key, spec, where: str) -> Variation:
    if not isinstance(spec, dict):
        raise ScenarioError(f"'{where}' must be a mapping with distribution, low/high or mean/std, got {spec!r}")
    unknown = [k for k in spec if k not in _VARY_KEYS]
    if unknown:
        raise ScenarioError(f"unknown campaign key '{where}.{unknown[0]}'; valid keys of a variation: {', '.join(sorted(_VARY_KEYS))}")
    spec = dict(spec)
    spec.setdefault("key", key)
    if key is not None and spec["key"] != key:
        raise ScenarioError(f"'{where}': key '{spec['key']}' differs from the mapping's key '{key}'")
    kwargs = {"key": _string(spec["key"], f"{where}.key"),
              "distribution": _string(spec.get("distribution", "uniform"), f"{where}.distribution")}
    for name in ("low", "high", "mean", "std"):
        kwargs[name] = _number(spec.get(name), f"{where}.{name}", optional=True)
    return Variation(**kwargs)


def _overrides(value) -> tuple[str, ...]:
    if value is None:
        return ()
    if isinstance(value, dict):
        return tuple(f"{k}={yaml_value(v)}" for k, v in value.items())
    if isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value):
        return tuple(value)
    raise ScenarioError(f"'overrides' must be a list of key=value strings or a mapping, got {value!r}")


def campaign_from_dict(data: dict, *, source=None) -> Campaign:
    """Build and check a :class:`Campaign` from plain data (as read from YAML or TOML).

    Every key of ``vary`` and ``grid`` is checked against the base scenario: an unknown one
    raises :class:`~urvm.errors.ScenarioError` naming it.
    """
    if not isinstance(data, dict):
        raise ScenarioError(f"a campaign must be a mapping of {', '.join(sorted(_TOP_KEYS))}")
    unknown = [k for k in data if k not in _TOP_KEYS]
    if unknown:
        raise ScenarioError(f"unknown campaign key '{unknown[0]}'; valid keys: {', '.join(sorted(_TOP_KEYS))}")
    kw: dict[str, Any] = {}
    for name in ("name", "description", "scenario"):
        if name in data:
            kw[name] = _string(data[name], name)
    kw["overrides"] = _overrides(data.get("overrides"))
    if data.get("controllers") is not None:
        ctrl = data["controllers"]
        if not isinstance(ctrl, (list, tuple)) or not all(isinstance(c, str) for c in ctrl):
            raise ScenarioError(f"'controllers' must be a list of controller names, got {ctrl!r}")
        kw["controllers"] = tuple(ctrl)
    for name in ("samples", "seed", "worst_cases"):
        if name in data:
            kw[name] = _number(data[name], name, integer=True)
    if "run_timeout_s" in data:
        value = _number(data["run_timeout_s"], "run_timeout_s", optional=True)
        kw["run_timeout_s"] = None if value is None else float(value)
    if "engine" in data:
        kw["engine"] = _string(data["engine"], "engine")
    vary = data.get("vary") or {}
    if isinstance(vary, dict):
        kw["vary"] = tuple(_variation(k, v, f"vary.{k}") for k, v in vary.items())
    elif isinstance(vary, list):
        kw["vary"] = tuple(_variation(None, v, f"vary.{i}") for i, v in enumerate(vary))
    else:
        raise ScenarioError(f"'vary' must be a mapping key -> distribution, got {vary!r}")
    grid = data.get("grid") or {}
    if isinstance(grid, dict):
        items = list(grid.items())
    elif isinstance(grid, list):
        items = []
        for i, g in enumerate(grid):
            if not isinstance(g, dict) or set(g) != {"key", "values"}:
                raise ScenarioError(f"'grid.{i}' must be a mapping with key and values, got {g!r}")
            items.append((g["key"], g["values"]))
    else:
        raise ScenarioError(f"'grid' must be a mapping key -> list of values, got {grid!r}")
    axes = []
    for key, values in items:
        if not isinstance(values, (list, tuple)):
            raise ScenarioError(f"'grid.{key}' must be a list of values, got {values!r}")
        axes.append(GridAxis(key=_string(key, "grid key"), values=tuple(values)))
    kw["grid"] = tuple(axes)
    campaign = Campaign(source=None if source is None else str(source), **kw)
    _check_keys(campaign)
    return campaign


def _check_keys(campaign: Campaign) -> None:
    """Apply a representative value of every varied key to the base scenario (names a bad key)."""
    base = campaign.base_scenario()
    trial = {v.key: v.midpoint() for v in campaign.vary}
    trial.update({g.key: g.values[0] for g in campaign.grid})
    for key, value in trial.items():
        if key.startswith("current.") and key not in DERIVED_KEYS:
            raise ScenarioError(f"unknown campaign variation key '{key}'; the current is varied by "
                                f"{' or '.join(DERIVED_KEYS)} or current_N.0/1/2")
        try:
            apply_overrides(base, _param_overrides({key: value}, base))
        except ScenarioError as exc:
            raise ScenarioError(f"campaign variation '{key}': {exc}") from None


def campaign_to_dict(campaign: Campaign) -> dict:
    """Plain data of a campaign (``campaign_from_dict`` inverts it, ``source`` aside)."""
    return {
        "name": campaign.name, "description": campaign.description, "scenario": campaign.scenario,
        "overrides": list(campaign.overrides), "controllers": list(campaign.controllers), "samples": campaign.samples,
        "seed": campaign.seed,
        "vary": {v.key: {k: getattr(v, k) for k in ("distribution", "low", "high", "mean", "std") if getattr(v, k) is not None}
                 for v in campaign.vary},
        "grid": {g.key: list(g.values) for g in campaign.grid},
        "worst_cases": campaign.worst_cases,
        "run_timeout_s": campaign.run_timeout_s,
        "engine": campaign.engine,
    }


# ------------------------------------------------------------------------------ files
def campaigns_dir() -> Path:
    """The folder of the shipped campaigns (``urvm/data/campaigns``)."""
    return Path(__file__).resolve().parents[2] / "data" / "campaigns"


def list_campaigns() -> dict[str, str]:
    """The shipped campaigns: name -> one-line description."""
    out = {}
    for path in sorted(campaigns_dir().iterdir()):
        if path.suffix in _SUFFIXES:
            out[path.stem] = str(_read(path).get("description", ""))
    return out


def _read(path: Path) -> dict:
    return read_mapping(path, "campaign")


def _resolve(name_or_path) -> Path:
    return resolve_named_file(name_or_path, campaigns_dir(), _SUFFIXES, "campaign", list_campaigns)


#: Campaign fields a ``key=value`` given to :func:`load_campaign` may set (the rest go to the base scenario).
CAMPAIGN_SET_KEYS = ("samples", "seed", "controllers", "worst_cases", "run_timeout_s", "engine", "scenario", "name",
                     "description")


def split_overrides(overrides) -> tuple[dict, list[str]]:
    """``key=value`` strings -> (campaign fields, base-scenario overrides).

    A key that is one of :data:`CAMPAIGN_SET_KEYS` sets that campaign field (value parsed as
    YAML: ``samples=5``, ``controllers=[smc, hinf]``); any other key is a base-scenario
    override (``duration=20``, ``model_error.damping=0.1``).

    >>> split_overrides(["samples=5", "duration=2"])
    ({'samples': 5}, ['duration=2'])
    """
    fields, scenario = {}, []
    for item in overrides:
        if "=" not in item:
            raise ScenarioError(f"--set expects key=value, got '{item}'")
        key, raw = item.split("=", 1)
        if key.strip() in CAMPAIGN_SET_KEYS:
            try:
                fields[key.strip()] = load_yaml(raw)
            except yaml.YAMLError as exc:
                raise ScenarioError(f"--set {key}: the value '{raw}' is not valid YAML ({exc})") from None
        else:
            scenario.append(item)
    return fields, scenario


def load_campaign(name_or_path, overrides=()) -> Campaign:
    """Load a shipped campaign by name, or a YAML/TOML campaign file.

    Parameters
    ----------
    name_or_path : str, Path or Campaign
        A shipped campaign (``robustness``, ``tiny``) or a file.
    overrides : sequence of str
        ``key=value`` strings (the command line's ``--set``): a key in
        :data:`CAMPAIGN_SET_KEYS` sets that campaign field (``samples=5``); any other is an
        override of the base scenario applied after the file's (``duration=2`` shortens
        every run).
    """
    fields, scenario_sets = split_overrides(list(overrides))
    if isinstance(name_or_path, Campaign):
        campaign = name_or_path
        if fields or scenario_sets:
            data = campaign_to_dict(campaign)
            data.update(fields)
            data["overrides"] = list(campaign.overrides) + scenario_sets
            campaign = campaign_from_dict(data, source=campaign.source)
        return campaign
    path = _resolve(name_or_path)
    data = _read(path)
    data.update(fields)
    if scenario_sets:
        data["overrides"] = list(_overrides(data.get("overrides"))) + scenario_sets
    try:
        return campaign_from_dict(data, source=path.resolve())
    except ScenarioError as exc:
        raise ScenarioError(f"file {path}: {exc}") from None
