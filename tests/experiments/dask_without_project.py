"""Dask worker preload: the worker cannot import the project, as on a machine without it."""

import sys


class _Blocked:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("experiments", "agents", "stigmergy", "experiment_helpers"):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None


for module in [m for m in sys.modules if m.split(".")[0] in ("experiments", "agents", "stigmergy")]:
    del sys.modules[module]
sys.meta_path.insert(0, _Blocked())
