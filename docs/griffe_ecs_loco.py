"""Griffe extensions the API reference needs (configured in ``mkdocs.yml``).

``PackageDirMapping``
    The distribution installs the top-level folders ``components/`` and ``systems/`` as
    ``ecs_loco.components`` and ``ecs_loco.systems`` (``[tool.setuptools] package-dir`` in
    ``pyproject.toml``). Griffe reads sources from disk, where ``ecs_loco/`` has no such
    subfolders, so this extension reads the same mapping from ``pyproject.toml`` and loads each
    mapped folder as the subpackage it installs as. Nothing is imported: the sources are read
    statically, exactly as they are in the checkout.

``RestToMarkdown``
    The docstrings are written with reST roles (``:class:`Terrain```), ``::`` literal blocks and
    reST simple tables. This extension rewrites them as Markdown before rendering: a role becomes
    a cross-reference when griffe can resolve its target from the docstring's scope (plain code
    otherwise, never a broken link), a literal block becomes a fenced code block, a simple table
    a Markdown table.
"""

from __future__ import annotations

import pathlib
import re
import tomllib
from typing import Any

import griffe

ROOT = pathlib.Path(__file__).resolve().parents[1]


def package_dir_mapping(pyproject: pathlib.Path) -> dict[str, pathlib.Path]:
    """``{"ecs_loco.components": <root>/components, ...}``: every mapped subpackage of the distribution."""
    table = tomllib.loads(pyproject.read_text())["tool"]["setuptools"].get("package-dir", {})
    return {name: (pyproject.parent / folder).resolve() for name, folder in table.items() if "." in name}


class PackageDirMapping(griffe.Extension):
    """Attach each ``package-dir`` folder under the package it is mapped into."""

    def __init__(self, pyproject: str = "pyproject.toml") -> None:
        super().__init__()
        path = pathlib.Path(pyproject)
        self.mapping = package_dir_mapping(path if path.is_absolute() else ROOT / path)

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        # Shallow names first, so a mapping inside a mapped package finds its parent attached.
        for name, folder in sorted(self.mapping.items(), key=lambda kv: kv[0].count(".")):
            head, _, tail = name.rpartition(".")
            if head.split(".")[0] != pkg.name:
                continue
            parent = pkg if head == pkg.name else pkg[head.split(".", 1)[1]]
            module = loader.load(folder, submodules=True, try_relative_path=True)
            loader.modules_collection.members.pop(module.name, None)  # loaded as a top-level name: move it
            module.name = tail
            module.parent = parent
            parent.set_member(tail, module)


_NUMPY_SECTIONS = {"Parameters", "Other Parameters", "Attributes", "Returns", "Yields", "Raises", "Warns"}
_NAMED = {"Parameters", "Other Parameters", "Attributes"}


def _numpy_sections(lines: list[str]) -> list[str]:
    """Rewrite numpydoc sections (``Parameters`` over a rule of dashes) as Google-style sections.

    An entry is a line at the section's indent (``name:``, ``name : type``, or a type for ``Returns`` and
    ``Raises``) followed by its more-indented description; the section ends at the first other line at the
    section's indent, so prose after it stays prose.
    """
    def is_title(k: int) -> bool:
        return (lines[k].strip() in _NUMPY_SECTIONS and k + 1 < len(lines)
                and re.fullmatch(r"-{3,}", lines[k + 1].strip() or "x") is not None)

    out: list[str] = []
    i = 0
    while i < len(lines):
        title = lines[i].strip()
        if is_title(i):
            indent = len(lines[i]) - len(lines[i].lstrip())
            pad = " " * indent
            out.append(f"{pad}{title}:")
            i += 2
            while i < len(lines):
                line = lines[i]
                if not line.strip():
                    k = next((k for k in range(i + 1, len(lines)) if lines[k].strip()), None)
                    nxt = None if k is None else lines[k]
                    deeper = nxt is not None and len(nxt) - len(nxt.lstrip()) > indent
                    entry = (nxt is not None and len(nxt) - len(nxt.lstrip()) == indent and not is_title(k)
                             and _entry(nxt, title))
                    if not (deeper or entry):
                        break
                    out.append("")
                    i += 1
                    continue
                depth = len(line) - len(line.lstrip())
                if depth == indent and not is_title(i) and _entry(line, title):
                    names, kind = _entry(line, title)
                    desc = []
                    i += 1
                    while i < len(lines) and (not lines[i].strip() or len(lines[i]) - len(lines[i].lstrip()) > indent):
                        if not lines[i].strip():
                            nxt = next((ln for ln in lines[i + 1:] if ln.strip()), None)
                            if nxt is None or len(nxt) - len(nxt.lstrip()) <= indent:
                                break
                        desc.append(lines[i].strip())
                        i += 1
                    first, rest = (desc[0], desc[1:]) if desc else ("", [])
                    for name in names:
                        head = f"{name} ({kind})" if kind and title in _NAMED else (name if title in _NAMED else kind)
                        out.append(f"{pad}    {head}: {first}".rstrip())
                        out += [f"{pad}        {r}" if r else "" for r in rest]
                    continue
                if depth > indent:  # a stray description line: keep it with the entry above
                    out.append(f"{pad}        {line.strip()}")
                    i += 1
                    continue
                break
            continue
        out.append(lines[i])
        i += 1
    return out


