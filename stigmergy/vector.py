"""Many worlds in one step: a Gymnasium vector env of every robot of B worlds.

## Description
``stigmergy.vector_env(num_worlds=B, **world_keywords)`` holds B independent worlds of
one config and steps them all — every robot's motion, the heat, the pheromone physics
and every sensor — in one compiled call, spread over the cores (numba ``prange`` over
worlds, the GIL released), writing into buffers it allocated once. It is a
:class:`gymnasium.vector.VectorEnv` whose sub-environments are the robots: sub-env
``k = b · n + i`` is robot ``i`` of world ``b``, so ``num_envs = B · n_robots`` and every
array has ``B · n_robots`` rows, world-major; ``.reshape(B, n_robots, …)`` of any of
them is a view. Each world is the world of :func:`stigmergy.batched_env`: the same
config, physics, sensors and streams, so that for the same actions world ``b`` follows
the trajectory of a batched env reset with ``world_seeds(seed, B)[b]``.

## Seeds
``reset(seed=s)`` starts world ``b`` with the integer seed :func:`world_seeds` ``(s,
B)[b]``; each later episode of a world (an autoreset, or ``reset()`` without a seed) is
seeded from that world's own stream, as a batched env reset without a seed is. Without
any seed, the worlds start from fresh entropy.

## Buffers
The arrays a step returns are the env's buffers, overwritten by the next step: copy
what you keep (a rollout buffer does). ``torch.from_numpy`` reads them without a copy.

## Autoreset
Same-step (``metadata["autoreset_mode"]`` is ``AutoresetMode.SAME_STEP``): a world
whose episode ends in a step is reset within that step, so the observation returned
for its robots is the first of its next episode, while ``terminated``/``truncated``
say that the last one ended; ``infos["final_obs"]`` and ``infos["final_info"]`` hold,
for those robots, the episode's last observation and info (object arrays, None
elsewhere; ``infos["_final_obs"]`` and ``infos["_final_info"]`` are their masks), as
Gymnasium's own vector envs give them.

## Spaces
``single_observation_space`` and ``single_action_space`` are one robot's, as in
:func:`stigmergy.batched_env` (``observation_form`` ``"dict"`` or a vector form);
``observation_space`` and ``action_space`` are their batches.

## Action masks
With ``action_masks=True``, ``(B · n, 6 · n_deposit_levels)`` int8 masks are the
observation's ``action_mask`` key (dict form) or ``infos["action_mask"]`` (vector
forms); :meth:`VectorForagingEnv.action_masks` gives them as bool either way.

## Rewards, ends and infos
``rewards`` ``(B · n,)`` float32, ``terminations`` and ``truncations`` ``(B · n,)``
bool. ``infos``: ``counters`` ``(B · n, len(COUNTERS))`` int64 and ``step`` ``(B · n,)``
int64 (the steps taken in the episode each robot is in), on every step and reset;
``action_mask`` as above; ``final_obs``/``final_info`` on a step where a world ended.

## Threads
The worlds are spread over ``threads`` threads of numba's ``workqueue`` layer, which
this module selects unless ``NUMBA_THREADING_LAYER`` is set (its idle threads sleep
rather than spin); that layer runs one parallel call at a time, so one process steps
its vector envs from one thread.

## Limits
Worlds whose pheromone fields would be kept in tiles (very large teams) and sensor
tables other than the built-in one are the batched env's alone.
"""

from __future__ import annotations

import os
from functools import cache
from typing import Any

import numba
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from stigmergy import bundles, jit_cache, stepping
from stigmergy.batched import BatchedForagingEnv, episode_streams
from stigmergy.config import ForagingConfig
from stigmergy.constants import N_MOTIONS
from stigmergy.counters import Counter
from stigmergy.forms import encode
from stigmergy.kernels import SensorReadings, StepBuffers, WorldArrays
from stigmergy.masks import motion_masks_of
from stigmergy.world import World

#: ``ended`` of a world after a step: still running, every target delivered, out of time.
RUNNING, TERMINATED, TRUNCATED = 0, 1, 2

