"""The compiled stigmergic robot (:class:`agents.compiled_stigmergic.StigmergicBatch`)
makes the Python stigmergic robot's decisions, and those of every control built on it:
whole seeded episodes are driven by the Python policies, their pheromone deposits
included, while the compiled one decides on the same observations; every step's action
(deposit level included) and behaviour label of every robot must agree, as must the
random draws."""

from __future__ import annotations

from collections import Counter

import pytest
from compiled_twins import Comparison, compare

import agents
import stigmergy
from agents import CONTROLS
from agents.compiled_reactive import ReactiveBatch
from agents.compiled_stigmergic import StigmergicBatch
from agents.odometry import STAY
from agents.stigmergic import StigmergicPolicy
from experiments.seeds import policy_rng
from stigmergy.config import ForagingConfig
from stigmergy.knowledge import Knowledge

#: The ablation study's pheromone physics (experiments/specs/ablation.toml): marks that
#: do not spread and last long; the other worlds keep the default physics (diffusion on).
ABLATION = dict(diffusion_rate=0.0, evaporation_rate=0.005)
UNIFORM = dict(width=20, height=20, n_type_a=3, n_type_b=2, n_obstacles=1, goal_length=4,
               max_cycles=600)  # fmt: skip
CLUSTERED = dict(width=30, height=30, layout="clustered", n_type_a=12, n_type_b=4,
                 goal_length=6, max_cycles=1500)  # fmt: skip
WORLDS = {
    "uniform": UNIFORM | ABLATION,
    "clustered": CLUSTERED | ABLATION,
    "uniform, default physics": UNIFORM,
    "clustered, default physics": CLUSTERED,
    "staged": dict(UNIFORM, n_type_a=2, n_obstacles=2, max_cycles=1200, collect_type_b=True,
                   n_deposit_levels=4),
}  # fmt: skip
#: The controls that are stigmergic with one switch off, by name.
VARIANTS = {name: values for name, (base, values, _) in CONTROLS.items() if base == "stigmergic"}
CASES = [
    ("uniform", 1, 3, {}),
    ("uniform", 4, 11, {}),
    ("uniform", 16, 5, {}),
    ("clustered", 1, 2, {}),
    ("clustered", 4, 7, {}),
    ("clustered", 16, 2, {}),
    ("uniform, default physics", 4, 3, {}),
    ("uniform, default physics", 16, 1, {}),
    ("clustered, default physics", 1, 5, {}),
    ("clustered, default physics", 4, 9, {}),
    ("clustered, default physics", 16, 4, {}),
    ("staged", 4, 5, {"travel_level": 2, "trail_level": 3}),
    ("clustered", 4, 3, {"covered_run": 1, "shared_lanes": False}),
    ("clustered", 16, 6, {"follow_ratio": 0.9, "recruit_threshold": 0.6, "recruit_cooldown": 20}),
    ("clustered, default physics", 16, 8,
     {"covered_run": 5, "follow_ratio": 0.2, "trail_level": 1, "recruit_cooldown": 0}),
    ("uniform", 4, 4, {"travel_level": 0, "shared_lanes": False, "restart_sweep": False}),
    *(("clustered", 4, 7, values) for values in VARIANTS.values()),
    *(("clustered, default physics", 16, 2, values) for values in VARIANTS.values()),
]  # fmt: skip


class Probe(StigmergicPolicy):
    """The Python stigmergic robot, counting the rare events of its rules."""

    def on_reset(self) -> None:
        super().on_reset()
        self.events: Counter[str] = Counter()

    def covered_ahead(self) -> bool:
        covered = super().covered_ahead()
        self.events["covered lane"] += covered
        return covered

    def _end_trail(self, key: str) -> None:
        self.events["trail end"] += 1
        super()._end_trail(key)


def _state(policy: StigmergicPolicy) -> str:
    return (
        f"(row, col) = ({policy.row}, {policy.col}), heading {policy.heading}, phase "
        f"{policy.phase!r}, queue {policy._queue}, carrying {policy.carrying}, laser "
        f"{policy.laser}, following {policy._following}, trail passed "
        f"{len(policy._trail_visited)} cells, look turns {policy._look_turns}, covered run "
        f"{policy._covered_cells}"
    )


def _compare(world: str, n_robots: int, seed: int, params: dict) -> Comparison:
    return compare(world, WORLDS[world], n_robots, seed, params, Probe, StigmergicBatch, _state)


def _events(result: Comparison) -> Counter[str]:
    return sum((policy.events for policy in result.policies), Counter())


