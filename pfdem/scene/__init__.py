"""The scene file: schema with paper-baseline defaults, loading, validation, presets."""

from pfdem.scene.load import load_scene, preset_names
from pfdem.scene.schema import Scene
from pfdem.scene.toml import scene_to_toml
from pfdem.scene.validate import warnings

__all__ = ["Scene", "load_scene", "preset_names", "scene_to_toml", "warnings"]
