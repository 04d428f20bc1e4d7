"""Each learner's own time per proposal as its history grows, on an analytic bowl that costs next to nothing to
score: the learners study's `proposal_cost` measurement (quadlearn.analysis.learner_comparison), run here on its own.

    python benchmarks/proposal_cost.py [--learners GP TPE] [--iterations 200] [--tpe-window 100] [--reach]

Prints the milliseconds per proposal over the first and the last tenth of the iterations and near 50, 200 and 2000
trials, to set beside a trial's wall time (about 25 ms on 2 cores: benchmarks/throughput.py). Run it beside a
simulation too, as a learner runs on a robot's computer or beside its grid's rollouts. With `--reach` the bowl's
reachable space is the simulator's and proposals that leave it are drawn again (20 redraws), so the learner's
checks of its proposals' reach are counted too.
"""

from __future__ import annotations

import argparse

import pandas as pd

from quadlearn.analysis.learner_comparison import proposal_cost, proposal_cost_table
from quadlearn.experiments.config import default_config, override
from quadlearn.simulation.trial import Simulator


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--learners", nargs="+", default=["GP", "TPE"])
    parser.add_argument("--iterations", type=int, default=200)
    parser.add_argument("--tpe-window", type=int, default=None, help="TPE's window (default: none, every point)")
    parser.add_argument("--reach", action="store_true", help="the simulator's reachable space (proposals drawn again)")
    args = parser.parse_args()
    config = override(default_config(), {"search.tpe_window": args.tpe_window})
    demands = Simulator(config.simulator).demands if args.reach else None
    table = proposal_cost_table(proposal_cost(config, args.learners, args.iterations, demands=demands))
    with pd.option_context("display.width", 200, "display.max_columns", 10):
        print(table.round(2).to_string(index=False))


if __name__ == "__main__":
    main()
