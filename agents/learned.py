"""``learned``: robots driven by a trained Stable-Baselines3 model.

The model is any actor-critic policy of Stable-Baselines3 or SB3-Contrib (PPO, A2C,
MaskablePPO) trained on one of this world's vector observation forms (``flat``,
``normalised`` or ``gymnasium``, :mod:`stigmergy.forms`), for example by
``examples/train_ppo.py``. It needs the ``rl`` extra: ``pip install 'stigmergy[rl]'``.

Parameters (``--param`` on the command line, keys of a team table in a spec):

* ``model`` — path of the ``.zip`` file that ``model.save(path)`` wrote; a relative
  path is read from the current directory.
* ``deterministic`` — take the most probable action instead of sampling (default false).

How it acts:

* The robot's Dict observation is turned into the form the model was trained on, which
  is recognised by its space (the spaces of the forms differ in bounds or dtype, and
  depend on the sensors only, not on the team).
* The actor's logits are computed without gradients; a policy network made of linear
  layers and element-wise activations (SB3's ``MlpPolicy``, the usual case) is run in
  numpy, which costs a few microseconds per robot instead of a torch call's tens.
* The robots of a team that run the same model decide in one forward pass a step
  (:class:`LearnedBatch`, the batched twin the experiments use): each row is computed
  exactly as it is alone, so the records are those of the per-robot form.
* The action is drawn from those probabilities with the policy's own generator, so the
  same episode seed gives the same record; torch's global generator is never used.
* An observation carrying an ``action_mask`` (PettingZoo's convention: 1 = allowed)
  restricts the draw, and the argmax, to the allowed actions.
* All robots of a process that load the same file share one copy of the network,
  cached by the file's SHA-256, which is also the policy's :meth:`~LearnedPolicy.fingerprint`:
  a changed model file is a changed policy.
"""

from __future__ import annotations

import hashlib
import io
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from agents.base import Policy
from agents.batch import BatchPolicy
from agents.params import Param
from stigmergy.forms import VECTOR_FORMS, encode, vector_space
from stigmergy.spaces import OBSERVATION_KEYS

INSTALL_HINT = "pip install 'stigmergy[rl]'"

#: Logits of a batch: (n, D) float32 observations → (n, n_actions) float64.
Forward = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Actor:
    """The part of a trained model that chooses actions.

    Attributes:
        observation_space: The space the model was trained on.
        n_actions: Size of its ``Discrete`` action space.
        logits: Its forward pass, see :data:`Forward`.
        engine: ``"numpy"`` or ``"torch"``: what runs the forward pass.
    """

    observation_space: spaces.Space
    n_actions: int
    logits: Forward
    engine: str


#: One actor per model file content in this process: SHA-256 → actor.
_ACTORS: dict[str, Actor] = {}


_DETERMINISTIC = Param("deterministic", bool, False, "Take the model's most likely action.")


class _Model:
    """What both forms of the learned policy hold: the shared actor of a model file, its
    fingerprint, and the observation form its robots' spaces call for."""

    def __init__(self, model: str | os.PathLike | None = None, deterministic: bool = False):
        super().__init__()
        self.model_path, self._sha256, self.actor = _shared_actor(model)
        self.deterministic = _DETERMINISTIC.check(deterministic)

    def fingerprint(self) -> str:
        """SHA-256 (hex) of the model file: what this policy loads beside its code."""
        return self._sha256

    def on_reset(self) -> None:
        """Check that the model fits the robots' spaces, and pick its observation form.

        Raises:
            ValueError: when the model was trained on other observations or actions.
        """
        self._form, self._readings = fitting_form(
            self.actor, self.model_path, self.observation_space, self.action_space
        )


class LearnedPolicy(_Model, Policy):
    """A robot driven by a Stable-Baselines3 actor-critic model (see the module docstring).

    Its batched twin, :class:`LearnedBatch`, decides for every robot of a team that
    loads the same model in one forward pass, and leaves the same records.

    Args:
        model: Path of the saved model (``.zip``); relative to the current directory.
        deterministic: Take the most probable allowed action instead of sampling.

    Raises:
        ValueError: for a model file that is missing, unreadable or not a model this
            policy can run, or when the ``rl`` extra is not installed.
    """

    name = "learned"
    batched = "agents.learned:LearnedBatch"

    def act(self, observation: Mapping[str, np.ndarray]) -> int:
        """The action id for this step's observation (see the module docstring)."""
        self.behaviour = "learned"
        readings = {key: np.asarray(observation[key])[None] for key in OBSERVATION_KEYS}
        mask = observation.get("action_mask")
        masks = None if mask is None else np.asarray(mask)[None]
        logits = self.actor.logits(encode(self._form, readings, self._readings))
        return int(choose(logits, masks, self.deterministic, [self.rng])[0])


