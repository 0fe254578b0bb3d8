"""Where a mission file's spec and named formulas are written: for reports that point at them.

The loader validates; this module only locates. Given the YAML text it finds the scalar of
``spec`` and of each entry of ``formulas`` and maps positions inside those strings (a
predicate's span) back to the file's line and column.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from yaml.nodes import MappingNode, ScalarNode

from ..errors import SpecError
from .yamlnodes import Document, compose


@dataclass(frozen=True)
class Location:
    """A 1-based line and column in a file (``file`` None when the text has no file)."""

    file: str | None
    line: int
    column: int


@dataclass
class MissionLocations:
    """The scalar nodes of a mission's spec and named formulas (a name of None is the spec)."""

    document: Document | None
    spec: ScalarNode | None = None
    formulas: dict[str, ScalarNode] = field(default_factory=dict)

    def node(self, name: str | None) -> ScalarNode | None:
        """The named formula's scalar, or the spec's for None."""
        return self.spec if name is None else self.formulas.get(name)

    def locate(self, name: str | None, line: int = 1, column: int = 1) -> Location | None:
        """Where (line, column) of the named formula's text (None: the spec's) is in the file."""
        node = self.node(name)
        doc = self.document
        if node is None or doc is None:
            return None
        at_line, at_column = doc.position(doc.value_index(node, line, column))
        return Location(doc.source, at_line, at_column)

    def relocate(self, error: SpecError, name: str | None) -> SpecError:
        """An error located in a formula's text, placed in the file (unchanged if unknown)."""
        node = self.node(name)
        if node is None or self.document is None:
            return error
        return self.document.relocate(error, node)

    def owner(self, line: int | None, column: int | None) -> tuple[bool, str | None]:
        """(found, name) of the scalar holding a file position: a formula's name, None the spec."""
        if line is None:
            return False, None
        here = (line - 1, (column or 1) - 1)
        items = [*self.formulas.items(), *([(None, self.spec)] if self.spec else [])]
        for name, node in items:
            start = (node.start_mark.line, node.start_mark.column)
            end = (node.end_mark.line, node.end_mark.column)
            if start <= here <= end:
                return True, name
        return False, None


def mission_locations(text: str, source: str | None = None) -> MissionLocations:
    """Locate a mission's spec and formulas; empty (never an error) when the YAML is broken."""
    try:
        doc = compose(text, source)
    except SpecError:
        return MissionLocations(None)
    out = MissionLocations(doc)
    root = doc.root
    if not isinstance(root, MappingNode):
        return out
    for key, value in root.value:
        if not isinstance(key, ScalarNode):
            continue
        if key.value == "spec" and isinstance(value, ScalarNode):
            out.spec = value
        elif key.value == "formulas" and isinstance(value, MappingNode):
            for fkey, fvalue in value.value:
                if isinstance(fkey, ScalarNode) and isinstance(fvalue, ScalarNode):
                    out.formulas.setdefault(fkey.value, fvalue)
    return out
