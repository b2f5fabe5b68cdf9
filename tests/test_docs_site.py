"""The documentation site: it builds without a warning, its Python runs, its links and
its reference hold, and nothing the README once said was lost in the move to it."""

from __future__ import annotations

import importlib
import os
import re
import subprocess
import sys
import tomllib
import unicodedata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PACKAGES = ("stigmergy", "agents", "experiments")
PAGES = [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))]

HEADING = re.compile(r"^(#{1,6}) +(.+?) *$")
LINK = re.compile(r"\[([^\]]+)\]\(([^)\s]+)\)")
FENCE = re.compile(r"^```")


def headings(page: Path) -> list[tuple[int, str]]:
    """(level, title) of each Markdown heading of ``page``, code blocks left out."""
    found, fenced = [], False
    for line in page.read_text(encoding="utf-8").splitlines():
        if FENCE.match(line):
            fenced = not fenced
        elif not fenced and (match := HEADING.match(line)):
            found.append((len(match[1]), match[2]))
    return found


def slug(title: str) -> str:
    """The anchor Python-Markdown's ``toc`` extension gives a heading."""
    text = re.sub(r"[`*]", "", title)
    text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode("ascii")
    text = re.sub(r"[^\w\s-]", "", text).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


def anchors(page: Path) -> set[str]:
    return {slug(title) for _, title in headings(page)}


def target_exists(page: Path, target: str) -> bool:
    """Whether the link ``target`` of ``page`` names a page (and anchor) that exists."""
    path, _, anchor = target.partition("#")
    linked = (page.parent / path).resolve() if path else page
    if not linked.is_file():
        return False
    return not anchor or anchor in anchors(linked)


# -- the site builds --------------------------------------------------------------------


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    pytest.importorskip("mkdocs")
    pytest.importorskip("mkdocstrings_handlers.python")
    out = tmp_path_factory.mktemp("site")
    environment = dict(os.environ, PYTHONPATH=str(ROOT), NO_MKDOCS_2_WARNING="1")
    result = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
        cwd=ROOT, env=environment, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr[-4000:]
    return out


def test_the_site_builds_with_no_warning(site):
    assert (site / "index.html").is_file()
    for name in ("environment", "policies", "experiments", "results", "benchmarks"):
        assert (site / name / "index.html").is_file(), name
    benchmarks = (site / "benchmarks" / "index.html").read_text(encoding="utf-8")
    assert "--8&lt;--" not in benchmarks and "Benchmarks" in benchmarks  # the include ran


def public_names(package: str) -> list[str]:
    module = importlib.import_module(package)
    names = getattr(module, "__all__", None)
    if names is None:
        names = [name for name in vars(module) if not name.startswith("_")]
    return list(names)


@pytest.mark.parametrize("package", PACKAGES)
def test_the_api_reference_holds_every_public_name_and_module(site, package):
    from experiments.docs.reference import modules

    page = (site / "reference" / package / "index.html").read_text(encoding="utf-8")
    missing = [name for name in public_names(package) if f'id="{package}.{name}"' not in page]
    assert missing == [], f"the API reference lacks {missing}"
    absent = [name for name in modules(package, ROOT) if f'id="{name}"' not in page]
    assert absent == [], f"the API reference lacks the modules {absent}"


def test_every_generated_part_is_up_to_date():
    from experiments.docs.build import regenerate

    assert regenerate(ROOT, write=False) == []


# -- every Python block runs ------------------------------------------------------------

BLOCK = re.compile(r"(?P<before>(?:<!--[^\n]*-->\n)?)```python\n(?P<code>.*?)```", re.S)
NOT_RUN = re.compile(r"<!-- not run: .+ -->\n")
#: A block that docs/extending.md places into a package file: tests/test_extending_doc.py
#: applies those to a copy of the packages and runs them.
PLACED = re.compile(r"<!-- \S+, (?:after|before|replace): .* -->\n")
#: A block that is a module of the reader's: ``# NAME.py`` on its first line, or
#: docs/extending.md's ``<!-- new file: NAME.py -->`` before it.
MODULE = re.compile(r"^# (?P<name>\w+)\.py\n")
NEW_FILE = re.compile(r"<!-- new file: (?P<name>\w+)\.py -->\n")

