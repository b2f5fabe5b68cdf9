"""Seconds of the edit–run loop, compile included: a copy of the three packages with
empty caches, run as a newcomer and a contributor would run it.

1. the first ``stigmergy run --team reactive --robots 4`` (cold caches), then again;
2. the first ``stigmergy scale`` with caches of its own (cold), then again (a new
   results folder, so that every episode runs);
3. ``stigmergy run --team stigmergic`` after editing one built-in rule (the guide's
   ``LOOK_ROUND = 8``), after editing a plot (a statement added to
   ``experiments/reports/plots.py``) and after editing a user's policy (the guide's
   ``wanderer`` turning left less often);

each beside the files its run added to the caches (compiled modules and numba's
entries), so that "recompiles nothing" is counted, not inferred from a time::

    python benchmarks/compile_times.py --json docs/data/benchmarks/compile_times.json
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GUIDE = ROOT / "docs" / "extending.md"


def wanderer_source() -> str:
    """The guide's compiled robot, as docs/extending.md writes it."""
    text = GUIDE.read_text(encoding="utf-8")
    match = re.search(r"<!-- new file: wanderer.py -->\n```python\n(.*?)```", text, re.DOTALL)
    assert match, "docs/extending.md has no wanderer.py block"
    return match.group(1)


class Copy:
    """The three packages under a folder of their own, with caches there too."""

    def __init__(self, root: Path):
        self.root = root
        for package in ("stigmergy", "agents", "experiments"):
            shutil.copytree(ROOT / package, root / package,
                            ignore=shutil.ignore_patterns("__pycache__"))  # fmt: skip
        (root / "wanderer.py").write_text(wanderer_source(), encoding="utf-8")
        self.runs = 0

    def cached(self, caches: str) -> int:
        folders = [self.root / f"{caches}-numba", self.root / f"{caches}-stigmergy"]
        return sum(1 for folder in folders if folder.exists() for p in folder.rglob("*")
                   if p.is_file())  # fmt: skip

    def run(self, caches: str, *arguments: str) -> tuple[float, float, int]:
        """Wall seconds, CPU seconds of the command's processes, cache files added."""
        self.runs += 1
        environment = dict(
            os.environ, PYTHONPATH=str(self.root), PYTHONDONTWRITEBYTECODE="1",
            NUMBA_CACHE_DIR=str(self.root / f"{caches}-numba"),
            STIGMERGY_CACHE=str(self.root / f"{caches}-stigmergy"),
        )  # fmt: skip
        before = self.cached(caches)
        script = "import sys; from experiments.cli import main; sys.exit(main())"
        start, cpu = time.perf_counter(), os.times()
        result = subprocess.run(
            [sys.executable, "-c", script, *arguments], cwd=self.root, env=environment,
            capture_output=True, text=True, timeout=1800,
        )  # fmt: skip
        wall, after = time.perf_counter() - start, os.times()
        if result.returncode != 0:
            raise SystemExit(f"{' '.join(arguments)} failed:\n{result.stderr[-3000:]}")
        used = after.children_user + after.children_system - cpu.children_user
        used -= cpu.children_system
        return wall, used, self.cached(caches) - before

    def edit(self, path: str, old: str, new: str) -> None:
        file = self.root / path
        text = file.read_text(encoding="utf-8")
        assert text.count(old) == 1, f"{old!r} must occur once in {path}"
        file.write_text(text.replace(old, new), encoding="utf-8")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="also store the run in this file")
    args = parser.parse_args()
    from experiments.bench.record import metadata, write_run

    meta = metadata()
    with tempfile.TemporaryDirectory() as folder:
        copy = Copy(Path(folder))
        run = ("run", "--team", "reactive", "--robots", "4")
        stigmergic = ("run", "--team", "stigmergic", "--robots", "4")
        wanderer = ("run", "--team", "wanderer:Wanderer", "--robots", "4")
        rows = [  # (key, what was run, (wall s, CPU s, cache files added))
            ("run_cold", "first `stigmergy run --team reactive --robots 4`, cold",
             copy.run("a", *run)),
            ("run_again", "the same again", copy.run("a", *run)),
            ("scale_cold", "first `stigmergy scale`, cold",
             copy.run("b", "scale", "--results", "s1")),
            ("scale_again", "`stigmergy scale` again (new results folder)",
             copy.run("b", "scale", "--results", "s2")),
        ]  # fmt: skip
        copy.run("a", *stigmergic)
        copy.run("a", *wanderer)
        rows.append(("stigmergic_warm", "`stigmergy run --team stigmergic`, warm",
                     copy.run("a", *stigmergic)))  # fmt: skip
        copy.edit("agents/rules/stigmergic.py", "LOOK_ROUND = 6", "LOOK_ROUND = 8")
        rows.append(("rule_edited", "… after editing one built-in rule",
                     copy.run("a", *stigmergic)))  # fmt: skip
        copy.edit("experiments/reports/plots.py", "\ndef _save(", "\nASPECT = 1.0\n\n\ndef _save(")
        rows.append(("plot_edited", "… after editing a plot", copy.run("a", *stigmergic)))
        rows.append(("wanderer_warm", "`stigmergy run --team wanderer:Wanderer`, warm",
                     copy.run("a", *wanderer)))  # fmt: skip
        copy.edit("wanderer.py", "draws.uniform(rng) < 0.5", "draws.uniform(rng) < 0.4")
        rows.append(("policy_edited", "… after editing the user's policy",
                     copy.run("a", *wanderer)))  # fmt: skip
    print("| command | wall s | CPU s | cache files added |")
    print("|---|---:|---:|---:|")
    for _, name, (wall, cpu, added) in rows:
        print(f"| {name} | {wall:.1f} | {cpu:.1f} | {added} |")
    if args.json:
        write_run(args.json, "compile_times", {"rows": [
            {"key": key, "command": name, "wall_s": wall, "cpu_s": cpu, "cache_files_added": added}
            for key, name, (wall, cpu, added) in rows
        ]}, meta=meta)  # fmt: skip


if __name__ == "__main__":
    main()
