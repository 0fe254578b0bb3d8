"""Typed, located reading of a composed YAML document.

A mission file is composed (``yaml.compose`` with the safe loader), never loaded, so that every
value keeps the position it came from; this module turns nodes into Python values one at a time
and reports each problem as a :class:`~stlcg_cli.errors.SpecError` at the node's line and
column. Values are constructed with ``SafeConstructor``, i.e. ``yaml.safe_load``'s semantics (a
``!!python/...`` or other unknown tag is an error; anchors, aliases and ``<<`` merges work: a
key written beside a merge overrides the merged one, as in safe_load), with three
differences, all stricter or more natural: a duplicate key written twice is an error
(safe_load keeps the last), keys are names as written (``on:`` is the key 'on', not True), and
where a number is expected a plain scalar in YAML 1.2's float syntax (``353.0e3``, ``1e-3``,
which PyYAML's YAML 1.1 rules leave a string) is read as that number.

Before anything reads it, a composed document is measured (:func:`compose`): aliases may not
expand it past ``limits.YAML_NODES`` values, lists and mappings may not nest past
``limits.YAML_DEPTH`` levels, and no alias may stand inside the value it names
(``g: &a [r, *a]``). The C parser (libyaml) composes where PyYAML has it: the same nodes and
marks, twenty times faster on a large file. It is stricter in one corner: an escape that
names no character (a lone surrogate, ``"\\ud800"``) is a syntax error there, where PyYAML's
own parser lets it through.
"""

from __future__ import annotations

import bisect
import contextlib
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field

import yaml
from yaml.constructor import ConstructorError, SafeConstructor
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from ..errors import SpecError, did_you_mean
from ..limits import NUMBER_CHARS, YAML_DEPTH, YAML_NODES

_TAG_PREFIX = "tag:yaml.org,2002:"
_MAP = _TAG_PREFIX + "map"
_SEQ = _TAG_PREFIX + "seq"
_STR = _TAG_PREFIX + "str"
_NULL = _TAG_PREFIX + "null"
_MERGE = _TAG_PREFIX + "merge"

#: YAML 1.2 core-schema floats and ints, which a plain scalar may be written as where a number
#: is expected (PyYAML's 1.1 resolver wants a dot and a signed exponent: ``353.0e+3``).
_YAML12_NUMBER = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?")


def _short_tag(tag: str) -> str:
    return "!!" + tag[len(_TAG_PREFIX):] if tag.startswith(_TAG_PREFIX) else tag


def kind_of(value: object) -> str:
    """How a constructed YAML value is described in messages ('a string', 'a list', ...)."""
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, int):
        return f"an integer ({value})"
    if isinstance(value, float):
        return f"a number ({value:g})"
    if isinstance(value, str):
        shown = value if len(value) <= 40 else value[:37] + "..."
        return f"a string ({shown!r})"
    if isinstance(value, (list, SequenceNode)):
        return "a list"
    if isinstance(value, (dict, MappingNode)):
        return "a mapping"
    return f"a {type(value).__name__}"


