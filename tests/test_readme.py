"""The environment page's observation table is held to the sensor table it documents."""

import re
from pathlib import Path

from stigmergy import ForagingConfig
from stigmergy.sensor_table import SENSORS

PAGE = Path(__file__).resolve().parents[1] / "docs" / "environment.md"
ROW = re.compile(r"^\| `(?P<key>\w+)` \| (?P<dtype>\w+) \| (?P<shape>\([^)]*\)) \|")


def observation_rows() -> list[tuple[str, str, str]]:
    text = PAGE.read_text(encoding="utf-8")
    section = text.split("\n## Observation space\n", 1)[1].split("\n## ", 1)[0]
    table = section.split("| key | dtype | shape | meaning |", 1)[1].split("\n\n", 1)[0]
    return [
        (match["key"], match["dtype"], match["shape"])
        for line in table.splitlines()
        if (match := ROW.match(line))
    ]


def test_the_environment_page_lists_every_sensor_in_order_with_its_dtype_and_shape():
    config = ForagingConfig()
    expected = [(s.name, str(s.space(config).dtype), s.shape) for s in SENSORS]
    assert observation_rows() == expected
