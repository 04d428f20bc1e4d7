"""quadlearn: policy search for quadruped locomotion (Jimenez, 2006) on the MuJoCo / dm_control quadruped.

The public names below load on first use, so `quadlearn.theory.mdp` (plain numpy) imports without MuJoCo.
"""

from importlib import import_module

_PUBLIC = {
    "GaitParams": "quadlearn.simulation.gait",
    "Simulator": "quadlearn.simulation.trial", "Outcome": "quadlearn.simulation.trial", "Recording": "quadlearn.simulation.trial",
    "Model": "quadlearn.learning.models", "DeterministicModel": "quadlearn.learning.models", "NondeterministicModel": "quadlearn.learning.models",
    "hill_climbing": "quadlearn.learning.search", "policy_gradient": "quadlearn.learning.search", "SearchTrace": "quadlearn.learning.search",
    "FunctionModel": "quadlearn.learning.models", "SearchConfig": "quadlearn.learning.search",
    "SimulatorConfig": "quadlearn.simulation.trial", "RobotConfig": "quadlearn.simulation.robot",
    "Terrain": "quadlearn.simulation.terrain", "GaitDesign": "quadlearn.simulation.gait",
    "ModelConfig": "quadlearn.learning.models", "Config": "quadlearn.experiments.config",
    "default_config": "quadlearn.experiments.config", "override": "quadlearn.experiments.config",
    "LEARNERS": "quadlearn.learning.learners", "cma_es": "quadlearn.learning.cma",
    "run_grid": "quadlearn.experiments.grid", "load_grid": "quadlearn.experiments.store",
}
__all__ = sorted(_PUBLIC)  # noqa: PLE0605 - the lazily loaded public names


def __getattr__(name: str):
    if name in _PUBLIC:
        return getattr(import_module(_PUBLIC[name]), name)
    raise AttributeError(f"module 'quadlearn' has no attribute {name!r}")
