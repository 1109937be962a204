"""Reading a scene: TOML text -> overrides -> typed, validated :class:`Scene`.

Every problem is a :class:`~pfdem.errors.SceneError` whose one-line message names
the dotted key, the offending value and what is allowed.
"""

from __future__ import annotations

import dataclasses
import difflib
import tomllib
import types
import typing
from importlib import resources
from pathlib import Path
from typing import Any

from pfdem.errors import SceneError
from pfdem.scene import schema
from pfdem.scene.schema import KNOWN_MINERALS, Scene


def preset_names() -> list[str]:
    """Names of the scenes shipped inside the package (usable instead of a path)."""
    folder = resources.files("pfdem.scene") / "presets"
    return sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml"))


def read_scene_text(source: str) -> tuple[str, Path]:
    """The TOML text of a scene path or preset name, and the folder relative paths start from."""
    path = Path(source)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise SceneError(f"scene file '{source}' does not exist (presets: {', '.join(preset_names())})")
        return path.read_text(), path.resolve().parent
    if source in preset_names():
        text = (resources.files("pfdem.scene") / "presets" / f"{source}.toml").read_text()
        return text, Path.cwd()
    hint = difflib.get_close_matches(source, preset_names(), n=1)
    did = f"; did you mean '{hint[0]}'?" if hint else ""
    raise SceneError(f"scene '{source}' is neither a file nor a preset{did} (presets: {', '.join(preset_names())})")


def load_scene(source: str, overrides: list[str] | tuple[str, ...] = (), base_dir: str | None = None) -> Scene:
    """Load, override and validate a scene from a path or a preset name; its relative file paths
    resolve against ``base_dir`` if given, else the scene file's folder."""
    text, base = read_scene_text(source)
    if base_dir is not None:
        base = base_dir
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"scene '{source}' is not valid TOML: {exc}") from None
    for item in overrides:
        apply_override(raw, item)
    inherit_grain_boundary(raw)
    scene = build(Scene, raw, "")
    scene.base_dir = str(base)
    from pfdem.scene.validate import validate

    validate(scene)
    return scene


def inherit_grain_boundary(raw: dict) -> None:
    """Grain-boundary keys that the scene omits take the intragranular values."""
    interfaces = raw.get("interfaces")
    if isinstance(interfaces, dict) and isinstance(interfaces.get("intragranular"), dict):
        own = interfaces.get("grain_boundary", {})
        if isinstance(own, dict):
            interfaces["grain_boundary"] = {**interfaces["intragranular"], **own}


