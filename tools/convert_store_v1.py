"""One-off: convert figures/data/grid from the first store format (grid.json, cells/*.json holding each cell's
whole last checkpoint) to journals (config.json, cells/*.journal). The traces are unchanged, entry for entry; the
first format kept only the final random state and memo table, so they go on the last record of each cell."""

import json
import sys
from pathlib import Path

from quadlearn.experiments.config import default_config, override, to_dict
from quadlearn.experiments.store import CONFIG_FILE, RUNS_FILE, Journal, write_atomically
from quadlearn.learning.search import SearchTrace
from quadlearn.provenance import code_version

store = Path(sys.argv[1])
old = json.loads((store / "grid.json").read_text())
config = override(default_config(), {
    "simulator.duration": old["duration"], "simulator.noise": old["noise"], "model.scenarios": old["scenarios"],
    "search.iterations": old["iterations"], "search.perturbations": old["perturbations"], "search.eta": old["eta"],
    "search.repeats": old["repeats"], "search.start": old["start"], "grid.learners": old["algorithms"],
    "grid.models": old["models"], "grid.seeds": old["seeds"]})
s = config.search
for path in sorted((store / "cells").glob("*.json")):
    learner, model, seed = path.stem.split("__")
    checkpoint = json.loads(path.read_text())
    trace = SearchTrace(**checkpoint["trace"])
    settings = {k: v for k, v in trace.settings.items() if k != "iterations"}
    settings = {"perturbations": settings.pop("perturbations"), **settings, "epsilon": list(s.epsilon),
                "lower": list(s.lower), "upper": list(s.upper)}
    journal = Journal(store, (learner, model, int(seed)), "")
    assert not journal.path.exists()
    for i in range(trace.iterations + 1):
        last = i == trace.iterations
        record = {"iteration": i, "entry": trace.entry(i), "rng": checkpoint["rng"] if last else None,
                  "model": checkpoint["model"] if last else None}
        if i == 0:
            record |= {"algorithm": trace.algorithm, "settings": settings}
        journal.append(record)
    path.unlink()
write_atomically(store / CONFIG_FILE, json.dumps(to_dict(config), indent=1) + "\n")
(store / "grid.json").unlink()
with open(store / RUNS_FILE, "a") as runs:
    runs.write(json.dumps({"converted": "first store format -> journals, traces unchanged", "commit": code_version(),
                           "command": "python tools/convert_store_v1.py figures/data/grid"}) + "\n")
