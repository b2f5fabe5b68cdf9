"""Shared test settings: headless drawing, Hypothesis profiles sized for a 2-core CI machine."""

import os

# No screen on CI: pygame draws into a dummy video driver, matplotlib into Agg.
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("MPLBACKEND", "Agg")

from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("dev", max_examples=10, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


#: Tests that take minutes (a cold compile of a copy of the packages): started first, so
#: that the other worker runs the rest of the suite beside them instead of after.
LONG = ("test_every_walk_runs_on_every_path_and_a_rule_edit_recompiles",)


def pytest_collection_modifyitems(items):
    items.sort(key=lambda item: item.name not in LONG)
