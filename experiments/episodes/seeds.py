"""Every random stream of an experiment, derived from seeds with :class:`numpy.random.SeedSequence`.

Replicate ``i`` of a study with root seed ``r`` has the episode seed drawn from
``SeedSequence(r, spawn_key=(i,))``: it does not depend on how many replicates there are,
so raising ``replicates`` keeps the first episodes, and every configuration of a study
sees the same seeds (common random numbers make paired comparisons sharper).
"""

from __future__ import annotations

import numpy as np

#: Spawn-key prefix of the policies' generators; the world uses the env's own streams.
POLICY_STREAM = 1


def replicate_seed(root_seed: int, replicate: int) -> int:
    """Episode seed of replicate ``replicate`` (0-based) of a study seeded with ``root_seed``.

    Returns:
        An int in ``[0, 2**32)``, the seed passed to ``env.reset``.
    """
    if root_seed < 0 or replicate < 0:
        raise ValueError(f"root_seed={root_seed}, replicate={replicate}: must be >= 0")
    sequence = np.random.SeedSequence(root_seed, spawn_key=(replicate,))
    return int(sequence.generate_state(1, dtype=np.uint32)[0])


def replicate_seeds(root_seed: int, replicates: int) -> tuple[int, ...]:
    """Seeds of replicates ``0 … replicates-1``; see :func:`replicate_seed`."""
    return tuple(replicate_seed(root_seed, i) for i in range(replicates))


def policy_rng(seed: int, robot_index: int) -> np.random.Generator:
    """The generator of robot ``robot_index``'s policy in the episode seeded with ``seed``."""
    sequence = np.random.SeedSequence(seed, spawn_key=(POLICY_STREAM, robot_index))
    return np.random.default_rng(sequence)
