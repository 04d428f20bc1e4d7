"""One-off at the flip (issue 44): drop the redundant "profile" from every saved measurement key under figures/stores.

A key is rewritten only where, without its profile, its parameters, config digest and stores digest equal what the
bound study computes now, and its uses digest equals the one recomputed from the used measurements' old keys; the
uses digest is then recomputed from their new keys. Anything else is left stale (and reported).
"""
import json
import sys

from quadlearn.analysis import registry
from quadlearn.experiments import store as stores
from quadlearn.studies import STUDIES

data = sys.argv[1] if len(sys.argv) > 1 else "figures/stores"
for name, declared in STUDIES.items():
    bound = declared.bind(data)
    path = bound.folder / stores.MEASUREMENTS / "keys.json"
    if not path.exists():
        continue
    keys = json.loads(path.read_text())
    old = {m: record["key"] for m, record in keys.items()}
    for measurement in declared.measurements:  # declared order: a measurement's uses come before it
        record = keys.get(measurement.name)
        if record is None:
            continue
        was = record["key"]
        if was.get("profile") not in ("margin", "full"):
            print(f"{name}/{measurement.name}: left (profile {was.get('profile')!r})")
            continue
        # the uses digest it was made with, from the used measurements' old keys
        if was["uses"] != registry._digest({u: old.get(u) for u in measurement.uses}):
            print(f"{name}/{measurement.name}: left (its uses changed since)")
            continue
        now = registry._json(bound._key(measurement))  # uses: the new keys already written above
        if {k: v for k, v in was.items() if k not in ("profile", "uses")} != {k: v for k, v in now.items() if k != "uses"}:
            print(f"{name}/{measurement.name}: left (made from other parameters, config or stores)")
            continue
        record["key"] = now
        path.write_text(json.dumps(dict(sorted(keys.items())), indent=1) + "\n")
        print(f"{name}/{measurement.name}: key migrated")
    print(name, {m: bound._state(m_) for m, m_ in ((m.name, m) for m in declared.measurements)})
