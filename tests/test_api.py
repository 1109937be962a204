"""The public functions of every pfdem module say what they take and return.

Public: a function or method whose name does not start with an underscore (and ``__init__``).
Each of its parameters but ``self``/``cls`` and ``*args``/``**kwargs`` carries an annotation,
and it annotates its return (``__init__`` excepted).
"""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "pfdem"


def unannotated(path: Path) -> list[str]:
    found = []

    def visit(node, prefix):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.ClassDef):
                visit(child, f"{prefix}{child.name}.")
            elif isinstance(child, ast.FunctionDef):
                if child.name.startswith("_") and child.name != "__init__":
                    continue
                args = child.args.posonlyargs + child.args.args + child.args.kwonlyargs
                bare = [a.arg for a in args if a.annotation is None and a.arg not in ("self", "cls")]
                if bare:
                    found.append(f"{path.relative_to(PACKAGE.parent)}: {prefix}{child.name}({', '.join(bare)})")
                if child.returns is None and child.name != "__init__":
                    found.append(f"{path.relative_to(PACKAGE.parent)}: {prefix}{child.name} -> ?")

    visit(ast.parse(path.read_text()), "")
    return found


def test_every_public_function_is_typed():
    missing = [line for path in sorted(PACKAGE.rglob("*.py")) for line in unannotated(path)]
    assert missing == [], "\n".join(missing)
