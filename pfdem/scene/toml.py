"""Writing a resolved scene back as TOML (the stdlib reads TOML but does not write it)."""

from __future__ import annotations

from typing import Any

from pfdem.scene.load import as_dict
from pfdem.scene.schema import Scene


def value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, list):
        return "[" + ", ".join(value(x) for x in v) + "]"
    return str(v)


def table(lines: list[str], data: dict, prefix: str) -> None:
    scalars = {k: v for k, v in data.items() if not isinstance(v, dict) and not is_table_array(v)}
    for k, v in scalars.items():
        lines.append(f"{k} = {value(v)}")
    for k, v in data.items():
        name = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            lines.append("")
            lines.append(f"[{name}]")
            table(lines, v, name)
        elif is_table_array(v):
            for item in v:
                lines.append("")
                lines.append(f"[[{name}]]")
                table(lines, item, name)


def is_table_array(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def scene_to_toml(scene: Scene) -> str:
    """The fully resolved scene as TOML text that :func:`pfdem.scene.load_scene` reads back unchanged."""
    lines: list[str] = []
    table(lines, as_dict(scene), "")
    return "\n".join(lines) + "\n"
