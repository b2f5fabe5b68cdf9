"""Train a team of PPO robots on a small world, then compare it with ``reactive`` and ``random``.

Run from the repository's root, with the ``rl`` extra installed::

    python examples/train_ppo.py                  # 500,000 robot-steps: a few minutes on 2 cores
    python examples/train_ppo.py --steps 20000    # a quick look (the robots learn little)

Training: every robot of every copy of the world is one environment of a vector env, so
one PPO network is trained on every robot's experience (parameter sharing) and drives
every robot. ``--env vector`` (the default) is ``stigmergy.team_vec_env``, all copies
stepped in one compiled call; ``--env supersuit`` builds the same from SuperSuit
(``pettingzoo_env_to_vec_env_v1`` + ``concat_vec_envs_v1``), one robot of one world
at a time. Either way the run reports the agent-steps per second its env delivered
inside training (the time spent in the env's ``step``), and ``--env both`` trains
twice, side by side in one run. The robots see the flat observation form,
the raw readings; ``--form normalised`` trains on readings scaled into [0, 1]
(:mod:`stigmergy.forms`), which learned less in the same steps here.

Comparison: a study of the three policies on the same replicate seeds, run through
:mod:`experiments` like any sweep; the trained model enters the team as the
``learned`` policy (``{"policy": "learned", "model": <path>}``). The results folder
keeps the model, the stored episodes and the study, so ``stigmergy report`` works on it,
and a second run with the same model reuses the stored episodes.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import stigmergy
from stigmergy.forms import VECTOR_FORMS

#: Four robots, ten type-A resources, a 10×10 arena, and no pheromone to lay (one deposit
#: level: six actions instead of 24): small enough to learn in minutes.
WORLD: dict[str, Any] = {
    "n_robots": 4,
    "width": 10,
    "height": 10,
    "n_obstacles": 0,
    "n_type_a": 10,
    "n_type_b": 0,
    "goal_length": 4,
    "max_cycles": 200,
    "n_deposit_levels": 1,
}

#: PPO's settings: rollouts of 128 steps from every robot of every copy of the world.
PPO_SETTINGS: dict[str, Any] = {
    "n_steps": 128,
    "batch_size": 1024,
    "n_epochs": 4,
    "learning_rate": 3e-4,
    "ent_coef": 0.01,
    "gamma": 0.99,
}


#: The vector envs one can train on (module docstring).
ENVS = ("vector", "supersuit")


def timed(venv: Any) -> Any:
    """``venv`` with a clock on its steps: ``.seconds`` spent in them, ``.agent_steps``."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class Timed(VecEnvWrapper):
        seconds, agent_steps = 0.0, 0

        def reset(self) -> Any:
            return self.venv.reset()

        def step_async(self, actions: Any) -> None:
            self._started = time.perf_counter()
            self.venv.step_async(actions)

        def step_wait(self) -> Any:
            out = self.venv.step_wait()
            self.seconds += time.perf_counter() - self._started
            self.agent_steps += self.num_envs
            return out

    return Timed(venv)


def vector_env(
    world: Mapping[str, Any], copies: int, seed: int, form: str = "flat", env: str = "vector"
) -> Any:
    """A Stable-Baselines3 vector env of ``copies × n_robots`` robots of ``world``, seeing
    the observation form ``form``: ``env`` ``"vector"`` (``team_vec_env``, seeded by
    PPO's ``seed``) or ``"supersuit"`` (seeded here)."""
    if env == "vector":
        return stigmergy.team_vec_env(copies, observation_form=form, **world)
    import supersuit

    env = stigmergy.parallel_env(observation_form=form, **world)
    robots = supersuit.pettingzoo_env_to_vec_env_v1(env)
    vec = supersuit.concat_vec_envs_v1(robots, copies, num_cpus=0, base_class="stable_baselines3")
    # SuperSuit's vector env has no seed(), so PPO(seed=...) fails on it; it is seeded
    # here instead (stigmergy.team_vec_env takes PPO's seed). The copies' first worlds
    # come from seed, seed + 1, …; every later episode of a copy from the stream its env
    # derives from them, so the whole run is repeatable.
    vec.venv.reset(seed=seed)
    return vec


def train(world: Mapping[str, Any], steps: int, path: Path, **options: Any) -> Path:
    """Train PPO for ``steps`` robot-steps and save the model to ``path`` (a ``.zip``);
    the options of :func:`train_timed`."""
    return train_timed(world, steps, path, **options)[0]


