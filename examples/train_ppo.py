"""Train a team of PPO robots on a small world, then compare it with ``reactive`` and ``random``.

Run from the repository's root, with the ``rl`` extra installed::

    python examples/train_ppo.py                  # 500,000 robot-steps: about a minute of training
    python examples/train_ppo.py --steps 20000    # a quick look (the robots learn little)
    python examples/train_ppo.py --curve curve.json --plot curve.png   # and the learning curve

Training: every robot of every copy of the world is one environment of a vector env, so
one PPO network is trained on every robot's experience (parameter sharing) and drives
every robot. ``--env vector`` (the default) is ``stigmergy.team_vec_env``, all copies
stepped in one compiled call; ``--env supersuit`` builds the same from SuperSuit
(``pettingzoo_env_to_vec_env_v1`` + ``concat_vec_envs_v1``), one robot of one world
at a time. Either way the run reports the agent-steps per second its env delivered
inside training (the time spent in the env's ``step``), and ``--env both`` trains
twice, side by side in one run. The robots see the normalised observation form, the
readings scaled into [0, 1] (:mod:`stigmergy.forms`), and PPO takes ten epochs at a
learning rate of 1e-3 over each rollout (:data:`PPO_SETTINGS`): in 500,000 robot-steps
the team then delivered 9.55, 9.45 and 9.85 of 10 on the comparison's seeds for training
seeds 0, 1 and 2, against 9.30, 7.95 and 7.40 on ``--form flat`` (the raw readings), and
4.25 with four epochs at 3e-4 (training seed 0, flat), this example's former settings.

``--algo maskable`` trains SB3-Contrib's ``MaskablePPO`` on the env's action masks
(``--env vector`` only). Inside training its teams delivered as much as PPO's (9 to 10
of 10 in the last rollouts), the masks ruling out every action that would change
nothing; but the comparison's robots see no masks, and a network that never had to learn
to avoid those actions takes them: its team delivered 0.00 of 10 there with these
settings (1.60 with the former ones). PPO is the default.

Learning curve: ``--curve PATH`` writes it as JSON, one point per rollout in which
episodes ended: ``robot_steps`` trained so far, ``episodes`` ended so far, and the
``mean_return`` of those that ended in the rollout, a team's return being the
resources it delivered (the sum of its robots' rewards) — counted from the env's rewards
during training, whose actions are drawn from the policy as the ``learned`` robots
draw theirs. ``--plot PATH`` draws it, with a running mean.

Comparison: a study of the three policies on the same replicate seeds, run through
:mod:`experiments` like any sweep; the trained model enters the team as the
``learned`` policy (``{"policy": "learned", "model": <path>}``). The results folder
keeps the model, the stored episodes and the study, so ``stigmergy report`` works on it,
and a second run with the same model reuses the stored episodes.
"""

from __future__ import annotations

import argparse
import json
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

#: PPO's settings: rollouts of 128 steps from every robot of every copy of the world, ten
#: epochs over each (module docstring).
PPO_SETTINGS: dict[str, Any] = {
    "n_steps": 128,
    "batch_size": 1024,
    "n_epochs": 10,
    "learning_rate": 1e-3,
    "ent_coef": 0.01,
    "gamma": 0.99,
}


#: The observation form the robots learn on (module docstring).
FORM = "normalised"

#: The vector envs one can train on (module docstring).
ENVS = ("vector", "supersuit")

#: The algorithms one can train: SB3's PPO, or SB3-Contrib's MaskablePPO on the action
#: masks of the ``vector`` env (module docstring).
ALGOS = ("ppo", "maskable")

#: Points of the learning curve in the running mean that :func:`plot_curve` draws.
CURVE_WINDOW = 10


def timed(venv: Any, n_robots: int) -> Any:
    """``venv`` with a clock on its steps: ``.seconds`` spent in them, ``.agent_steps``;
    and a tally of its worlds' episodes: ``.team_returns``, the team return (the sum of
    its ``n_robots`` robots' rewards) of every episode that ended, in the order they ended.
    Its sub-environments are robots, world by world (both :data:`ENVS` order them so)."""
    import numpy as np
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class Timed(VecEnvWrapper):
        seconds, agent_steps = 0.0, 0

        def reset(self) -> Any:
            self.returns = np.zeros(self.num_envs)
            self.team_returns: list[float] = []
            return self.venv.reset()

        def step_async(self, actions: Any) -> None:
            self._started = time.perf_counter()
            self.venv.step_async(actions)

        def step_wait(self) -> Any:
            out = self.venv.step_wait()
            self.seconds += time.perf_counter() - self._started
            self.agent_steps += self.num_envs
            _, rewards, dones, _ = out
            self.returns += rewards
            # a world's episode ends for all its robots at once
            ended = np.asarray(dones).reshape(-1, n_robots).all(axis=1)
            if ended.any():
                worlds = self.returns.reshape(-1, n_robots)
                self.team_returns.extend(worlds[ended].sum(axis=1).tolist())
                worlds[ended] = 0.0
            return out

    return Timed(venv)


