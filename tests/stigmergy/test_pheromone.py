import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from stigmergy.pheromone import PheromonePhysics, deposit, step_reference


def walled(interior: np.ndarray) -> np.ndarray:
    solid = np.ones((interior.shape[0] + 2, interior.shape[1] + 2), dtype=bool)
    solid[1:-1, 1:-1] = interior
    return solid


@st.composite
def stacks(draw):
    height, width = draw(st.integers(3, 12)), draw(st.integers(3, 12))
    interior = draw(
        hnp.arrays(
            bool, (height, width), elements=st.booleans().map(lambda b: b and draw(st.booleans()))
        )
    )
    solid = walled(interior)
    n = draw(st.integers(1, 4))
    values = draw(
        hnp.arrays(
            np.float32,
            (n, *solid.shape),
            elements=st.floats(0, 100, width=32, allow_subnormal=False),
        )
    )
    values[:, solid] = 0.0
    return values, solid


@given(stacks(), st.floats(0, 1), st.floats(0, 1), st.sampled_from([0.0, 1e-4, 0.5]))
def test_fast_physics_equals_the_scipy_reference(stack, diffusion, evaporation, floor):
    values, solid = stack
    expected = step_reference(values, solid, diffusion, evaporation, floor)
    physics = PheromonePhysics(solid, diffusion, evaporation, floor)
    fast = values.copy()
    physics.step(fast)
    # Values at the floor threshold may round either way in float32: kept by one path
    # (float32 1e-4 is below float64 1e-4) and flushed by the other.
    borderline = np.isclose(expected, floor, rtol=1e-5, atol=1e-7) | np.isclose(
        fast, floor, rtol=1e-5, atol=1e-7
    )
    scale = max(float(np.abs(expected).max()), 1.0)
    assert np.all((np.abs(fast - expected) <= 1e-6 * scale) | borderline)


@given(stacks(), st.floats(0, 1))
def test_diffusion_alone_conserves_every_field(stack, diffusion):
    values, solid = stack
    after = step_reference(values, solid, diffusion, 0.0)
    np.testing.assert_allclose(
        after.sum(axis=(1, 2)), values.sum(axis=(1, 2), dtype=np.float64), rtol=1e-5, atol=1e-6
    )
    fast = values.copy()
    PheromonePhysics(solid, diffusion, 0.0, 0.0).step(fast)
    np.testing.assert_allclose(
        fast.sum(axis=(1, 2), dtype=np.float64),
        values.sum(axis=(1, 2), dtype=np.float64),
        rtol=1e-5,
        atol=1e-4,
    )


@given(stacks(), st.floats(0, 1))
def test_evaporation_alone_multiplies_exactly(stack, evaporation):
    values, solid = stack
    after = step_reference(values, solid, 0.0, evaporation)
    np.testing.assert_allclose(after, values.astype(np.float64) * (1.0 - evaporation), rtol=1e-12)
    fast = values.copy()
    PheromonePhysics(solid, 0.0, evaporation, 0.0).step(fast)
    np.testing.assert_allclose(fast, values * np.float32(1.0 - evaporation), rtol=1e-6)


def test_nothing_flows_into_obstacles_and_the_share_stays():
    interior = np.zeros((3, 3), dtype=bool)
    interior[0, :] = True  # a row of obstacle above the centre
    solid = walled(interior)
    values = np.zeros((1, *solid.shape), dtype=np.float32)
    values[0, 2, 2] = 8.0  # the middle of the arena
    after = step_reference(values, solid, 0.8, 0.0)
    assert (after[0][solid] == 0).all()
    # 5 free neighbours get 0.8 * 8 / 8 = 0.8 each; the 3 blocked shares stay.
    assert after[0, 2, 2] == pytest.approx(8.0 - 5 * 0.8)
    assert after[0, 3, 2] == pytest.approx(0.8)


def test_floor_zeroes_values_that_carry_no_signal():
    solid = walled(np.zeros((3, 3), dtype=bool))
    values = np.zeros((1, *solid.shape), dtype=np.float32)
    values[0, 2, 2] = 1e-3
    physics = PheromonePhysics(solid, 0.0, 0.5, 1e-3)
    physics.step(values)
    assert values.max() == 0.0


def test_deposit_adds_at_each_robots_own_field_and_cell():
    fields = np.zeros((3, 5, 5), dtype=np.float32)
    deposit(fields, np.array([[1, 1], [2, 3], [1, 1]]), np.array([1.0, 2.0, 0.0]))
    assert fields[0, 1, 1] == 1.0 and fields[1, 2, 3] == 2.0 and fields[2].sum() == 0.0
    assert fields.sum() == 3.0


def test_border_must_be_solid():
    solid = np.zeros((5, 5), dtype=bool)
    with pytest.raises(ValueError, match="border"):
        PheromonePhysics(solid, 0.1, 0.1, 0.0)
