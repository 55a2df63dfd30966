"""YAML loading with line numbers, so file errors can say where they are."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from .errors import InputError


def load_yaml_with_lines(
    path: str | os.PathLike, error: type[InputError] = InputError
) -> tuple[Any, dict[tuple, int]]:
    """Parse a YAML file; return the data and a map from each node's path to its 1-based line.

    Paths are tuples of mapping keys and sequence indices, such as
    ``("gestures", "box", "strokes", 2)``.
    Syntax errors raise ``error`` naming the file and line.
    """
    import yaml

    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise error(p, "file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise error(p, f"cannot read: {exc}") from None
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        data = loader.construct_document(node) if node is not None else None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise error(p, f"YAML error{where}: {getattr(exc, 'problem', None) or exc}") from None
    finally:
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
