"""The learner registry: a new learner is its own code and one `register` call, and no committed study runs it."""

import json
import subprocess
import sys

import numpy as np
import pytest

from quadlearn.experiments.config import default_config, override
from quadlearn.experiments.grid import run_grid
from quadlearn.learning import learners
from quadlearn.learning.search import SearchConfig, SearchLoop, SearchTrace, Step
from quadlearn.provenance import ROOT


def random_search(model, search: SearchConfig, seed: int, resume=None, on_iteration=None) -> SearchTrace:
    """A toy learner: each iteration holds the best of `perturbations` thesis moves from the start."""
    loop = SearchLoop(model, search.start, search.iterations, search.perturbations, seed, search.epsilon,
                      search.lower, search.upper, search.redraws)
    trace = SearchTrace("random_search", loop.settings(seed=seed))

    def step(policy: np.ndarray, score: float) -> Step:
        candidates = loop.perturb(loop.start)
        evaluation = loop.evaluate(candidates.policies)
        loop.note_perturbations(trace, candidates, evaluation)
        best = int(np.argmax(evaluation.scores))
        return Step(candidates.policies[best], evaluation.scores[best], evaluation.new_trials, evaluation.memo_hits)

    return loop.run(trace, loop.score_start, step, resume, on_iteration)


# Every committed study's grids, printed by a fresh interpreter, with the toy learner registered before the studies
# are imported (a study that ran every registered learner would grow then) or not at all.
GRIDS = """
import json, sys
if sys.argv[1] == "toy":
    from quadlearn.learning import learners
    learners.register("RS", learners.Learner("Random search", lambda *arguments: None))
from quadlearn.experiments.config import to_dict
from quadlearn.analysis import registry
from quadlearn.studies import STUDIES
print(json.dumps({name: {store: [to_dict(part) for part in parts] for store, parts in
                         study.bind(registry.DATA).configs().items()} for name, study in STUDIES.items()}))
"""


@pytest.fixture
def toy():
    """The toy learner registered as "RS" for one test."""
    learners.register("RS", learners.Learner("Random search", random_search))
    try:
        yield learners.LEARNERS["RS"]
    finally:
        del learners._REGISTRY["RS"]


def test_a_registered_learner_runs_a_grid_cell(toy, tmp_path):
    config = override(default_config(), {"grid.learners": ["RS"], "grid.models": ["deterministic"],
                                         "grid.seeds": [0], "search.iterations": 1, "simulator.duration": 0.5})
    traces = run_grid(config, tmp_path / "toy", progress=False)
    (trace,) = traces.values()
    assert trace.algorithm == "random_search" and trace.iterations == 1
    assert trace.new_trials[1] == toy.trials_per_iteration(config.search) == config.search.perturbations


def test_no_committed_studys_grid_changes_when_a_learner_is_registered():
    grids = {case: json.loads(subprocess.run([sys.executable, "-c", GRIDS, case], capture_output=True, text=True,
                                             check=True, cwd=ROOT).stdout) for case in ("toy", "none")}
    assert grids["toy"] == grids["none"] and "robot_budget" in grids["none"]


def test_a_learner_is_registered_once_and_an_unknown_name_is_refused():
    with pytest.raises(ValueError, match="a learner named 'HC1' is registered already"):
        learners.register("HC1", learners.LEARNERS["HC1"])
    with pytest.raises(ValueError, match=r"unknown learner 'RS'; the learners are \['HC1', 'HC2'"):
        override(default_config(), {"grid.learners": ["RS"]})
