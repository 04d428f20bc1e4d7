"""The committed results are what the committed stores, measurements and code give: nothing in figures/ is edited
by hand, every store belongs to a study, and the saved fresh trials are what the simulator gives again."""

import json

import numpy as np
import pytest

import quadlearn as ql
from quadlearn.analysis import chapter5, fall_regime, registry, sweeps
from quadlearn.experiments import store
from quadlearn.experiments.config import override
from quadlearn.experiments.grid import run_cell
from quadlearn.experiments.store import load_grid, load_traces, open_store, store_config
from quadlearn.notebook_runner import FIGURES
from quadlearn.provenance import ROOT, simd_path
from quadlearn.reporting import readme
from quadlearn.reporting.artifacts import csv_text, recompute
from quadlearn.simulation.gait import BOUND_REASONS, FIELDS
from quadlearn.simulation.trial import fresh_seeds
from quadlearn.studies import STUDIES
from tests.tolerance import assert_same_table, close_trials

pytestmark = pytest.mark.slow  # reads the committed stores (tens of megabytes)

DATA = FIGURES / "studies"
MANIFEST = json.loads((FIGURES / "manifest.json").read_text())
DERIVED = {name: entry for name, entry in MANIFEST.items() if "computed_by" in entry}
REPLAYS_BIT_FOR_BIT = store.simd_paths(DATA / "grid") == {simd_path()}  # this machine's numpy path made the store


def replayed(again: list[float], saved: list[float], measurement: str) -> bool:
    """Return whether re-simulated trials are a chapter-5 measurement's saved ones: equal on the SIMD path of the
    machine that made the measurement (not always the store's), else within the trial tolerance."""
    made_on = store.measurement_keys(DATA / "grid")[measurement]["simd"]
    return again == saved if made_on == simd_path() else close_trials(again, saved)


@pytest.fixture(scope="module")
def trials():
    return STUDIES["chapter5"].bind(DATA).load("trials")


@pytest.fixture(scope="module")
def chapter5_tables(trials):
    others = (sweeps.claim_groups(STUDIES["sweeps"].bind(DATA).load("trials"))
              | fall_regime.claim_groups(STUDIES["fall_regime"].bind(DATA).load("trials")))
    memo = STUDIES["chapter5"].bind(DATA).load("memo_wall_time")
    scan = STUDIES["chapter5"].bind(DATA).load("neighbourhood")
    any_gait = STUDIES["chapter5"].bind(DATA).load("any_gait")
    return chapter5.chapter5_tables(DATA / "grid", trials, scan, any_gait) | chapter5.analysis_tables(
        DATA / "grid", trials, others, memo, DATA / "fall_regime", STUDIES["chapter5"].bind(DATA).load("curves"))


def test_every_chapter_5_table_recomputes_from_the_committed_data(chapter5_tables):
    for name, table in chapter5_tables.items():
        assert_same_table(csv_text(table), (FIGURES / f"{name}.csv").read_text(), name)


@pytest.mark.parametrize("name", sorted(DERIVED))
def test_every_derived_table_recomputes_from_its_saved_data(name):
    table = recompute(DERIVED[name], FIGURES)
    assert_same_table(csv_text(table), (FIGURES / name).read_text(), f"{name} against what its data gives")


def test_every_committed_table_is_recomputed_by_a_test(chapter5_tables):
    tables = {name.removesuffix(".csv") for name in MANIFEST if name.endswith(".csv")}
    recomputed = {name.removesuffix(".csv") for name in DERIVED} | set(chapter5_tables)
    assert tables - recomputed == {"run_times"}  # wall times of the main job: a measurement, not derived


