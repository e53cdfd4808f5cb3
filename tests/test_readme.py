"""The README's Python blocks run as written."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_examples_run():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks
    for code in blocks:
        exec(compile(code, str(README), "exec"), {})


def test_the_model_file_reference_lists_every_field():
    """docs/models.md has a table per part of a model file: its keys are the fields the
    schema takes, no more and no fewer."""
    import dataclasses

    from coopdyn.model import description as d

    text = (README.parent / "docs" / "models.md").read_text()
    sections = dict(re.findall(r"^## (.+?)\n(.*?)(?=^## |\Z)", text, flags=re.S | re.M))
    parts = {"The system": d.Description, "The base": d.Base, "A DH arm": d.Arm,
             "A URDF arm": d.UrdfArm, "The payload": d.Payload}
    def keys(title: str) -> list[set[str]]:
        tables = re.findall(r"((?:^\|.*\|\n)+)", sections[title], flags=re.M)
        return [set(re.findall(r"^\| `(\w+)` \|", t, flags=re.M)) for t in tables]

    for title, cls in parts.items():
        assert keys(title)[0] == {f.name for f in dataclasses.fields(cls)}, title
    assert keys("A DH arm")[1] == {f.name for f in dataclasses.fields(d.Link)}, "a DH link"