if "NUMBA_THREADING_LAYER" not in os.environ:
    # numba's own thread pool, whose idle threads sleep: the OpenMP layer it would pick
    # first spins its threads while they wait, and on cores busy with other work two
    # threads then stepped 64 worlds 4.6× slower than one (workqueue: 1.4× faster).
    # Read at the first parallel call of the process; NUMBA_THREADING_LAYER overrides.
    numba.config.THREADING_LAYER = "workqueue"


def world_seeds(seed: int, num_worlds: int) -> list[int]:
    """The integer seed of each world's first episode after ``reset(seed=seed)``: world
    ``b``'s is drawn from ``numpy.random.SeedSequence(seed).spawn(num_worlds)[b]``."""
    children = np.random.SeedSequence(seed).spawn(num_worlds)
    return [int(child.generate_state(1, np.uint64)[0] >> np.uint64(1)) for child in children]


class VectorForagingEnv(VectorEnv):
    """Every robot of ``num_worlds`` worlds as one Gymnasium vector env; see the module.

    Args:
        num_worlds: B, the worlds stepped together.
        config, observation_form, action_masks, world, world keywords: those of
            :func:`stigmergy.batched_env` (the engine is the fast one).
        threads: Threads that step the worlds (default: one per core, at most one per
            world); 1 on a machine whose cores are busy with other work, where threads
            that wait for each other cost more than they share.
        autoreset: False leaves a world that ended as it is, for the caller to reset
            with :meth:`reset_worlds` before the next step (``AutoresetMode.DISABLED``;
            TorchRL resets its envs so).
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(
        self,
        num_worlds: int = 1,
        config: ForagingConfig | None = None,
        *,
        observation_form: str = "dict",
        action_masks: bool = False,
        threads: int | None = None,
        autoreset: bool = True,
        **world_keywords: Any,
    ) -> None:
        for name, value in (("num_worlds", num_worlds), ("threads", threads)):
            if value is None and name == "threads":
                continue
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"{name}={value!r}: must be an integer >= 1")
        # One batched env checks the arguments and holds the config, spaces and layout.
        template = BatchedForagingEnv(
            config, observation_form=observation_form, action_masks=action_masks,
            engine="fast", **world_keywords,
        )  # fmt: skip
        if "render_mode" in world_keywords:
            raise ValueError("render_mode: the vector env does not render; render a batched env")
        self.config, self._template = template.config, template
        self.num_worlds, self.n_robots = int(num_worlds), template.n_robots
        self.num_envs = self.num_worlds * self.n_robots
        self.observation_form, self.with_masks = observation_form, action_masks
        self.single_observation_space = template.observation_space
        self.single_action_space = template.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.n_actions = int(self.single_action_space.n)
        self._seeders: list[np.random.Generator | None] = [None] * self.num_worlds
        probe = World(self.config, episode_streams(0, None)[0], template.fixed_layout, "fast")
        if probe.storage != "dense":
            raise ValueError(
                "the vector env steps dense pheromone fields; this world keeps them in tiles "
                "(pheromone_storage='tiled', or a team too large for dense fields)"
            )
        self._allocate(probe)
        self._started = False
        self.autoreset = bool(autoreset)
        if not self.autoreset:
            self.metadata = {**self.metadata, "autoreset_mode": AutoresetMode.DISABLED}
        self.threads = min(int(threads or numba.config.NUMBA_NUM_THREADS), self.num_worlds)
        parallel_step, parallel_observe, serial_step, serial_observe = vector_kernels()
        self._step_kernel, self._observe_kernel = (
            (serial_step, serial_observe) if self.threads == 1
            else (parallel_step, parallel_observe)
        )  # fmt: skip

    # -- Gymnasium's VectorEnv -------------------------------------------------------------

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Start an episode in every world (module docstring, "Seeds").

        Args:
            seed: One integer for all worlds (:func:`world_seeds`), a list of one seed
                (or None) per world, or None.
        """
        seeds = self._seeds(seed)
        for b, world_seed in enumerate(seeds):
            self._load(b, self._new_world(world_seed, b))
        self._terminated[:] = self._truncated[:] = False
        self._observe(np.ones(self.num_worlds, dtype=np.bool_))
        self._started = True
        return self._observations(), self._infos()

    def step(self, actions: Any) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict]:
        """Apply one action id per robot of every world; see the module docstring.

        Args:
            actions: ``(B · n,)`` or ``(B, n)`` integer ids of the single action space.

        Raises:
            ValueError: naming the first robot whose action is out of range, or the
                shape or dtype of ``actions``; nothing has changed then.
            RuntimeError: before the first reset.
        """
        if not self._started:
            raise RuntimeError("call reset() before step()")
        if not self.autoreset and self._ended.any():
            b = int(np.flatnonzero(self._ended)[0])
            raise RuntimeError(
                f"the episode of world {b} is over; reset it (reset_worlds) before the next step"
            )
        ids = actions if type(actions) is np.ndarray else np.asarray(actions)
        if ids.shape != self._actions.shape and ids.shape != self._flat_shape:
            raise ValueError(
                f"actions must be one action id per robot of every world, shape "
                f"({self.num_envs},) or ({self.num_worlds}, {self.n_robots}); got shape {ids.shape}"
            )
        if ids.dtype.kind not in "iu":
            raise ValueError(f"actions must be integer action ids; got dtype {ids.dtype}")
        # Cast as numpy casts (a negative or huge id stays out of range); the kernel
        # checks every id before it steps any world.
        self._actions[...] = ids.reshape(self._actions.shape)
        if self.threads > 1:
            numba.set_num_threads(self.threads)
        ended = self._step_kernel(self._state)
        if ended < 0:
            self._refuse(ids.reshape(-1), -1 - ended)
        infos = self._infos()
        if ended and self.autoreset:
            self._autoreset(np.flatnonzero(self._ended), infos)
        flat = self._flat
        return self._observations(), flat["rewards"], flat["terminated"], flat["truncated"], infos

    def reset_worlds(self, which: Any) -> tuple[Any, dict[str, Any]]:
        """Start the next episode of the worlds ``which`` selects (a ``(B,)`` bool mask),
        each from its own stream, the others left as they are; returns the observations
        and infos of every world.

        Raises:
            ValueError: ``which`` is not a ``(B,)`` bool mask.
            RuntimeError: before the first reset.
        """
        if not self._started:
            raise RuntimeError("call reset() before reset_worlds()")
        mask = np.asarray(which)
        if mask.shape != (self.num_worlds,) or mask.dtype != np.bool_:
            raise ValueError(
                f"which must be a ({self.num_worlds},) bool mask of the worlds to reset; got "
                f"shape {mask.shape}, dtype {mask.dtype}"
            )
        for b in np.flatnonzero(mask).tolist():
            self._load(b, self._new_world(None, b))
            self._terminated[b] = self._truncated[b] = False
        self._observe(mask)
        return self._observations(), self._infos()

    def action_masks(self) -> np.ndarray:
        """``(B · n, 6 · n_deposit_levels)`` bool — which actions can change each world now
        (:mod:`stigmergy.masks`), whether or not ``action_masks`` is on."""
        w = WorldArrays(*self._world)  # the stacks, by name
        delivered_a = w.counters[..., Counter.DELIVERIES_A].sum(axis=-1)
        type_b = self.config.collect_type_b & (delivered_a == self.config.n_type_a)
        motions = motion_masks_of(
            w.solid, w.occupancy, w.resource_at, w.goal, w.resource_type, w.robot_pos,
            w.robot_heading, w.robot_load, type_b,
        )  # fmt: skip
        return np.tile(motions.reshape(self.num_envs, N_MOTIONS), (1, self.config.n_deposit_levels))

    def close_extras(self, **kwargs: Any) -> None:
        self._template.close()

    @property
    def knowledge(self) -> Any:
        """What every robot knows a priori of its world (the batched env's ``knowledge``)."""
        return self._template.knowledge

    # -- worlds ---------------------------------------------------------------------------

    def _new_world(self, seed: int | None, b: int) -> World:
        """World ``b``'s next episode (its first with ``seed``, else from its stream)."""
        streams, self._seeders[b] = episode_streams(seed, self._seeders[b])
        return World(self.config, streams, self._template.fixed_layout, "fast")

    def _seeds(self, seed: Any) -> list[int | None]:
        if seed is None:
            return [None] * self.num_worlds
        if isinstance(seed, (list, tuple)):
            if len(seed) != self.num_worlds:
                raise ValueError(
                    f"seed: a list of {len(seed)} seeds for {self.num_worlds} worlds; give one "
                    "per world, or one integer for all"
                )
            return list(seed)
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed={seed!r}: must be a non-negative integer, a list, or None")
        return list(world_seeds(int(seed), self.num_worlds))

    def _allocate(self, world: World) -> None:
        """The stacked arrays of every world, shaped after ``world``'s, and the shared
        tables; allocated once."""
        engine, B, n = world.engine, self.num_worlds, self.n_robots

        def stack(array: np.ndarray) -> np.ndarray:
            return np.zeros((B, *np.shape(array)), dtype=np.asarray(array).dtype)

        self._world = tuple(stack(a) for a in engine.arrays)
        self._buffers = tuple(stack(a) for a in engine.buffers)
        physics, rules = engine._step_args[0], engine._step_args[1]
        live, total, keep, share, flush_below, deposit_unit = physics
        self._physics = (stack(live), stack(total), stack(keep), stack(share),
                         flush_below, deposit_unit)  # fmt: skip
        near_goal, laser, heat_offsets, heat_gradient, heat_shifts, priority, streams = rules[:7]
        self._rules = (stack(near_goal), laser, heat_offsets, heat_gradient, heat_shifts,
                       stack(priority), stack(streams), rules[7], rules[8], rules[9])  # fmt: skip
        draw, _, colour_scale, low, span, colour, thermal = engine._noise[:7]
        pheromone_low, pheromone_span, own, others = engine._noise[9:]
        self._noise = (draw, colour_scale, low, span, stack(colour), stack(thermal),
                       pheromone_low, pheromone_span, stack(own), stack(others))  # fmt: skip
        self._tables = tuple(engine.tables)
        layouts = engine._fused_outputs
        self._readings = tuple(np.zeros((B, *shape), dtype=dtype) for shape, dtype in layouts)
        self._fields = stack(world.state.pheromone)
        self._spare = stack(world.state.pheromone)
        self._parity = np.zeros(B, dtype=np.int64)
        self._status = np.zeros((B, 2), dtype=np.int64)  # steps, targets left
        self._actions = np.zeros((B, n), dtype=np.int64)
        self._motion, self._level = np.zeros((B, n), np.int64), np.zeros((B, n), np.int64)
        self._rewards = np.zeros((B, n), dtype=np.float32)
        self._ended = np.zeros(B, dtype=np.int8)
        self._terminated = np.zeros((B, n), dtype=np.bool_)
        self._truncated = np.zeros((B, n), dtype=np.bool_)
        self._step_of = np.zeros((B, n), dtype=np.int64)
        self._flat_shape = (B * n,)
        # What a step returns: views of the buffers, one row per robot, made once.
        pairs = zip(SensorReadings._fields, self._readings, strict=True)
        self._views = {key: r.reshape(B * n, *r.shape[2:]) for key, r in pairs}
        self._flat = {
            "rewards": self._rewards.reshape(-1), "terminated": self._terminated.reshape(-1),
            "truncated": self._truncated.reshape(-1), "step": self._step_of.reshape(-1),
            "counters": WorldArrays(*self._world).counters.reshape(B * n, -1),
        }  # fmt: skip
        # Every buffer above, as the one argument of the compiled step (stigmergy.bundles).
        self._state = bundles.vector_bundle(
            actions=self._actions, n_actions=self.n_actions, motion=self._motion,
            level=self._level, rewards=self._rewards, ended=self._ended,
            terminated=self._terminated, truncated=self._truncated, step_of=self._step_of,
            fields=self._fields, spare=self._spare, parity=self._parity, physics=self._physics,
            rules=self._rules, world=self._world, buffers=self._buffers, noise=self._noise,
            tables=self._tables, readings=self._readings, status=self._status,
            max_cycles=int(self.config.max_cycles),
        )  # fmt: skip

    def _load(self, b: int, world: World) -> None:
        """Put ``world`` (just reset) into slot ``b`` of the stacks."""
        engine = world.engine
        for stack, array in zip(self._world, engine.arrays, strict=True):
            stack[b] = array
        for stack, array in zip(self._buffers, engine.buffers, strict=True):
            stack[b] = array
        live, total, keep, share = self._physics[:4]
        live[b], total[b] = True, 0.0
        keep[b], share[b] = world.physics.keep, world.physics.share
        self._rules[0][b] = world.near_goal
        self._rules[6][b] = world.packed_streams()
        self._fields[b], self._spare[b], self._parity[b] = world.state.pheromone, 0.0, 0
        self._status[b] = (world.state.step, world.targets_left)
        self._step_of[b] = world.state.step
        self._ended[b] = RUNNING  # its flags keep saying how the last episode ended

    def _observe(self, which: np.ndarray) -> None:
        if self.threads > 1:
            numba.set_num_threads(self.threads)
        self._observe_kernel(which, self._state)

    def _autoreset(self, ended: np.ndarray, infos: dict[str, Any]) -> None:
        """Reset the worlds that ended this step, keeping their last observation and info."""
        rows = (ended[:, None] * self.n_robots + np.arange(self.n_robots)).ravel()
        last = self._observations()
        final_obs = np.full(self.num_envs, None, dtype=object)
        final_info = np.full(self.num_envs, None, dtype=object)
        for k in rows.tolist():
            if isinstance(last, dict):
                final_obs[k] = {key: value[k].copy() for key, value in last.items()}
            else:
                final_obs[k] = last[k].copy()
            final_info[k] = {key: value[k].copy() for key, value in infos.items()}
        mask = np.zeros(self.num_envs, dtype=np.bool_)
        mask[rows] = True
        infos.update(final_obs=final_obs, _final_obs=mask, final_info=final_info,
                     _final_info=mask.copy())  # fmt: skip
        for b in ended.tolist():
            self._load(b, self._new_world(None, b))
        which = np.zeros(self.num_worlds, dtype=np.bool_)
        which[ended] = True
        self._observe(which)
        infos["counters"] = self._flat["counters"].copy()
        infos["step"] = self._flat["step"].copy()
        if self.with_masks and self.observation_form != "dict":
            infos["action_mask"] = self.action_masks().astype(np.int8)

    # -- outputs ---------------------------------------------------------------------------

    def _refuse(self, ids: np.ndarray, k: int) -> None:
        """Raise the error of sub-env ``k``'s action id, the first the kernel refused."""
        b, i = divmod(k, self.n_robots)
        raise ValueError(
            f"action {ids[k]} of robot {i} of world {b} (sub-env {k}) is outside "
            f"Discrete({self.n_actions}): give an integer 0…{self.n_actions - 1}"
        )

    def _observations(self) -> Any:
        if self.observation_form != "dict":
            return encode(self.observation_form, self._views, self._template._readings)
        if self.with_masks:
            return {**self._views, "action_mask": self.action_masks().astype(np.int8)}
        return self._views

    def _infos(self) -> dict[str, Any]:
        infos: dict[str, Any] = {"counters": self._flat["counters"], "step": self._flat["step"]}
        if self.with_masks and self.observation_form != "dict":
            infos["action_mask"] = self.action_masks().astype(np.int8)
        return infos


