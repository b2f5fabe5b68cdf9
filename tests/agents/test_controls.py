"""The controls: built-in names for a policy that lacks one mechanism, and what each lacks."""

from __future__ import annotations

import pytest

import agents
from agents.reactive import ReactivePolicy
from agents.stigmergic import StigmergicPolicy
from stigmergy.fixtures import world_from_ascii

from .conftest import compiled, run
from .test_stigmergic import AHEAD, CLUSTER_WORLD, covered_ahead, sense, stigmergic


def _values(spec) -> dict:
    """The checked parameters of the robot ``agents.make(spec)`` builds."""
    return compiled(agents.make(spec)).values


def test_every_control_is_its_policy_with_one_switch_off():
    memory = compiled(agents.make("memory_only"))
    assert type(memory) is ReactivePolicy and memory.values["restart_sweep"] is False
    assert _values("no_pheromone")["sense_pheromone"] is False
    assert _values("no_own_trail")["avoid_own"] is False
    assert _values("no_return_trail")["follow_trail"] is False
    assert _values("no_avoidance")["avoid_others"] is False
    assert _values("no_recruitment")["recruit"] is False
    for name in (
        "no_pheromone",
        "no_own_trail",
        "no_return_trail",
        "no_avoidance",
        "no_recruitment",
    ):
        assert type(compiled(agents.make(name))) is StigmergicPolicy
        assert agents.resolve(name) is StigmergicPolicy
    # Parameters given with a control's name add to its preset.
    tuned = _values({"policy": "no_avoidance", "travel_level": 0})
    assert (tuned["avoid_others"], tuned["travel_level"]) == (False, 0)
    # Each control differs from stigmergic in its preset's switches alone (one, but for
    # no_coverage, whose one mechanism, coverage reading, has a switch per field).
    full = _values("stigmergic")
    for name, (base, preset, _) in agents.CONTROLS.items():
        if base == "stigmergic":
            control = _values(name)
            changed = {k for k in full if control[k] != full[k]}
            assert changed == set(preset) and len(changed) == (2 if name == "no_coverage" else 1)


def test_switches_are_validated_with_their_names():
    with pytest.raises(ValueError, match="sense_pheromone=1"):
        StigmergicPolicy(sense_pheromone=1)
    for name in ("avoid_own", "avoid_others", "shared_lanes", "follow_trail", "recruit"):
        with pytest.raises(ValueError, match=f"^{name}='yes': must be true or false$"):
            StigmergicPolicy(**{name: "yes"})
    for name, bad in (
        ("covered_run", 0),
        ("recruit_cooldown", -1),
        ("recruit_distance", 1.5),
        ("recruit_threshold", -0.1),
        ("avoid_threshold", "high"),
    ):
        with pytest.raises(ValueError, match=f"^{name}=") as error:
            StigmergicPolicy(**{name: bad})
        assert "\n" not in str(error.value)
    with pytest.raises(ValueError, match="unknown policy 'memory'.*memory_only"):
        agents.make("memory")


def _covered(**params) -> bool:
    policy = stigmergic(**params)
    return covered_ahead(policy, sense(policy, others=AHEAD, own=AHEAD))


def test_without_avoidance_or_pheromone_a_marked_lane_is_not_left():
    assert _covered(avoid_threshold=0.5, covered_run=1)
    assert _covered(avoid_threshold=0.5, covered_run=1, avoid_others=False)
    assert _covered(avoid_threshold=0.5, covered_run=1, avoid_own=False)
    assert not _covered(avoid_threshold=0.5, covered_run=1, avoid_own=False, avoid_others=False)
    assert not _covered(avoid_threshold=0.5, covered_run=1, sense_pheromone=False)


def _behaviours(policy: str) -> tuple[set[str], int]:
    """The behaviour labels one robot showed on the cluster world, and its deliveries."""
    config, world = world_from_ascii(CLUSTER_WORLD)
    labels: set[str] = set()

    def watch(episode, _):
        labels.add(episode.policies["robot_0"].behaviour)

    episode = run(policy, config=config, world=world, max_steps=1500, on_step=watch)
    return labels, episode.total("deliveries_a")


@pytest.mark.parametrize("control", ["no_return_trail", "no_pheromone"])
def test_without_the_return_trail_the_robot_never_follows_it(control):
    assert "follow trail" in _behaviours("stigmergic")[0]
    labels, delivered = _behaviours(control)
    assert "follow trail" not in labels and delivered >= 1
