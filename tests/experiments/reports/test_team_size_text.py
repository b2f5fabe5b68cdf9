"""The report's team-size table names the fastest sizes as a set."""

import numpy as np
import pandas as pd

from experiments.analysis import scaling
from experiments.reports.report import team_size_text

LABELS = {1: "n=1", 2: "n=2", 4: "n=4", 8: "n=8"}


def analysis(base: dict[int, float], noise: float, series: str) -> scaling.TeamSizeAnalysis:
    rng = np.random.default_rng(7)
    worlds = rng.uniform(0.8, 1.25, 12)
    rows = [
        {"label": f"n={size}", "seed": s, "steps": mean * worlds[s] * (1 + noise * rng.normal())}
        for size, mean in base.items()
        for s in range(12)
    ]
    return scaling.analyse_team_sizes(pd.DataFrame(rows), LABELS, "steps", series)


def test_the_fastest_sizes_read_as_a_set_or_as_the_best_alone():
    alone = analysis({1: 1000, 2: 600, 4: 500, 8: 700}, 0.01, "clear")
    tied = analysis({1: 1000, 2: 505, 4: 500, 8: 900}, 0.1, "tied")
    text = team_size_text([alone, tied])
    assert "| clear | 4 (every other size detectably slower) | – |" in text
    assert f"| tied | 2–4 (not detectably slower than {tied.fastest}) | " in text
    other = 6 - tied.fastest
    assert f"{other}: " in text.split("| tied |")[1].split("\n")[0]
