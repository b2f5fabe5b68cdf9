"""The package's version is the newest release of the changelog, and every release says
what it added or changed."""

import re
import tomllib
from pathlib import Path

from experiments.episodes.episode import code_version

ROOT = Path(__file__).resolve().parents[1]
RELEASE = re.compile(r"^## (?P<version>\d+\.\d+\.\d+) - (?P<date>\d{4}-\d{2}-\d{2})$", re.M)


def releases() -> list[re.Match[str]]:
    return list(RELEASE.finditer((ROOT / "CHANGELOG.md").read_text(encoding="utf-8")))


def test_the_version_is_the_changelogs_newest_release():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    newest = releases()[0]["version"]
    assert project["version"] == newest
    assert code_version() == newest, "reinstall the package: its metadata is older"


def test_releases_are_newest_first_with_their_changes():
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    found = releases()
    versions = [tuple(map(int, m["version"].split("."))) for m in found]
    assert versions == sorted(versions, reverse=True) and len(set(versions)) == len(versions)
    assert [m["date"] for m in found] == sorted((m["date"] for m in found), reverse=True)
    for match, following in zip(found, [*found[1:], None], strict=True):
        body = text[match.end() : following.start() if following else len(text)]
        assert re.search(r"^### (Added|Changed|Fixed|Removed|Deprecated|Security)$", body, re.M)
