"""The ``learned`` policy: a Stable-Baselines3 model trained by examples/train_ppo.py, run as
a team member by the experiments, with its own seeded draws and its model file's hash."""

import hashlib
import importlib.util
import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

import agents
from agents import learned
from experiments import ResultStore, run_episode
from experiments.cli import main

ROOT = Path(__file__).resolve().parents[2]
WORLD = {
    "n_robots": 2,
    "width": 6,
    "height": 6,
    "n_obstacles": 0,
    "n_type_a": 4,
    "n_type_b": 0,
    "goal_length": 3,
    "max_cycles": 60,
}
TINY_PPO = {"n_steps": 64, "batch_size": 128, "n_epochs": 2, "learning_rate": 1e-3}


def load_example():
    spec = importlib.util.spec_from_file_location("train_ppo", ROOT / "examples" / "train_ppo.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def example():
    return load_example()


@pytest.fixture(scope="module")
def trained(example, tmp_path_factory):
    """A PPO model trained for 2,048 robot-steps through SuperSuit, as the example trains."""
    path = tmp_path_factory.mktemp("model") / "ppo.zip"
    return example.train(WORLD, 2048, path, copies=2, seed=1, settings=TINY_PPO)


@pytest.fixture(scope="module")
def retrained(example, tmp_path_factory):
    path = tmp_path_factory.mktemp("model") / "ppo.zip"
    return example.train(WORLD, 2048, path, copies=2, seed=2, settings=TINY_PPO)


def episode_observations(n=200, form="flat"):
    """Observations of a random team's episode in WORLD, (n, D), in a vector form."""
    import stigmergy

    env = stigmergy.parallel_env(observation_form=form, **WORLD)
    observations, _ = env.reset(seed=5)
    rows, rng = [], np.random.default_rng(0)
    while len(rows) < n and env.agents:
        rows.extend(observations.values())
        actions = {a: int(rng.integers(env.action_space(a).n)) for a in env.agents}
        observations, *_ = env.step(actions)
    return np.array(rows[:n])


def test_learned_is_a_builtin_that_runs_a_team(trained):
    record = run_episode(WORLD, {"policy": "learned", "model": str(trained)}, seed=3)
    assert record.steps > 0 and record.team[0]["policy"] == "learned"
    assert {robot.behaviours.get("learned") for robot in record.robots} == {record.steps}
    assert agents.resolve("learned") is learned.LearnedPolicy


def test_its_logits_are_the_models_own(trained):
    from stable_baselines3 import PPO

    model = PPO.load(trained, device="cpu")
    observations = episode_observations()
    actor = agents.make("learned", model=str(trained)).actor
    assert actor.engine == "numpy"
    with torch.no_grad():
        expected = model.policy.get_distribution(torch.as_tensor(observations))
        probabilities = expected.distribution.probs.numpy()
    logits = actor.logits(observations)
    ours = np.exp(logits - logits.max(axis=1, keepdims=True))
    ours /= ours.sum(axis=1, keepdims=True)
    np.testing.assert_allclose(ours, probabilities, atol=1e-5)
    greedy, _ = model.predict(observations, deterministic=True)
    np.testing.assert_array_equal(np.argmax(logits, axis=1), greedy)


def test_a_network_numpy_cannot_run_goes_through_torch(example, tmp_path):
    settings = TINY_PPO | {"policy_kwargs": {"activation_fn": torch.nn.SiLU}}
    path = tmp_path / "silu.zip"
    example.train(WORLD, 128, path, copies=1, form="gymnasium", settings=settings)
    from stable_baselines3 import PPO

    actor = agents.make("learned", model=str(path)).actor
    assert actor.engine == "torch"
    observations = episode_observations(50, form="gymnasium")  # float64, as trained
    greedy, _ = PPO.load(path, device="cpu").predict(observations, deterministic=True)
    np.testing.assert_array_equal(np.argmax(actor.logits(observations), axis=1), greedy)
    alone = np.concatenate([actor.logits(row[None]) for row in observations])
    np.testing.assert_array_equal(actor.logits(observations), alone)


def test_a_row_has_the_same_logits_in_a_batch_as_alone(trained):
    """To the last bit: a team's robots then draw what each would draw alone (one (n, D)
    matrix product sums in another order than n products of one row)."""
    actor = agents.make("learned", model=str(trained)).actor
    observations = episode_observations(200)
    alone = np.concatenate([actor.logits(row[None]) for row in observations])
    np.testing.assert_array_equal(actor.logits(observations), alone)


def test_the_example_writes_its_learning_curve(example, tmp_path, capsys):
    """Two rollouts of one world (4 robots × 128 steps each): its first episode ends
    in the second, 200 steps in, and is the curve's one point."""
    curve, plot = tmp_path / "curve.json", tmp_path / "curve.png"
    options = "--steps 1024 --copies 1 --replicates 1 --workers 1 --algo maskable".split()
    outputs = ["--results", str(tmp_path / "out"), "--curve", str(curve), "--plot", str(plot)]
    assert example.main(options + outputs) == 0
    [point] = json.loads(curve.read_text())
    assert point["robot_steps"] == 1024 and point["episodes"] == 1
    assert 0 <= point["mean_return"] <= example.WORLD["n_type_a"]
    assert plot.stat().st_size > 0
    assert "trained maskable on the vector env for 1024 robot-steps" in capsys.readouterr().out


@pytest.mark.parametrize("form", ["normalised", "gymnasium"])
def test_a_model_of_any_vector_form_is_recognised_by_its_space(example, form, tmp_path):
    path = example.train(WORLD, 128, tmp_path / "m.zip", copies=1, form=form, settings=TINY_PPO)
    import stigmergy

    env = stigmergy.parallel_env(**WORLD)
    observations, infos = env.reset(seed=0)
    policy = agents.make("learned", model=str(path), deterministic=True)
    policy.reset("robot_0", env.observation_space("robot_0"), env.action_space("robot_0"),
                 np.random.default_rng(0), env.knowledge)  # fmt: skip
    vector = stigmergy.parallel_env(observation_form=form, **WORLD).reset(seed=0)[0]["robot_0"]
    logits = policy.actor.logits(vector[None].astype(np.float32))
    assert policy.act(observations["robot_0"]) == int(np.argmax(logits))


def test_a_model_of_other_sensors_is_refused_at_reset(trained):
    team = {"policy": "learned", "model": str(trained)}
    with pytest.raises(ValueError, match="none of this world's forms"):
        run_episode(WORLD | {"pheromone_radius": 2}, team, seed=1)


def test_the_same_seed_gives_the_same_record_whatever_torchs_generator_holds(trained):
    team = {"policy": "learned", "model": str(trained)}
    torch.manual_seed(0)
    first = run_episode(WORLD, team, seed=11)
    torch.manual_seed(12345)
    torch.rand(1000)
    second = run_episode(WORLD, team, seed=11)
    assert first == second
    other = run_episode(WORLD, team, seed=12)
    assert other.robots != first.robots  # the seed does drive the draws


def test_draws_follow_the_softmax_of_the_logits():
    rng = np.random.default_rng(0)
    logits = np.array([0.0, np.log(3.0), -np.inf, 0.0])
    draws = np.array([learned.sample_categorical(logits, rng) for _ in range(20_000)])
    shares = np.bincount(draws, minlength=4) / len(draws)
    np.testing.assert_allclose(shares, [0.2, 0.6, 0.0, 0.2], atol=0.015)


def test_an_action_mask_limits_the_choice(trained):
    import stigmergy

    env = stigmergy.parallel_env(**WORLD)
    observations, infos = env.reset(seed=0)
    for deterministic in (False, True):
        policy = agents.make("learned", model=str(trained), deterministic=deterministic)
        robot = "robot_0"
        space = env.action_space(robot)
        policy.reset(
            robot, env.observation_space(robot), space, np.random.default_rng(0), env.knowledge
        )
        mask = np.zeros(space.n, dtype=np.int8)
        mask[[1, 7]] = 1
        chosen = {policy.act(observations[robot] | {"action_mask": mask}) for _ in range(200)}
        assert chosen <= {1, 7} and (deterministic or chosen == {1, 7})


def test_the_fingerprint_is_the_model_files_sha256(trained, retrained, tmp_path):
    policy = agents.make("learned", model=str(trained))
    assert policy.fingerprint() == hashlib.sha256(trained.read_bytes()).hexdigest()
    moved = tmp_path / "same.zip"
    shutil.copy(trained, moved)
    assert agents.make("learned", model=str(moved)).fingerprint() == policy.fingerprint()
    shutil.copy(retrained, moved)  # another model behind the same path
    assert agents.make("learned", model=str(moved)).fingerprint() != policy.fingerprint()


def test_a_relative_model_path_is_read_from_the_current_directory(trained, tmp_path, monkeypatch):
    shutil.copy(trained, tmp_path / "ppo.zip")
    monkeypatch.chdir(tmp_path)
    assert (
        agents.make("learned", model="ppo.zip").fingerprint()
        == hashlib.sha256(trained.read_bytes()).hexdigest()
    )


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({}, "needs model="),
        ({"model": "missing.zip"}, "model file 'missing.zip' not found"),
        ({"model": 3}, "must be the path of a .zip file"),
        ({"model": "garbage.zip"}, "is not a saved Stable-Baselines3 model"),
    ],
)
def test_a_bad_model_is_one_line_naming_it(params, message, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "garbage.zip").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match=message) as caught:
        agents.make("learned", **params)
    assert "\n" not in str(caught.value)


