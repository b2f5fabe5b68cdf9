"""The dense physics step skips the fields that are zero and get no deposit, and every
value stays that of the unskipped step: the numpy physics, which the kernel equals."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stigmergy import engines, kernels
from stigmergy.config import ForagingConfig
from stigmergy.pheromone import PheromonePhysics, deposit
from stigmergy.world import Streams, World

UNIT = np.float32(1.0)
NEVER, ONCE, OFTEN = range(3)


def grid(rng, height, width, obstacles):
    """(H, W) solid: walls around an arena with ``obstacles`` share of obstacle cells."""
    solid = rng.random((height + 2, width + 2)) < obstacles
    solid[[0, -1], :] = solid[:, [0, -1]] = True
    return solid


class Stacks:
    """The kernel's stack, its spare (or none: in place) and its live flags, beside the
    numpy reference stepped with the same deposits."""

    def __init__(self, solid, n, diffusion, evaporation, floor, in_place, summed):
        self.physics = PheromonePhysics(solid, diffusion, evaporation, floor)
        self.fields = np.zeros((n, *solid.shape), dtype=np.float32)
        self.spare = engines.IN_PLACE if in_place else np.zeros_like(self.fields)
        self.live = np.ones(n, dtype=bool)
        self.total = np.zeros(solid.shape if summed else (1, 1))
        self.reference = self.fields.copy()
        self.levels = np.zeros(n, dtype=np.int64)

    def step(self, robot_pos, levels):
        p = self.physics
        kernels.deposit_and_diffuse(
            self.fields, self.spare, self.live, robot_pos, levels, UNIT, p.keep, p.share,
            p.flush_below, self.total,
        )  # fmt: skip
        if self.spare.shape[0]:
            self.fields, self.spare = self.spare, self.fields
        deposit(self.reference, robot_pos, levels * UNIT)
        self.levels = levels
        p.step(self.reference)

    def assert_equal(self):
        # As bits: a -0.0 for a +0.0 would count as a difference.
        np.testing.assert_array_equal(self.fields.view(np.uint32), self.reference.view(np.uint32))
        if self.total.shape == self.fields.shape[1:]:
            expected = np.zeros(self.total.shape)
            for field in self.reference:  # in order, in float64, as the kernel sums
                expected += field
            np.testing.assert_array_equal(self.total.view(np.uint64), expected.view(np.uint64))
        assert_live_exactly_when_needed(self.live, self.fields, self.levels)
        dead = ~self.live
        if self.spare.shape[0]:
            assert not self.spare[dead].any()


def assert_live_exactly_when_needed(live, fields, levels):
    """A field that got a deposit is live; one that did not, exactly when non-zero."""
    checked = levels == 0
    assert live[~checked].all()
    np.testing.assert_array_equal(live[checked], fields[checked].any(axis=(1, 2)))


@st.composite
def layouts(draw):
    """A seeded generator and a walled grid of 1…20 × 1…20 cells with obstacles."""
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    size = draw(st.integers(1, 20)), draw(st.integers(1, 20))
    return rng, grid(rng, *size, draw(st.sampled_from([0.0, 0.1, 0.3])))


#: (diffusion, evaporation, floor): evaporation 1 empties every field in one step,
#: floor 0 flushes nothing, and 0.2 with 1e-2 flushes a trail within a few dozen steps.
PHYSICS = st.tuples(
    st.sampled_from([0.0, 0.05, 0.3, 1.0]),
    st.sampled_from([0.0, 0.01, 0.2, 1.0]),
    st.sampled_from([0.0, 1e-4, 1e-2]),
)


@settings(max_examples=40, deadline=None)
@given(layout=layouts(), physics=PHYSICS, n=st.integers(1, 8), in_place=st.booleans(),
       summed=st.booleans())  # fmt: skip
def test_skipping_zero_fields_keeps_every_value_bit_for_bit(layout, physics, n, in_place, summed):
    rng, solid = layout
    free = np.argwhere(~solid)
    if len(free) == 0:
        return
    stacks = Stacks(solid, n, *physics, in_place, summed)
    # Many robots never deposit, some once (their fields then die by the flush when
    # anything evaporates), some often, and stop at step 50.
    kind = rng.choice([NEVER, ONCE, OFTEN], size=n, p=[0.5, 0.25, 0.25])
    first = rng.integers(0, 30, size=n)
    for step in range(80):
        robot_pos = free[rng.integers(len(free), size=n)]
        often = (kind == OFTEN) & (rng.random(n) < 0.5) & (step < 50)
        levels = rng.integers(1, 4, size=n) * (((kind == ONCE) & (first == step)) | often)
        stacks.step(robot_pos, levels)
        stacks.assert_equal()
        assert not stacks.live[kind == NEVER].any()


@pytest.mark.parametrize("in_place", [False, True], ids=["double-buffered", "in place"])
def test_a_field_that_flushes_to_zero_is_skipped_again(in_place):
    rng = np.random.default_rng(3)
    solid = grid(rng, 12, 12, 0.1)
    free = np.argwhere(~solid)
    stacks = Stacks(solid, 3, 0.3, 0.2, 1e-2, in_place, summed=True)
    robot_pos = free[:3]
    live = []
    for step in range(200):
        levels = np.array([0, 3 if step in (0, 60) else 0, 2], dtype=np.int64)
        stacks.step(robot_pos, levels)
        stacks.assert_equal()
        live.append(bool(stacks.live[1]))
        assert not stacks.live[0] and stacks.live[2]
    # Robot 1's field died after each of its two deposits, 60 steps apart.
    deaths = [step for step in range(1, 200) if live[step - 1] and not live[step]]
    assert len(deaths) == 2 and 0 < deaths[0] < 60 < deaths[1] and live[60]
    # Once dead, it is not stepped: a value planted where the step would write stays,
    # and the sum does not read it. (Stepped, the NaN would be flushed to 0.)
    r, c = robot_pos[0]
    (stacks.fields if in_place else stacks.spare)[1, r, c] = np.nan
    stacks.step(robot_pos, np.zeros(3, dtype=np.int64))
    assert np.isnan(stacks.fields[1, r, c])  # double-buffered: the spare became the stack
    assert np.isfinite(stacks.total).all()


@pytest.mark.parametrize("in_place", [False, True], ids=["double-buffered", "in place"])
def test_engine_skips_silent_robots_and_equals_the_reference(monkeypatch, in_place):
    if in_place:
        monkeypatch.setattr(engines, "DOUBLE_BUFFER_BYTES", 0)  # every stack counts as large
    config = ForagingConfig(n_robots=12, width=20, height=16, n_type_a=6, n_type_b=2,
                            goal_length=4, diffusion_rate=0.3, evaporation_rate=0.1,
                            pheromone_floor=1e-2)  # fmt: skip
    fast, reference = (
        World(config, Streams.from_seed_sequence(np.random.SeedSequence(5)), engine=engine)
        for engine in ("fast", "reference")
    )
    assert (fast.engine.spare_pheromone.size == 0) == in_place
    rng = np.random.default_rng(4)
    depositing = np.arange(12) < 4  # the others never lay pheromone
    for step in range(150):
        motion = rng.integers(6, size=12)
        levels = rng.integers(0, 4, size=12) * depositing * (step < 40)
        fast.step(motion, levels)
        reference.step(motion, levels)
        np.testing.assert_array_equal(fast.state.pheromone, reference.state.pheromone)
        np.testing.assert_array_equal(fast.state.robot_pos, reference.state.robot_pos)
        live = fast.engine.live_fields
        assert not live[~depositing].any()
        assert_live_exactly_when_needed(live, fast.state.pheromone, levels)
    assert not fast.engine.live_fields.any()  # every trail has evaporated


def test_a_field_written_between_steps_is_stepped_once_flagged():
    config = ForagingConfig(n_robots=3, width=12, height=10, n_type_a=2, n_type_b=0,
                            goal_length=3, diffusion_rate=0.3, evaporation_rate=0.1)  # fmt: skip
    fast, reference = (
        World(config, Streams.from_seed_sequence(np.random.SeedSequence(2)), engine=engine)
        for engine in ("fast", "reference")
    )
    stay, nothing = np.zeros(3, dtype=np.int64), np.zeros(3, dtype=np.int64)
    for world in (fast, reference):
        world.step(stay, nothing)
    assert not fast.engine.live_fields.any()
    cell = tuple(np.argwhere(~fast.state.solid)[5])
    for world in (fast, reference):
        world.state.pheromone[1][cell] = 2.0
    fast.engine.live_fields[1] = True
    for _ in range(3):
        for world in (fast, reference):
            world.step(stay, nothing)
        np.testing.assert_array_equal(fast.state.pheromone, reference.state.pheromone)
    assert fast.state.pheromone[1].any() and fast.engine.live_fields[1]
