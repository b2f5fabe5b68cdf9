"""The README's observation table is held to the sensor table it documents."""

import re
from pathlib import Path

from stigmergy import ForagingConfig
from stigmergy.sensor_table import SENSORS

README = Path(__file__).resolve().parents[1] / "README.md"
ROW = re.compile(r"^\| `(?P<key>\w+)` \| (?P<dtype>\w+) \| (?P<shape>\([^)]*\)) \|")


def observation_rows() -> list[tuple[str, str, str]]:
    text = README.read_text(encoding="utf-8")
    section = text.split("### Observation space\n", 1)[1].split("\n### ", 1)[0]
    table = section.split("| key | dtype | shape | meaning |", 1)[1].split("\n\n", 1)[0]
    return [
        (match["key"], match["dtype"], match["shape"])
        for line in table.splitlines()
        if (match := ROW.match(line))
    ]


def test_the_readme_lists_every_sensor_in_order_with_its_dtype_and_shape():
    config = ForagingConfig()
    expected = [(s.name, str(s.space(config).dtype), s.shape) for s in SENSORS]
    assert observation_rows() == expected
