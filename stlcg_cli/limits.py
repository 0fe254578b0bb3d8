"""Every size a user controls, with its limit: checked before any work starts.

Each limit is a stated contract (README, "Limits"): going past one is bad input (SpecError,
exit 2) with a message that names the limit, never a crash, a hang or an out-of-memory kill.
"""

from __future__ import annotations

from collections.abc import Callable

from .errors import SpecError

#: Bytes read from one input file of each kind; larger files are refused unread.
FILE_BYTES = {
    "mission file": 4 * 2**20,
    "spec file": 4 * 2**20,
    "plan file": 64 * 2**20,
    "chi file": 64 * 2**20,
    "trace file": 1 * 2**30,
}
#: Characters of a number written in a mission or spec (a 5001-digit integer is refused).
NUMBER_CHARS = 64
#: Steps of a mission's horizon (horizon / dt).
HORIZON_STEPS = 100_000
#: Rows of a --chi-file.
CHI_ROWS = 100_000
#: Counts a user sets on the command line or in a mission's planner block.
COUNTS = {
    "initial_examples": 10_000,
    "max_rounds": 1_000,
    "inner_iterations": 1_000_000,
    "adversary_iterations": 100_000,
    "adversary_budget": 1_000_000,
    "adversary_restarts": 4_096,
    "dr_examples": 10_000,
    "mip_facets": 1_024,
    "samples": 1_000_000,
    "budget": 1_000_000,
    "restarts": 4_096,
    "starts": 4_096,
    "iterations": 100_000,
    "max_boxes": 10_000_000,
    "workers": 256,
    "seeds": 100_000,
}
#: Largest seed (NumPy's generators take any non-negative integer; this keeps them in 64 bits).
SEED_MAX = 2**63 - 1
#: Bytes of one batched evaluation (samples x samples-per-trace x columns x 8): larger
#: batches are refused rather than run out of memory.
BATCH_BYTES = 4 * 2**30
#: Nesting depth of one formula: operators inside operators, arithmetic included
#: (``x1 + x2 + ... + x300`` is 300 deep; ``a and b and ... and z`` is 2 deep, being one
#: n-ary conjunction). Every pass over a formula recurses once per level, so deeper
#: formulas are refused with the position where the limit is passed.
NESTING_DEPTH = 1000
#: Characters of a message's quoted user text (a 1 MB token is shown clipped).
QUOTE_CHARS = 80


def check_count(name: str, value: int, *, option: str | None = None) -> int:
    """``value`` if it is within COUNTS[name], else a SpecError naming the limit."""
    limit = COUNTS[name]
    if value > limit:
        label = option or name
        raise SpecError(f"{label} is {value}, above the limit of {limit:,}")
    return value


def check_seed(value: int, option: str = "--seed") -> int:
    """A seed in 0..SEED_MAX, else a SpecError."""
    if not 0 <= value <= SEED_MAX:
        raise SpecError(f"{option} must be an integer in 0..{SEED_MAX}, got {value}")
    return value


def check_batch(count: int, samples_per_trace: int, columns: int, what: str) -> None:
    """Refuse a batched evaluation that would need more than BATCH_BYTES."""
    need = count * samples_per_trace * max(columns, 1) * 8
    if need > BATCH_BYTES:
        raise SpecError(
            f"{what}: {count:,} x {samples_per_trace:,} samples x {columns} columns would "
            f"need {need / 2**30:.1f} GiB, above the limit of {BATCH_BYTES / 2**30:.0f} GiB"
        )


def clip_quote(text: str, limit: int = QUOTE_CHARS) -> str:
    """User text for a message, clipped to ``limit`` characters with a count of the rest."""
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text) - limit:,} more characters)"


def check_nesting(
    node: object,
    error: Callable[[str, object], SpecError],
    limit: int | None = None,
) -> None:
    """Raise ``error(message, span)`` if a formula or expression nests deeper than ``limit``
    (default :data:`NESTING_DEPTH`); ``span`` is the first node past the limit (or the nearest
    enclosing node with a span). Iterative, so it is safe on any depth.
    """
    limit = NESTING_DEPTH if limit is None else limit
    stack: list[tuple[object, int, object]] = [(node, 1, None)]
    while stack:
        current, depth, outer_span = stack.pop()
        span = getattr(current, "span", None) or outer_span
        if depth > limit:
            raise error(
                f"the formula nests more than {limit:,} operators deep here (the limit); "
                "split it into named formulas or sub-expressions",
                span,
            )
        for value in _node_children(current):
            stack.append((value, depth + 1, span))


def _node_children(node: object) -> list[object]:
    """The AST nodes directly inside ``node`` (any dataclass node, spans and intervals aside)."""
    out: list[object] = []
    for value in getattr(node, "__dict__", {}).values():
        if isinstance(value, tuple):
            out.extend(v for v in value if hasattr(v, "__dataclass_fields__"))
        elif hasattr(value, "__dataclass_fields__") and not _is_leaf_data(value):
            out.append(value)
    return out


def _is_leaf_data(value: object) -> bool:
    return type(value).__name__ in ("Span", "Interval")