class LearnedBatch(_Model, BatchPolicy):
    """The robots of a team that run one model, decided in one forward pass a step.

    Row ``i`` gets what :class:`LearnedPolicy` with robot ``i``'s generator would choose
    from its observation: the network computes each row as it computes one alone, and
    each robot draws from its own generator, so both forms leave the same records.

    Args:
        model: Path of the saved model (``.zip``); relative to the current directory.
        deterministic: Take the most probable allowed action instead of sampling.
    """

    name = "learned"
    behaviours = ("learned",)

    def act_batch(self, observations: Mapping[str, np.ndarray]) -> np.ndarray:
        """(n,) int64 action ids, one per row of ``observations`` (a dict of ``(n, ...)``
        readings, with ``action_mask`` when the world gives masks)."""
        readings = {key: np.asarray(observations[key]) for key in OBSERVATION_KEYS}
        mask = observations.get("action_mask")
        logits = self.actor.logits(encode(self._form, readings, self._readings))
        self.behaviour_codes = np.zeros(self.n_robots, dtype=np.int64)
        return choose(logits, None if mask is None else np.asarray(mask), self.deterministic,
                      self.rngs)  # fmt: skip


def _shared_actor(model: Any) -> tuple[Path, str, Actor]:
    """The model's path, the SHA-256 of its content, and its actor, loaded once per
    content in this process.

    Raises:
        ValueError: naming the bad ``model`` (see :func:`load_actor`).
    """
    if model is None:
        raise ValueError("learned: needs model=<path of a saved Stable-Baselines3 .zip>")
    if not isinstance(model, str | os.PathLike):
        raise ValueError(f"learned: model={model!r}: must be the path of a .zip file")
    path = Path(model)
    content = _read_model(path)
    sha256 = hashlib.sha256(content).hexdigest()
    if sha256 not in _ACTORS:
        _ACTORS[sha256] = load_actor(content, path)
    return path, sha256, _ACTORS[sha256]


def fitting_form(
    actor: Actor, path: Path, observation_space: spaces.Space, action_space: spaces.Space
) -> tuple[str, spaces.Dict]:
    """The vector form whose space is the one ``actor`` was trained on, and the Dict of
    the readings it encodes.

    Raises:
        ValueError: when the model was trained on other observations or actions.
    """
    readings = spaces.Dict({key: observation_space[key] for key in OBSERVATION_KEYS})
    offered = {form: vector_space(form, readings) for form in VECTOR_FORMS}
    expected = actor.observation_space
    matching = [form for form, space in offered.items() if space == expected]
    if not matching:
        raise ValueError(
            f"learned: {path} was trained on observations {expected}, none of "
            f"this world's forms: {', '.join(f'{f} {s}' for f, s in offered.items())}"
        )
    n_actions = getattr(action_space, "n", None)
    if n_actions != actor.n_actions:
        raise ValueError(
            f"learned: {path} chooses among {actor.n_actions} actions; "
            f"this world has {action_space}"
        )
    return matching[0], readings


def choose(
    logits: np.ndarray,
    masks: np.ndarray | None,
    deterministic: bool,
    rngs: Sequence[np.random.Generator],
) -> np.ndarray:
    """(n,) int64 — each row's action: the most probable allowed one, or one draw from
    the softmax of its allowed logits with that row's generator.

    Args:
        logits: (n, A) float64.
        masks: (n, A), nonzero where allowed (PettingZoo's convention), or None.
        deterministic: Take the argmax instead of drawing.
        rngs: One generator per row; each is drawn from once (not when deterministic).
    """
    if masks is not None:
        logits = np.where(masks > 0, logits, -np.inf)
    if deterministic:
        return np.argmax(logits, axis=1)
    weights = np.exp(logits - logits.max(axis=1)[:, None])
    cumulative = weights.cumsum(axis=1)
    draws = np.array([rng.random() for rng in rngs])
    # The entries at or below the draw, as searchsorted(side="right") counts them: a draw
    # of exactly a boundary goes past an entry of weight 0.
    below = cumulative <= (draws * cumulative[:, -1])[:, None]
    return np.count_nonzero(below, axis=1).astype(np.int64, copy=False)


def sample_categorical(logits: np.ndarray, rng: np.random.Generator) -> int:
    """One draw from the softmax of ``logits`` ((A,) float, -inf for excluded entries)."""
    return int(choose(np.asarray(logits)[None], None, False, [rng])[0])


