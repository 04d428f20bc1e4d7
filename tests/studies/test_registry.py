"""The registry of studies and the command line on tiny data folders: bad input, status, unfinished studies."""

import ast
import dataclasses
import re
import sys
from pathlib import Path

import pytest

from quadlearn import studies
from quadlearn.__main__ import main
from quadlearn.analysis import registry
from quadlearn.experiments.config import base_config, default_config, override
from quadlearn.experiments.store import log_run, open_store
from quadlearn.notebook_runner import check_studies
from quadlearn.reporting.decisions import rules_digest
from quadlearn.simulation.terrain import Terrain
from quadlearn.studies import STUDIES, Unfinished


def layout_faults(folder: Path) -> list[str]:
    """Return what breaks the studies' layout in `folder`: a module that does not register exactly one study named as
    itself, or that imports another study module."""
    faults = []
    for path in sorted(folder.glob("*.py")):
        if path.name == "__init__.py":
            continue
        source = path.read_text()
        names = re.findall(r'register\(Study\(\s*(?:name=)?"(\w+)"', source)
        if names != [path.stem]:
            faults.append(f"{path.name} registers {names}, not one study named {path.stem!r}")
        imported = set()
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, ast.Import):
                imported |= {alias.name for alias in node.names}
            elif isinstance(node, ast.ImportFrom):  # a relative import is one of this package's
                imported.add(f"quadlearn.studies.{node.module or ''}" if node.level else node.module or "")
        if any(module.startswith("quadlearn.studies") for module in imported):
            faults.append(f"{path.name} imports a study module")
    return faults


def test_every_module_of_the_studies_layer_registers_one_study_named_as_itself_and_imports_no_other():
    folder = Path(studies.__file__).parent
    assert layout_faults(folder) == []
    imported = {name.rsplit(".", 1)[-1] for name in sys.modules if name.startswith("quadlearn.studies.")}
    assert sorted(path.stem for path in folder.glob("*.py") if path.stem != "__init__") == sorted(STUDIES)
    assert set(STUDIES) <= imported


def test_a_module_of_the_studies_layer_that_registers_no_study_or_imports_another_fails_the_layout(tmp_path):
    (tmp_path / "helpers.py").write_text("def shared():\n    return 1\n")
    (tmp_path / "mine.py").write_text('from quadlearn.studies.chapter5 import CHAPTER5\nregister(Study("mine"))\n')
    (tmp_path / "two.py").write_text('register(Study("two"))\nregister(Study("three"))\n')
    (tmp_path / "yours.py").write_text('import quadlearn.studies.chapter5\nregister(Study("yours"))\n')
    (tmp_path / "ours.py").write_text('from .chapter5 import CHAPTER5\nregister(Study("ours"))\n')
    assert layout_faults(tmp_path) == ["helpers.py registers [], not one study named 'helpers'",
                                       "mine.py imports a study module", "ours.py imports a study module",
                                       "two.py registers ['two', 'three'], not one study named 'two'",
                                       "yours.py imports a study module"]


def test_a_measurement_reaches_only_the_studies_its_reads_name_and_loads_only_what_its_uses_name(tmp_path):
    chapter5 = STUDIES["chapter5"].bind(tmp_path, "quick")
    measuring = dataclasses.replace(chapter5, measuring=chapter5.study.measurement("any_gait"))
    with pytest.raises(ValueError, match=r"measurement 'any_gait' of study 'chapter5' reads study 'learners', which "
                                         r"its reads \[\] do not name"):
        measuring.other("learners")
    with pytest.raises(ValueError, match=r"loads its study's measurement 'curves', which its uses \['trials'\] do "
                                         r"not name"):
        measuring.load("curves")
    with pytest.raises(Unfinished):
        measuring.load("trials")  # declared: it reads as any load does
    controller = STUDIES["controller"].bind(tmp_path, "quick")
    sway = dataclasses.replace(controller, measuring=controller.study.measurement("sway"))
    assert sway.other("chapter5").study.name == "chapter5"


