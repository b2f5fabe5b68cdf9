"""``[invariant]``: a control the swept fields cannot change runs once per seed, and the
gain across the grid is analysed in words."""

import pytest

from experiments import run_episode
from experiments.analysis.tables import load
from experiments.reports.gain import gain_analyses, gain_text, invariant_text
from experiments.studies.execute import run_study
from experiments.studies.spec import build_study
from experiments.studies.store import ResultStore

SMALL = {"width": 16, "height": 16, "n_type_a": 3, "n_type_b": 1, "n_obstacles": 1,
         "goal_length": 3, "n_robots": 3, "max_cycles": 1500}  # fmt: skip


def sweep(**changes) -> dict:
    table = {
        "name": "held",
        "root_seed": 3,
        "replicates": 4,
        "team": "pheromone_matched",
        "world": dict(SMALL),
        "grid": {
            "policy": ["pheromone_matched", "pheromone_matched_off"],
            "evaporation_rate": [0.0, 0.05],
            "diffusion_rate": [0.0, 0.2],
        },
        "compare": [{"policy": "pheromone_matched", "against": "pheromone_matched_off"}],
        "invariant": {"policy": "pheromone_matched_off",
                      "fields": ["evaporation_rate", "diffusion_rate"]},
    }  # fmt: skip
    return table | changes


def test_the_control_keeps_the_world_value_and_runs_once_per_seed():
    study = build_study(sweep())
    held = [p for p in study.points if p.coords["policy"] == "pheromone_matched_off"]
    swept = [p for p in study.points if p.coords["policy"] == "pheromone_matched"]
    assert {p.config["evaporation_rate"] for p in held} == {default_evaporation()}
    assert {p.config["evaporation_rate"] for p in swept} == {0.0, 0.05}
    assert len({t.key for t in study.trials()}) == 4 * 4 + 4  # four cells, one control


def default_evaporation() -> float:
    from stigmergy import ForagingConfig

    return ForagingConfig().evaporation_rate


def test_without_invariant_the_control_runs_in_every_cell_and_the_study_id_is_unchanged():
    plain = sweep()
    del plain["invariant"]
    study = build_study(plain)
    assert len({t.key for t in study.trials()}) == 8 * 4
    assert "invariant" not in study.to_dict()


def test_the_pheromone_physics_cannot_change_an_episode_of_the_robot_reading_none():
    base = dict(SMALL, evaporation_rate=0.0, diffusion_rate=0.0)
    other = dict(SMALL, evaporation_rate=0.05, diffusion_rate=0.2)
    first = run_episode(base, "pheromone_matched_off", seed=5)
    second = run_episode(other, "pheromone_matched_off", seed=5)
    assert (first.steps, first.deliveries) == (second.steps, second.deliveries)
    assert [r.to_dict() for r in first.robots] == [r.to_dict() for r in second.robots]
    reading = run_episode(other, "pheromone_matched", seed=5)
    assert (reading.steps, reading.deliveries) != (first.steps, first.deliveries)


@pytest.mark.parametrize(
    ("invariant", "message"),
    [
        ({"layout": "x", "fields": ["evaporation_rate"]}, "give one swept dimension"),
        ({"policy": "reactive", "fields": ["evaporation_rate"]}, "not one of the swept policy"),
        ({"policy": "pheromone_matched_off", "fields": ["width"]}, "'width' is not a swept"),
        ({"policy": "pheromone_matched_off", "fields": []}, "non-empty list"),
        ({"policy": "pheromone_matched_off", "fields": ["policy"]}, "'policy' is not a swept"),
        ("policy", "must be a table"),
    ],
)
def test_a_bad_invariant_is_one_line_naming_it(invariant, message):
    with pytest.raises(ValueError, match=message) as error:
        build_study(sweep(invariant=invariant), source="s.toml")
    assert str(error.value).startswith("s.toml: [invariant]") and "\n" not in str(error.value)


def test_the_report_says_whether_the_gain_depends_on_each_swept_field(tmp_path):
    study = build_study(sweep())
    with ResultStore(tmp_path) as store:
        run_study(study, store, workers=1, progress=False)
    results = load(tmp_path)
    ((comparison, analysis, pairs),) = gain_analyses(results)
    assert len(pairs) == 4 * 4
    assert analysis.factors == ("evaporation_rate", "diffusion_rate")
    assert analysis.n == 4 * 4 and analysis.blocked
    text = gain_text(results)
    for term in ("evaporation_rate (F(1,", "diffusion_rate (F(1,",
                 "the interaction evaporation_rate × diffusion_rate"):  # fmt: skip
        assert term in text
    assert text.count("depend") == 3
    said = invariant_text(results)
    assert "its 4 cells share 4 episodes (one per seed)" in said


def test_the_gain_is_drawn_against_the_swept_field_of_most_levels(tmp_path):
    from experiments.reports.gain import gain_figures

    study = build_study(sweep(grid={
        "policy": ["pheromone_matched", "pheromone_matched_off"],
        "evaporation_rate": [0.0, 0.01, 0.05], "diffusion_rate": [0.0, 0.2],
    }))  # fmt: skip
    with ResultStore(tmp_path / "store") as store:
        run_study(study, store, workers=1, progress=False)
    (path,) = gain_figures(load(tmp_path / "store"), tmp_path)
    name = "gain_policy-pheromone_matched-vs-pheromone_matched_off_evaporation_rate.png"
    assert path.name == name
    assert path.stat().st_size > 10_000


def test_two_comparisons_of_one_policy_keep_their_own_rows_and_figures(tmp_path):
    from experiments.analysis.tables import declared_table
    from experiments.reports.gain import comparison_rows, gain_figures

    table = sweep(
        grid={"policy": ["pheromone_matched", "pheromone_matched_off", "memory_only"],
              "evaporation_rate": [0.0, 0.01, 0.05]},
        compare=[{"policy": "pheromone_matched", "against": "pheromone_matched_off"},
                 {"policy": "pheromone_matched", "against": "memory_only"}],
        invariant={"policy": "pheromone_matched_off", "fields": ["evaporation_rate"]},
    )  # fmt: skip
    study = build_study(table)
    with ResultStore(tmp_path / "store") as store:
        run_study(study, store, workers=1, progress=False)
    results = load(tmp_path / "store")
    labels = {p.label: p for p in study.points}
    declared = declared_table(results)
    for comparison in study.comparisons:
        rows = comparison_rows(declared, comparison, labels)
        assert len(rows) == 3
        assert {labels[b].coords["policy"] for b in rows["baseline"]} == {comparison.against}
    paths = gain_figures(results, tmp_path)
    assert len({p.name for p in paths}) == 2
