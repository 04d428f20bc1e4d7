"""The studies of the project, one module each, all in one registry (`STUDIES`, name -> Study).

Importing this package imports every module in it, so each study module registers itself (a new study is one
module that calls `register`, listed nowhere else); quadlearn.studies.registry says what a study declares.
"""

import importlib
import pkgutil

from quadlearn.studies.registry import DATA, STUDIES, Study, Unfinished, study

for _module in pkgutil.iter_modules(__path__):
    importlib.import_module(f"{__name__}.{_module.name}")

__all__ = ["DATA", "STUDIES", "Study", "Unfinished", "study"]