def test_the_manifest_and_the_artifacts_match_one_to_one():
    for name, entry in MANIFEST.items():
        assert (FIGURES / name).is_file(), f"manifest names a missing file: {name}"
        assert {"notebook", "parameters", "seeds", "commit", "seconds_since_start"} <= set(entry)
        assert entry["parameters"]["profile"] == "full"
    on_disk = {p.relative_to(FIGURES).as_posix() for p in FIGURES.rglob("*") if p.is_file()}
    # each store's cells are described by its config and runs files, its measurements by their keys file
    described = {name for name in on_disk if f"/{store.CELLS}/" in name or f"/{store.MEASUREMENTS}/" in name}
    # the next controller's stores, rerun under registry.NEXT_DATA, until they replace the studies' (issue 44)
    rerun = {name for name in on_disk if name.startswith(f"{registry.NEXT_DATA.relative_to(FIGURES).as_posix()}/")}
    assert on_disk - described - rerun - {"manifest.json"} == set(MANIFEST)


def test_every_store_belongs_to_a_registered_study_and_every_published_study_is_finished():
    """A study is published once a notebook reads it or figures/studies has its folder; one that is neither is being
    run elsewhere first (runs/README.md)."""
    assert registry.unowned_stores(DATA) == []
    for name, declared in STUDIES.items():
        study = declared.bind(DATA)
        if declared.notebooks or study.folder.exists():
            assert study.finished(), f"{name}: {study.status()['measurements']} (run {study.command()})"


def test_the_reruns_stores_resume_under_the_configs_and_rules_their_studies_make_now():
    """Issue 44's rerun (registry.NEXT_DATA, `--profile margin`): every store belongs to a study, was made by the
    config its study makes now (so it resumes) and recorded the digest of the rules that judge it now (so its
    verdicts were fixed before its runs). Making the next controller the defaults must keep all three."""
    assert registry.unowned_stores(registry.NEXT_DATA) == []
    for name, declared in STUDIES.items():
        study = declared.bind(registry.NEXT_DATA, "margin")
        assert set(study.rules_state().values()) <= {"fixed before its runs"}, (name, study.rules_state())
        for store_name, path in study.stores().items():
            made = store.store_key(store_config(path))
            assert all(store.store_key(part) == made for part in study.configs()[store_name]), (name, store_name)


def test_every_committed_measurement_reads_back_as_its_record():
    read = 0
    for declared in STUDIES.values():
        study = declared.bind(DATA)
        for measurement in declared.measurements:
            if study.status()["measurements"][measurement.name] == "up to date":
                assert isinstance(study.load(measurement.name), measurement.record), measurement.name
                read += 1
    assert read >= 30  # every published study's measurements


def test_the_saved_fresh_trials_are_what_the_simulator_gives_again(trials):
    """A sample of the saved re-scoring trials, simulated again from their saved seeds: bit for bit on the SIMD path
that made them, within the trial tolerance on another."""
    grid = load_grid(DATA / "grid")
    config = store_config(DATA / "grid")
    runs = sorted(trials.optimum_iteration)[::37][:3]
    rows = [grid[(grid.algorithm + "/" + grid.model + "/" + grid.seed.astype(str) == run)
                 & (grid.iteration == trials.optimum_iteration[run])].iloc[0] for run in runs]
    policies = np.repeat(np.array([row[list(FIELDS)].to_numpy(float) for row in rows]), 2, axis=0)
    seeds = np.array([seed for run in runs for seed in trials.trial_seeds[run][:2]])
    with ql.Simulator(config.simulator) as sim:
        again = sim.run(policies, seeds).speed_mm_s.reshape(-1, 2)
    for run, scores in zip(runs, again):
        assert replayed(scores.tolist(), trials.reevaluated[run][:2], "trials"), run
    curves = STUDIES["chapter5"].bind(DATA).load("curves")
    first = next(iter(curves.curves))  # the first cell's first point: the first seeds its stream drew
    seeds = fresh_seeds(np.random.default_rng(curves.seed), curves.trials)
    start = load_traces(DATA / "grid")[tuple(first.split("/")[:2]) + (int(first.split("/")[2]),)].policies[0]
    with ql.Simulator(config.simulator) as sim:
        assert replayed(sim.run(np.repeat([start], curves.trials, axis=0), seeds).speed_mm_s.tolist(),
                        curves.curves[first].scores[0], "curves")


