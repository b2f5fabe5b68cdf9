"""Whole episodes on the batched path leave the records of the per-robot path."""

from __future__ import annotations

import numpy as np
import pytest

import agents
from experiments.episodes import paths
from experiments.episodes.episode import PolicyError, run_episode, simulate
from experiments.episodes.paths import team_groups

SMALL = dict(width=16, height=16, n_type_a=3, n_type_b=2, n_obstacles=2, goal_length=4,
             max_cycles=700)  # fmt: skip


class Wander(agents.Policy):
    """A user's per-robot policy: forward until a wall, then turn; lays pheromone."""

    name = "wander"

    def act(self, observation):
        blocked = observation["laser"][0] == 0
        self.behaviour = "turn" if blocked else "forward"
        return 3 if blocked else 1 + 6 * int(self.rng.integers(2))


class Turner(agents.BatchPolicy):
    """A user's batch policy: every robot turns left, or moves on a coin flip."""

    name = "turner"
    behaviours = ("turn", "move")

    def act_batch(self, observations):
        coins = np.array([rng.integers(2) for rng in self.rngs], dtype=np.int64)
        self.behaviour_codes = coins
        return np.where(coins == 1, 1, 2).astype(np.int64)


def _both(team, n_robots, seed, **world):
    config = dict(SMALL, n_robots=n_robots, **world)
    per_robot, env_a = simulate(config, team, seed, path="per_robot")
    batched, env_b = simulate(config, team, seed, path="batched")
    fields_a, fields_b = env_a.pheromone_fields(), env_b.pheromone_fields()
    env_a.close(), env_b.close()
    return per_robot, batched, fields_a, fields_b


TEAMS = {
    "reactive": ("reactive", 1),
    "reactive team": ("reactive", 4),
    "memory_only": ("memory_only", 3),
    "random": ("random", 5),
    "mixed": (["reactive", "random", f"{__name__}:Wander", "memory_only", "random"], 5),
    "user batch and per-robot": ([f"{__name__}:Turner", "stigmergic", f"{__name__}:Turner"], 3),
}


@pytest.mark.parametrize("name", list(TEAMS))
@pytest.mark.parametrize("seed", [0, 7])
def test_the_batched_path_leaves_the_per_robot_record(name, seed):
    team, n = TEAMS[name]
    per_robot, batched, fields_a, fields_b = _both(team, n, seed)
    assert per_robot == batched  # counters, behaviours, deliveries, steps, outcome
    assert per_robot.wall_time_s > 0 and batched.wall_time_s > 0
    np.testing.assert_array_equal(fields_a, fields_b)
    if name != "random":  # the comparison is not vacuous: robots did things
        assert sum(r.counters["moves"] for r in batched.robots) > 0
        assert any(len(r.behaviours) > 1 for r in batched.robots)


#: Worlds that exercise each branch of the compiled loop: tie-breaks in a crowd, staged
#: collection of type B, no thermal noise, a world past the double-buffering size.
COMPILED_WORLDS = {
    "crowd": dict(n_robots=12),
    "staged": dict(n_robots=4, collect_type_b=True, n_type_a=1, n_type_b=1, max_cycles=1500),
    "no thermal noise": dict(n_robots=3, thermal_noise=0.0),
    "one robot": dict(n_robots=1),
    # the ablation study's pheromone physics (experiments/specs/ablation.toml)
    "ablation physics": dict(n_robots=6, diffusion_rate=0.0, evaporation_rate=0.005),
}
#: The teams the compiled loop runs: the stigmergic robot and two of its controls read
#: the pheromone windows (in the crowd, others' pheromone comes from the summed field).
COMPILED_TEAMS = ["random", "reactive", "memory_only", "stigmergic", "no_recruitment",
                  "no_avoidance"]  # fmt: skip


