"""Every public function and method of the package is fully annotated (parameters and return).

Public: a module-level function, or a method of a public class, whose name has no leading underscore,
in ``ecs_loco/`` (kernels and facade), ``components/`` and ``systems/``. The numba loops in
``ecs_loco/core/compiled/`` are left out: numba infers their types from the calls.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _unannotated(path: Path) -> list[str]:
    found: list[str] = []

    def visit(body: list[ast.stmt], prefix: str) -> None:
        for node in body:
            if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                visit(node.body, f"{prefix}{node.name}.")
            elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and not node.name.startswith("_"):
                a = node.args
                params = [p for p in (*a.posonlyargs, *a.args, *a.kwonlyargs) if p.arg not in ("self", "cls")]
                params += [p for p in (a.vararg, a.kwarg) if p is not None]
                if node.returns is None or any(p.annotation is None for p in params):
                    found.append(f"{path.relative_to(ROOT).as_posix()}:{node.lineno} {prefix}{node.name}")

    visit(ast.parse(path.read_text()).body, "")
    return found


def test_every_public_function_and_method_is_fully_annotated():
    files = [p for top in ("ecs_loco", "components", "systems") for p in (ROOT / top).rglob("*.py")]
    files = [p for p in files if "compiled" not in p.relative_to(ROOT).parts
             and not (p.name.startswith("_") and p.name != "__init__.py")]
    assert len(files) > 80  # the scan sees the package
    missing = [entry for p in sorted(files) for entry in _unannotated(p)]
    assert missing == []