def test_without_the_rl_extra_the_error_names_it(trained, monkeypatch):
    monkeypatch.setattr(learned, "_ACTORS", {})
    for name in [name for name in sys.modules if name.startswith("stable_baselines3")]:
        monkeypatch.setitem(sys.modules, name, None)  # as if it were not installed
    with pytest.raises(ValueError, match=r"pip install 'stigmergy\[rl\]'"):
        agents.make("learned", model=str(trained))


def test_a_model_of_another_action_space_is_refused_at_reset(trained):
    # Three levels of 1.5 units lay at most what four of 1 do: the same observation space.
    world = WORLD | {"n_deposit_levels": 3, "deposit_unit": 1.5}
    with pytest.raises(ValueError, match="chooses among 24 actions"):
        run_episode(world, {"policy": "learned", "model": str(trained)}, seed=0)


def test_the_command_line_runs_a_learned_team(trained, tmp_path, monkeypatch, capsys):
    shutil.copy(trained, tmp_path / "ppo.zip")
    monkeypatch.chdir(tmp_path)
    world = [f"--set={key}={value}" for key, value in WORLD.items()]
    assert main(["run", "--team", "learned", "--param", "model=ppo.zip", *world]) == 0
    assert "learned(model=ppo.zip) × 2" in capsys.readouterr().out
    assert main(["run", "--team", "learned", "--param", "model=other.zip", *world]) == 2
    error = capsys.readouterr().err.strip()
    assert error.startswith("stigmergy run: error: learned: model file 'other.zip' not found")
    assert "\n" not in error


