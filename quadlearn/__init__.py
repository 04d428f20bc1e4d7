"""quadlearn: policy search for quadruped locomotion (Jimenez, 2006) on the MuJoCo / dm_control quadruped."""

from quadlearn.gait import GaitParams
from quadlearn.models import DeterministicModel, Model, NondeterministicModel
from quadlearn.trial import Outcome, Recording, Simulator

__all__ = ["DeterministicModel", "GaitParams", "Model", "NondeterministicModel", "Outcome", "Recording", "Simulator"]
