"""quadlearn: policy search for quadruped locomotion (Jimenez, 2006) on the MuJoCo / dm_control quadruped.

The public names below load on first use, so `quadlearn.theory.mdp` (plain numpy) imports without MuJoCo.
"""

from importlib import import_module

_PUBLIC = {
    "GaitParams": "quadlearn.simulation.gait",
    "Simulator": "quadlearn.simulation.trial", "Outcome": "quadlearn.simulation.trial", "Recording": "quadlearn.simulation.trial",
    "Model": "quadlearn.learning.models", "DeterministicModel": "quadlearn.learning.models", "NondeterministicModel": "quadlearn.learning.models",
    "hill_climbing": "quadlearn.learning.search", "policy_gradient": "quadlearn.learning.search", "SearchTrace": "quadlearn.learning.search",
    "run_grid": "quadlearn.experiments.grid", "load_grid": "quadlearn.experiments.grid",
}
__all__ = ["DeterministicModel", "GaitParams", "Model", "NondeterministicModel", "Outcome", "Recording", "SearchTrace",
           "Simulator", "hill_climbing", "load_grid", "policy_gradient", "run_grid"]


def __getattr__(name: str):
    if name in _PUBLIC:
        return getattr(import_module(_PUBLIC[name]), name)
    raise AttributeError(f"module 'quadlearn' has no attribute {name!r}")
