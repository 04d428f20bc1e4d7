"""One typed configuration for every experiment, each default in one place.

A `Config` gathers the components' own configs (each default lives in its component: `SimulatorConfig` in
quadlearn.simulation.trial, `RobotConfig` in .robot, `ModelConfig` in quadlearn.learning.models, `SearchConfig`
in .search) and the grid of runs. Settings are named by dotted paths and changed by explicit overrides:

    config = override(default_config(), {"simulator.noise": 0.05, "grid.seeds": [0, 1, 2]})
    settings(config)["simulator.noise"]   # 0.05

An override's value may be a string (as a command line gives it); it is parsed by the setting's type.
"""

from __future__ import annotations

import dataclasses
import functools
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field

from quadlearn.learning.learners import THESIS_LEARNERS, learner
from quadlearn.learning.models import MODEL_KINDS, ModelConfig
from quadlearn.learning.search import SearchConfig
from quadlearn.simulation.gait import UNCOMPENSATED_EPSILON
from quadlearn.simulation.trial import SimulatorConfig
from quadlearn.validation import NOT_ADDED, non_negative_int, setting


@dataclass(frozen=True)
class GridConfig:
    """The runs of a grid: every learner on every model with every seed (thesis chapter 5: 4 x 2, 200 iterations)."""

    learners: tuple[str, ...] = setting(THESIS_LEARNERS, "names in the learner registry (learning.learners.LEARNERS)")
    models: tuple[str, ...] = setting(MODEL_KINDS, "model kinds: deterministic, nondeterministic")
    seeds: tuple[int, ...] = setting(
        tuple(range(10)), "one run per seed (a decision needs 10); cell seeds derive from it")

    def __post_init__(self) -> None:
        for name in ("learners", "models", "seeds"):
            values = tuple(getattr(self, name))
            if not values or len(set(values)) != len(values):
                raise ValueError(f"grid.{name} must name at least one, each once, got {list(values)}")
            object.__setattr__(self, name, values)
        for name in self.learners:
            learner(name)
        for kind in self.models:
            ModelConfig(kind=kind)
        object.__setattr__(self, "seeds", tuple(non_negative_int("a seed of grid.seeds", s) for s in self.seeds))


