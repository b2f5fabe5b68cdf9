"""The results pages' tables, written from the archived runs of the shipped specs.

Part ``results/<spec>`` is a study's provenance (its spec, seeds, episodes, release,
commit, code fingerprint and dates) followed by the headline and the tables
``stigmergy report`` prints for it; part ``results/readme`` is the chosen studies'
headlines, for the README.
Both come from ``docs/data/results/<spec>.json.gz`` (see :mod:`experiments.docs.archive`).
"""

from __future__ import annotations

from pathlib import Path

from experiments.docs.archive import FOLDER, SUFFIX, Archive, archives
from experiments.docs.blocks import Generator
from experiments.studies.precision import replication_text

#: The page the results tables live on, relative to ``docs/``.
PAGE = "results.md"


def provenance(archive: Archive) -> str:
    """Where a table's numbers come from, in a sentence."""
    study, run = archive.study, archive.run
    fingerprints = sorted({code["source"] for code in study.code.values()}) or ["none"]
    commit = f"commit `{run['commit'][:10]}`" if run.get("commit") else "an unrecorded commit"
    return (
        f"From `{archive.spec}` (study `{study.name}`, id `{study.study_id[:12]}`): "
        f"{len(study.points)} configurations × {replication_text(study)} seeds from root seed "
        f"{study.root_seed}, "
        f"{len(archive.episodes)} episodes stored"
        + (f", {archive.missing} missing" if archive.missing else "")
        + f"; run {_day(run['started_at'])} to {_day(run['last_run_at'])} by stigmergy "
        f"{run['version']} at {commit}, code fingerprint "
        + ", ".join(f"`{f}`" for f in fingerprints)
        + f". Archive: `{FOLDER.as_posix()}/{archive.name}{SUFFIX}`."
    )


def tables_text(archive: Archive) -> str:
    """The archived study's provenance, headline and tables."""
    from experiments.reports.headline import headline_text
    from experiments.reports.report import results_text

    results = archive.results()
    return "\n\n".join(
        [f"*{provenance(archive)}*", headline_text(results), results_text(results)]
    )


#: The studies whose headlines the README shows, in order, with the question each answers.
README_STUDIES = (
    ("scaling", "How far does adding robots help?"),
    ("clean_ablation", "What does the pheromone add, one mechanism at a time?"),
    ("controls", "Matched controls, and the random walk of the density literature"),
    ("pheromone_sweep", "Where does the pheromone help?"),
    ("drift", "Does the pheromone matter more when odometry drifts?"),
    ("failures", "Which team degrades gracefully when robots fail?"),
)


def readme_results(found: dict[str, Archive]) -> str:
    """The README's results: each chosen study's headline bullets under its question,
    with a link to its tables; how the words are meant, once."""
    from experiments.analysis.verdicts import meaning_text
    from experiments.reports.headline import headline_text

    parts = [
        "Comparisons are on seed-matched pairs (Wilcoxon signed-rank, Hodges–Lehmann "
        "ratios with their 95 % CI, Holm within the family named). " + meaning_text()
    ]
    for name, question in README_STUDIES:
        if name not in found:
            continue
        bullets = headline_text(found[name].results()).split("\n\n", 1)[-1]
        anchor = name.replace("_", "-")
        parts.append(f"**{question}** ([tables](docs/{PAGE}#{anchor}))\n\n{bullets}")
    return "\n\n".join(parts)


def _day(stamp: str) -> str:
    return stamp[:16].replace("T", " ") + " UTC"


def generators(root: Path) -> dict[str, Generator]:
    """A part for each archive of the repository at ``root``, and the README's."""
    found: dict[str, Generator] = {}
    kept = archives(root)
    for name, archive in kept.items():
        found[f"results/{name}"] = lambda _root, a=archive: tables_text(a)
    found["results/readme"] = lambda _root: readme_results(kept)
    return found