def _entry(line: str, title: str) -> tuple[list[str], str] | None:
    """``(names, type)`` of a numpydoc entry line, or None when the line is prose."""
    text = line.strip()
    if title in _NAMED:
        m = re.fullmatch(r"([A-Za-z_*][\w*]*(?:\s*,\s*[A-Za-z_*][\w*]*)*)\s*:\s*(.*)", text)
        if not m:
            return None
        return [n.strip() for n in m.group(1).split(",")], m.group(2).strip()
    if re.fullmatch(r"[\w.\[\], |]+", text):
        return [""], text
    return None


_ROLE = re.compile(r":(?:py:)?(class|func|meth|mod|data|attr|exc|obj|const):`(~?)([^`<>]+?)`")
_RULE = re.compile(r"^ *=+( +=+)+ *$")


def _resolve(obj: griffe.Object, name: str, collection: griffe.ModulesCollection) -> str | None:
    """The full path of ``name`` as seen from ``obj``'s scope, or None when griffe cannot tell."""
    name = name.strip().rstrip("()")
    try:
        collection.get_member(name)
        return name
    except (KeyError, ValueError, AttributeError):
        pass
    head, _, rest = name.partition(".")
    scope: griffe.Object | None = obj
    while scope is not None:
        try:
            full = scope.resolve(head)
        except (griffe.NameResolutionError, AttributeError, KeyError, ValueError):
            scope = scope.parent
            continue
        path = f"{full}.{rest}" if rest else full
        try:
            collection.get_member(path)
        except (KeyError, ValueError, AttributeError):
            return None
        return path
    return None


def _roles(text: str, obj: griffe.Object, collection: griffe.ModulesCollection) -> str:
    def sub(m: re.Match) -> str:
        tilde, target = m.group(2), m.group(3).strip()
        shown = target.rsplit(".", 1)[-1] if tilde else target
        code = f"<code>{shown}</code>"
        path = _resolve(obj, target, collection)
        if path is None:
            return f"`{shown}`"
        return f'<autoref identifier="{path}" optional>{code}</autoref>'

    return _ROLE.sub(sub, text)


def _literal_blocks(lines: list[str]) -> list[str]:
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.rstrip().endswith("::") and not line.strip().startswith(".."):
            indent = len(line) - len(line.lstrip())
            stripped = line.rstrip()[:-2].rstrip()
            j = i + 1
            while j < len(lines) and not lines[j].strip():
                j += 1
            block_start = j
            while j < len(lines) and (not lines[j].strip() or len(lines[j]) - len(lines[j].lstrip()) > indent):
                j += 1
            block = lines[block_start:j]
            while block and not block[-1].strip():
                block.pop()
            if block:
                if stripped:
                    out.append(stripped + ":")
                out.append("")
                depth = min(len(b) - len(b.lstrip()) for b in block if b.strip())
                out.append(" " * indent + "```python")
                out += [" " * indent + b[depth:] for b in block]
                out.append(" " * indent + "```")
                out.append("")
                i = j
                continue
        out.append(line)
        i += 1
    return out


def _simple_tables(lines: list[str]) -> list[str]:
    out: list[str] = []
    i = 0
    while i < len(lines):
        if not _RULE.match(lines[i]):
            out.append(lines[i])
            i += 1
            continue
        rule = lines[i]
        spans = [(m.start(), m.end()) for m in re.finditer(r"=+", rule)]
        rules = [i]
        j = i + 1
        while j < len(lines) and len(rules) < 3:
            if lines[j].strip() == rule.strip():
                rules.append(j)
            elif not lines[j].strip():
                break
            j += 1
        if len(rules) < 3:
            out.append(lines[i])
            i += 1
            continue

        def cells(row: str) -> list[str]:
            ends = [s[0] for s in spans[1:]] + [None]
            return [row[start:end].strip() for (start, _), end in zip(spans, ends, strict=True)]

        header = [cells(r) for r in lines[rules[0] + 1:rules[1]]]
        body: list[list[str]] = []
        for row in lines[rules[1] + 1:rules[2]]:
            c = cells(row)
            if body and not c[0]:  # a continuation line
                body[-1] = [f"{a} {b}".strip() for a, b in zip(body[-1], c, strict=True)]
            else:
                body.append(c)
        head = [" ".join(h[k] for h in header).strip() for k in range(len(spans))]
        out.append("")
        out.append("| " + " | ".join(head) + " |")
        out.append("|" + "---|" * len(spans))
        out += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in body]
        out.append("")
        i = rules[2] + 1
    return out


class RestToMarkdown(griffe.Extension):
    """Rewrite every docstring's reST roles, literal blocks and simple tables as Markdown."""

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        self._walk(pkg, loader.modules_collection, set())

    def _walk(self, obj: griffe.Object, collection: griffe.ModulesCollection, seen: set[int]) -> None:
        if id(obj) in seen:
            return
        seen.add(id(obj))
        if obj.docstring is not None:
            lines = _simple_tables(_literal_blocks(_numpy_sections(obj.docstring.value.split("\n"))))
            obj.docstring.value = _roles("\n".join(lines), obj, collection)
        for member in obj.members.values():
            if not member.is_alias:
                self._walk(member, collection, seen)
