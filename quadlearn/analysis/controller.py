"""The controller's measurements (chapter 4, and chapter 3's check on the quadruped): the epsilons of Table 4.1,
the reachable space's extent and the tracking across it, the spread of scores under joint noise, the swing orders,
the sway and the optimum's sensitivity to each fixed choice, each simulated once and saved, so notebooks 03 and
04 read them instead of simulating them on every main job.

    python -m quadlearn run controller       # make (or remake) the missing measurements in figures/studies/controller

The study runs no grid; the sway and fixed-choice measurements also walk chapter 5's optimum (its best Hill
Climbing 1 crawl, the chapter's `trials` measurement).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from quadlearn.analysis import definitions, epsilon_probes, gait_design, space
from quadlearn.analysis.registry import Bound
from quadlearn.experiments.config import Config
from quadlearn.learning.models import DeterministicModel, NondeterministicModel
from quadlearn.simulation import gait
from quadlearn.simulation.trial import Simulator

OPTIMUM = "chapter 5's optimum"  # the walked policy that comes from chapter 5: its best Hill Climbing 1 crawl

# In the crawl with margin (issue 44): no rules; Table 4.1's epsilons are measured as the searches score
# (definitions.EPSILONS).
UNDER_MARGIN = ((), (*definitions.SIMULATION, definitions.EPSILONS))


def walked_policies(config: Config, optimum=None) -> dict[str, np.ndarray]:
    """Return the policies the sway and the reachable intervals are measured at: the start, and chapter 5's optimum
    (the `trials` measurement's "optimum": its best Hill Climbing 1 crawl) where it is given."""
    policies = {"start": np.array(config.search.start, dtype=float)}
    if optimum is not None:
        policies[OPTIMUM] = np.array(optimum, dtype=float)
    return policies


def chapter5_optimum(study: Bound) -> list[float] | None:
    """Return chapter 5's optimum where its grid has run (its `trials` measurement's), else None."""
    return study.other("chapter5").load("trials").optimum if study.other("chapter5").stores() else None


def measure_epsilon_probes(study: Bound, trials: int, start_trials: int, ladder_steps: list[int] | None,
                    seed: int) -> epsilon_probes.EpsilonProbes:
    ladders = epsilon_probes.LADDERS if ladder_steps is None else {
        name: steps[slice(*ladder_steps)] for name, steps in epsilon_probes.LADDERS.items()}
    whole = dataclasses.replace(study.config.simulator, crawl_limit=None)  # the gait's own response, not the crawl's

    def probe(simulator):
        with Simulator(simulator) as sim:
            return epsilon_probes.measure_epsilons(sim, gait.GaitParams(*study.config.search.start),
                                                   study.config.search.epsilon, trials=trials,
                                                   start_trials=start_trials, ladders=ladders, seed=seed)

    if not study.defines(definitions.EPSILONS):
        return probe(whole)
    return dataclasses.replace(probe(study.config.simulator), whole_trials=probe(whole))  # as the searches score


def measure_reachable_extent(study: Bound, steps: int, seed: int) -> space.ReachableExtent:
    with Simulator(study.config.simulator) as sim:
        return space.reachable_extent(sim, np.array(study.config.search.start), steps=steps, seed=seed)


@dataclass(frozen=True)
class InitialGait:
    """Trials of the start (seeds 0, 1, ...), one value per trial."""

    speed_mm_s: list[float]
    leg_lengths_per_s: list[float]
    heading_drift: list[float]  # [deg]
    fell: list[bool]
    # Where the crawl rule's margin is measured (definitions.CRAWL): whether each trial kept the crawl (to its end
    # or its fall: `Outcome.crawled`), and the same trials run whole (no crawl rule), whose spread the rule's
    # should be close to.
    crawled: list[bool] | None = None
    whole_speed_mm_s: list[float] | None = None


def initial_gait_trials(sim: Simulator, start, trials: int, whole: Simulator | None = None) -> InitialGait:
    """Return `trials` trials of the start (seeds 0, 1, ...): speed in both units, heading drift and falls; given a
    simulator of the same trials run `whole`, whether each kept the crawl and its speed run whole."""
    seeds = list(range(trials))
    out = sim.run([start] * trials, seeds=seeds)
    beside = {} if whole is None else {"crawled": out.crawled.tolist(),
                                       "whole_speed_mm_s": whole.run([start] * trials, seeds=seeds).speed_mm_s.tolist()}
    return InitialGait(out.speed_mm_s.tolist(), out.leg_lengths_per_s.tolist(), out.heading_drift.tolist(),
                       out.fell.tolist(), **beside)


@dataclass(frozen=True)
class NoiseSpread:
    """The start's scores [mm/s]: fresh nondeterministic trials, and deterministic models' estimates."""

    fresh: list[float]
    deterministic: dict[str, list[float]]  # by scenario count: one estimate per model seed


def noise_spread_trials(sim: Simulator, start, trials: int, scenario_counts: list[int], model_seeds: int,
                        seed: int) -> NoiseSpread:
    """Return one nondeterministic trial each of `trials` copies of the start, and its score under `model_seeds`
    deterministic models (seeds seed, seed + 1, ...) of each scenario count; check the memo table on the way."""
    fresh = NondeterministicModel(sim, seed=seed).evaluate([start] * trials)
    estimates = {}
    for m in scenario_counts:
        models = [DeterministicModel(sim, seed=seed + k, scenarios=m) for k in range(model_seeds)]
        estimates[str(m)] = [float(model.evaluate([start])[0]) for model in models]
        if models[0].evaluate([start])[0] != estimates[str(m)][0] or models[0].cache_hits != 1:
            raise AssertionError("the deterministic model's memo table did not return the scored policy")
    return NoiseSpread(fresh.tolist(), estimates)


def measure_initial_gait(study: Bound, trials: int) -> InitialGait:
    start = gait.GaitParams(*study.config.search.start)
    with Simulator(study.config.simulator) as sim:
        if not study.defines(definitions.CRAWL):
            return initial_gait_trials(sim, start, trials)
        with Simulator(dataclasses.replace(study.config.simulator, crawl_limit=None)) as whole:
            return initial_gait_trials(sim, start, trials, whole)


def measure_noise_spread(study: Bound, trials: int, scenario_counts: list[int], model_seeds: int,
                  seed: int) -> NoiseSpread:
    with Simulator(study.config.simulator) as sim:
        return noise_spread_trials(sim, gait.GaitParams(*study.config.search.start), trials, scenario_counts,
                                   model_seeds, seed)


def measure_swing_orders(study: Bound, rates: list[float], trials: int, seed: int) -> gait_design.SwingOrders:
    return gait_design.order_study(study.config.simulator, np.array(study.config.search.start), rates, trials, seed)


def measure_sway(study: Bound, rates: list[float], sways: list[float], trials: int, seed: int) -> gait_design.Sway:
    start = np.array(study.config.search.start, dtype=float)
    policies = {f"start at {rate:g} Hz": np.where(np.arange(6) == gait.FIELDS.index("speed"), rate, start)
                for rate in rates}
    walked = walked_policies(study.config, chapter5_optimum(study))
    policies |= {name: policy for name, policy in walked.items() if name != "start"}
    return gait_design.sway_study(study.config.simulator, policies, sways, trials, seed)


def measure_fixed_choices(study: Bound, trials: int, seed: int) -> gait_design.FixedChoices:
    """Chapter 5's optimum (the start where its grid has not run) under each fixed choice of the design changed
    alone."""
    walked = walked_policies(study.config, chapter5_optimum(study))
    name = OPTIMUM if OPTIMUM in walked else "start"
    return gait_design.fixed_choices_study(study.config.simulator, walked[name], trials, seed, name)


def measure_tracking(study: Bound, every: int, trials: int, seed: int) -> space.Tracking:
    """The reachable space's sampled walk (every `every`-th policy), walked: saturation and tracking across it."""
    walk = np.array(study.load("reachable_extent").walk)[::every]
    with Simulator(study.config.simulator) as sim:
        return space.tracking_study(sim, walk, trials, seed)


@dataclass(frozen=True)
class ToePaths:
    """Where the toes went over one cycle of one trial, by named policy."""

    policies: dict[str, list[float]]  # FIELDS' order
    achieved: dict[str, list[list[list[float]]]]  # per phase and leg, the toe's position [m]
    phases: int


def measure_toe_paths(study: Bound, phases: int, seed: int) -> ToePaths:
    """Where the toes go over a cycle against their plan (Figs. 4-2 and 5-5), at the start and chapter 5's optimum:
    one trial each (`Simulator.achieved_toe_paths`)."""
    walked = walked_policies(study.config, chapter5_optimum(study))
    with Simulator(study.config.simulator) as sim:
        paths = sim.achieved_toe_paths(np.array(list(walked.values())), np.full(len(walked), seed), phases)
    return ToePaths({name: policy.tolist() for name, policy in walked.items()},
                    {name: path.tolist() for name, path in zip(walked, paths)}, phases)


@dataclass(frozen=True)
class CommonNoise:
    """Chapter 3's check on the quadruped [mm/s]: the start's deterministic score (m = 1), fresh trials, and the
    start (a) and a neighbour (b) on shared noise seeds, the start on other seeds (a_other)."""

    deterministic: float
    fresh: list[float]
    a: list[float]
    a_other: list[float]
    b: list[float]


def common_noise_trials(sim: Simulator, start, trials: int, seed: int, fore_step: float) -> CommonNoise:
    """Return chapter 3's check on the quadruped: the deterministic score (m = 1), fresh trials, and the start
    and a neighbour one fore-step epsilon (`fore_step` [m]) further walked on shared noise seeds (a, b) and on other
    seeds (a_other)."""
    deterministic = DeterministicModel(sim, seed=seed, scenarios=1).evaluate([start])[0]
    fresh = NondeterministicModel(sim, seed=seed).evaluate([start] * trials)
    neighbour = start.to_array() + fore_step * np.array([0, 0, 0, 1, 0, 0])
    shared_seeds, other_seeds = np.random.default_rng(seed).integers(0, 2**63, size=(2, trials))
    out = sim.run([start] * (2 * trials) + [neighbour] * trials, np.concatenate([shared_seeds, other_seeds, shared_seeds]))
    a, a_other, b = np.split(out.speed_mm_s, 3)
    return CommonNoise(float(deterministic), fresh.tolist(), a.tolist(), a_other.tolist(), b.tolist())


def measure_common_noise(study: Bound, trials: int, seed: int) -> CommonNoise:
    with Simulator(study.config.simulator) as sim:
        return common_noise_trials(sim, gait.GaitParams(*study.config.search.start), trials, seed,
                                   study.config.search.epsilon[gait.FIELDS.index("fore_step")])