@dataclass
class Document:
    """The text of one YAML file and its composed root node, with located errors."""

    text: str
    source: str | None
    root: Node | None
    _line_starts: list[int] = field(default_factory=list, repr=False)
    _char_maps: dict[int, list[int]] = field(default_factory=dict, repr=False)
    _constructor: SafeConstructor = field(default_factory=SafeConstructor, repr=False)
    #: Per mapping node (by id), how many of its leading entries came from ``<<`` merges.
    _merged: dict[int, int] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        self._line_starts = [0, *(m.end() for m in re.finditer("\n", self.text))]

    # ------------------------------------------------------------------ positions and errors

    def position(self, index: int) -> tuple[int, int]:
        """1-based (line, column) of a character index in the text."""
        row = bisect.bisect_right(self._line_starts, index) - 1
        return row + 1, index - self._line_starts[row] + 1

    def error(self, message: str, node: Node | None = None) -> SpecError:
        """A SpecError at the start of ``node`` (the top of the file when None)."""
        if node is None:
            line, column = 1, 1
        else:
            line, column = node.start_mark.line + 1, node.start_mark.column + 1
        return SpecError(message, text=self.text, line=line, column=column, source=self.source)

    def error_at_index(self, message: str, index: int) -> SpecError:
        line, column = self.position(index)
        return SpecError(message, text=self.text, line=line, column=column, source=self.source)

    def relocate(self, err: SpecError, node: ScalarNode) -> SpecError:
        """An error raised while parsing ``node.value`` (STL text), placed in the YAML file.

        The error's line and column are relative to the string; they are mapped back through
        the scalar's style (quotes, folding, block indentation) to the file's own positions.
        """
        if err.line is None:
            return self.error(err.message, node)
        return self.error_at_index(err.message, self.value_index(node, err.line, err.column or 1))

    def value_index(self, node: ScalarNode, line: int, column: int) -> int:
        """The text index of the character at (line, column) of a string scalar's value."""
        lines = node.value.split("\n")
        line = min(max(line, 1), len(lines))
        offset = sum(len(s) + 1 for s in lines[: line - 1]) + column - 1
        offset = min(max(offset, 0), len(node.value))
        return self._char_map(node)[offset]

    def _char_map(self, node: ScalarNode) -> list[int]:
        """For each character of the value (and its end), the text index it was read from.

        Characters other than whitespace appear in the source in order, whatever the style, so
        each is matched to its next occurrence; whitespace (which folding, indentation and
        escapes rewrite) maps to just after the previous match. Escapes in double-quoted
        strings may make a position approximate, never wrong by more than the escape.
        """
        key = id(node)
        if key in self._char_maps:
            return self._char_maps[key]
        text, value = self.text, node.value
        start, end = node.start_mark.index, node.end_mark.index
        p = start
        while p < end and text[p] in "&!":  # anchor or tag properties before the scalar
            while p < end and not text[p].isspace():
                p += 1
            while p < end and text[p].isspace():
                p += 1
        if node.style in ('"', "'"):
            q = text.find(node.style, p, end)
            p = q + 1 if q >= 0 else p
        elif node.style in ("|", ">"):
            q = text.find("\n", p, end)
            p = q + 1 if q >= 0 else end
        out: list[int] = []
        last = p
        for ch in value:
            if ch.isspace():
                out.append(last)
                continue
            q = text.find(ch, p, end)
            if q < 0:
                out.append(last)
                continue
            out.append(q)
            p = last = q + 1
        out.append(last)
        self._char_maps[key] = out
        return out

    # ------------------------------------------------------------------ scalar values

    def scalar(self, node: Node, what: str) -> object:
        """A scalar node's value with ``yaml.safe_load`` semantics; collections are errors."""
        if not isinstance(node, ScalarNode):
            self._check_collection_tag(node, what)
            raise self.error(f"{what} must be a single value, not {kind_of(node)}", node)
        if (node.tag.endswith((":int", ":float")) and isinstance(node.value, str)
                and len(node.value) > NUMBER_CHARS):
            raise self.error(f"{what}: a number of {len(node.value):,} characters; numbers "
                             f"have at most {NUMBER_CHARS}", node)
        try:
            return self._constructor.construct_object(node, deep=True)
        except ConstructorError:
            raise self.error(
                f"{what}: unsupported YAML tag '{_short_tag(node.tag)}' (mission files hold "
                f"plain data and are read with safe_load semantics)",
                node,
            ) from None
        except (ValueError, TypeError) as err:  # e.g. a malformed !!int
            raise self.error(f"{what}: bad {_short_tag(node.tag)} value: {err}", node) from None

    def _check_collection_tag(self, node: Node, what: str) -> None:
        expected = _MAP if isinstance(node, MappingNode) else _SEQ
        if node.tag != expected:
            raise self.error(
                f"{what}: unsupported YAML tag '{_short_tag(node.tag)}' (mission files hold "
                f"plain data and are read with safe_load semantics)",
                node,
            )

    def is_null(self, node: Node) -> bool:
        return isinstance(node, ScalarNode) and node.tag == _NULL

    def string(self, node: Node, what: str, *, nonempty: bool = True) -> str:
        value = self.scalar(node, what)
        if not isinstance(value, str):
            raise self.error(f"{what} must be a string, got {kind_of(value)}", node)
        if nonempty and not value.strip():
            raise self.error(f"{what} must not be empty", node)
        return value

    def number(self, node: Node, what: str) -> float:
        """A finite number (int or float, never a boolean)."""
        value = self.scalar(node, what)
        if (
            isinstance(value, str)
            and isinstance(node, ScalarNode)
            and not node.style  # plain: None from PyYAML, "" from libyaml
            and _YAML12_NUMBER.fullmatch(value)
        ):
            value = float(value)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(f"{what} must be a number, got {kind_of(value)}", node)
        value = float(value)
        if not math.isfinite(value):
            raise self.error(f"{what} must be a finite number, got {value}", node)
        return value

    def integer(self, node: Node, what: str) -> int:
        value = self.scalar(node, what)
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(f"{what} must be an integer, got {kind_of(value)}", node)
        return value

    def choice(self, node: Node, what: str, options: Sequence[str]) -> str:
        value = self.scalar(node, what)
        if not isinstance(value, str) or value not in options:
            shown = repr(value) if isinstance(value, str) else kind_of(value)
            hint = did_you_mean(value, list(options)) if isinstance(value, str) else ""
            raise self.error(
                f"{what} must be one of {', '.join(options)}; got {shown}{hint}", node
            )
        return value

    # ------------------------------------------------------------------ collections

    def sequence(self, node: Node, what: str) -> list[Node]:
        if not isinstance(node, SequenceNode):
            raise self.error(f"{what} must be a list, got {self.describe(node, what)}", node)
        self._check_collection_tag(node, what)
        return list(node.value)

    def mapping(self, node: Node, what: str) -> list[tuple[str, Node, Node]]:
        """(key, key node, value node) for each entry, keys checked to be unique strings."""
        if not isinstance(node, MappingNode):
            raise self.error(f"{what} must be a mapping, got {self.describe(node, what)}", node)
        self._check_collection_tag(node, what)
        merged = self._flatten(node, what)
        # safe_load's dict: the last entry of a key wins. Entries from '<<' merges come first
        # (flatten_mapping puts them there, earlier merges overriding later ones), so a key
        # written in the mapping overrides a merged one; a key written twice is an error.
        out: dict[str, tuple[str, Node, Node]] = {}
        written: dict[str, Node] = {}
        for index, (key_node, value_node) in enumerate(node.value):
            if not isinstance(key_node, ScalarNode) or key_node.tag not in (
                _STR, _TAG_PREFIX + "int", _TAG_PREFIX + "float", _TAG_PREFIX + "bool", _NULL,
            ):
                raise self.error(f"{what}: keys must be plain names", key_node)
            key = key_node.value  # the key as written: 'on' and 'y' stay names
            if index >= merged:
                if key in written:
                    first = written[key].start_mark.line + 1
                    raise self.error(f"{what}: duplicate key '{key}' (first given on line "
                                     f"{first})", key_node)
                written[key] = key_node
            out.pop(key, None)  # the winner takes the place where it is written
            out[key] = (key, key_node, value_node)
        return list(out.values())

    def _flatten(self, node: MappingNode, what: str) -> int:
        """Apply the mapping's ``<<`` merges (once: the node keeps the result) and return how
        many leading entries came from them."""
        if id(node) in self._merged:
            return self._merged[id(node)]
        for key, value in node.value:  # the merged mappings first, so that their counts
            if key.tag == _MERGE:     # are known before flatten_mapping flattens them too
                sources = value.value if isinstance(value, SequenceNode) else [value]
                for source in sources:
                    if isinstance(source, MappingNode):
                        self._flatten(source, what)
        written = sum(1 for key, _ in node.value if key.tag != _MERGE)
        try:
            self._constructor.flatten_mapping(node)  # '<<' merge keys, as safe_load does
        except ConstructorError as err:
            mark = err.problem_mark
            line = mark.line + 1 if mark else node.start_mark.line + 1
            column = mark.column + 1 if mark else node.start_mark.column + 1
            raise SpecError(
                f"{what}: {err.problem}", text=self.text, line=line, column=column,
                source=self.source,
            ) from None
        self._merged[id(node)] = len(node.value) - written
        return self._merged[id(node)]

    def describe(self, node: Node, what: str) -> str:
        """'a list', 'a string ('x')', ...: what was found, for 'must be X, got Y' messages."""
        if isinstance(node, ScalarNode):
            return kind_of(self.scalar(node, what))
        self._check_collection_tag(node, what)
        return kind_of(node)

    def fields(
        self,
        node: Node,
        what: str,
        allowed: Sequence[str],
        *,
        required: Sequence[str] = (),
        explain: dict[str, str] | None = None,
    ) -> dict[str, tuple[Node, Node]]:
        """A mapping with a fixed set of keys: unknown keys get 'did you mean', missing required
        keys are reported at the mapping; optional keys whose value is null count as absent.

        ``explain`` gives a sentence for keys that are not allowed here but are allowed
        elsewhere (``bounds`` in an open-loop design).
        """
        entries = self.mapping(node, what)
        for key, key_node, _ in entries:
            if key not in allowed:
                if explain and key in explain:
                    raise self.error(f"{join(what, key)}: {explain[key]}", key_node)
                raise self.error(
                    f"unknown key '{key}' in {what}{did_you_mean(key, list(allowed))}; "
                    f"expected one of: {', '.join(allowed)}",
                    key_node,
                )
        out = {
            key: (key_node, value_node)
            for key, key_node, value_node in entries
            if key in required or not self.is_null(value_node)
        }
        missing = [k for k in required if k not in out]
        if missing:
            keys = ", ".join(f"'{k}'" for k in missing)
            noun = "key" if len(missing) == 1 else "keys"
            raise self.error(f"{what} is missing the required {noun} {keys}", node)
        return out


