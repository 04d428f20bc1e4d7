"""Looking for a regime where perturbations fall (issue 10): the thesis explains policy gradient's lag by fallen
perturbations, so we look for a documented condition in which at least 5% of them fall. Each condition is a
set of overrides of the chapter-5 config (more noise, a slippery floor, a heavier torso, weaker servos, rough
ground); in each, perturbations of named policies are drawn as the searches draw them (one epsilon per
parameter, kept inside the reachable space) and walked once each.

None of the conditions on our splayed legs makes 5% fall, at the start or at chapter 5's optimum. `FALL_REGIME`
does: an Aibo-like narrow track (the feet at most 14 cm outside the hips, as the Aibo's legs stand under its body)
on 30 cm bumps, searched from a slow narrow gait (`narrow_start`: its shoulder moved until the space reaches it).
The study runs Hill Climbing 1 and Policy Gradient 1 there, on the deterministic model, 10 seeds, into a store of
its own, then re-scores their best policies and curves; its probe is the search for the regime.

    python -m quadlearn run fall_regime      # run (or resume) into figures/studies/fall_regime, then measure
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pandas as pd

from quadlearn.analysis import definitions
from quadlearn.analysis.definitions import FALL_REGIME_SHARE
from quadlearn.analysis.registry import Bound
from quadlearn.analysis.rescoring import Curves, StoreTrials, finished_traces, rescore_curves, store_trials
from quadlearn.analysis.search_analysis import perturbation_falls, perturbation_stops
from quadlearn.analysis.space import reachable_start
from quadlearn.experiments.config import Config, override
from quadlearn.experiments.store import store_config
from quadlearn.learning.models import FunctionModel
from quadlearn.learning.search import SearchLoop
from quadlearn.reporting.decisions import Group
from quadlearn.simulation.trial import Simulator, fresh_seeds

CONDITIONS = {
    "chapter 5 (3% noise, flat)": {},
    "noise 10%": {"simulator.noise": 0.10},
    "noise 30%": {"simulator.noise": 0.30},
    "toe friction 0.3": {"simulator.robot.toe_friction": 0.3},
    "toe friction 0.1": {"simulator.robot.toe_friction": 0.1},
    "torso mass x2": {"simulator.robot.torso_mass_factor": 2.0},
    "torso mass x4": {"simulator.robot.torso_mass_factor": 4.0},
    "servo stiffness x0.5": {"simulator.robot.stiffness_factor": 0.5},
    "bumps 15 cm": {"simulator.terrain.kind": "bumps", "simulator.terrain.height": 0.15},
    "bumps 30 cm": {"simulator.terrain.kind": "bumps", "simulator.terrain.height": 0.30},
    "bumps 30 cm, noise 10%, toe friction 0.3": {"simulator.terrain.kind": "bumps", "simulator.terrain.height": 0.30,
                                                 "simulator.noise": 0.10, "simulator.robot.toe_friction": 0.3},
    # Random steps (issue 21's rough family at the feet's scale): squares 20 cm on a side, a little over a toe's
    # footprint, each of a random height up to 20 or 30 cm.
    "blocks 20 cm": {"simulator.terrain.kind": "blocks", "simulator.terrain.height": 0.20,
                     "simulator.terrain.scale": 0.2},
    "blocks 30 cm": {"simulator.terrain.kind": "blocks", "simulator.terrain.height": 0.30,
                     "simulator.terrain.scale": 0.2},
}


NARROW_START = (0.70, 0.6, 0.15, 0.13, -0.10, 0.14)  # a slow gait on a narrow track (it walks)
FALL_REGIME = {"simulator.terrain.kind": "bumps", "simulator.terrain.height": 0.30,
               "grid.learners": ["HC1", "PG1"], "grid.models": ["deterministic"], "grid.seeds": list(range(10))}
NARROW_WIDTH = 0.14  # [m] the box's leg width in the fall regime: the feet at most this far outside the hips


def fall_regime(config: Config) -> dict:
    """Return the fall regime's settings for `config`: FALL_REGIME, in the config's box narrowed to NARROW_WIDTH."""
    return FALL_REGIME | {"search.upper": [*config.search.upper[:-1], NARROW_WIDTH]}
STORE = "fall regime"  # the store's name in the re-scored trials
REGIME_CONDITION = "the fall regime (narrow track, 30 cm bumps)"  # the probe's condition of the regime itself
MEASURES = ("best", "tilt", "tilt by chance")
# In the crawl with margin (issue 44): chapter 5's rules judge these runs; the regime is one where perturbations
# fall, falls only (definitions.FALL_REGIME).
UNDER_MARGIN = ((), (*definitions.SIMULATION, definitions.HELD_OPTIMUM, definitions.FALL_REGIME,
                     definitions.FALL_CLAIMS))


def narrow_start(config: Config) -> list[float]:
    """Return NARROW_START with its shoulder height moved until its targets are reachable in the config's space
    (`space.reachable_start`: a derived sway and neutral point can put narrow feet out of reach at 0.70 m)."""
    ground = {name: value for name, value in FALL_REGIME.items() if name.startswith("simulator.")}
    return list(reachable_start(override(config, ground).simulator, NARROW_START))


@dataclass(frozen=True)
class ProbeRow:
    """One condition and policy of the fall probe."""

    condition: str
    policy: str
    perturbations: int  # walked, one trial each
    fell: int  # of them
    speed_mm_s: float  # their mean speed
    cut_short: int = 0  # of them, ended by the crawl limit (before any fall, unless `FallProbe.falls_only`)


@dataclass(frozen=True)
class FallProbe:
    """The search for a fall regime: per condition and policy, how many perturbations fell."""

    rows: list[ProbeRow]
    threshold: float  # the share that makes a fall regime (FALL_REGIME_SHARE)
    falls_only: bool = False  # a fall regime is judged by falls only (the trials showed later falls,
    # `SimulatorConfig.shows_later_falls`), else by every stop


def fall_probe(config: Config, policies: dict[str, np.ndarray], perturbations: int = 32, seed: int = 0,
               conditions: dict[str, dict] | None = None) -> FallProbe:
    """Return, per condition (overrides of `config`: its ground, physics or box) and named policy, how many of
    `perturbations` perturbed policies (drawn as a search draws them, inside the condition's reachable space and
    box) fell in one trial each, how many the crawl limit cut short, and their mean speed."""
    rng = np.random.default_rng(seed)
    rows = []
    for name, changes in (CONDITIONS if conditions is None else conditions).items():
        condition = override(config, changes)
        search = condition.search
        with Simulator(condition.simulator) as sim:
            space = FunctionModel(lambda x: np.zeros(len(x)), demands=sim.demands)
            for label, policy in policies.items():
                draw = SearchLoop(space, policy, 1, perturbations, int(rng.integers(2**32)), search.epsilon,
                                  search.lower, search.upper, search.redraws)
                candidates = draw.perturb(np.asarray(policy, dtype=float)).policies
                out = sim.run(candidates, fresh_seeds(rng, len(candidates)))
                rows.append(ProbeRow(name, label, len(candidates), int(out.fell.sum()), float(out.speed_mm_s.mean()),
                                     int(out.cut_short.sum())))
    return FallProbe(rows, FALL_REGIME_SHARE, config.simulator.shows_later_falls)


def fall_probe_table(data: FallProbe) -> pd.DataFrame:
    """Return, per condition and policy, the shares of perturbations that fell and that stopped (fell, or were cut
    short by the crawl limit, which scores a trial as a fall), and whether that makes it a fall regime: fell at
    least FALL_REGIME_SHARE where the probe counts falls only (definitions.FALL_REGIME), else stopped."""
    table = pd.DataFrame(data.rows)
    table["fell (share)"] = table.fell / table.perturbations
    if not data.falls_only:
        table["stopped (share)"] = (table.fell + table.cut_short) / table.perturbations
    table["a fall regime"] = table["fell (share)" if data.falls_only else "stopped (share)"] >= data.threshold
    return table.rename(columns={"speed_mm_s": "speed, mean [mm/s]"})



def group(learner: str, measure: str = "best") -> Group:
    """Return the claim group of a learner's fall-regime runs, by what each seed contributes (MEASURES)."""
    if learner not in FALL_REGIME["grid.learners"] or measure not in MEASURES:
        raise ValueError(f"the fall regime has no group {learner!r}, {measure!r}; its learners are "
                         f"{FALL_REGIME['grid.learners']} and its measures {list(MEASURES)}")
    label = f"{learner}/fall regime" + ("" if measure == "best" else f" {measure}")
    return Group("fall_regime", learner, "deterministic", measure=measure, label=label)


