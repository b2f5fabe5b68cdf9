"""How long a fresh process takes to import the project and run its first compiled
episode, caches warm: run it twice (the first run may compile).

    python benchmarks/startup.py
"""

from __future__ import annotations

import time

started = time.perf_counter()
import stigmergy  # noqa: E402

imported = time.perf_counter()
from experiments.episodes.episode import run_episode  # noqa: E402

ready = time.perf_counter()
config = stigmergy.ForagingConfig(width=20, height=20, n_robots=4, max_cycles=50)
record = run_episode(config, ({"policy": "stigmergic"},) * 4, 1)
done = time.perf_counter()
print(
    f"import stigmergy {imported - started:.2f} s, experiments {ready - imported:.2f} s, "
    f"a 50-step compiled episode {done - ready:.2f} s ({record.path} path): "
    f"{done - started:.2f} s in all"
)