def test_table_5_3_shows_the_cycle_rate_the_proxy_walked_between_the_thesis_cut_and_the_optimum(chapter5_tables):
    """Each Hill Climbing 1 optimum walks the proxy at a cycle rate cut by the thesis's third of its gain or, where
    that asks beyond the legs' reach, by less: the table's share of the gain kept lies between a third and all."""
    table = chapter5_tables["table5-3_transfer_to_proxy"].set_index("policy (simulated hardware proxy)")
    start = store_config(DATA / "grid").search.start[FIELDS.index("speed")]
    assert table.loc["initial", "cycle rate [Hz]"] == start
    optimized = table.iloc[1:]
    assert (optimized["speed gain kept"] >= 1 / 3 - 1e-12).all() and (optimized["speed gain kept"] <= 1).all()
    assert (optimized["cycle rate [Hz]"] > start).all()
    assert (optimized["thesis speed gain kept"] == 1 / 3).all()


def test_no_chapter_5_optimum_sits_at_a_bound_that_is_not_physical(trials):
    for run, limits in trials.limits.items():
        for field, sides in limits.items():
            for direction, stop in sides.items():
                bound = {"down": "lower", "up": "upper"}[direction]
                assert stop != "the box" or (field, bound) in BOUND_REASONS, f"{run} sits at the box's {bound} {field}"


def test_a_chapter_5_optimums_fresh_trial_with_two_feet_up_5_percent_of_its_time_is_one_the_crawl_limit_ended(trials):
    """The crawl limit ends a trial once two or more feet have been up for 5% of its scored duration, so a trial
    over 5% of the time it counted stopped early. The three runs with the most, simulated again from their saved
    seeds: every such trial ended early, and (on the SIMD path that made them) the shares are the saved ones."""
    grid = load_grid(DATA / "grid")
    config = store_config(DATA / "grid")
    worst = sorted(trials.two_feet_up, key=lambda run: -max(trials.two_feet_up[run]))[:3]
    assert max(trials.two_feet_up[worst[0]]) >= 0.05  # what this test is about is there
    rows = [grid[(grid.algorithm + "/" + grid.model + "/" + grid.seed.astype(str) == run)
                 & (grid.iteration == trials.optimum_iteration[run])].iloc[0] for run in worst]
    with ql.Simulator(config.simulator) as sim:
        for run, row in zip(worst, rows):
            seeds = np.array(trials.trial_seeds[run])
            out = sim.run(np.repeat(row[list(FIELDS)].to_numpy(float)[None], len(seeds), axis=0), seeds)
            if REPLAYS_BIT_FOR_BIT:
                assert out.airborne_fraction.tolist() == trials.two_feet_up[run], run
            over = out.airborne_fraction >= 0.05
            assert over.any() and out.cut_short[over].all(), run


def test_the_readme_tables_are_the_committed_ones():
    text = (ROOT / "README.md").read_text()
    assert "<!-- made: reproduction -->" in text
    assert readme.refresh(text) == text, "README.md differs from figures/: run python -m quadlearn.reporting.readme"


def test_the_current_code_reproduces_the_committed_store(tmp_path):
    """Bit for bit on the SIMD path that made it. On another, the first iteration (its perturbations are drawn from
    the seed before any score) within the trial tolerance: the held policies part where two scores swap."""
    config = override(store_config(DATA / "grid"), {"search.iterations": 2})
    open_store(tmp_path, config)
    for cell in [("HC1", "deterministic", 0), ("PG2", "nondeterministic", 1)]:
        again = run_cell(tmp_path, config, cell)
        stored = load_traces(DATA / "grid", iterations=2)[cell]
        if REPLAYS_BIT_FOR_BIT:
            assert again.policies == stored.policies and again.scores == stored.scores
            assert again.perturbation_scores == stored.perturbation_scores
        else:
            assert again.policies[0] == stored.policies[0]
            assert close_trials(again.scores[:1] + again.perturbation_scores[1],
                                stored.scores[:1] + stored.perturbation_scores[1])


def test_status_names_every_store_under_the_data_folder():
    named = set(registry.status_table(DATA).store)
    on_disk = {path.parent.relative_to(DATA).as_posix() for path in DATA.rglob(store.CONFIG_FILE)}
    assert on_disk - named == set()