def learned_sweep(model, folder, name):
    """The sweep command of a spec comparing reactive with ``model`` (copied into
    ``folder`` as ppo.zip), for the working directory ``folder``."""
    shutil.copy(model, folder / "ppo.zip")
    world = "\n".join(f"{key} = {value}" for key, value in WORLD.items())
    (folder / "spec.toml").write_text(
        f'name = "{name}"\nreplicates = 2\nmetric = "delivered"\n'
        f"[world]\n{world}\n"
        '[grid]\npolicy = ["reactive", { policy = "learned", model = "ppo.zip" }]\n'
    )
    return ["sweep", "spec.toml", "--workers", "1", "--results", "out", "--no-snapshot"]


def test_a_sweep_spec_compares_learned_with_reactive(trained, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    command = learned_sweep(trained, tmp_path, "learned-vs-reactive")
    assert main(command) == 0
    assert "4 episodes (2 configurations × 2 seeds): 4 run" in capsys.readouterr().out
    with ResultStore(tmp_path / "out") as store:
        teams = sorted(record.team[0]["policy"] for record in store.records().values())
    assert teams == ["learned", "learned", "reactive", "reactive"]
    assert main(command) == 0  # the same model: the stored episodes are reused
    assert "0 run, 4 already stored" in capsys.readouterr().out


def test_a_changed_model_file_reruns_the_sweeps_learned_episodes(
    trained, retrained, tmp_path, monkeypatch, capsys
):
    monkeypatch.chdir(tmp_path)
    command = learned_sweep(trained, tmp_path, "learned-model-change")
    assert main(command) == 0
    capsys.readouterr()
    shutil.copy(retrained, tmp_path / "ppo.zip")  # same path, other weights
    assert main(command) == 0
    out = capsys.readouterr().out
    # The reactive points are unchanged and reused; the learned ones are keyed by the
    # new file's hash and run again.
    assert "2 run, 2 already stored" in out, out


def test_a_model_whose_weights_do_not_fit_its_network_is_one_line(trained, tmp_path):
    """torch's own message lists every mismatched tensor over many lines."""
    import io
    import zipfile

    damaged = tmp_path / "damaged.zip"
    with zipfile.ZipFile(trained) as source, zipfile.ZipFile(damaged, "w") as target:
        for item in source.infolist():
            content = source.read(item.filename)
            if item.filename == "policy.pth":
                weights = torch.load(io.BytesIO(content), map_location="cpu")
                name = next(key for key in weights if key.endswith("weight"))
                weights[name] = torch.zeros(3, 3)
                buffer = io.BytesIO()
                torch.save(weights, buffer)
                content = buffer.getvalue()
            target.writestr(item, content)
    with pytest.raises(ValueError) as caught:
        agents.make("learned", model=str(damaged)).actor  # noqa: B018 - loads the model
    message = str(caught.value)
    assert message.startswith(f"learned: {str(damaged)!r}: its weights do not fit the network")
    assert "size mismatch" in message and "\n" not in message


@pytest.fixture(scope="module")
def maskable(tmp_path_factory):
    """A MaskablePPO model trained for 256 steps on the single-robot env with masks."""
    import gymnasium
    from sb3_contrib import MaskablePPO

    import stigmergy

    world = {key: value for key, value in WORLD.items() if key != "n_robots"}
    env = gymnasium.make(stigmergy.ENV_ID, observation_form="flat", **world)
    model = MaskablePPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=1, seed=0,
                        device="cpu")  # fmt: skip
    model.learn(256)
    path = tmp_path_factory.mktemp("model") / "maskable.zip"
    model.save(path)
    return path


