"""The studies of the project, one declaration each, all in one registry (`STUDIES`, name -> Study).

Each module here registers exactly one study, named as the module, and holds nothing but its declaration: its
grids, measurements, rules and notebooks, whose code lies in quadlearn.analysis. Importing this package imports
every module in it, so each study registers itself (a new study is one module that calls `register`, listed nowhere
else); quadlearn.analysis.registry says what a study declares.
"""

import importlib
import pkgutil

from quadlearn.analysis.registry import DATA, STUDIES, Study, Unfinished, study

for _module in pkgutil.iter_modules(__path__):
    importlib.import_module(f"{__name__}.{_module.name}")

__all__ = ["DATA", "STUDIES", "Study", "Unfinished", "study"]
