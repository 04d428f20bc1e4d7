"""The rule that decides "the crawl falls less than the trot" in the fall regime (issue 21), fixed before the trot's
runs in runs/fall_trot/ were made, and its verdict once they finish.

The crawl's runs are the fall regime study's Hill Climbing 1 cells (figures/data/fall_regime: an Aibo-like narrow
track on 30 cm bumps, deterministic model, seeds 0-9, 200 iterations); the trot's are Hill Climbing 1 with the
diagonal trot on the same ground, seeds and budget, from the same narrow start moved to where the trot reaches it
(`space.reachable_start`: a 0.70 m shoulder), made by

    python -m quadlearn.experiments --store runs/fall_trot --no-progress \
        --simulator.gait.swing_order front_left+back_right front_right+back_left \
        --simulator.terrain.kind bumps --simulator.terrain.height 0.3 \
        --search.start 0.70 0.6 0.15 0.13 -0.10 0.14 --search.upper 0.95 3.0 0.4 0.4 0.4 0.14 \
        --grid.learners HC1 --grid.models deterministic --grid.seeds 0 1 2 3 4 5 6 7 8 9

The measure is each run's share of perturbation trials that fell while it searched; the runs share seeds, so the
comparison is paired. The claim is reproduced when the trot's share exceeds the crawl's by more than MARGIN with a
95% interval above it, not reproduced when the interval lies below -MARGIN, and inconclusive otherwise.

    python runs/fall_trot_rule.py
"""

from __future__ import annotations

import numpy as np

from quadlearn.reporting.decisions import compare
from quadlearn.studies.rescoring import finished_traces
from quadlearn.studies.search_analysis import perturbation_falls

MARGIN = 0.01  # one percentage point of the perturbations
CRAWL, TROT = "figures/data/fall_regime", "runs/fall_trot"


def fallen_shares(store: str) -> dict[int, float]:
    """Return per seed the share of Hill Climbing 1's perturbation trials that fell in the store's finished runs."""
    shares = {}
    for (algorithm, _, seed), trace in finished_traces(store).items():
        if algorithm == "HC1":
            shares[seed] = float(perturbation_falls(trace).mean())
    return shares


def main() -> None:
    crawl, trot = fallen_shares(CRAWL), fallen_shares(TROT)
    seeds = sorted(set(crawl) & set(trot))
    result = compare([trot[s] for s in seeds], [crawl[s] for s in seeds], "greater", margin=MARGIN, paired=True)
    print(f"The crawl falls less than the trot in the fall regime (Hill Climbing 1, {len(seeds)} paired seeds):")
    print(f"  trot {np.mean([trot[s] for s in seeds]):.3f}, crawl {np.mean([crawl[s] for s in seeds]):.3f} of the "
          f"perturbations fell; trot - crawl {result.difference:+.3f} [{result.low:+.3f}, {result.high:+.3f}], "
          f"margin {MARGIN}: {result.verdict}")


if __name__ == "__main__":
    main()