def fall_counts(traces: dict, falls_only: bool) -> dict[Group, tuple[int, int]]:
    """Return, per group of the fall regime's runs (each learner's best, and policy gradient's tilts), the
    perturbation trials its runs' searches scored that fell, and those scored: falls alone where `falls_only`
    (definitions.FALL), else every stop (what a fall claim reads, definitions.FALL_CLAIMS)."""
    counted = {}
    for learner in FALL_REGIME["grid.learners"]:
        fallen = [perturbation_falls(trace) if falls_only else np.concatenate(perturbation_stops(trace))
                  for cell, trace in traces.items() if cell[0] == learner]
        if fallen:
            share = np.concatenate(fallen)
            count = (int(np.round(np.nansum(share))), len(share))
            counted |= {group(learner, measure): count for measure in MEASURES
                        if measure == "best" or learner.startswith("PG")}
    return counted


def claim_groups(trials: StoreTrials) -> dict[Group, np.ndarray]:
    """Return each learner's per-seed re-scored best in the fall regime, by group."""
    return {group(learner): np.array([np.mean(per_seed[seed]) for seed in sorted(per_seed, key=int)])
            for learner, per_seed in trials.scores.get(STORE, {}).items()}


def measure_trials(study: Bound, trials: int, seed: int) -> StoreTrials:
    return store_trials({STORE: study.store()}, trials, seed)


def measure_curves(study: Bound, every: int, trials: int, seed: int) -> Curves:
    store = study.store()
    return rescore_curves(store_config(store).simulator, finished_traces(store), every, trials, seed)


def measure_probe(study: Bound, perturbations: int, seed: int) -> FallProbe:
    """The search for a fall regime, around the start and chapter 5's optimum (its best Hill Climbing 1 crawl) in
    each of CONDITIONS, and where the fall claims are decided by the falls there (definitions.FALL_CLAIMS) around
    the regime's own start (`narrow_start`) on its ground and in its box."""
    optimum = np.array(study.other("chapter5").load("trials").optimum)
    policies = {"start": np.array(study.config.search.start), "chapter 5 optimum": optimum}
    probe = fall_probe(study.config, policies, perturbations, seed)
    if not study.defines(definitions.FALL_CLAIMS):
        return probe
    start = narrow_start(study.config)
    regime = {name: value for name, value in fall_regime(study.config).items() if not name.startswith("grid.")}
    own = fall_probe(study.config, {"narrow start": np.array(start)}, perturbations, seed + 1,
                     {REGIME_CONDITION: regime | {"search.start": start}})
    return dataclasses.replace(probe, rows=probe.rows + own.rows)