@pytest.mark.parametrize(("world", "n_robots", "seed", "params"), CASES)
def test_every_step_of_a_seeded_episode_decides_as_the_python_policy(world, n_robots, seed, params):
    result = _compare(world, n_robots, seed, params)
    assert result.steps > 100 and {"wander", "move to goal"} <= result.labels
    # The robots delivered, and the actions compared carried deposits: the trail's level
    # (and the travel marks' unless they are off).
    assert "detect goal: drop" in result.labels
    top = ForagingConfig.from_mapping(WORLDS[world]).n_deposit_levels - 1
    trail = params.get("trail_level", top)
    travel = params.get("travel_level", 1)
    assert {trail, travel} <= result.deposit_levels


def test_the_compared_episodes_reach_the_pheromone_rules():
    """Crowded clustered episodes follow their own trails and others', look round at
    the end, give a trail up for a robot in the way, and finish lanes at marked ground:
    compared episodes that did not would prove little."""
    labels, events, decisions = set(), Counter(), set()
    for world, n_robots, seed, params in [("clustered", 16, 2, {}),
                                          ("clustered, default physics", 16, 4, {})]:  # fmt: skip
        result = _compare(world, n_robots, seed, params)
        labels |= result.labels
        events += _events(result)
        decisions |= result.decisions
    assert {"follow trail", "recruited: follow trail", "look around"} <= labels
    assert events["covered lane"] > 0 and events["trail end"] > 0
    trail_labels = ("follow trail", "recruited: follow trail")
    assert any((STAY, label) in decisions for label in trail_labels), "no trail wait"


def test_parameters_are_checked_as_the_python_policy_checks_them():
    for bad in ({"covered_run": 0}, {"follow_ratio": 1.5}, {"recruit": 1}, {"lane_spacing": 0}):
        with pytest.raises(ValueError) as python_error:
            StigmergicPolicy(**bad)
        with pytest.raises(ValueError) as compiled_error:
            StigmergicBatch(**bad)
        assert str(compiled_error.value) == str(python_error.value)


def _reset_errors(world: dict, params: dict) -> list[str]:
    """The errors that resetting a Python robot and a compiled team of one in ``world``
    raise."""
    env = stigmergy.parallel_env(**world, n_robots=1)
    _, infos = env.reset(seed=0)
    spaces = (env.observation_space("robot_0"), env.action_space("robot_0"))
    knowledge = Knowledge.from_mapping(infos["robot_0"])
    env.close()
    errors = []
    with pytest.raises(ValueError) as error:
        StigmergicPolicy(**params).reset("robot_0", *spaces, policy_rng(0, 0), knowledge)
    errors.append(str(error.value))
    with pytest.raises(ValueError) as error:
        StigmergicBatch(**params).reset(["robot_0"], *spaces, [policy_rng(0, 0)], [knowledge])
    errors.append(str(error.value))
    return errors


def test_what_the_world_does_not_offer_is_refused_as_the_python_policy_refuses_it():
    few_levels = _reset_errors({**UNIFORM, "n_deposit_levels": 2}, {"trail_level": 3})
    assert few_levels == ["trail_level=3: the world has deposit levels 0…1 (n_deposit_levels)"] * 2
    # The rules read the cells next to the robot, which a window of one cell lacks.
    no_neighbours = _reset_errors({**UNIFORM, "pheromone_radius": 0}, {})
    assert len(set(no_neighbours)) == 1 and "pheromone_radius=0" in no_neighbours[0]


def test_parameters_it_does_not_compile_make_it_refuse():
    assert StigmergicBatch.supports({}) and StigmergicBatch.supports({"covered_run": 5})
    for values in VARIANTS.values():
        assert StigmergicBatch.supports(values)
    assert not StigmergicBatch.supports({"diagonal": True})
    assert not StigmergicBatch.supports({"hot_cell_target": False})
    assert not StigmergicBatch.supports({"trail_width": 3})
    with pytest.raises(ValueError, match="StigmergicBatch does not implement lap=False"):
        StigmergicBatch(lap=False)
    # The reactive twin does not take the stigmergic robot's parameters.
    assert not ReactiveBatch.supports({"covered_run": 3})


def test_the_stigmergic_policies_name_their_batched_form():
    assert StigmergicPolicy.batched == "agents.compiled_stigmergic:StigmergicBatch"
    assert isinstance(agents.batched("stigmergic"), StigmergicBatch)
    for name, values in VARIANTS.items():
        batch = agents.batched(name)
        assert isinstance(batch, StigmergicBatch) and batch.params == values
    assert agents.batched("stigmergic", diagonal=True) is None
    assert agents.batched({"policy": "no_recruitment", "lap": False}) is None
