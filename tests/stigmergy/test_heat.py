"""Heat stamps: the compiled stamps equal the numpy definition on every cell."""

import numpy as np
import pytest

from stigmergy.config import ForagingConfig
from stigmergy.generator import generate_layout
from stigmergy.heat import HeatModel, gradient_offsets
from stigmergy.world import Streams, World

# Dense obstacles cast many shadows; the paper's world has few; a radius past the
# arena reaches every wall.
WORLDS = [
    dict(
        width=14, height=11, n_obstacles=9, obstacle_size=2, n_type_a=3, n_type_b=1, goal_length=3
    ),  # fmt: skip
    dict(width=20, height=20, n_obstacles=12, obstacle_size=1, n_type_a=3, n_type_b=1),
    dict(),
]


def streams(seed: int) -> Streams:
    return Streams.from_seed_sequence(np.random.SeedSequence(seed))


def _reference_stamp(model: HeatModel, cell: np.ndarray) -> np.ndarray:
    index, value = model.stamp(cell)
    return np.bincount(index, weights=value, minlength=model.solid.size).reshape(model.solid.shape)


@pytest.mark.parametrize(
    ("world", "radius"), [(0, 1), (0, 2), (0, 4), (0, 7), (1, 3), (1, 5), (2, 4)]
)
def test_the_compiled_stamp_of_every_cell_equals_the_numpy_stamp(world, radius):
    config = ForagingConfig(**WORLDS[world], heat_radius=radius)
    solid = generate_layout(config, np.random.default_rng(world + 10 * radius)).solid
    reference = HeatModel(solid, radius, compiled=False)
    compiled = HeatModel(solid, radius)
    shadowed = 0
    for cell in np.argwhere(np.ones_like(solid)):  # solid cells too: the rules are the same
        expected = _reference_stamp(reference, cell)
        got = compiled.field(cell.reshape(1, 2))
        np.testing.assert_array_equal(got, expected, err_msg=f"cell {cell}")
        shadowed += np.count_nonzero(expected) < _free_cells_in_reach(solid, cell, radius)
    assert shadowed > 0  # the layouts do cast shadows


def _free_cells_in_reach(solid: np.ndarray, cell: np.ndarray, radius: int) -> int:
    """Free cells within ``radius`` of ``cell`` that a shadow-free world would heat."""
    offsets, _ = gradient_offsets(radius)
    target = cell + offsets
    inside = ((target >= 0) & (target < solid.shape)).all(axis=1)
    return int((~solid[target[inside, 0], target[inside, 1]]).sum())


def test_fields_of_many_sources_added_and_removed_are_exact():
    config = ForagingConfig(**WORLDS[0])
    layout = generate_layout(config, np.random.default_rng(5))
    reference = HeatModel(layout.solid, config.heat_radius, compiled=False)
    compiled = HeatModel(layout.solid, config.heat_radius)
    sources = layout.resource_pos
    field = compiled.field(sources)
    np.testing.assert_array_equal(field, reference.field(sources))
    assert field.sum() > 0
    # Removing all but the first source stamp by stamp gives that one source's field.
    compiled.add_many(field, sources[1:], -np.ones(len(sources) - 1))
    np.testing.assert_array_equal(field, reference.field(sources[:1]))
    np.testing.assert_array_equal(compiled.field(sources[:0]), np.zeros(layout.solid.shape))


@pytest.mark.parametrize("engine", ["fast", "reference"])
def test_a_new_world_starts_with_the_heat_of_the_resources_on_its_floor(engine):
    for seed in range(5):
        world = World(ForagingConfig(**WORLDS[seed % 2]), streams(seed), engine=engine)
        before = world.state.heat.copy()
        world.refresh_heat()  # summed afresh from the floor
        assert before.sum() > 0
        np.testing.assert_array_equal(before, world.state.heat)