def train_timed(
    world: Mapping[str, Any],
    steps: int,
    path: Path,
    *,
    copies: int = 8,
    seed: int = 0,
    form: str = "flat",
    settings: Mapping[str, Any] | None = None,
    env: str = "vector",
) -> tuple[Path, float]:
    """Train PPO for ``steps`` robot-steps on observations of ``form`` and save the model
    to ``path`` (a ``.zip``); returns it and the agent-steps per second of the env's
    steps inside training."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.utils import set_random_seed

    # PPO draws minibatches and initial weights from numpy's and torch's global
    # generators: seeding them makes the training run repeatable.
    set_random_seed(seed)
    threads = torch.get_num_threads()
    # A network this small is slower on two threads than on one.
    torch.set_num_threads(1)
    try:
        venv = timed(vector_env(world, copies, seed, form, env))
        model = PPO(
            "MlpPolicy",
            venv,
            device="cpu",
            verbose=0,
            seed=seed if env == "vector" else None,
            **(PPO_SETTINGS if settings is None else settings),
        )
        model.learn(total_timesteps=steps)
    finally:
        torch.set_num_threads(threads)
    path.parent.mkdir(parents=True, exist_ok=True)
    model.save(path)
    return path, venv.agent_steps / max(venv.seconds, 1e-9)


def compare(
    world: Mapping[str, Any],
    model: Path,
    results: Path,
    *,
    replicates: int,
    workers: int | None = None,
) -> list[dict[str, Any]]:
    """Run ``random``, ``reactive`` and the trained model on the same seeds.

    Returns:
        One row per policy: ``team``, ``episodes``, the mean team ``return`` (resources
        delivered, the sum of the robots' rewards), its standard deviation, the share of
        episodes ``completed`` and the mean ``steps``.
    """
    from experiments import ResultStore, build_study, load_results, run_study

    policies = ["random", "reactive", {"policy": "learned", "model": str(model)}]
    study = build_study(
        {
            "name": "train-ppo",
            "replicates": replicates,
            "metric": "delivered",
            "world": dict(world),
            "grid": {"policy": policies},
        }
    )
    with ResultStore(results) as store:
        summary = run_study(study, store, workers=workers, progress=False)
    if summary.failures:
        label, seed, error = summary.failures[0]
        raise RuntimeError(f"episode {label!r} seed {seed} failed:\n{error}")
    frame = load_results(results, study.study_id)
    rows = []
    for team, episodes in frame.groupby("team", sort=False):
        rows.append(
            {
                "team": team,
                "episodes": len(episodes),
                "return": float(episodes["delivered"].mean()),
                "return_sd": float(episodes["delivered"].std(ddof=1)),
                "completed": float(episodes["completed"].mean()),
                "steps": float(episodes["steps"].mean()),
            }
        )
    return rows


def table(rows: Sequence[Mapping[str, Any]], n_targets: int) -> str:
    """The comparison as aligned text."""
    lines = [f"{'team':<40} {'episodes':>8} {'return':>14} {'completed':>10} {'steps':>7}"]
    for row in rows:
        team = str(row["team"])
        team = team if len(team) <= 40 else "…" + team[-39:]
        spread = f"{row['return']:.2f} ± {row['return_sd']:.2f}"
        lines.append(
            f"{team:<40} {row['episodes']:>8} {spread:>14} {row['completed']:>10.0%} "
            f"{row['steps']:>7.1f}"
        )
    lines.append(f"return: resources delivered by the team per episode (of {n_targets}), mean ± sd")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--steps", type=int, default=500_000, help="robot-steps of training")
    parser.add_argument("--copies", type=int, default=8, help="copies of the world per update")
    parser.add_argument("--replicates", type=int, default=20, help="seeds per policy compared")
    parser.add_argument("--workers", type=int, default=None, help="processes of the comparison")
    parser.add_argument("--seed", type=int, default=0, help="seed of the training run")
    parser.add_argument(
        "--form", default="flat", choices=VECTOR_FORMS, help="observation form to learn on"
    )
    parser.add_argument(
        "--env", default="vector", choices=(*ENVS, "both"),
        help="vector env to train on; both: each, side by side (default vector)",
    )  # fmt: skip
    parser.add_argument(
        "--results", type=Path, default=Path("results/train_ppo"), help="folder of the outputs"
    )
    args = parser.parse_args(argv)
    envs = ENVS if args.env == "both" else (args.env,)
    model = args.results / "ppo.zip"
    for env in envs:
        path = model if env == envs[0] else args.results / f"ppo-{env}.zip"
        started = time.perf_counter()
        _, rate = train_timed(WORLD, args.steps, path, copies=args.copies, seed=args.seed,
                              form=args.form, env=env)  # fmt: skip
        trained = time.perf_counter() - started
        print(f"trained PPO on the {env} env for {args.steps} robot-steps in {trained:.0f} s "
              f"(the env's steps: {rate:,.0f} agent-steps/s): {path}")  # fmt: skip
    started = time.perf_counter()
    rows = compare(WORLD, model, args.results, replicates=args.replicates, workers=args.workers)
    compared = time.perf_counter() - started
    print(f"compared on {args.replicates} seeds in {compared:.0f} s:\n")
    print(table(rows, WORLD["n_type_a"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
