"""The one error type for bad model input: it names the file, the field and the problem."""

from __future__ import annotations


class ModelError(ValueError):
    """Bad model or scenario input.

    Attributes
    ----------
    source : str or None
        The file the input came from, if any.
    field : str
        Field path inside the input, e.g. ``arms[1].links[3].inertia`` ("" for the top).
    problem : str
        What is wrong, in one sentence.
    more : tuple of ModelError
        Further problems found in the same input.
    """

    def __init__(self, problem: str, *, field: str = "", source: str | None = None,
                 more: tuple["ModelError", ...] = ()):
        self.problem = problem
        self.field = field
        self.source = source
        self.more = more
        super().__init__(self.line())

    def line(self) -> str:
        """One line: ``file: field: problem``, then up to two further problems, counted:
        ``... (and 2 more problems: field: problem; field: problem)``."""
        text = ": ".join([p for p in (self.source, self.field) if p] + [self.problem])
        if self.more:
            shown = [": ".join(p for p in (m.field, m.problem) if p) for m in self.more[:2]]
            rest = "; …" if len(self.more) > 2 else ""
            text += (f" (and {len(self.more)} more problem{'s' if len(self.more) > 1 else ''}: "
                     f"{'; '.join(shown)}{rest})")
        return text

    def located(self, *, source: str | None = None, prefix: str = "") -> "ModelError":
        """The same problem with a file name and a field-path prefix added."""
        return ModelError(self.problem, field=join_path(prefix, self.field),
                          source=source or self.source,
                          more=tuple(m.located(source=source, prefix=prefix) for m in self.more))


def join_path(prefix: str, field: str) -> str:
    """Join two field paths: ``join_path("arms[0]", "links[2].mass") == "arms[0].links[2].mass"``."""
    if not prefix:
        return field
    if not field:
        return prefix
    return prefix + ("" if field.startswith("[") else ".") + field


def format_location(loc: tuple) -> str:
    """Pydantic location tuple → field path: ``('arms', 1, 'links', 3)`` → ``arms[1].links[3]``."""
    path = ""
    for part in loc:
        path = join_path(path, f"[{part}]" if isinstance(part, int) else str(part))
    return path
