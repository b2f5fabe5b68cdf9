"""A counter added to stigmergy.counters flows into records, metrics, spec names and
tables with no other edit: checked in a fresh interpreter whose COUNTER_SPECS holds
one more counter before anything downstream is imported."""

import json
import subprocess
import sys
import textwrap

import experiments.episodes.episode as episode
import experiments.studies.spec as spec
from stigmergy.counters import COUNTERS

EXTENDED = textwrap.dedent(
    """
    import json
    import stigmergy.counters as counters

    extra = counters.CounterSpec("recharges", "visits to a charger")
    counters.COUNTER_SPECS = (*counters.COUNTER_SPECS, extra)
    counters.COUNTERS = (*counters.COUNTERS, extra.name)
    counters.N_COUNTERS = len(counters.COUNTERS)

    from experiments.analysis import tables

    from experiments.reports import plots, report

    from experiments.studies import spec
    from experiments.episodes.episode import METRICS, EpisodeRecord, EpisodeTally, RobotRecord

    tally = EpisodeTally(["robot_0"])
    tally.count_step({"robot_0": dict.fromkeys(counters.COUNTERS, 0) | {"recharges": 3}})
    robots = tally.robot_records([{"policy": "random"}])
    record = EpisodeRecord(
        key="k", config={}, team=({"policy": "random"},), seed=0, completed=False,
        truncated=True, steps=1, n_targets=1, deliveries=(), robots=robots,
    )
    again = EpisodeRecord.from_dict(json.loads(json.dumps(record.to_dict())))
    print(json.dumps({
        "metrics": list(METRICS),
        "spec_metrics": list(spec.METRICS),
        "figures": record.metrics(),
        "robot_attribute": robots[0].recharges,
        "round_trip": again == record,
        "stored_keys": list(record.to_dict()["robots"][0]),
        "title": plots.METRIC_TITLES["recharges"],
    }))
    """
)


def test_a_new_counter_reaches_records_metrics_spec_names_and_titles():
    done = subprocess.run(
        [sys.executable, "-c", EXTENDED], capture_output=True, text=True, check=True
    )
    seen = json.loads(done.stdout)
    assert seen["metrics"][-1] == "recharges" and seen["spec_metrics"] == seen["metrics"]
    assert seen["figures"]["recharges"] == 3.0
    assert seen["robot_attribute"] == 3 and seen["round_trip"]
    assert "recharges" in seen["stored_keys"]
    assert seen["title"] == "visits to a charger (team total)"


def test_the_metric_names_are_the_episode_figures_then_every_counter():
    assert spec.METRICS is episode.METRICS
    assert episode.METRICS[-len(COUNTERS) :] == COUNTERS
    assert set(episode.DELIVERY_COUNTERS.values()) <= set(COUNTERS)