def test_a_maskable_ppo_model_runs_and_keeps_to_the_masks(maskable):
    import stigmergy

    record = run_episode(WORLD, {"policy": "learned", "model": str(maskable)}, seed=4)
    assert record.steps > 0 and record.team[0]["policy"] == "learned"

    env = stigmergy.parallel_env(action_masks=True, **WORLD)
    observations, infos = env.reset(seed=2)
    team = {}
    for i, robot in enumerate(env.possible_agents):
        team[robot] = agents.make("learned", model=str(maskable), deterministic=i == 0)
        team[robot].reset(robot, env.observation_space(robot), env.action_space(robot),
                          np.random.default_rng(i), env.knowledge)  # fmt: skip
    overruled = 0  # steps where robot_0's greedy choice, unmasked, was forbidden
    while env.agents:
        actions = {robot: team[robot].act(observations[robot]) for robot in env.agents}
        for robot, action in actions.items():
            assert observations[robot]["action_mask"][action] == 1, (robot, action)
        greedy = {k: v for k, v in observations["robot_0"].items() if k != "action_mask"}
        overruled += int(observations["robot_0"]["action_mask"][team["robot_0"].act(greedy)] == 0)
        observations, *_ = env.step(actions)
    assert overruled > 0  # the mask did decide


@pytest.mark.parametrize("deterministic", [False, True])
def test_the_team_form_leaves_the_records_of_the_per_robot_form(trained, deterministic):
    from experiments.episodes.episode import simulate

    team = {"policy": "learned", "model": str(trained), "deterministic": deterministic}
    world = WORLD | {"n_robots": 5}
    batched, _ = simulate(world, team, 7, path="auto")
    per_robot, _ = simulate(world, team, 7, path="per_robot")
    assert (batched.path, per_robot.path) == ("batched", "per_robot")
    assert batched == per_robot
    assert batched.total("waits") < batched.steps * 5  # the robots did act


def test_the_team_form_decides_as_each_robot_does_under_masks(maskable):
    import stigmergy

    env = stigmergy.batched_env(action_masks=True, **(WORLD | {"n_robots": 5}))
    observations, info = env.reset(seed=3)
    team = learned.LearnedBatch(model=str(maskable))
    team.reset(env.robot_ids, env.observation_space, env.action_space,
               [np.random.default_rng(i) for i in range(5)], [env.knowledge] * 5)  # fmt: skip
    robots = [agents.make("learned", model=str(maskable)) for _ in range(5)]
    for i, robot in enumerate(robots):
        robot.reset(env.robot_ids[i], env.observation_space, env.action_space,
                    np.random.default_rng(i), env.knowledge)  # fmt: skip
    while not env.episode_over:
        actions = team.act_batch(observations)
        rows = [{key: value[i] for key, value in observations.items()} for i in range(5)]
        assert actions.tolist() == [robot.act(row) for robot, row in zip(robots, rows, strict=True)]
        assert observations["action_mask"][np.arange(5), actions].all()
        observations, *_ = env.step(actions)