def _read_model(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except FileNotFoundError:
        where = "" if path.is_absolute() else f" (relative paths are read from {os.getcwd()})"
        raise ValueError(f"learned: model file {str(path)!r} not found{where}") from None
    except OSError as error:
        raise ValueError(
            f"learned: model file {str(path)!r} cannot be read: {error.strerror}"
        ) from None


def load_actor(content: bytes, path: Path) -> Actor:
    """The actor of a saved Stable-Baselines3 model (the bytes of its ``.zip``).

    Raises:
        ValueError: when the ``rl`` extra is missing, or the file is not a saved
            actor-critic model with a ``Discrete`` action space and a ``Box`` observation.
    """
    try:
        import torch
        from stable_baselines3.common.save_util import load_from_zip_file
    except ImportError as error:
        raise ValueError(f"learned: needs the rl extra ({INSTALL_HINT}): {error}") from None
    try:
        data, parameters, _ = load_from_zip_file(io.BytesIO(content), device="cpu")
    except Exception:  # noqa: BLE001 - any failure means "not a saved model"
        # The loader's own message names a buffer, not the file: leave it out.
        raise ValueError(f"learned: {str(path)!r} is not a saved Stable-Baselines3 model") from None
    policy_class = data.get("policy_class") if data else None
    if not (isinstance(policy_class, type) and issubclass(policy_class, _actor_critic_classes())):
        raise ValueError(
            f"learned: {str(path)!r} holds {getattr(policy_class, '__name__', policy_class)}; "
            "learned runs actor-critic models (PPO, A2C, MaskablePPO)"
        )
    observation_space, action_space = data["observation_space"], data["action_space"]
    if not isinstance(action_space, spaces.Discrete) or not isinstance(
        observation_space, spaces.Box
    ):
        raise ValueError(
            f"learned: {str(path)!r} maps {observation_space} to {action_space}; learned "
            "runs models of flat (Box) observations and Discrete actions"
        )
    # Inference needs no optimiser, and building one of torch's imports its compiler,
    # several seconds per process: a stand-in takes its place.
    kwargs = {**data.get("policy_kwargs", {}), "optimizer_class": _NoOptimizer}
    policy = policy_class(observation_space, action_space, lambda _: 0.0, **kwargs)
    try:
        policy.load_state_dict(parameters["policy"])
    except (RuntimeError, KeyError) as error:  # torch lists every mismatched tensor
        first = str(error).strip().splitlines()
        detail = next((line.strip() for line in first[1:] if line.strip()), first[0] if first
                      else type(error).__name__)  # fmt: skip
        raise ValueError(
            f"learned: {str(path)!r}: its weights do not fit the network its settings describe "
            f"({detail})"
        ) from None
    policy.set_training_mode(False)
    logits = _numpy_forward(policy, torch)
    engine = "numpy"
    if logits is None:
        logits, engine = _torch_forward(policy, torch), "torch"
    return Actor(observation_space, int(action_space.n), logits, engine)


def _actor_critic_classes() -> tuple[type, ...]:
    """The policy classes whose networks :func:`load_actor` knows how to run.

    SB3-Contrib's masked policy is not a subclass of SB3's ``ActorCriticPolicy`` but has
    the same parts (a features extractor, an ``MlpExtractor`` and an ``action_net``);
    the mask is applied by the caller, not by the network.
    """
    from stable_baselines3.common.policies import ActorCriticPolicy

    try:
        from sb3_contrib.common.maskable.policies import MaskableActorCriticPolicy
    except ImportError:  # SB3-Contrib is part of the rl extra, but PPO models run without it
        return (ActorCriticPolicy,)
    return (ActorCriticPolicy, MaskableActorCriticPolicy)


class _NoOptimizer:
    def __init__(self, parameters: Any, **kwargs: Any) -> None:
        pass


def _numpy_forward(policy: Any, torch: Any) -> Forward | None:
    """The actor's logits in numpy, when its layers are all ones numpy can run:
    a flattening feature extractor, linear layers and element-wise activations."""
    from stable_baselines3.common.torch_layers import FlattenExtractor

    if not isinstance(policy.pi_features_extractor, FlattenExtractor):
        return None
    activations = {
        torch.nn.Tanh: np.tanh,
        torch.nn.ReLU: lambda x: np.maximum(x, 0.0),
        torch.nn.Identity: lambda x: x,
    }
    layers: list[Callable[[np.ndarray], np.ndarray]] = []
    for module in (*policy.mlp_extractor.policy_net, policy.action_net):
        if isinstance(module, torch.nn.Linear):
            weight = module.weight.detach().numpy().T.astype(np.float64)
            bias = module.bias.detach().numpy().astype(np.float64)
            layers.append(lambda x, w=weight, b=bias: x @ w + b)
        elif type(module) in activations:
            layers.append(activations[type(module)])
        else:
            return None

    def logits(observations: np.ndarray) -> np.ndarray:
        # (n, 1, D): matmul then runs one product per row, each exactly as for one row
        # alone; one (n, D) product may sum in another order and differ in the last bit.
        values = observations.astype(np.float64)[:, None, :]
        for layer in layers:
            values = layer(values)
        return values[:, 0, :]

    return logits


def _torch_forward(policy: Any, torch: Any) -> Forward:
    from stable_baselines3.common.preprocessing import preprocess_obs

    def one(observation: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            tensor = preprocess_obs(
                torch.as_tensor(observation, dtype=torch.float32),
                policy.observation_space,
                policy.normalize_images,
            )
            latent = policy.mlp_extractor.forward_actor(policy.pi_features_extractor(tensor))
            return policy.action_net(latent).numpy().astype(np.float64)

    def logits(observations: np.ndarray) -> np.ndarray:
        # Row by row: torch's batched products may round otherwise than one row's.
        return np.concatenate([one(row[None]) for row in observations])

    return logits