#: Blocks that cannot run here, by page: each is marked ``<!-- not run: why -->``.
EXPECTED_NOT_RUN = {"docs/environment.md": 2, "docs/learning.md": 1}
#: Blocks docs/extending.md places into the packages.
EXPECTED_PLACED = {"docs/extending.md": 13}


def python_blocks(page: Path) -> list[tuple[str, str, str | None]]:
    """(kind, code, module name) of each ```python block: its kind ``run``, ``module``,
    ``not run`` or ``placed``."""
    found = []
    for match in BLOCK.finditer(page.read_text(encoding="utf-8")):
        before, code = match["before"], match["code"]
        module = NEW_FILE.fullmatch(before) or MODULE.match(code)
        if NOT_RUN.fullmatch(before):
            found.append(("not run", code, None))
        elif PLACED.fullmatch(before):
            found.append(("placed", code, None))
        elif module:
            found.append(("module", code, module["name"]))
        else:
            found.append(("run", code, None))
    return found


def name(page: Path) -> str:
    return str(page.relative_to(ROOT))


def test_only_the_marked_blocks_are_left_out():
    counted: dict[str, dict[str, int]] = {"not run": {}, "placed": {}}
    for page in PAGES:
        for kind, _, _ in python_blocks(page):
            if kind in counted:
                counted[kind][name(page)] = counted[kind].get(name(page), 0) + 1
    assert counted["not run"] == EXPECTED_NOT_RUN
    assert counted["placed"] == EXPECTED_PLACED
    kinds = [kind for kind, _, _ in python_blocks(DOCS / "extending.md")]
    assert kinds.count("module") == 2 and kinds.count("run") == 2


RUNNABLE = [page for page in PAGES if any(b[0] == "run" for b in python_blocks(page))]


