"""The documentation keeps up with the code it describes."""

from pathlib import Path

from pfdem.scene.schema import describe

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_every_scene_key_is_documented():
    text = (DOCS / "scene.md").read_text()
    missing = [key for key, *_ in describe() if f"`{key}`" not in text]
    assert not missing, f"docs/scene.md lacks {missing}: regenerate with docs/make_scene_table.py"


def test_documented_figures_exist():
    for name in ("paper-baseline-grains.png", "paper-baseline-mesh.png"):
        assert (DOCS / "figures" / name).stat().st_size > 10_000