def make_vec(num_envs: int = 1, max_episode_steps: int | None = None, **kwargs: Any) -> Any:
    """``gymnasium.make_vec("stigmergy/Foraging-v0", num_envs=B,
    vectorization_mode="vector_entry_point")``: B worlds (``num_envs`` counts worlds;
    the env's own ``num_envs`` counts robots, B · n_robots). ``max_episode_steps``, which
    Gymnasium passes from the registered spec, is the worlds' ``max_cycles`` unless that
    is given."""
    if max_episode_steps is not None and "config" not in kwargs:
        kwargs.setdefault("max_cycles", max_episode_steps)
    return VectorForagingEnv(num_envs, **kwargs)


# -- the compiled step over worlds -----------------------------------------------------------


def _slot(group: str, size: int, shared: tuple[int, ...] = ()) -> str:
    """``(group[0][b], group[1][b], …)``: world ``b``'s members of a stacked group (those
    in ``shared`` are the same for every world)."""
    members = [f"{group}[{k}]" if k in shared else f"{group}[{k}][b]" for k in range(size)]
    return "(" + ", ".join(members) + ",)"


_VECTOR_KERNELS = """from numba import prange

from stigmergy.constants import N_MOTIONS


@njit(nogil=True, inline="always")
def arguments(b, physics, rules, world, noise, readings):
    phys = {physics}
    rule = {rules}
    arrays = {world}
    draw, scale, low, span, colour, thermal, p_low, p_span, own, others = noise
    streams, collect_b, n_type_a = rules[6], rules[7], rules[8]
    sensing = (draw, streams[b], scale, low, span, colour[b], thermal[b], collect_b, n_type_a,
               p_low, p_span, own[b], others[b])
    return phys, rule, arrays, sensing, {readings}
"""

