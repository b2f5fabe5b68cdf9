"""Seeded episodes of the built-in policies, pinned to the figures they gave before the
policies' hooks were made public: a refactoring that changes a decision changes a figure.

Each entry: (steps, team moves, team turns, team blocked moves, delivery steps, digest
of every robot's behaviour histogram).
"""

import hashlib
import json

import pytest

from experiments.episodes.episode import run_episode

PLAIN = dict(width=20, height=20, n_type_a=3, n_type_b=2, n_obstacles=1, goal_length=4,
             max_cycles=600)  # fmt: skip
STAGED = dict(width=20, height=20, n_type_a=2, n_type_b=2, n_obstacles=2, goal_length=4,
              max_cycles=1500, collect_type_b=True, n_deposit_levels=4)  # fmt: skip

PINNED = {
    ("plain", "reactive", 1, 3): (290, 203, 76, 0, (103, 147, 290), "a8c360a470a6"),
    ("plain", "reactive", 1, 11): (257, 176, 70, 0, (98, 158, 257), "d3a8accb5948"),
    ("plain", "reactive", 4, 3): (261, 759, 249, 1, (64, 134, 261), "033e568e4b6d"),
    ("plain", "reactive", 4, 11): (238, 705, 202, 1, (97, 117, 238), "eea58373e42f"),
    ("plain", "stigmergic", 1, 3): (264, 189, 64, 0, (103, 147, 264), "b1aa34183c44"),
    ("plain", "stigmergic", 1, 11): (263, 174, 78, 0, (98, 158, 263), "93d4cff1e6f9"),
    ("plain", "stigmergic", 4, 3): (179, 558, 115, 2, (64, 134, 179), "f5a0552029ce"),
    ("plain", "stigmergic", 4, 11): (238, 649, 259, 3, (97, 117, 238), "391438cc929c"),
    ("plain", "privileged_planner", 1, 3): (99, 71, 22, 0, (24, 50, 99), "c7841e05e5ad"),
    ("plain", "privileged_planner", 4, 11): (45, 82, 32, 0, (12, 30, 45), "a373be06b5f2"),
    ("plain", "random", 1, 3): (600, 51, 210, 45, (), "dc5dbef9e8e1"),
    ("plain", "random", 4, 11): (600, 301, 796, 115, (), "8126c0267596"),
    ("staged", "reactive", 1, 5): (589, 370, 204, 0, (144, 329, 402, 589), "a514efa1421b"),
    ("staged", "reactive", 4, 5): (639, 1668, 846, 1, (66, 341, 367, 639), "4192895b7b75"),
    ("staged", "stigmergic", 1, 5): (1500, 807, 680, 0, (144, 305, 350), "03ed0f07bff7"),
    ("staged", "stigmergic", 4, 5): (905, 2020, 1543, 2, (66, 307, 352, 905), "49c18864d58d"),
    ("staged", "privileged_planner", 4, 5): (80, 118, 68, 1, (32, 37, 56, 80), "a3526489a45e"),
}
WORLDS = {"plain": PLAIN, "staged": STAGED}


@pytest.mark.parametrize(("world", "policy", "n_robots", "seed"), sorted(PINNED))
def test_a_seeded_episode_gives_the_figures_it_always_gave(world, policy, n_robots, seed):
    record = run_episode(WORLDS[world] | {"n_robots": n_robots}, policy, seed)
    histograms = json.dumps([robot.behaviours for robot in record.robots], sort_keys=True)
    figures = (
        record.steps,
        record.total("moves"),
        record.total("turns"),
        record.total("blocked_moves"),
        tuple(step for step, _, _ in record.deliveries),
        hashlib.sha256(histograms.encode()).hexdigest()[:12],
    )
    assert figures == PINNED[(world, policy, n_robots, seed)]
