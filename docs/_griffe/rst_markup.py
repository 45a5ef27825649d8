"""Griffe extension: ffct's docstrings use a little reStructuredText; render it as Markdown.

ffct's docstrings are Google style (parsed by mkdocstrings) with Sphinx cross-reference
roles (``:class:`~ffct.robot.Robot```, ``:func:`load```, ``:mod:``, ``:meth:``,
``:attr:``, ``:data:``), literal blocks introduced by ``::`` and simple tables
(``====  ====`` borders). Once the whole package is loaded, this extension rewrites
each docstring:

- a role becomes a cross-reference to the object it names, resolved the way Sphinx
  resolves it (the enclosing class, the module, its parent packages, then ``ffct``);
  ``~`` shows only the last component. The reference is *optional* for autorefs (no
  warning when the target is not rendered on any page), but a target that exists
  nowhere in ffct is reported as a warning, which ``mkdocs build --strict`` turns into
  an error: a misspelt reference fails the docs build. Targets outside ffct (numpy,
  Pinocchio, the standard library) become code spans.
- ``text::`` before an indented block becomes ``text:`` (the block stays a code block);
- a simple table becomes a Markdown table;
- ``a, b: description`` in an Args section (one description for several parameters)
  becomes one Google-style entry per parameter.
"""

from __future__ import annotations

