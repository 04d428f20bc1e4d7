"""The studies of the project, one module each, all in one registry (`STUDIES`, name -> Study).

Importing this package registers every study; quadlearn.studies.registry says what a study declares.
"""

from quadlearn.studies import chapter5, controller, fall_regime, learners, robot_budget, sweeps, terrain, terrain_aware  # noqa: F401 - each registers itself
from quadlearn.studies.registry import DATA, STUDIES, Study, Unfinished, study

__all__ = ["DATA", "STUDIES", "Study", "Unfinished", "study"]
