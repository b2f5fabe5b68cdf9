"""The results page is what its archived runs give, names only runs and specs that exist,
and holds no figure typed by hand."""

from pathlib import Path

import pytest

from experiments.docs import archive, build
from experiments.docs.blocks import parts, typed_figures
from experiments.studies.spec import load_study

ROOT = Path(__file__).resolve().parents[3]
PAGE = ROOT / "docs" / "results.md"
ARCHIVES = archive.archives(ROOT)


def test_every_generated_part_of_the_readme_and_the_site_is_what_its_source_gives():
    stale = build.regenerate(ROOT, write=False)
    assert stale == [], "run `stigmergy docs` to rewrite: " + "; ".join(
        f"{s.page} ({', '.join(s.parts)})" for s in stale
    )


def test_the_results_page_shows_every_archived_run_and_only_those():
    shown = {name.removeprefix("results/") for name, _ in parts(PAGE.read_text())}
    assert shown == set(ARCHIVES)


@pytest.mark.parametrize("name", sorted(ARCHIVES))
def test_an_archived_run_names_a_shipped_spec_that_still_describes_it(name):
    kept = ARCHIVES[name]
    spec = ROOT / kept.spec
    assert spec.is_file(), f"{kept.spec}: the spec of archive {name} does not exist"
    assert archive.spec_changes(kept.study, load_study(spec)) == []
    assert kept.missing == 0 and len(kept.episodes) > 0


def test_a_page_naming_a_run_that_is_not_archived_is_refused(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "README.md").write_text("# x\n")
    (tmp_path / "docs" / "results.md").write_text(
        "<!-- generated: results/nowhere -->\n<!-- end generated -->\n"
    )
    with pytest.raises(KeyError, match=r"docs/results\.md: no generator 'results/nowhere'"):
        build.regenerate(tmp_path, write=False)


def test_the_results_page_types_no_figure():
    assert typed_figures(PAGE.read_text()) == []


def test_the_readme_results_section_types_no_figure():
    text = (ROOT / "README.md").read_text()
    section = text.split("\n## Results\n", 1)[1].split("\n## ", 1)[0]
    assert typed_figures(section) == []
