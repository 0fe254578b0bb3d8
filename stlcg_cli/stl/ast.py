"""The abstract syntax of STL formulas and arithmetic expressions.

Every node is a frozen dataclass, so formulas are hashable values that can key caches.
Source spans are carried for error messages but never take part in equality.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Span:
    """A region of the source text (1-based line and column, 0-based offsets)."""

    line: int
    column: int
    end_line: int
    end_column: int
    start: int
    end: int


_NO_SPAN = field(default=None, compare=False, repr=False)


# ----------------------------------------------------------------------------- expressions


@dataclass(frozen=True)
class Number:
    """A numeric literal."""

    value: float
    span: Span | None = _NO_SPAN


@dataclass(frozen=True)
class Name:
    """A reference to a signal (in an expression) by name."""

    name: str
    span: Span | None = _NO_SPAN


@dataclass(frozen=True)
class Negate:
    """Unary minus."""

    operand: Expr
    span: Span | None = _NO_SPAN


@dataclass(frozen=True)
class BinaryOp:
    """Arithmetic `left op right` with op one of + - * / ^."""

    op: str
    left: Expr
    right: Expr
    span: Span | None = _NO_SPAN


@dataclass(frozen=True)
class Call:
    """A call of a built-in function such as `norm(px, py)`."""

    function: str
    args: tuple[Expr, ...]
    span: Span | None = _NO_SPAN


Expr = Number | Name | Negate | BinaryOp | Call

#: Built-in functions and their arity (None: one or more arguments).
FUNCTIONS: dict[str, int | None] = {
    "abs": 1,
    "sqrt": 1,
    "exp": 1,
    "log": 1,
    "sin": 1,
    "cos": 1,
    "min": None,
    "max": None,
    "norm": None,
}


# ----------------------------------------------------------------------------- formulas


@dataclass(frozen=True)
class Interval:
    """A closed time interval [lo, hi] in seconds; hi may be infinite."""

    lo: float = 0.0
    hi: float = math.inf
    span: Span | None = _NO_SPAN

    @property
    def is_default(self) -> bool:
        """Whether this is [0, inf], the interval an operator without brackets gets."""
        return self.lo == 0.0 and math.isinf(self.hi)


@dataclass(frozen=True)
class Constant:
    """`true` or `false`."""

    value: bool
    span: Span | None = _NO_SPAN


@dataclass(frozen=True)
class Predicate:
    """`left rel right` with rel one of < <= > >= ==.

    ``surrogate``, when set (region tests), is a piecewise-affine expression with the same
    sign as ``left`` that a mixed-integer encoding may use in its place: it equals ``left``
    where the region test holds, and only errs on the side of the test's robustness that the
    encoding's seed does not rely on (see ``regions``). Every exact semantics ignores it.
    """

    left: Expr
    rel: str
    right: Expr
    span: Span | None = _NO_SPAN
    surrogate: Expr | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class FormulaRef:
    """A reference to a named formula, resolved against a table of formulas."""

    name: str
    span: Span | None = _NO_SPAN


@dataclass(frozen=True)
class Not:
    operand: Formula
    span: Span | None = _NO_SPAN


@dataclass(frozen=True)
class And:
    """Conjunction of two or more operands (chains are flattened)."""

    operands: tuple[Formula, ...]
    span: Span | None = _NO_SPAN


@dataclass(frozen=True)
class Or:
    """Disjunction of two or more operands (chains are flattened)."""

    operands: tuple[Formula, ...]
    span: Span | None = _NO_SPAN


@dataclass(frozen=True)
class Implies:
    left: Formula
    right: Formula
    span: Span | None = _NO_SPAN


@dataclass(frozen=True)
class Iff:
    left: Formula
    right: Formula
    span: Span | None = _NO_SPAN


@dataclass(frozen=True)
class Eventually:
    interval: Interval
    operand: Formula
    span: Span | None = _NO_SPAN


@dataclass(frozen=True)
class Always:
    interval: Interval
    operand: Formula
    span: Span | None = _NO_SPAN


@dataclass(frozen=True)
class Once:
    interval: Interval
    operand: Formula
    span: Span | None = _NO_SPAN


@dataclass(frozen=True)
class Historically:
    interval: Interval
    operand: Formula
    span: Span | None = _NO_SPAN


@dataclass(frozen=True)
class Until:
    interval: Interval
    left: Formula
    right: Formula
    span: Span | None = _NO_SPAN


@dataclass(frozen=True)
class Release:
    interval: Interval
    left: Formula
    right: Formula
    span: Span | None = _NO_SPAN


@dataclass(frozen=True)
class Since:
    interval: Interval
    left: Formula
    right: Formula
    span: Span | None = _NO_SPAN


Formula = (
    Constant
    | Predicate
    | FormulaRef
    | Not
    | And
    | Or
    | Implies
    | Iff
    | Eventually
    | Always
    | Once
    | Historically
    | Until
    | Release
    | Since
)

UNARY_TEMPORAL = (Eventually, Always, Once, Historically)
BINARY_TEMPORAL = (Until, Release, Since)
EXPRESSION_TYPES = (Number, Name, Negate, BinaryOp, Call)
FORMULA_TYPES = (
    Constant,
    Predicate,
    FormulaRef,
    Not,
    And,
    Or,
    Implies,
    Iff,
    *UNARY_TEMPORAL,
    *BINARY_TEMPORAL,
)


def children(node: Formula) -> tuple[Formula, ...]:
    """The direct sub-formulas of a formula node (predicates and constants have none)."""
    if isinstance(node, (Not, *UNARY_TEMPORAL)):
        return (node.operand,)
    if isinstance(node, (And, Or)):
        return node.operands
    if isinstance(node, (Implies, Iff, *BINARY_TEMPORAL)):
        return (node.left, node.right)
    return ()


# ----------------------------------------------------------------------------- surface syntax
# Nodes the parser builds for regions and quantifiers; ``stl.desugar`` replaces them by the
# formulas above before a formula leaves the parser, so nothing else ever sees them.


@dataclass(frozen=True)
class RegionTest:
    """``inside(region)`` (``inside=True``) or ``outside(region)``, by region or variable name;
    ``inside(region, agent)`` names the agent whose coordinates a region over an agent's own
    quantities (``px``, ``py``) is tested with (``agent``: an agent or a variable bound to
    one)."""

    inside: bool
    region: str
    span: Span | None = _NO_SPAN
    name_span: Span | None = field(default=None, compare=False, repr=False)
    agent: str | None = None
    agent_span: Span | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class DomainName:
    """A list by name: a group, or a quantified variable bound to a list."""

    name: str
    span: Span | None = _NO_SPAN


@dataclass(frozen=True)
class DomainList:
    """A literal list ``[a, b, ...]`` of region names, group names, variables and lists."""

    items: tuple[Domain, ...]
    span: Span | None = _NO_SPAN


@dataclass(frozen=True)
class DomainZip:
    """``zip(l1, l2, ...)``: the lists' i-th items side by side (equal lengths required)."""

    lists: tuple[Domain, ...]
    span: Span | None = _NO_SPAN


Domain = DomainName | DomainList | DomainZip


@dataclass(frozen=True)
class Quantifier:
    """``forall x in D: body`` (``universal=True``) or ``exists (x, y) in D: body``.

    ``distinct`` (``forall a, b in D``, no parentheses): the variables range over every
    unordered choice of distinct items of D, pairs for two variables, instead of unpacking
    each item.
    """

    universal: bool
    binders: tuple[str, ...]
    domain: Domain
    body: object  # a formula, possibly with surface nodes
    span: Span | None = _NO_SPAN
    binder_span: Span | None = field(default=None, compare=False, repr=False)
    distinct: bool = False


SURFACE_TYPES = (RegionTest, Quantifier)