def join(path: str, key: str) -> str:
    """A dotted path for messages: ``join('design', 'bounds') == 'design.bounds'``."""
    return key if path in ("", "the mission") else f"{path}.{key}"


#: The C parser where PyYAML was built with libyaml (same nodes and marks), else PyYAML's own.
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
#: A syntax error this early in a file is described by PyYAML's own parser, whose messages
#: say what was found ("expected ',' or '}', but got ':'"); it reaches 64 KiB in about a
#: second. Later errors keep libyaml's message (at the same place).
_DESCRIBED_WITHIN = 64 * 1024


def _compose(text: str) -> Node | None:
    """The composed root node, with libyaml where there is one."""
    try:
        return yaml.compose(text, Loader=_LOADER)
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        if _LOADER is yaml.SafeLoader or mark is None or mark.index > _DESCRIBED_WITHIN:
            raise
        # raises the same error, described; deeper than PyYAML's composer goes, libyaml's
        # error stands
        with contextlib.suppress(RecursionError):
            yaml.compose(text, Loader=yaml.SafeLoader)
        raise


def compose(text: str, source: str | None = None) -> Document:
    """Compose one YAML document and measure it (see the module docstring); syntax errors
    and documents past the limits become SpecErrors at the problem's mark."""
    try:
        root = _compose(text)
    except RecursionError:  # PyYAML's own composer recurses once per level
        raise SpecError(f"the document nests lists and mappings more than {YAML_DEPTH} levels "
                        "deep (the limit YAML_DEPTH)", source=source) from None
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        problem, context = err.problem or "", err.context or ""
        if problem.startswith("but ") and context:  # "expected X" + "but found Y"
            detail = f"{context} {problem}"
        elif problem and context:
            detail = f"{problem} ({context})"
        else:
            detail = problem or context or "malformed YAML"
        message = f"invalid YAML: {detail}"
        if "nesting depth" in detail:  # libyaml's own limit (1,000 levels)
            message = (f"lists and mappings nest more than {YAML_DEPTH} levels deep here (the "
                       "limit YAML_DEPTH)")
        if mark is None:
            raise SpecError(message, source=source) from None
        raise SpecError(
            message, text=text, line=mark.line + 1, column=mark.column + 1, source=source
        ) from None
    except yaml.YAMLError as err:  # e.g. a reader error on a control character
        raise SpecError(f"invalid YAML: {err}", source=source) from None
    document = Document(text, source, root)
    if root is not None:
        _measure(document, root)
    return document


