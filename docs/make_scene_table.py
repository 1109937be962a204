"""Print the scene-key table of docs/scene.md from the schema itself:

    ./run python docs/make_scene_table.py
"""

from pfdem.scene.schema import describe

print("| key | default | allowed | meaning |")
print("| --- | --- | --- | --- |")
for key, default, allowed, doc in describe():
    if isinstance(default, bool):
        shown = "true" if default else "false"  # as written in TOML
    else:
        shown = "(none)" if default is None else repr(list(default) if isinstance(default, tuple) else default)
    print(f"| `{key}` | `{shown}` | {allowed} | {doc} |")
