"""YAML key paths such as ``pulleys[0].at`` or ``tendons.FDP.insertion.height_mm``: the one parser.

A key path names a value in a design, problem or spec file; errors, free values and design
changes all speak in them.
"""

from __future__ import annotations

import re

_PART = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def parse(path: str) -> tuple[str | int, ...]:
    """The keys of a path: ``pulleys[0].at`` -> ``("pulleys", 0, "at")``."""
    parts = []
    for match in _PART.finditer(path):
        name, index = match.groups()
        parts.append(int(index) if index is not None else name)
    return tuple(parts)


def join(path: str, key: str | int) -> str:
    """The path of ``key`` below ``path``: ``join("pulleys", 0)`` is ``pulleys[0]``."""
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else str(key)


def replace_nodes(data, match, replace, skip=()):
    """A deep copy of parsed YAML data in which every node ``match(node)`` accepts is replaced by
    ``replace(node, path)``; top-level keys in ``skip`` are left as they are. (How free values of
    a problem and ranges of a sweep become a design's plain values.)"""
    import copy

    data = copy.deepcopy(data)

    def visit(node, path):
        items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else []
        for key, value in list(items):
            sub = join(path, key)
            if match(value):
                node[key] = replace(value, sub)
            elif not (path == "" and key in skip):
                visit(value, sub)

    visit(data, "")
    return data