def _collections(node: Node) -> list[Node]:
    """The lists and mappings directly inside ``node`` (keys included)."""
    if isinstance(node, MappingNode):
        return [n for pair in node.value for n in pair if not isinstance(n, ScalarNode)]
    return [n for n in node.value if not isinstance(n, ScalarNode)]


def _measure(doc: Document, root: Node) -> None:
    """SpecError if the document, aliases expanded, holds more than YAML_NODES values, nests
    deeper than YAML_DEPTH, or has an alias inside the value it names. Iterative, and linear
    in the distinct nodes (an alias is a shared node: it is measured once)."""
    if isinstance(root, ScalarNode):
        return
    size: dict[int, int] = {}
    height: dict[int, int] = {}
    open_nodes: set[int] = set()
    stack: list[tuple[Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if done:
            open_nodes.discard(key)
            values = node.value
            count = len(values) * (2 if isinstance(node, MappingNode) else 1)
            total, tallest = 1 + count, 1 if count else 0
            for kid in _collections(node):
                total += size[id(kid)] - 1
                tallest = max(tallest, height[id(kid)])
            size[key], height[key] = total, tallest + 1
            if total > YAML_NODES:
                raise doc.error(
                    f"this value expands, aliases included, to {total:,} values, above "
                    f"the limit of {YAML_NODES:,} (YAML_NODES); an alias (*name) repeats the "
                    "whole value it names", node)
            if tallest + 1 > YAML_DEPTH:
                raise doc.error(f"lists and mappings nest more than {YAML_DEPTH} levels deep "
                                "here (the limit YAML_DEPTH)", node)
            continue
        if key in size:
            continue
        open_nodes.add(key)
        stack.append((node, True))
        for kid in _collections(node):
            if id(kid) in open_nodes:
                raise doc.error("an alias stands inside the value it names (a recursive "
                                "alias such as 'g: &a [r, *a]'), which has no end", kid)
            if id(kid) not in size:
                stack.append((kid, False))