@pytest.mark.parametrize("page", RUNNABLE, ids=name)
def test_every_python_block_of_a_page_runs_in_order(page, tmp_path, monkeypatch, capsys):
    """The page's blocks run top to bottom in one namespace, in a fresh folder; a block
    whose first line is ``# NAME.py`` is written there as the module NAME instead."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")  # the play window, without a screen
    written = []
    namespace: dict = {"__name__": "__main__"}
    try:
        for index, (kind, code, module) in enumerate(python_blocks(page)):
            if kind == "module":
                (tmp_path / f"{module}.py").write_text(code, encoding="utf-8")
                written.append(module)
            elif kind == "run":
                exec(compile(code, f"{name(page)} block {index + 1}", "exec"), namespace)
    finally:
        for module in written:
            sys.modules.pop(module, None)
    capsys.readouterr()


# -- the TOML of the experiments page loads ---------------------------------------------


def toml_blocks(page: Path) -> list[str]:
    return re.findall(r"```toml\n(.*?)```", page.read_text(encoding="utf-8"), flags=re.S)


def test_the_experiments_pages_specs_load():
    from experiments import build_study

    blocks = toml_blocks(DOCS / "experiments.md")
    specs = [tomllib.loads(block) for block in blocks if "name = " in block]
    assert len(specs) == 2
    sweep, control = (build_study(spec, source="docs/experiments.md") for spec in specs)
    assert len(sweep.points) == 3 * 2
    assert len(control.points) == 4 and len(control.seeds()) == 10
    assert {point.coords["policy"] for point in control.points} == {
        "stigmergic", "no_recruitment",
    }  # fmt: skip
    assert [(c.against, c.family) for c in control.comparisons] == [
        ("no_recruitment", "recruitment")
    ]


def test_the_policies_pages_compiled_policies_are_compiled():
    """policies.md: random, reactive, stigmergic and every control and variant compile."""
    import agents
    from agents.batch import OneRobot
    from agents.compiled_policy import CompiledPolicy

    for spec in ("random", "reactive", "stigmergic", *agents.CONTROLS, *agents.VARIANTS):
        policy = agents.make(spec)
        inner = policy.batch if isinstance(policy, OneRobot) else policy
        assert isinstance(inner, CompiledPolicy), spec
    assert not isinstance(agents.make("privileged_planner"), CompiledPolicy)


# -- links, layout, and nothing lost from the README -----------------------------------

#: What a newcomer looks for first, by the home page's link text.
HOME_LINKS = (
    "Run the main job", "Write a policy", "Write a compiled policy",
    "Write a sweep with a control", "Run it on Dask", "Read the report",
)  # fmt: skip


def test_the_home_page_links_to_each_first_task():
    links = dict(LINK.findall((DOCS / "index.md").read_text(encoding="utf-8")))
    for text in HOME_LINKS:
        assert text in links, f"docs/index.md has no link {text!r}"
        assert "#" in links[text], f"{text!r} should link to the section itself"
        assert target_exists(DOCS / "index.md", links[text]), (text, links[text])


@pytest.mark.parametrize("page", PAGES, ids=name)
def test_links_between_pages_lead_somewhere(page):
    broken = [
        target
        for _, target in LINK.findall(page.read_text(encoding="utf-8"))
        if not re.match(r"\w+:", target) and not target_exists(page, target)
    ]
    assert broken == []


def test_the_layout_page_lists_every_module():
    layout = (DOCS / "layout.md").read_text(encoding="utf-8")
    files = sorted(
        str(path.relative_to(ROOT))
        for package in PACKAGES
        for path in (ROOT / package).rglob("*.py")
        if "__pycache__" not in path.parts
    )
    assert files and [path for path in files if f"`{path}`" not in layout] == []


#: Every heading of the README before the site (commit e5b595f), in order.
OLD_README_HEADINGS = (
    "stigmergy", "Quick start", "The environment", "The world", "Action space",
    "Observation space", "The batched API", "Many worlds in one step: the vector env",
    "Policies", "Batch policies", "Compiled policies", "Learning robots",
    "Experiments from the command line", "Watching and steering a run", "Results",
    "The pheromone's own gain: ablation",
    "Matched controls: the pheromone with memory held fixed, site fidelity, recruitment, "
    "a random walk",
    "Under odometry drift and robot failures, the pheromone's gain does not grow",
    "Density: the paper's world is fastest with 16–64 robots (least median at 32), and the "
    "pheromone's edge does not reverse up to 256 robots there or 1024 on a larger arena",
    "The pheromone field: evaporation × diffusion", "The paper's robot", "Speed", "Layout",
)  # fmt: skip
#: Where a heading went under another title.
MOVED = {
    "Experiments from the command line": "docs/experiments.md#the-command-line",
    "Layout": "docs/layout.md#layout-of-the-code",
    # The results, regenerated from their stored runs, one section per shipped spec.
    "The pheromone's own gain: ablation": "docs/results.md#ablation",
    "Matched controls: the pheromone with memory held fixed, site fidelity, recruitment, "
    "a random walk": "docs/results.md#controls",
    "Under odometry drift and robot failures, the pheromone's gain does not grow":
        "docs/results.md#drift",
    "Density: the paper's world is fastest with 16–64 robots (least median at 32), and the "
    "pheromone's edge does not reverse up to 256 robots there or 1024 on a larger arena":
        "docs/results.md#density",
    "The pheromone field: evaporation × diffusion": "docs/results.md#pheromone-sweep",
    "The paper's robot": "docs/results.md#reproduction",
    "Speed": "docs/benchmarks.md",
}


def normal(title: str) -> str:
    return re.sub(r"[^a-z0-9]+", " ", title.replace("`", "").lower()).strip()


def test_every_old_readme_heading_has_a_home():
    titles = {normal(title) for page in PAGES for _, title in headings(page)}
    homeless = []
    for heading in OLD_README_HEADINGS:
        if heading in MOVED:
            if not target_exists(ROOT / "README.md", MOVED[heading]):
                homeless.append(f"{heading} → {MOVED[heading]}")
        elif normal(heading) not in titles:
            homeless.append(heading)
    assert homeless == []


def test_the_readme_stays_short_and_keeps_its_quick_start():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(readme.splitlines()) < 200
    start = (DOCS / "getting-started.md").read_text(encoding="utf-8")
    commands = re.findall(r"```bash\n(.*?)```", start, flags=re.S)[:2]
    assert len(commands) == 2 and all(command in readme for command in commands)
    assert "stigmergy scale" in commands[0] and "pytest" in commands[1]
    assert "## Results" in readme and "docs/results.md" in readme
