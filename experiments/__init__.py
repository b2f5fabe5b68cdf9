"""Experiments over many episodes: specs, execution, storage, statistics, plots, the CLI.

The entry points for code are :func:`run_episode` (one episode → a frozen
:class:`EpisodeRecord`), :func:`load_study` / :func:`run_study` (a batch into a durable
:class:`ResultStore`) and :func:`load_results` (stored episodes as a pandas DataFrame).
"""

from experiments.episodes.episode import EpisodeRecord, RobotRecord, run_episode
from experiments.studies.execute import run_study
from experiments.studies.spec import Study, build_study, load_study
from experiments.studies.store import ResultStore


def load_results(results, study=None):  # noqa: ANN001, ANN201 - pandas imported lazily
    """Stored episodes of a study (the latest by default) as a DataFrame, one row each."""
    from experiments.analysis.tables import load_results as _load

    return _load(results, study)


__all__ = [
    "EpisodeRecord",
    "ResultStore",
    "RobotRecord",
    "Study",
    "build_study",
    "load_results",
    "load_study",
    "run_episode",
    "run_study",
]