@pytest.mark.parametrize("team", COMPILED_TEAMS)
@pytest.mark.parametrize("world", list(COMPILED_WORLDS))
def test_the_compiled_loop_leaves_the_per_robot_record(world, team):
    config = dict(SMALL, **COMPILED_WORLDS[world])
    per_robot, env_a = simulate(config, team, 3, path="per_robot")
    compiled, env_b = simulate(config, team, 3, path="compiled")
    assert per_robot == compiled
    np.testing.assert_array_equal(env_a.pheromone_fields(), env_b.pheromone_fields())
    np.testing.assert_array_equal(env_a.world.state.heat, env_b.world.state.heat)
    np.testing.assert_array_equal(env_a.state(), env_b.state())
    for stream in ("sensors", "tie_break"):  # drawn as the engine draws: left where it leaves them
        a, b = (getattr(env.world.streams, stream).bit_generator.state for env in (env_a, env_b))
        assert a == b
    assert compiled.total("grabs") > 0  # resources moved: the heat updates ran
    if team != "random":
        assert compiled.delivered > 0 and any(len(r.behaviours) > 2 for r in compiled.robots)
    if team not in ("random", "reactive", "memory_only"):  # the robots laid their marks
        assert env_b.pheromone_fields().any()
    if world == "crowd" and team in ("stigmergic", "no_avoidance"):  # and followed them
        labels = set().union(*(robot.behaviours for robot in compiled.robots))
        assert {"follow trail", "recruited: follow trail"} <= labels
    if world == "crowd" and team == "random":  # robots met and the tie-break stream was drawn from
        fresh = simulate(dict(config, max_cycles=1), "random", 3, path="per_robot")[1]
        assert fresh.world.streams.tie_break.random() != env_a.world.streams.tie_break.random()


@pytest.mark.parametrize(("team", "storage", "compiled"), [
    ("stigmergic", "dense", True), ("no_return_trail", "dense", True),
    ("stigmergic", "tiled", False), ({"policy": "stigmergic", "diagonal": True}, "dense", True),
    ("paper_faithful", "dense", True),
])  # fmt: skip
def test_auto_runs_stigmergic_teams_compiled_on_dense_fields(monkeypatch, team, storage, compiled):
    """Every built-in robot runs compiled, the paper's readings of it included; tiled fields
    take the batched path."""
    calls = []
    run_compiled = paths._run_compiled
    monkeypatch.setattr(
        paths, "_run_compiled", lambda *args: calls.append(1) or run_compiled(*args)
    )
    config = dict(SMALL, n_robots=3, max_cycles=50, pheromone_storage=storage)
    record, _ = simulate(config, team, 2, path="auto")
    assert bool(calls) == compiled
    assert record == simulate(config, team, 2, path="per_robot")[0]


def test_a_team_without_a_compiled_step_is_refused_the_compiled_path():
    with pytest.raises(ValueError, match="path='compiled': the team has no compiled step"):
        simulate(dict(SMALL, n_robots=2), ["random", f"{__name__}:Wander"], 0, path="compiled")


def test_equal_records_include_deliveries_and_completion():
    per_robot, batched, *_ = _both("reactive", 2, 1, n_type_b=0, max_cycles=3000)
    assert batched.completed and batched.deliveries == per_robot.deliveries
    assert len(batched.deliveries) == batched.n_targets


def test_auto_takes_the_batched_path_only_when_every_robot_has_a_batched_form():
    _, every = team_groups([{"policy": "random"}] * 3)
    _, some = team_groups([{"policy": "random"}, {"policy": f"{__name__}:Wander"}])
    groups, _ = team_groups([{"policy": "random"}, {"policy": "reactive"}, {"policy": "random"}])
    assert every and not some
    assert [g.indices.tolist() for g in groups][0] == [0, 2]  # one batch per identical spec
    record = run_episode(dict(SMALL, n_robots=3), "random", seed=3)
    assert record == simulate(dict(SMALL, n_robots=3), "random", 3, path="per_robot")[0]


class Broken(Turner):
    name = "broken"

    def act_batch(self, observations):
        if self.rngs[0].random() < 0.2:
            raise RuntimeError("lost")
        return super().act_batch(observations)


class Reckless(Turner):
    name = "reckless"

    def act_batch(self, observations):
        actions = super().act_batch(observations)
        actions[-1] = 10_000
        return actions


def test_a_failing_batch_policy_is_named_with_its_robot_and_step():
    with pytest.raises(PolicyError, match=r"policy 'broken' of robot_0 at step \d+: RuntimeError"):
        simulate(dict(SMALL, n_robots=2), Broken, 0, path="batched")


def test_an_action_outside_the_space_names_the_robot_that_chose_it():
    with pytest.raises(PolicyError, match="of robot_2 at step 1: .*outside Discrete"):
        simulate(dict(SMALL, n_robots=3), Reckless, 0, path="batched")


def test_an_unknown_path_is_named():
    with pytest.raises(ValueError, match="path='fast'"):
        simulate(SMALL, "random", 0, path="fast")
