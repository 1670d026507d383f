"""The README is the front door: short, its commands exact, its example and the docs' examples run as written."""

from __future__ import annotations

import pathlib
import re
import subprocess
import sys

import esper
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = ROOT / "docs"
PAGES = sorted(DOCS.rglob("*.md"))
BLOCK = re.compile(r"```python\n(.*?)```", flags=re.S)
BLOCKS = BLOCK.findall(README.read_text())
DOC_BLOCKS = [(page, i, code) for page in PAGES for i, code in enumerate(BLOCK.findall(page.read_text()))]

QUICK_START = (
    "python -m pip install -e '.[demo,fast]' && python -m demo_game",
    "python -m pip install -e '.[test]' && python -m pytest",
)


def _exec(code: str, label: str) -> dict:
    """Run ``code`` in a fresh namespace; worlds it creates (as a game would) are removed afterwards."""
    namespace: dict = {}
    previous, worlds = esper.current_world, set(esper.list_worlds())
    try:
        exec(compile(code, label, "exec"), namespace)
    finally:
        esper.switch_world(previous)
        for name in set(esper.list_worlds()) - worlds:
            esper.delete_world(name)
    return namespace


def test_the_readme_has_python_examples():
    assert len(BLOCKS) >= 1


def test_the_readme_is_at_most_200_lines():
    assert len(README.read_text().splitlines()) <= 200


def test_the_readme_quick_start_is_the_two_commands():
    text = README.read_text()
    quick = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    bash = re.findall(r"```bash\n(.*?)```", quick, flags=re.S)
    assert bash and bash[0].strip().splitlines() == list(QUICK_START)
    assert "--headless" in quick and 'python -m pytest -m "not slow"' in quick


@pytest.mark.slow
@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_each_readme_example_runs(index):
    namespace = _exec(BLOCKS[index], f"README.md example {index}")
    if "walked" in namespace:  # the facade example: the spider was driven forward for 5 s on hills
        assert namespace["walked"] > 3.0
        assert namespace["metrics"]["foot_skate_max_m"] == 0.0
        assert namespace["metrics"]["neighbour_violations"] == 0
        steps = namespace["landings"]
        assert steps and {s.creature for s in steps} == {namespace["spider"], namespace["crab"]}


def test_the_readme_example_is_about_30_lines():
    assert all(len(block.strip().splitlines()) <= 35 for block in BLOCKS)


@pytest.mark.slow  # several seconds of simulation each; the README's own example stays in the fast tier
@pytest.mark.parametrize(
    ("page", "index"), [(p, i) for p, i, _ in DOC_BLOCKS], ids=[f"{p.relative_to(DOCS)}-{i}" for p, i, _ in DOC_BLOCKS]
)
def test_each_docs_example_runs(page, index):
    code = BLOCK.findall(page.read_text())[index]
    namespace = _exec(code, f"{page.relative_to(ROOT)} example {index}")
    sim = namespace.get("sim")
    if sim is not None and hasattr(sim, "creatures"):
        for body in sim.creatures():
            assert sim.metrics(body)["foot_skate_max_m"] == 0.0


def _links(path: pathlib.Path) -> list[str]:
    text = re.sub(r"```.*?```", "", path.read_text(), flags=re.S)
    return [m for m in re.findall(r"\]\(([^)\s]+)\)", text) if "://" not in m and not m.startswith("#")]


@pytest.mark.parametrize("path", [README, *PAGES], ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_point_at_files_of_this_repository(path):
    for link in _links(path):
        target = (path.parent / link.split("#", 1)[0]).resolve()
        assert target.exists(), f"{path.relative_to(ROOT)} links to {link}, which does not exist"
        assert ROOT in target.parents, f"{path.relative_to(ROOT)} links outside the repository: {link}"


@pytest.mark.parametrize("path", [README, *PAGES], ids=lambda p: str(p.relative_to(ROOT)))
def test_docs_state_the_rule_not_the_history(path):
    text = path.read_text()
    for pattern in (r"\bsession \d+", r"\bissue \d+", r"\bstop \d+", r"\.\./shared", r"DESIGN\.md", r"REFERENCE\.md"):
        assert not re.search(pattern, text, flags=re.I), f"{path.relative_to(ROOT)} mentions {pattern!r}"


def test_the_generated_tables_are_current():
    """Every marked table is what `python docs/generate.py --render-only` writes from docs/data and the code."""
    pytest.importorskip("pyglet")  # the demo's key table is read from demo_game
    result = subprocess.run([sys.executable, str(DOCS / "generate.py"), "--check"], cwd=ROOT,
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