import builtins
import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:py:)?(class|func|mod|meth|attr|data|exc|obj|const):`(~?)([^`]+)`")
EXTERNAL = ("np.", "numpy", "pin.", "pinocchio", "concurrent", "dask", "distributed", "scipy",
            "proxsuite", "matplotlib", "SPARTpy", "pydrake", "mujoco", "example_robot_data",
            "typing", "collections", "os.", "pathlib", "dataclasses", "importlib", "tqdm")
BORDER = re.compile(r"^( *)(=+)( +=+)+ *$")


def _lookup(root: griffe.Object, path: str) -> griffe.Object | None:
    """The object at dotted ``path`` (``ffct.x.y``) under the package ``root``, or None."""
    if path == root.path:
        return root
    if not path.startswith(root.path + "."):
        return None
    try:
        return root[path[len(root.path) + 1:]]
    except (KeyError, ValueError, griffe.AliasResolutionError, griffe.CyclicAliasError):
        return None


def _scopes(obj: griffe.Object) -> list[str]:
    """Paths a relative name is tried against: the object, its parents, up to the root."""
    out = []
    node: Any = obj
    while node is not None:
        out.append(node.path)
        node = node.parent
    return out


def resolve(root: griffe.Object, obj: griffe.Object, target: str) -> str | None:
    """The full path of ``target`` as written in ``obj``'s docstring, or None."""
    target = target.strip().removesuffix("()")
    if target.startswith("."):
        target = target.lstrip(".")
    candidates = [target] if target.startswith(root.path + ".") or target == root.path else []
    candidates += [f"{scope}.{target}" for scope in _scopes(obj)]
    for path in candidates:
        found = _lookup(root, path)
        if found is not None:  # an imported name: point at its definition
            return found.target_path if found.is_alias else path  # type: ignore[union-attr]
    return None


def convert_roles(root: griffe.Object, obj: griffe.Object, text: str,
                  lenient: tuple[str, ...] = ()) -> str:
    """Sphinx roles to autorefs (optional) or code spans."""

    def replace(match: re.Match[str]) -> str:
        _, tilde, target = match.groups()
        shown = target.removesuffix("()").split(".")[-1] if tilde else target
        shown = shown + "()" if match.group(1) in ("func", "meth") and tilde \
            and not shown.endswith("()") else shown
        if target.startswith(EXTERNAL) or hasattr(builtins, target):
            return f"`{shown}`"
        path = resolve(root, obj, target)
        if path is None:  # griffe's logger: mkdocs counts its warnings (strict fails)
            report = griffe.logger.info if obj.path.startswith(lenient) else \
                griffe.logger.warning
            report("%s: docstring reference :%s:`%s` names nothing in %s",
                         obj.path, match.group(1), target, root.path)
            return f"`{shown}`"
        return f'<autoref identifier="{path}" optional><code>{shown}</code></autoref>'

    return ROLE.sub(replace, text)


def convert_tables(text: str) -> str:
    """Turn reST simple tables (border, header, border, rows, border) into Markdown tables."""
    lines = text.splitlines()
    out: list[str] = []
    i = 0
    while i < len(lines):
        top = BORDER.match(lines[i])
        border = lines[i].strip()
        is_table = top and i + 2 < len(lines) and lines[i + 2].strip() == border
        bottom = next((k for k in range(i + 3, len(lines)) if lines[k].strip() == border),
                      None) if is_table else None
        if bottom is None:
            out.append(lines[i])
            i += 1
            continue
        starts = [m.start() for m in re.finditer(r"=+", lines[i])]
        rows: list[list[str]] = []
        for k in (i + 1, *range(i + 3, bottom)):
            line = lines[k]
            cells = [line[a:b].strip() for a, b in zip(starts, [*starts[1:], None],
                                                           strict=True)]
            if k > i + 3 and not cells[0]:  # a continuation line of the previous row
                rows[-1] = [f"{x} {y}".strip() for x, y in zip(rows[-1], cells, strict=True)]
            else:
                rows.append(cells)
        indent = top.group(1)
        out.append(indent + "| " + " | ".join(rows[0]) + " |")
        out.append(indent + "|" + "---|" * len(starts))
        out += [indent + "| " + " | ".join(r) + " |" for r in rows[1:]]
        i = bottom + 1
    return "\n".join(out)


def convert_literal_blocks(text: str) -> str:
    """``text::`` + indented block -> ``text:`` + the block (a Markdown code block)."""
    return re.sub(r"(\S)::[ \t]*$", r"\1:", text, flags=re.MULTILINE)


ARGS = re.compile(r"^(\s*)(Args|Arguments|Parameters|Keyword Args|Other Parameters):\s*$")
JOINED = re.compile(r"^(\s*)([A-Za-z_]\w*(?:\s*,\s*[A-Za-z_]\w*)+)\s*:(.*)$")


def split_joined_parameters(text: str) -> str:
    """``a, b: description`` in an Args section -> one entry per parameter (Google style)."""
    lines = text.splitlines()
    out: list[str] = []
    i = 0
    while i < len(lines):
        out.append(lines[i])
        head = ARGS.match(lines[i])
        i += 1
        if not head:
            continue
        base = len(head.group(1))
        while i < len(lines) and (not lines[i].strip()
                                  or len(lines[i]) - len(lines[i].lstrip()) > base):
            m = JOINED.match(lines[i])
            if not m:
                out.append(lines[i])
                i += 1
                continue
            indent = len(m.group(1))
            entry = [m.group(3)]
            i += 1
            while i < len(lines) and lines[i].strip() and \
                    len(lines[i]) - len(lines[i].lstrip()) > indent:
                entry.append("\n" + lines[i])
                i += 1
            for name in (n.strip() for n in m.group(2).split(",")):
                out.append(f"{m.group(1)}{name}:" + "".join(entry))
    return "\n".join(out)


def convert(root: griffe.Object, obj: griffe.Object, text: str,
            lenient: tuple[str, ...] = ()) -> str:
    """Every conversion, tables first (their borders must not look like text)."""
    text = split_joined_parameters(convert_literal_blocks(convert_tables(text)))
    return convert_roles(root, obj, text, lenient)


class RstMarkup(griffe.Extension):
    """Rewrite the reST markup of every docstring of a package once it is loaded.

    Args:
        lenient: Module paths (prefixes) whose unresolved references are logged at
            INFO level instead of failing the build (modules being rewritten).
    """

    def __init__(self, lenient: list[str] | None = None) -> None:
        super().__init__()
        self.lenient = tuple(lenient or ())

    def on_package(self, *, pkg: griffe.Module, **kwargs: Any) -> None:  # noqa: D102
        seen: set[int] = set()

        def visit(obj: griffe.Object) -> None:
            if id(obj) in seen:
                return
            seen.add(id(obj))
            if obj.docstring is not None:
                obj.docstring.value = convert(pkg, obj, obj.docstring.value, self.lenient)
            for member in obj.members.values():
                if not member.is_alias:
                    visit(member)  # type: ignore[arg-type]

        visit(pkg)