def curve_recorder(venv: Any) -> Any:
    """An SB3 callback that appends a point of the learning curve to its ``.points`` at
    the end of every rollout in which episodes of ``venv`` (a :func:`timed` env) ended:
    ``robot_steps`` trained so far, ``episodes`` ended so far, and the ``mean_return``
    of the team returns of the episodes that ended in that rollout."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Curve(BaseCallback):
        points: list[dict[str, Any]]

        def _on_training_start(self) -> None:
            self.points, self._seen = [], 0

        def _on_step(self) -> bool:
            return True

        def _on_rollout_end(self) -> None:
            returns = venv.team_returns
            if len(returns) > self._seen:
                fresh = returns[self._seen :]
                self.points.append(
                    {
                        "robot_steps": int(self.num_timesteps),
                        "episodes": len(returns),
                        "mean_return": sum(fresh) / len(fresh),
                    }
                )
                self._seen = len(returns)

    return Curve()


def vector_env(
    world: Mapping[str, Any], copies: int, seed: int, form: str = FORM, env: str = "vector"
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
    """Train for ``steps`` robot-steps and save the model to ``path`` (a ``.zip``);
    the options of :func:`train_timed`."""
    return train_timed(world, steps, path, **options)[0]


def train_timed(
    world: Mapping[str, Any],
    steps: int,
    path: Path,
    *,
    copies: int = 8,
    seed: int = 0,
    form: str = FORM,
    settings: Mapping[str, Any] | None = None,
    env: str = "vector",
    algo: str = "ppo",
) -> tuple[Path, float, list[dict[str, Any]]]:
    """Train ``algo`` (one of :data:`ALGOS`) for ``steps`` robot-steps on observations of
    ``form`` and save the model to ``path`` (a ``.zip``); returns it, the agent-steps
    per second of the env's steps inside training, and the learning curve (the points
    of :func:`curve_recorder`)."""
    import torch
    from stable_baselines3.common.utils import set_random_seed

    if algo == "maskable":
        from sb3_contrib import MaskablePPO as Algorithm
    else:
        from stable_baselines3 import PPO as Algorithm

    # PPO draws minibatches and initial weights from numpy's and torch's global
    # generators: seeding them makes the training run repeatable.
    set_random_seed(seed)
    threads = torch.get_num_threads()
    # A network this small is slower on two threads than on one.
    torch.set_num_threads(1)
    try:
        venv = timed(vector_env(world, copies, seed, form, env), world["n_robots"])
        model = Algorithm(
            "MlpPolicy",
            venv,
            device="cpu",
            verbose=0,
            seed=seed if env == "vector" else None,
            **(PPO_SETTINGS if settings is None else settings),
        )
        curve = curve_recorder(venv)
        model.learn(total_timesteps=steps, callback=curve)
    finally:
        torch.set_num_threads(threads)
    path.parent.mkdir(parents=True, exist_ok=True)
    model.save(path)
    return path, venv.agent_steps / max(venv.seconds, 1e-9), curve.points


def plot_curve(curve: Sequence[Mapping[str, Any]], path: Path, n_targets: int) -> None:
    """Draw the learning curve: the mean team return of each point against the
    robot-steps trained, and its running mean over ``CURVE_WINDOW`` points."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    steps = [p["robot_steps"] for p in curve]
    returns = np.array([p["mean_return"] for p in curve])
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(steps, returns, lw=0.8, alpha=0.5, label="episodes ended in a rollout")
    window = min(CURVE_WINDOW, len(returns))
    if window:
        running = np.convolve(returns, np.ones(window) / window, mode="valid")
        ax.plot(steps[window - 1 :], running, label=f"running mean of {window} points")
    ax.legend(loc="lower right")
    ax.set_xlabel("robot-steps trained")
    ax.set_ylabel(f"mean team return (delivered, of {n_targets})")
    ax.set_ylim(0, n_targets)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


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
        "--form", default=FORM, choices=VECTOR_FORMS, help="observation form to learn on"
    )
    parser.add_argument(
        "--env", default="vector", choices=(*ENVS, "both"),
        help="vector env to train on; both: each, side by side (default vector)",
    )  # fmt: skip
    parser.add_argument(
        "--algo", default="ppo", choices=ALGOS,
        help="ppo, or maskable: MaskablePPO on the env's action masks (vector env only)",
    )  # fmt: skip
    parser.add_argument(
        "--results", type=Path, default=Path("results/train_ppo"), help="folder of the outputs"
    )
    parser.add_argument("--curve", type=Path, help="write the learning curve here (JSON)")
    parser.add_argument("--plot", type=Path, help="draw the learning curve here (an image)")
    args = parser.parse_args(argv)
    envs = ENVS if args.env == "both" else (args.env,)
    if args.algo == "maskable" and "supersuit" in envs:
        parser.error("--algo maskable needs the action masks of --env vector")
    model = args.results / "ppo.zip"
    for env in envs:
        path = model if env == envs[0] else args.results / f"ppo-{env}.zip"
        started = time.perf_counter()
        _, rate, curve = train_timed(WORLD, args.steps, path, copies=args.copies, seed=args.seed,
                                     form=args.form, env=env, algo=args.algo)  # fmt: skip
        trained = time.perf_counter() - started
        print(f"trained {args.algo} on the {env} env for {args.steps} robot-steps in "
              f"{trained:.0f} s (the env's steps: {rate:,.0f} agent-steps/s): {path}")  # fmt: skip
        if env == envs[0]:
            if curve:
                last = curve[-1]
                print(f"  last rollout's episodes: mean team return {last['mean_return']:.2f} "
                      f"after {last['episodes']} episodes")  # fmt: skip
            if args.curve:
                args.curve.parent.mkdir(parents=True, exist_ok=True)
                args.curve.write_text(json.dumps(curve, indent=1) + "\n")
            if args.plot:
                plot_curve(curve, args.plot, WORLD["n_type_a"])
    started = time.perf_counter()
    rows = compare(WORLD, model, args.results, replicates=args.replicates, workers=args.workers)
    compared = time.perf_counter() - started
    print(f"compared on {args.replicates} seeds in {compared:.0f} s:\n")
    print(table(rows, WORLD["n_type_a"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
