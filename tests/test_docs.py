"""The documentation keeps up with the code it describes."""

from pathlib import Path

from pfdem.scene.schema import describe

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_every_scene_key_is_documented():
    text = (DOCS / "scene.md").read_text()
    missing = [key for key, *_ in describe() if f"`{key}`" not in text]
    assert not missing, f"docs/scene.md lacks {missing}: regenerate with docs/make_scene_table.py"


def test_documented_figures_exist():
    """Every image a page of docs/ or the README shows is in the repository."""
    import re

    pages = [*DOCS.glob("*.md"), DOCS.parent / "README.md"]
    shown = [(page, link) for page in pages for link in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", page.read_text())]
    assert len(shown) >= 10
    missing = [f"{page.name}: {link}" for page, link in shown if not (page.parent / link).is_file()]
    assert not missing, missing
