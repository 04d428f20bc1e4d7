"""quadlearn: policy search for quadruped locomotion (Jimenez, 2006) on the MuJoCo / dm_control quadruped.

The public names below load on first use, so `quadlearn.mdp` (plain numpy) imports without MuJoCo.
"""

from importlib import import_module

_PUBLIC = {
    "GaitParams": "quadlearn.gait",
    "Simulator": "quadlearn.trial", "Outcome": "quadlearn.trial", "Recording": "quadlearn.trial",
    "Model": "quadlearn.models", "DeterministicModel": "quadlearn.models", "NondeterministicModel": "quadlearn.models",
    "hill_climbing": "quadlearn.search", "policy_gradient": "quadlearn.search", "SearchTrace": "quadlearn.search",
    "run_grid": "quadlearn.experiments", "load_grid": "quadlearn.experiments",
}
__all__ = ["DeterministicModel", "GaitParams", "Model", "NondeterministicModel", "Outcome", "Recording", "SearchTrace",
           "Simulator", "hill_climbing", "load_grid", "policy_gradient", "run_grid"]


def __getattr__(name: str):
    if name in _PUBLIC:
        return getattr(import_module(_PUBLIC[name]), name)
    raise AttributeError(f"module 'quadlearn' has no attribute {name!r}")