def parse_value(text: str) -> Any:
    """A ``--set`` value: TOML syntax (numbers, strings, arrays, booleans), else a bare string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_override(raw: dict, item: str) -> None:
    """Apply ``a.b.c=value`` to the raw scene dict; list entries are addressed by index (``minerals.0.density``)."""
    if "=" not in item:
        raise SceneError(f"--set '{item}': expected key.path=value")
    path, text = item.split("=", 1)
    parts = path.strip().split(".")
    if not all(parts):
        raise SceneError(f"--set '{item}': empty key in '{path}'")
    defaults = as_dict(Scene())
    node: Any = raw
    dnode: Any = defaults
    for depth, part in enumerate(parts[:-1]):
        where = ".".join(parts[: depth + 1])
        if isinstance(node, list):
            index = list_index(part, node, where)
            node, dnode = node[index], None
            continue
        if part not in node:
            if isinstance(dnode, dict) and isinstance(dnode.get(part), list):
                node[part] = [dict(x) for x in dnode[part]]
            else:
                node[part] = {}
        node = node[part]
        dnode = dnode.get(part) if isinstance(dnode, dict) else None
        if not isinstance(node, (dict, list)):
            raise SceneError(f"--set '{item}': '{where}' is a value, not a table")
    last = parts[-1]
    if isinstance(node, list):
        node[list_index(last, node, path)] = parse_value(text)
    else:
        node[last] = parse_value(text)


def list_index(part: str, items: list, where: str) -> int:
    if not part.isdigit() or int(part) >= len(items):
        raise SceneError(f"--set: '{where}' needs an index 0..{len(items) - 1}, got '{part}'")
    return int(part)


def as_dict(obj: Any) -> Any:
    """A scene (or part of one) as plain TOML-ready data; ``None`` values are left out."""
    if dataclasses.is_dataclass(obj):
        return {
            f.name: as_dict(getattr(obj, f.name))
            for f in dataclasses.fields(obj)
            if not f.metadata.get("internal") and getattr(obj, f.name) is not None
        }
    if isinstance(obj, (list, tuple)):
        return [as_dict(x) for x in obj]
    return obj


# ---------------------------------------------------------------- typed build


def build(cls: type, raw: Any, where: str, fallback: dict | None = None) -> Any:
    """Turn a raw TOML table into dataclass ``cls``, checking keys, types and ranges.

    ``fallback`` supplies values for keys the table omits (before the class defaults).
    """
    if not isinstance(raw, dict):
        raise SceneError(f"{where or 'scene'} = {show(raw)}: expected a table")
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls) if not f.metadata.get("internal")]
    for name in raw:
        if name not in names:
            full = join(where, name)
            hint = difflib.get_close_matches(name, names, n=1)
            did = f"; did you mean '{join(where, hint[0])}'?" if hint else ""
            raise SceneError(f"unknown key '{full}'{did} (allowed in [{where or 'top level'}]: {', '.join(names)})")
    values = {}
    for f in dataclasses.fields(cls):
        if f.name not in names:
            continue
        full = join(where, f.name)
        if f.name in raw:
            values[f.name] = convert(hints[f.name], raw[f.name], full)
        elif fallback and f.name in fallback:
            values[f.name] = fallback[f.name]
    obj = cls(**values)
    for f in dataclasses.fields(cls):
        check = f.metadata.get("check")
        value = getattr(obj, f.name)
        if check is not None and value is not None and not check.ok(value):
            raise SceneError(f"{join(where, f.name)} = {show(value)}: expected {check.allows}")
    return obj


def convert(hint: Any, value: Any, where: str) -> Any:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):  # float | None
        return convert(next(a for a in args if a is not type(None)), value, where)
    if dataclasses.is_dataclass(hint):
        return build(hint, value, where)
    if origin is list and dataclasses.is_dataclass(args[0]):
        if not isinstance(value, list):
            raise SceneError(f"{where} = {show(value)}: expected an array of tables ([[{where}]])")
        return [build_entry(args[0], item, f"{where}.{i}") for i, item in enumerate(value)]
    if origin is tuple:
        if not (isinstance(value, list) and len(value) == len(args) and all(is_number(x) for x in value)):
            raise SceneError(f"{where} = {show(value)}: expected [x, y], {len(args)} numbers")
        return tuple(float(x) for x in value)
    if origin is list:
        if not (isinstance(value, list) and all(isinstance(x, str) for x in value)):
            raise SceneError(f"{where} = {show(value)}: expected an array of strings")
        return list(value)
    if hint is bool:
        if not isinstance(value, bool):
            raise SceneError(f"{where} = {show(value)}: expected true or false")
        return value
    if hint is float:
        if not is_number(value):
            raise SceneError(f"{where} = {show(value)}: expected a number")
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise SceneError(f"{where} = {show(value)}: expected a whole number")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise SceneError(f"{where} = {show(value)}: expected a string")
        return value
    raise TypeError(f"no conversion for {hint}")  # a schema bug, not a user error


def build_entry(cls: type, raw: Any, where: str) -> Any:
    """One [[minerals]] or [[gauges]] entry: ``name`` is required; a known mineral fills its gaps."""
    if not isinstance(raw, dict) or not isinstance(raw.get("name"), str) or not raw["name"]:
        raise SceneError(f"{where}.name is missing: every [[{where.rsplit('.', 1)[0]}]] entry needs a name")
    if cls is schema.Mineral:
        known = KNOWN_MINERALS.get(raw["name"])
        required = [f.name for f in dataclasses.fields(cls) if f.name != "name"]
        if known is None:
            missing = [k for k in required if k not in raw]
            if missing:
                raise SceneError(
                    f"{where} ('{raw['name']}') lacks {', '.join(missing)}: a mineral other than "
                    f"{', '.join(KNOWN_MINERALS)} must give every key"
                )
        return build(cls, raw, where, fallback=known)
    if cls is schema.Gauge and "position" not in raw:
        raise SceneError(f"{where}.position is missing: gauge '{raw['name']}' needs [x, y] in m")
    return build(cls, raw, where)


def is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def join(where: str, name: str) -> str:
    return f"{where}.{name}" if where else name


def show(value: Any) -> str:
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, tuple):
        value = list(value)
    return repr(value)
