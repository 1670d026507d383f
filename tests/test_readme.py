"""The README's Python examples run as written."""

from __future__ import annotations

import pathlib
import re

import esper
import pytest

README = pathlib.Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_the_readme_has_python_examples():
    assert len(BLOCKS) >= 2


@pytest.mark.slow
@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_each_readme_example_runs(index):
    namespace: dict = {}
    previous, worlds = esper.current_world, set(esper.list_worlds())
    try:
        exec(compile(BLOCKS[index], f"README.md example {index}", "exec"), namespace)
    finally:  # an example may switch to a world of its own, as a game would
        esper.switch_world(previous)
        for name in set(esper.list_worlds()) - worlds:
            esper.delete_world(name)
    if "walked" in namespace:  # the hand-built creature: 2.67 m asked for
        assert namespace["walked"] > 2.2
    sim = namespace.get("sim")
    if sim is not None:
        for body in sim.creatures():
            assert sim.metrics(body)["foot_skate_max_m"] == 0.0