def test_run_of_an_unknown_study_names_the_known_ones_and_exits_2(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["run", "chapter6"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert "unknown study 'chapter6'" in err and all(name in err for name in STUDIES)


def test_status_lists_a_store_that_belongs_to_no_study(tmp_path, capsys):
    open_store(tmp_path / "stray", default_config())
    main(["status", "--data", str(tmp_path)])
    out = capsys.readouterr().out
    assert "belongs to no study" in out and "stray" in out
    assert registry.unowned_stores(tmp_path) == [tmp_path / "stray"]
    open_store(tmp_path / "robot_budget" / "from_simulation", default_config())  # a measurement's store, in its folder
    assert registry.unowned_stores(tmp_path) == [tmp_path / "stray"]


def test_report_of_an_unfinished_study_names_the_missing_cells_and_the_command(tmp_path):
    with pytest.raises(Unfinished) as error:
        check_studies(["05_results"], tmp_path)
    message = str(error.value)
    assert "chapter5: 160 missing cells" in message and "HC1/deterministic/0" in message  # its 20 seeds
    assert f"python -m quadlearn run chapter5 --data {tmp_path}" in message


def test_a_missing_measurement_is_refused_with_the_command_that_makes_it(tmp_path):
    with pytest.raises(Unfinished, match="measurement 'trials' is missing; make it with: python -m quadlearn run"):
        STUDIES["sweeps"].bind(tmp_path).load("trials")
    with pytest.raises(ValueError, match="has no measurement 'nothing'"):
        STUDIES["sweeps"].bind(tmp_path).load("nothing")


def test_a_users_overrides_win_over_the_profiles_and_a_grown_store_makes_its_measurements_stale(tmp_path):
    study = STUDIES["chapter5"]
    small = {"grid.learners": ["HC1"], "grid.models": ["deterministic"], "simulator.duration": 0.5}
    study.bind(tmp_path, "quick", small).run(progress=False, measure=False)
    study.bind(tmp_path, "quick", small).measure(names=["curves"], progress=False)
    assert study.bind(tmp_path, "quick", small).status()["measurements"]["curves"] == "up to date"
    longer = small | {"search.iterations": 3}  # the quick profile's is 2: the override wins
    configs = study.configs(registry.base_config("quick", longer), "quick")[""]
    assert configs[0].search.iterations == 3 and configs[0].simulator.duration == 0.5
    study.bind(tmp_path, "quick", longer).run(progress=False, measure=False)
    assert study.bind(tmp_path, "quick", longer).status()["measurements"]["curves"] == "stale"
    assert study.bind(tmp_path, "quick", longer).status()["stores"][""]["finished"] == [("HC1", "deterministic", 0)]


def test_a_users_override_of_a_setting_a_study_sets_itself_is_refused_and_the_user_still_chooses_its_cells():
    from quadlearn.analysis.rough_ground import TROT_SETTINGS

    mine = {"simulator.noise": 0.04, "grid.seeds": [3]}
    config = registry.base_config("full", mine)
    trot, crawl = registry.in_profile([override(config, TROT_SETTINGS), config], config, "full", mine)
    assert trot.simulator.crawl_limit is None and crawl.simulator.crawl_limit == config.simulator.crawl_limit
    assert trot.simulator.noise == crawl.simulator.noise == 0.04 and trot.grid.seeds == crawl.grid.seeds == (3,)
    fall = registry.in_profile([override(config, {"grid.seeds": [0, 1]})], config, "full", mine)[0]
    assert fall.grid.seeds == (3,)  # a user's restriction of the cells wins over the study's
    limited = mine | {"simulator.crawl_limit": 0.08}
    config = registry.base_config("full", limited)
    with pytest.raises(ValueError, match=r"the trot sets simulator.crawl_limit = None itself; the override of it is "
                                         r"refused"):
        registry.in_profile([override(config, TROT_SETTINGS), config], config, "full", limited, "the trot")
    with pytest.raises(ValueError, match="study 'terrain', store 'trot_on_flat' sets simulator.crawl_limit = None"):
        STUDIES["terrain"].bind(registry.DATA, "full", {"simulator.crawl_limit": 0.08}).configs()
    whole = {"simulator.terrain": Terrain("step")}  # a whole component covers the settings in it
    with pytest.raises(ValueError, match=r"store 'crawl_on_bumps' sets simulator\.terrain\.\w+ = "):
        STUDIES["terrain"].bind(registry.DATA, "full", whole).configs()


def test_a_bound_studys_config_is_one_resolution_of_its_own_settings_the_profile_and_the_users_overrides(monkeypatch):
    own = STUDIES["chapter5"].settings
    assert own  # chapter 5 sets its seeds
    user = {"grid.seeds": [4, 5], "simulator.noise": 0.05}
    calls = []
    monkeypatch.setattr(registry, "base_config", lambda *arguments: calls.append(arguments) or base_config(*arguments))
    bound = STUDIES["chapter5"].bind(registry.DATA, "quick", user)
    assert calls == [("quick", user, own)]  # resolved once, when bound
    once = override(override(override(default_config(), own), registry.PROFILES["quick"].settings), user)
    assert bound.config == once and bound.config.grid.seeds == (4, 5)  # the user's override of its own setting wins
    assert bound.config.simulator.duration == registry.PROFILES["quick"].settings["simulator.duration"]
    assert {part.grid.seeds for parts in bound.configs().values() for part in parts} == {(4, 5)}
    assert STUDIES["chapter5"].bind(registry.DATA).config.grid.seeds == tuple(own["grid.seeds"])


def test_a_study_without_a_grid_is_listed_by_status_and_its_measurement_goes_stale_with_the_settings(tmp_path, capsys):
    study = STUDIES["controller"]
    study.bind(tmp_path, "quick", {"simulator.duration": 0.5}).measure(names=["initial_gait"], progress=False)
    data = study.bind(tmp_path, "quick", {"simulator.duration": 0.5}).load("initial_gait")
    assert len(data.speed_mm_s) == 4 and not any(data.fell)
    assert study.bind(tmp_path, "quick", {"simulator.duration": 0.6}).status()["measurements"]["initial_gait"] == "stale"
    main(["status", "--data", str(tmp_path)])
    row = next(line for line in capsys.readouterr().out.splitlines() if line.startswith("| controller"))
    assert "(no grid)" in row and "epsilon_probes (missing)" in row


def test_the_fall_regimes_narrow_start_is_lowered_only_as_far_as_the_space_needs():
    from quadlearn.analysis import fall_regime

    earlier = registry.base_config("full", {"simulator.control_limit": 0.0, "simulator.gait.sway": 0.15,
                                            "simulator.gait.sway_lead": 0.125, "simulator.gait.neutral_reach": 0.3})
    assert fall_regime.narrow_start(earlier) == list(fall_regime.NARROW_START)  # reachable as it is
    derived = registry.base_config("full", {"simulator.control_limit": None, "simulator.gait.sway": None,
                                            "simulator.gait.sway_lead": None, "simulator.gait.neutral_reach": None})
    lowered = fall_regime.narrow_start(derived)
    assert lowered[0] < fall_regime.NARROW_START[0] and lowered[1:] == list(fall_regime.NARROW_START[1:])


def test_the_trots_grids_start_with_the_shoulder_raised_only_where_the_space_needs_it():
    from quadlearn.analysis.space import reachable_start

    hand_set = registry.base_config("full", {"simulator.control_limit": None, "simulator.gait.neutral_reach": 0.3})
    derived = registry.base_config("full", {"simulator.control_limit": None, "simulator.gait.sway": None,
                                            "simulator.gait.sway_lead": None, "simulator.gait.neutral_reach": None})
    for config, raised in ((hand_set, 0.0), (derived, 0.01)):  # the trot reaches the start at the hand-set point
        starts = {name: parts[0].search.start for name, parts in STUDIES["terrain"].configs(config).items()}
        assert starts["crawl_on_bumps"] == config.search.start
        trot = starts["trot_on_flat"]
        assert trot[0] == pytest.approx(config.search.start[0] + raised) and trot[1:] == config.search.start[1:]
        assert starts["trot_on_bumps"] == trot
    trot = STUDIES["terrain"].configs(derived)["trot_on_flat"][0]
    assert trot.simulator.gait.neutral_reach is None  # the config's own gait settings stay under the trot's
    with pytest.raises(ValueError, match="no shoulder height"):
        reachable_start(trot.simulator, (0.63, 1.0, 0.15, 0.11, 0.40, 0.3))  # a stride no shoulder height reaches


def test_run_measure_makes_only_the_named_measurements_and_refuses_an_unknown_one(tmp_path, capsys):
    flags = ["--data", str(tmp_path), "--no-progress", "--grid.learners", "HC1",
             "--grid.models", "deterministic", "--simulator.duration", "0.5"]
    with pytest.raises(SystemExit):
        main(["--profile", "quick", "run", "chapter5", "--measure", "tials", *flags])
    assert "no measurement 'tials'" in capsys.readouterr().err and not (tmp_path / "grid").exists()
    main(["--profile", "quick", "run", "chapter5", "--measure", "trials", *flags])
    small = {"grid.learners": ["HC1"], "grid.models": ["deterministic"], "simulator.duration": 0.5}
    made = STUDIES["chapter5"].bind(tmp_path, "quick", small).status()["measurements"]
    assert made == {"trials": "up to date", "any_gait": "missing", "curves": "missing", "neighbourhood": "missing",
                    "memo_wall_time": "missing"}


@dataclasses.dataclass(frozen=True)
class _Scores:
    scores: list[float]


def test_a_measurement_whose_parameters_are_not_its_computes_is_refused_when_declared(monkeypatch):
    def compute(study, trials: int, seed: int) -> _Scores:
        return _Scores([])

    def untyped(study, trials: int, seed: int) -> dict:
        return {}

    assert registry.Measurement("fine", compute, {"trials": 8, "seed": 0}).record is _Scores
    with pytest.raises(ValueError, match="untyped must be annotated to return a dataclass"):
        registry.Measurement("untyped", untyped, {"trials": 8, "seed": 0})
    with pytest.raises(ValueError, match=r"parameters \['seed', 'trails'\] are not those of compute"):
        registry.Measurement("typo", compute, {"trails": 8, "seed": 0})
    fine = registry.Measurement("fine", compute, {"trials": 8, "seed": 0})
    quick = dataclasses.replace(registry.PROFILES["quick"], measurements={"toy/fine": {"iterations": 2}})
    monkeypatch.setitem(registry.PROFILES, "quick", quick)
    with pytest.raises(ValueError, match="toy/fine: the quick profile changes 'iterations'"):
        registry.Study("toy", "a toy", "toy", lambda config: {}, (fine,))
    monkeypatch.setitem(registry.PROFILES, "quick", dataclasses.replace(quick, measurements={"toy/fine": {"trials": 2.5}}))
    with pytest.raises(ValueError, match="the quick profile's trials = 2.5 is not of the full profile's kind"):
        registry.Study("toy", "a toy", "toy", lambda config: {}, (fine,))
    monkeypatch.setitem(registry.PROFILES, "quick", dataclasses.replace(quick, measurements={"toy/fine": {"trials": 2}}))
    assert fine.settings("quick", "toy") == {"trials": 2, "seed": 0} and fine.settings("full", "toy") == {"trials": 8,
                                                                                                          "seed": 0}
    with pytest.raises(ValueError, match="profile must be one of"):
        fine.settings("medium", "toy")


def test_every_profiles_changes_name_a_registered_measurement_or_notebook():
    from quadlearn.notebook_runner import notebook_paths

    measurements = {f"{name}/{m.name}" for name, study in STUDIES.items() for m in study.measurements}
    notebooks = {path.stem for path in notebook_paths()}
    for profile in registry.PROFILES.values():
        assert set(profile.measurements) <= measurements and set(profile.notebooks) <= notebooks


def test_a_store_records_the_rules_that_judge_it_when_its_runs_begin_and_a_rule_changed_after_shows(tmp_path,
                                                                                                     monkeypatch):
    import dataclasses

    study = STUDIES["chapter5"]
    small = {"grid.learners": ["HC1"], "grid.models": ["deterministic"], "simulator.duration": 0.5}
    open_store(tmp_path / "learners", default_config())  # a store begun before runs recorded their rules
    assert STUDIES["learners"].bind(tmp_path).rules_state() == {"": "not recorded"}
    study.bind(tmp_path, "quick", small).run(progress=False, measure=False)
    assert study.bind(tmp_path, "quick", small).rules_state() == {"": "fixed before its runs"}
    looser = dataclasses.replace(study.rules[0], margin_share=0.5)  # a margin moved after the runs began
    changed = dataclasses.replace(study, rules=(looser, *study.rules[1:]))
    monkeypatch.setitem(registry._REGISTRY, "chapter5", changed)
    assert changed.bind(tmp_path, "quick", small).rules_state() == {"": "changed after its runs began"}
    # A rule of another study that compares chapter 5's runs judges them too.
    sweeps = dataclasses.replace(STUDIES["sweeps"], rules=(study.rules[0],))
    monkeypatch.setitem(registry._REGISTRY, "chapter5", study)
    monkeypatch.setitem(registry._REGISTRY, "sweeps", sweeps)
    assert study.bind(tmp_path, "quick", small).rules_state() == {"": "changed after its runs began"}


def test_a_definition_or_a_rule_changed_after_a_stores_runs_began_under_a_profile_shows(tmp_path, monkeypatch):
    """The rules and definitions a profile judges a study by (`Study.under`) are recorded when its runs begin; the
    optimum's definition, a scoring rule or a rule changed afterwards shows."""
    study = STUDIES["chapter5"]
    rules, definitions = study.under["margin"]
    assert {d.name for d in definitions} >= {"score", "crawl", "fall", "optimum"}
    assert registry.rules_judging("chapter5", "margin") != registry.rules_judging("chapter5")
    open_store(tmp_path / "grid", default_config())
    log_run(tmp_path / "grid", {"rules": rules_digest(registry.rules_judging("chapter5", "margin"))})
    assert study.bind(tmp_path, "margin").rules_state() == {"": "fixed before its runs"}
    assert study.bind(tmp_path).rules_state() == {"": "changed after its runs began"}  # not the full profile's
    for changed in ((rules, (*definitions[:-1], dataclasses.replace(definitions[-1], text="the last iteration's"))),
                    (rules, tuple(dataclasses.replace(d, values=(("AIR_GAP", 0.03),)) if d.name == "crawl" else d
                                  for d in definitions)),
                    (rules[1:], definitions)):
        monkeypatch.setitem(registry._REGISTRY, "chapter5", dataclasses.replace(study, under={"margin": changed}))
        assert registry._REGISTRY["chapter5"].bind(tmp_path, "margin").rules_state() == {
            "": "changed after its runs began"}


def test_a_profiles_defaults_lose_to_a_studys_own_settings_and_a_grids():
    """The margin profile changes the defaults: a study's own settings and a grid's own (the fall probe's weak
    servos, the terrain-aware study's crawl with no lag made up, a trot's whole trials) win over them."""
    margin = registry.PROFILES["margin"].defaults
    bound = STUDIES["terrain_aware"].bind(registry.DATA, "margin")
    assert bound.config.simulator.robot.servo_kp == margin["simulator.robot.servo_kp"]
    parts = {name: parts[0] for name, parts in bound.configs().items()}
    assert parts["blind_crawl_on_a_step_no_lag_made_up"].simulator.gait.sway_lag == 0.0
    assert parts["terrain_aware_crawl_on_a_step"].simulator.gait.sway_lag == margin["simulator.gait.sway_lag"]
    assert parts["trot_in_the_fall_regime"].simulator.crawl_limit is None
    assert STUDIES["chapter5"].bind(registry.DATA, "margin").config.grid.seeds == tuple(
        STUDIES["chapter5"].settings["grid.seeds"])


def test_every_store_that_recorded_its_rules_is_judged_by_the_rules_it_recorded():
    for name, study in STUDIES.items():
        states = study.bind(registry.DATA).rules_state()
        assert "changed after its runs began" not in states.values(), (name, states)


def test_the_profile_given_once_before_any_command_is_the_one_it_runs(monkeypatch):
    from quadlearn import notebook_runner

    seen = []
    monkeypatch.setattr(notebook_runner, "main", lambda names, profile: seen.append((names, profile)))
    main(["--profile", "quick", "report", "01_introduction"])
    main(["report"])
    main(["--profile", "quick"])
    assert seen == [(["01_introduction"], "quick"), ([], "full"), ([], "quick")]
    with pytest.raises(SystemExit):
        main(["report", "--profile", "quick"])  # one place for it: before the command


def test_a_measurement_loads_a_declared_measurement_whose_own_reads_are_not_its_own(tmp_path):
    budget = STUDIES["robot_budget"].bind(tmp_path, "quick")
    measuring = dataclasses.replace(budget, measuring=budget.study.measurement("budgets"))  # reads no study
    with pytest.raises(Unfinished, match="measurement 'fine_tuning' is missing"):
        measuring.load("fine_tuning")  # whose key holds chapter 5's stores: read as its key says, not refused


def test_the_next_controllers_start_is_reachable_inside_its_box_and_its_trials_keep_the_crawl():
    import numpy as np

    import quadlearn as ql

    config = base_config("margin")
    start = np.array(config.search.start)
    assert (np.array(config.search.lower) <= start).all() and (start <= np.array(config.search.upper)).all()
    with ql.Simulator(override(config, {"simulator.duration": 3.0}).simulator) as sim:
        assert sim.demands(start[None]).reachable[0]
        out = sim.run(np.repeat(start[None], 4, axis=0), [0, 1, 2, 3])
    assert out.crawled.all() and not out.cut_short.any()