#: The step and the observation over worlds, written out twice: over threads
#: (``parallel=True``), and in the calling thread, which one thread is best served by
#: (no hand-over to a worker thread, whose wake-up on busy cores costs a time slice).
_OVER_WORLDS = """

@njit(cache=CACHE, nogil=True{options})
def step{suffix}(state):
    actions, n_actions, motion, level = state.actions, state.n_actions, state.motion, state.level
    rewards, ended, terminated, truncated = (state.rewards, state.ended, state.terminated,
                                             state.truncated)
    step_of, fields, spare, parity = state.step_of, state.fields, state.spare, state.parity
    physics, rules, world, buffers = state.physics, state.rules, state.world, state.buffers
    noise, tables, readings, status = state.noise, state.tables, state.readings, state.status
    max_cycles = state.max_cycles
    n = actions.shape[1]
    # Every id is checked before any world moves: -1 - k names the first refused.
    for b in range(actions.shape[0]):
        for i in range(n):
            if not 0 <= actions[b, i] < n_actions:
                return -1 - (b * n + i)
    for b in prange(actions.shape[0]):
        for i in range(n):
            level[b, i], motion[b, i] = divmod(actions[b, i], N_MOTIONS)
        phys, rule, arrays, sensing, reading = arguments(b, physics, rules, world, noise,
                                                         readings)
        if parity[b] == 0:
            now, new = fields[b], spare[b]
        else:
            now, new = spare[b], fields[b]
        _, deliveries = step_world(motion[b], level[b], rewards[b], now, new, phys, rule,
                                   arrays, {buffers})
        parity[b] = 1 - parity[b]
        status[b, 0] += 1
        status[b, 1] -= deliveries
        observe_world(new, phys[1], sensing, arrays, tables, reading)
        done = 1 if status[b, 1] == 0 else (2 if status[b, 0] >= max_cycles else 0)
        ended[b] = done
        for i in range(n):
            terminated[b, i] = done == 1
            truncated[b, i] = done == 2
            step_of[b, i] = status[b, 0]
    n_ended = 0
    for b in range(actions.shape[0]):
        if ended[b] != 0:
            n_ended += 1
    return n_ended


@njit(cache=CACHE, nogil=True{options})
def observe{suffix}(which, state):
    fields, spare, parity, physics = state.fields, state.spare, state.parity, state.physics
    rules, world, noise, tables = state.rules, state.world, state.noise, state.tables
    readings = state.readings
    for b in prange(which.shape[0]):
        if which[b]:
            phys, _, arrays, sensing, reading = arguments(b, physics, rules, world, noise,
                                                          readings)
            now = fields[b] if parity[b] == 0 else spare[b]
            observe_world(now, phys[1], sensing, arrays, tables, reading)
"""


@cache
def vector_kernels() -> tuple[Any, Any, Any, Any]:
    """The compiled ``step`` and ``observe`` over every world — over threads, then in the
    calling thread — cached on disk under the sources they compile
    (:mod:`stigmergy.jit_cache`)."""
    slots = dict(
        physics=_slot("physics", 6, shared=(4, 5)),
        rules=_slot("rules", 10, shared=(1, 2, 3, 4, 7, 8, 9)),
        world=_slot("world", len(WorldArrays._fields)),
        buffers=_slot("buffers", len(StepBuffers._fields)),
        readings=_slot("readings", len(SensorReadings._fields)),
    )
    body = _VECTOR_KERNELS.format(**slots) + "".join(
        _OVER_WORLDS.format(options=options, suffix=suffix, buffers=slots["buffers"])
        for options, suffix in ((", parallel=True", ""), ("", "_serial"))
    )
    # The bundle's class keys the module too: its file defines the type the body reads.
    names = {"step_world": stepping.step_world, "observe_world": stepping.observe_world,
             "VectorBundle": bundles.VectorBundle}  # fmt: skip
    module = jit_cache.compile_module("vector_step", body, names)
    return module.step, module.observe, module.step_serial, module.observe_serial