@dataclass(frozen=True)
class Config:
    """Everything that decides an experiment's results (threads and progress bars do not)."""

    simulator: SimulatorConfig = field(default_factory=SimulatorConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    search: SearchConfig = field(default_factory=SearchConfig)
    grid: GridConfig = field(default_factory=GridConfig)

    def __post_init__(self) -> None:
        learner(self.search.learner)


def default_config() -> Config:
    """Return the configuration of the thesis's chapter-5 grid."""
    return Config()


# The uncompensated controller, as overrides of the defaults: the sway's lead derived from the swings' middles with no
# lag made up, the legs' commands on the plan's clock, swings that fill their quarter of the cycle, no load fed
# forward, every trial run whole, and the epsilons the thesis's rule gave there. It isolates a mechanism that the
# servo compensation would hide (the tests' `short_uncompensated_sim`), and it reproduces the stores made before that
# compensation was the default (issue 34; chapter 5 with `grid.seeds` 0-9, at a commit before it).
# benchmarks/walking_the_plan.py measures the two against each other.
UNCOMPENSATED = {"simulator.gait.sway_lead": None, "simulator.gait.command_lead": 0.0, "simulator.gait.sway_lag": 0.0,
                 "simulator.gait.swing_pause": 0.0, "simulator.gait.load_feedforward": False,
                 "simulator.crawl_limit": None, "search.epsilon": UNCOMPENSATED_EPSILON}

@dataclass(frozen=True)
class Profile:
    """A named set of changes, each defined here once: to the defaults (dotted overrides applied before a study's own
    settings, which win over them: a controller the studies run in), to the config's settings (applied after a
    study's own settings and before the user's), to measurements' parameters ("study/measurement" -> its changes,
    checked against its parameters when the study registers) and to notebooks' parameters (notebook stem -> the values
    the main job hands papermill), so that no notebook and no study branches on a profile's name."""

    defaults: Mapping[str, object] = field(default_factory=dict)
    settings: Mapping[str, object] = field(default_factory=dict)
    measurements: Mapping[str, Mapping[str, object]] = field(default_factory=dict)
    notebooks: Mapping[str, Mapping[str, object]] = field(default_factory=dict)


# A crawl with margin (issue 44), as changes to the defaults, each chosen by a physical rule that never looks at the
# score, in this order (benchmarks/servo_and_timing.py derives them, benchmarks/crawl_margin.py measures the result):
# - the servos' kp doubled: the smallest factor of the model's (1, 1.5, 2, 3) at which the 10th percentile swing of
#   the start and of chapter 5's optimum rises its whole lift (at the model's kp the optimum's rises 0.64 of it; the
#   servos' time constant, the joints' damping over kp, is then 15 ms); the Aibo's servos are stiff position servos;
# - the derived sway leans the centre of pressure, not the body, half the way to the feet (`pressure_lean`, the
#   cart-table model): the body's lean of today puts the centre of pressure 3.5 times as far at 1 Hz, past the feet,
#   and the torso rolls, lifting a foot 53.5 mm at the start (22.4 mm with the centre of pressure's lean);
# - the torso's sway lag measured with no lead (`torso_lag`; `sway_lag` makes up what the lead leaves of it); the
#   legs' command lead: the feet's median lift-off lag with no lead; the pause between swings: the shortest in which
#   99 in 100 feet have landed before the next lifts;
# - the cycle rate's upper bound (the box's): the highest, in 0.1 Hz steps, at which 99 in 100 of the start's swings
#   rise at least 70% of their planned lift (1.6 Hz; 0.62 of it at 1.8 Hz): past it a swing is too short for the
#   servos to lift the foot its planned height, and lift_height loses its meaning;
# - the crawl rule judged over two cycles (WINDOW_SHARE) and ended only by a foot that drags twice running;
# - TPE fitting on a window of 100 points in every study (the learners study's own), so that TPE learned on bumps
#   compares with TPE learned on flat ground;
# - the start with its shoulder moved until its targets are reachable (`space.reachable_start`, as the trot's and the
#   fall regime's are): the longer swings and the sway's lag ask the start's feet 10 mm beyond the legs' reach at
#   the thesis's 0.63 m, and 0.64 m reaches;
# - the searches' epsilons by the thesis's rule (Table 4.1, quadlearn.analysis.epsilon_probes at that start, the
#   same with its trials run whole and kept to the crawl): speed 0.1 Hz, fore and aft step 0.02 m; shoulder height,
#   lift height and leg width move the score by no measurable amount up to 8 cm (the start walks its plan, whose
#   speed is the stride's and the cycle rate's), so they take the fore step's, as the lift did before.
# It is the studies' next controller: `--profile margin` runs them in it, judged by their rules under it
# (`Study.under`), until its stores replace today's and it becomes the defaults.
MARGIN = {"simulator.robot.servo_kp": 2000.0, "simulator.gait.pressure_lean": True,
          "simulator.gait.torso_lag": 0.1, "simulator.gait.command_lead": 0.04, "simulator.gait.sway_lag": 0.06,
          "simulator.gait.swing_pause": 0.055,
          "simulator.crawl_limit": 0.15, "simulator.crawl_window": 2.0, "simulator.drag_limit": 2,
          "search.epsilon": [0.02, 0.1, 0.02, 0.02, 0.02, 0.02], "search.start": [0.64, 1.0, 0.15, 0.11, 0.09, 0.3],
          "search.upper": [0.95, 1.6, 0.4, 0.4, 0.4, 0.7], "search.tpe_window": 100}

# The profiles of the command line, the notebooks and the tests: "full" is the defaults, "quick" shrinks every loop
# (short trials, few iterations, one seed, small samples) and makes a notebook's tiny studies where it runs; "margin"
# runs in the next controller.
PROFILES = {"full": Profile(), "margin": Profile(defaults=MARGIN), "quick": Profile(
    settings={"simulator.duration": 2.0, "search.iterations": 2, "grid.seeds": [0]},
    measurements={
        "chapter5/trials": {"fresh_trials": 2, "proxy_trials": 2},
        "chapter5/curves": {"every": 1, "trials": 2},
        "chapter5/neighbourhood": {"trials": 2},
        "chapter5/memo_wall_time": {"seeds": 2, "iterations": 2},
        "controller/epsilon_probes": {"trials": 2, "start_trials": 4, "ladder_steps": [2, 5]},
        "controller/reachable_extent": {"steps": 100},
        "controller/initial_gait": {"trials": 4},
        "controller/noise_spread": {"trials": 4, "scenario_counts": [1, 4], "model_seeds": 2},
        "controller/swing_orders": {"rates": [0.5, 1.0, 1.5], "trials": 2},
        "controller/sway": {"rates": [1.0, 1.35], "sways": [0.0, 0.1, 0.15], "trials": 2},
        "controller/common_noise": {"trials": 8},
        "controller/fixed_choices": {"trials": 2},
        "controller/tracking": {"every": 25, "trials": 1},
        "fall_regime/trials": {"trials": 2},
        "fall_regime/curves": {"every": 1, "trials": 2},
        "fall_regime/probe": {"perturbations": 2},
        "learners/comparison": {"fresh_trials": 2, "curve_every": 1, "curve_trials": 2},
        "learners/rates": {"seeds": 1, "iterations": 2},
        "learners/proposal_cost": {"iterations": 5},
        "robot_budget/budgets": {"budgets": [10, 20], "trials": 2},
        "sweeps/trials": {"trials": 2},
        "terrain/optima": {"fresh_trials": 2},
        "terrain/transfer": {"fields": 2, "trials": 2},
        "terrain/bump_sweep": {"fields": 2, "trials": 2},
        "terrain/obstacles": {"trials": 2},
        "terrain/coarse_field": {"fields": 2, "trials": 2},
        "terrain_aware/optima": {"fresh_trials": 2},
        "terrain_aware/obstacles": {"trials": 2, "longest": 10.0},
        "terrain_aware/fall_regime": {"trials": 2},
        "terrain_aware/climb": {"seconds": 2.0}},
    notebooks={
        "01_introduction": {"duration": 3.0, "gif_seconds": 2.0},
        "02_background_mdp": {"q_steps": 5_000, "histories": 20},
        "03_policy_search_by_dp": {"repeats": 20, "psdp_mdps": 50, "ms": [1, 4, 16, 64], "horizon_mdps": 5,
                                   "bound_draws": 200, "run_missing": True},
        "04_controller": {"box_samples": 200, "limit_points": 21, "run_missing": True},
        **{name: {"run_missing": True} for name in ("05_results", "06_analysis", "07_beyond_learners",
                                                     "08_rough_terrain", "A_appendix_joints_torques")}})}


def _walk(config_class: type, leaf) -> dict[str, object]:
    """Return `leaf(owner, field, type)` for every setting of a config class, by its dotted name."""
    return {name: leaf(owner, f, kind) for name, owner, f, kind in _leaves(config_class)}


@functools.cache
def _leaves(config_class: type) -> tuple[tuple[str, type, dataclasses.Field, object], ...]:
    """Return every setting of a config class as (dotted name, owning class, field, type), resolved once (the type
    hints of a module with postponed annotations cost a compile each time)."""
    hints = typing.get_type_hints(config_class)
    leaves = []
    for f in dataclasses.fields(config_class):
        if dataclasses.is_dataclass(hints[f.name]):
            leaves += [(f"{f.name}.{name}", *rest) for name, *rest in _leaves(hints[f.name])]
        else:
            leaves.append((f.name, config_class, f, hints[f.name]))
    return tuple(leaves)


def settings(config) -> dict[str, object]:
    """Return every setting of a config (or of one component) by its dotted name."""
    return {name: functools.reduce(getattr, name.split("."), config) for name in setting_types(type(config))}


def setting_types(config_class: type = Config) -> dict[str, object]:
    """Return the type of every setting by its dotted name."""
    return _walk(config_class, lambda owner, f, kind: kind)


def key_settings(config) -> dict[str, object]:
    """Return the settings that identify what a config makes: every setting, less those added after results were
    saved that are at the value reproducing them (their field's `before`, quadlearn.validation.setting)."""
    before = setting_before(type(config))
    return {name: value for name, value in settings(config).items()
            if before[name] is NOT_ADDED or value != before[name]}


def setting_before(config_class: type = Config) -> dict[str, object]:
    """Return each setting's `before` by its dotted name: the value that reproduces what was made before it was
    added (quadlearn.validation.setting), or NOT_ADDED for a setting there from the start."""
    return _walk(config_class, lambda owner, f, kind: f.metadata.get("before", NOT_ADDED))


def setting_help(config_class: type = Config) -> dict[str, str]:
    """Return what each setting means by its dotted name: its field's "help" (quadlearn.validation.setting)."""
    return _walk(config_class, lambda owner, f, kind: f.metadata.get("help", ""))


def override(config, overrides: Mapping[str, object], prefix: str = ""):
    """Return `config` with the named settings changed; an unknown name or a bad value raises ValueError. A name may
    also be a whole component, given as an instance of its class (`{"simulator.terrain": Terrain("step")}`)."""
    types_ = setting_types(type(config))
    components = _components(type(config))
    unknown = sorted(set(overrides) - set(types_) - set(components))
    if unknown:
        raise ValueError(f"unknown setting {prefix + unknown[0]!r}; the settings are "
                         f"{', '.join(prefix + name for name in types_)}")
    nested: dict[str, dict] = {}
    changes = {}
    for name, value in overrides.items():
        head, _, rest = name.partition(".")
        if name in components:
            if not isinstance(value, components[name]):
                raise ValueError(f"{prefix + name} must be a {components[name].__name__}, got {value!r}")
            if rest:
                nested.setdefault(head, {})[rest] = value
            else:
                changes[head] = value
        elif rest:
            nested.setdefault(head, {})[rest] = value
        else:
            changes[head] = parse(prefix + name, types_[name], value)
    for head, inner in nested.items():
        changes[head] = override(changes.get(head, getattr(config, head)), inner, f"{prefix}{head}.")
    return dataclasses.replace(config, **changes)


@functools.cache
def _components(config_class: type) -> dict[str, type]:
    """Return every component (a nested config class) of a config class by its dotted name (not to be changed)."""
    hints = typing.get_type_hints(config_class)
    found = {}
    for f in dataclasses.fields(config_class):
        if dataclasses.is_dataclass(hints[f.name]):
            found[f.name] = hints[f.name]
            found |= {f"{f.name}.{name}": kind for name, kind in _components(hints[f.name]).items()}
    return found


def parse(name: str, kind, value):
    """Return `value` (a string from a command line, or a Python value) as the setting's type."""
    origin, arguments = typing.get_origin(kind), typing.get_args(kind)
    if origin in (types.UnionType, typing.Union) and type(None) in arguments:
        if value is None or (isinstance(value, str) and value.lower() == "none"):
            return None
        return parse(name, next(a for a in arguments if a is not type(None)), value)
    if origin is tuple:
        items = value.replace(",", " ").split() if isinstance(value, str) else list(value)
        return tuple(parse(name, arguments[0], item) for item in items)
    if isinstance(value, str) and kind is not str:
        try:
            return kind(value)
        except ValueError:
            raise ValueError(f"{name} must be {'an integer' if kind is int else 'a number'}, got {value!r}") from None
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


def to_dict(config) -> dict:
    """Return the config as JSON-able nested dicts (tuples become lists)."""
    return dataclasses.asdict(config)


def from_dict(data: Mapping) -> Config:
    """Return the Config of nested dicts that `to_dict` made, as it was made: a setting the dicts lack (one added
    after they were saved) reads as its field's `before`, the value that reproduces what was made without it; a
    lacking setting with no `before` raises ValueError naming every one."""
    flat = {}

    def walk(prefix: str, value) -> None:
        if isinstance(value, Mapping):
            for key, inner in value.items():
                walk(f"{prefix}{key}.", inner)
        else:
            flat[prefix[:-1]] = value

    walk("", data)
    before = setting_before()
    lacking = [name for name in before if name not in flat]
    unknown = [name for name in lacking if before[name] is NOT_ADDED]
    if unknown:
        raise ValueError(f"a saved config lacks {', '.join(unknown)}, which have no value from before they were "
                         f"added (quadlearn.validation.setting's `before`); it cannot be read as it was made")
    return override(default_config(), {name: before[name] for name in lacking} | flat)


CELL_SETTINGS = ("search.learner", "model.kind")  # chosen per cell by the grid


def with_cell(config: Config, learner_name: str, model_kind: str) -> Config:
    """Return the config of one run of the grid: its learner and its model."""
    return override(config, {"search.learner": learner_name, "model.kind": model_kind})



# A notebook's parameters cell names its knobs shortly; None leaves the config's default.
KNOBS = {"noise": "simulator.noise", "duration": "simulator.duration", "scenarios": "model.scenarios",
         "iterations": "search.iterations", "seeds": "grid.seeds"}


def check_profile(profile: str) -> str:
    """Return `profile` if it is one of PROFILES, else raise ValueError naming them."""
    if profile not in PROFILES:
        raise ValueError(f"profile must be one of {list(PROFILES)}, got {profile!r}")
    return profile


def base_config(profile: str = "full", overrides: Mapping | None = None, own: Mapping | None = None) -> Config:
    """Return the defaults with a profile's changes to them, then a study's `own` settings, then the profile's
    settings, then the user's `overrides` (dotted names), each applied once, in that order (a later one wins, also
    where it sets a whole component): every study, notebook and command line starts here."""
    chosen = PROFILES[check_profile(profile)]
    config = default_config()
    for changes in (chosen.defaults, own or {}, chosen.settings, overrides or {}):
        config = override(config, changes)
    return config


def notebook_config(profile: str, **knobs) -> Config:
    """Return the default config with a profile's overrides, then each knob of KNOBS that is not None."""
    unknown = sorted(set(knobs) - set(KNOBS))
    if unknown:
        raise ValueError(f"unknown knob {unknown[0]!r}; the knobs are {list(KNOBS)}")
    return base_config(profile, {KNOBS[name]: value for name, value in knobs.items() if value is not None})
