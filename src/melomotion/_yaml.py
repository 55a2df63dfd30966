"""YAML loading with line numbers, so file errors can say where they are."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from .errors import InputError

MAX_YAML_BYTES = 1024 * 1024
MAX_YAML_DEPTH = 64


def _check_tree(root, p, error) -> None:
    """Refuse anchors and aliases (a billion-laughs file, a recursive one) and deep nesting."""
    import yaml

    seen: set[int] = set()
    stack = [(root, 0)]
    while stack:
        node, depth = stack.pop()
        if id(node) in seen:
            raise error(
                p, f"YAML anchors and aliases are not supported (line {node.start_mark.line + 1})"
            )
        seen.add(id(node))
        if depth > MAX_YAML_DEPTH:
            raise error(p, f"YAML is nested more than {MAX_YAML_DEPTH} levels deep")
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                stack.append((k, depth + 1))
                stack.append((v, depth + 1))
        elif isinstance(node, yaml.SequenceNode):
            stack.extend((v, depth + 1) for v in node.value)


def _check_flow_depth(text: str, p, error) -> None:
    """Refuse flow collections (``[...]``, ``{...}``) nested deeper than ``MAX_YAML_DEPTH``
    before the parser sees them: PyYAML's scanner spends seconds on a small file of nothing but
    brackets before any depth check can run. Brackets in quoted strings count too; a real file
    has no string with dozens of unclosed ones."""
    import re

    depth = 0
    for m in re.finditer(r"[\[\]{}]", text):
        if m.group() in "[{":
            depth += 1
            if depth > MAX_YAML_DEPTH:
                line = text.count("\n", 0, m.start()) + 1
                raise error(
                    p, f"YAML is nested more than {MAX_YAML_DEPTH} levels deep (line {line})"
                )
        elif depth:
            depth -= 1


def load_yaml_with_lines(
    path: str | os.PathLike, error: type[InputError] = InputError
) -> tuple[Any, dict[tuple, int]]:
    """Parse a YAML file; return the data and a map from each node's path to its 1-based line.

    Paths are tuples of mapping keys and sequence indices, such as
    ``("gestures", "box", "strokes", 2)``.
    Syntax errors raise ``error`` naming the file and line.
    """
    import yaml

    from ._io import read_capped

    p = Path(path)
    raw = read_capped(p, MAX_YAML_BYTES, "a melomotion YAML file", error)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(p, f"cannot read: {exc}") from None
    _check_flow_depth(text, p, error)
    loader = None
    try:
        loader = yaml.SafeLoader(text)  # the reader itself refuses control characters
        node = loader.get_single_node()
        if node is not None:
            _check_tree(node, p, error)
        data = loader.construct_document(node) if node is not None else None
    except RecursionError:
        raise error(p, "YAML is nested too deeply") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise error(p, f"YAML error{where}: {getattr(exc, 'problem', None) or exc}") from None
    finally:
        if loader is not None:
            loader.dispose()
    lines: dict[tuple, int] = {}

    def walk(n, path: tuple) -> None:
        lines[path] = n.start_mark.line + 1
        if isinstance(n, yaml.MappingNode):
            for k, v in n.value:
                key = k.value if isinstance(k, yaml.ScalarNode) else str(k)
                walk(v, (*path, key))
                lines[(*path, key)] = k.start_mark.line + 1
        elif isinstance(n, yaml.SequenceNode):
            for i, v in enumerate(n.value):
                walk(v, (*path, i))

    if node is not None:
        walk(node, ())
    return data, lines
