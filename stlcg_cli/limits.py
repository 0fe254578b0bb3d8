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
    "results file": 1 * 2**30,
}
#: Values in one mission file, counting a value reached through an alias (``*a``) once per
#: use: ten levels of ten aliases would expand to 10^10 ("billion laughs"). A file without
#: aliases cannot come near it within FILE_BYTES.
YAML_NODES = 1_000_000
#: Levels of lists and mappings nested in one mission file (a mission needs about 6).
YAML_DEPTH = 100
#: Characters of a number written in a mission or spec (a 5001-digit integer is refused).
NUMBER_CHARS = 64
#: Steps of a mission's horizon (horizon / dt).
HORIZON_STEPS = 100_000
#: Samples of a trace resampled onto a uniform grid (``eval --resample``, whose --dt sets
#: the grid: 1e-9 s over a few seconds asked for 4.5 GiB).
RESAMPLE_SAMPLES = 10_000_000
#: Rows of a --chi-file.
CHI_ROWS = 100_000
#: Counts a user sets on the command line or in a mission's planner block.
COUNTS = {
    "initial_examples": 10_000,
    "max_rounds": 1_000,
    "counterexamples": 100,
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
#: n-ary conjunction). Every pass over a formula (evaluation, printing, hashing, JAX
#: compilation) recurses a few Python frames per level, so deeper formulas are refused, at the
#: position where the limit is passed, rather than overflow Python's default recursion limit
#: of 1,000 frames. 200 is also CPython's own limit on nested brackets.
NESTING_DEPTH = 200
#: Nodes of one formula, counting a named formula once per use (names and numbers included):
#: a 100,000-operator conjunction of comparisons has about 400,000.
FORMULA_NODES = 2_000_000
#: Nodes that quantifiers (``forall``, ``exists``) and the region tests inside them may
#: produce in one formula, counted before any is built: five nested quantifiers over ten
#: regions make 100,000 copies of their body.
EXPANSION_NODES = 200_000
#: The smooth semantics' k: (0, SMOOTHING_MAX]. Smooth robustness is (1/k) logsumexp(k x),
#: computed on k x with +-1e30 standing for +-inf; past k = 1e6 a robustness of -1e24 already
#: reads as -inf, and at k = 1e31 a violated spec can print 'inf (satisfied)'.
SMOOTHING_MAX = 1e6
#: Missions and methods per mission in one `stlplan plot` of a bench folder (each mission is
#: a row of panels; 20,000 of them took minutes and a figure no viewer opens).
PLOT_MISSIONS = 40
PLOT_METHODS = 16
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


def check_smoothing(value: float, option: str = "--smoothing") -> float:
    """``value`` if it is a smoothing k in (0, SMOOTHING_MAX], else a SpecError naming it."""
    if not 0 < value <= SMOOTHING_MAX:  # NaN fails too
        raise SpecError(
            f"{option} must be a number in (0, {SMOOTHING_MAX:g}] (the smooth semantics' k), "
            f"got {shown_number(value)}"
        )
    return value


def shown_number(value: float) -> str:
    """A number for a message, short where that loses nothing (1e+06, 0.5) and in full where
    it would (1000001 rather than 1e+06, which would read as within a limit of 1e6)."""
    short = f"{value:g}"
    try:
        if float(short) == value:
            return short
    except ValueError:  # nan, inf
        return short
    return f"{value:.17g}" if not float(value).is_integer() else str(int(value))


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
    nodes: int | None = None,
) -> None:
    """Raise ``error(message, span)`` if a formula nests more than ``limit`` operators deep
    (default :data:`NESTING_DEPTH`; names and numbers are not operators) or, counting a shared
    sub-formula once per use, holds more than ``nodes`` nodes (default :data:`FORMULA_NODES`).

    ``span`` locates the operator where the depth limit is passed (or the nearest enclosing
    node with a span). Iterative and linear in the distinct nodes, so it is safe on any input,
    including named formulas that reuse each other (a DAG whose tree is exponentially large).
    """
    limit = NESTING_DEPTH if limit is None else limit
    nodes = FORMULA_NODES if nodes is None else nodes
    measured: dict[int, tuple[int, int]] = {}  # id -> (height, tree size)
    stack: list[tuple[object, bool]] = [(node, False)]
    while stack:
        current, expanded = stack.pop()
        if id(current) in measured:
            continue
        children = _node_children(current)
        if not expanded:
            stack.append((current, True))
            stack.extend((c, False) for c in children if id(c) not in measured)
            continue
        if children:
            height = 1 + max(measured[id(c)][0] for c in children)
            size = 1 + sum(measured[id(c)][1] for c in children)
        else:
            height, size = 0, 1
        measured[id(current)] = (height, size)
    height, size = measured[id(node)]
    if height > limit:
        raise error(
            f"the formula nests more than {limit:,} operators deep here (the limit); flatten "
            "it (a chain of 'and' or 'or' is one level) or split the arithmetic",
            _deep_span(node, measured, limit),
        )
    if size > nodes:
        raise error(
            f"the formula expands to {size:,} nodes, above the limit of {nodes:,} (a named "
            "formula is copied at every use)",
            getattr(node, "span", None),
        )


def tree_size(node: object) -> int:
    """The nodes of a formula or expression counted once per use (as ``check_nesting`` counts
    them), in time linear in its distinct nodes."""
    measured: dict[int, int] = {}
    stack: list[tuple[object, bool]] = [(node, False)]
    while stack:
        current, expanded = stack.pop()
        if id(current) in measured:
            continue
        children = _node_children(current)
        if not expanded:
            stack.append((current, True))
            stack.extend((c, False) for c in children if id(c) not in measured)
            continue
        measured[id(current)] = 1 + sum(measured[id(c)] for c in children)
    return measured[id(node)]


def _deep_span(node: object, measured: dict[int, tuple[int, int]], limit: int) -> object:
    """The span of the operator ``limit`` levels down the deepest path from ``node``."""
    span = getattr(node, "span", None)
    for _ in range(limit):
        node = max(_node_children(node), key=lambda c: measured[id(c)][0])
        span = getattr(node, "span", None) or span
    return span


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
