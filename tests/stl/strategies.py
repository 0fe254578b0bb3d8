"""Hypothesis strategies for random STL formulas (reference tuples) and random traces."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from tests.stl.reference import exact_trace, signal_names, to_text

SIGNALS = ("x", "y", "z")
#: Sample periods that are exact in binary, so that interval bounds k*dt are exact too.
DTS = (1.0, 0.5, 0.25)
CONSTANTS = (0.0, 0.2, 0.3, 0.5, 1.0, 1.5, 2.0)

# operators a formula node can have; atoms are listed more than once to keep formulas small
_BOOLEAN = ("not", "and", "or", "implies", "iff")
_TEMPORAL = ("F", "G", "U", "R", "O", "H", "S")


# ----------------------------------------------------------------------------- expressions


@st.composite
def expressions(draw, depth: int = 2, signals: tuple[str, ...] = SIGNALS) -> tuple:
    """Simple linear expressions: signals, non-negative constants, +, -, constant * e, -e, e / 2."""
    if depth == 0 or draw(st.integers(0, 2)) == 0:
        if draw(st.integers(0, 2)) == 0:
            return ("num", draw(st.sampled_from(CONSTANTS)))
        return ("sig", draw(st.sampled_from(signals)))
    op = draw(st.sampled_from(("add", "sub", "scale", "neg", "half")))
    if op in ("add", "sub"):
        return (op, draw(expressions(depth - 1, signals)), draw(expressions(depth - 1, signals)))
    if op == "scale":
        c = ("num", draw(st.sampled_from((0.5, 2.0, 3.0))))
        e = draw(expressions(depth - 1, signals))
        return ("mul", c, e) if draw(st.booleans()) else ("mul", e, c)
    if op == "neg":
        return ("neg", draw(expressions(depth - 1, signals)))
    return ("div", draw(expressions(depth - 1, signals)), ("num", 2.0))


@st.composite
def predicates(draw, signals: tuple[str, ...] = SIGNALS) -> tuple:
    """`e1 REL e2` with at least one signal on one side, e.g. `x - 0.3 >= 0`, `2 * y <= z`."""
    shape = draw(st.integers(0, 3))
    sig = ("sig", draw(st.sampled_from(signals)))
    if shape == 0:  # x REL c
        left, right = sig, ("num", draw(st.sampled_from(CONSTANTS)))
    elif shape == 1:  # x - c REL 0
        left = ("sub", sig, ("num", draw(st.sampled_from(CONSTANTS))))
        right = ("num", 0.0)
    else:
        left = draw(expressions(2, signals))
        right = draw(expressions(1, signals))
        if not signal_names(left) | signal_names(right):
            left = ("add", left, sig)
        if draw(st.booleans()):
            left, right = right, left
    return ("pred", left, draw(st.sampled_from(("<", "<=", ">", ">="))), right)


# ----------------------------------------------------------------------------- formulas


@st.composite
def intervals(draw, dt: float, max_lo: int = 4, max_len: int = 5):
    """None (no brackets), [0, inf], [a, inf] or [a, b]: bounds are whole multiples of dt."""
    kind = draw(st.sampled_from(("none", "none", "zero_inf", "a_inf", "ab", "ab", "ab", "ab")))
    if kind == "none":
        return None
    if kind == "zero_inf":
        return (0.0, math.inf)
    a = draw(st.integers(0, max_lo))
    if kind == "a_inf":
        return (a * dt, math.inf)
    b = a + draw(st.integers(0, max_len))
    return (a * dt, b * dt)


@st.composite
def formulas(
    draw,
    dt: float = 1.0,
    max_depth: int = 4,
    constants: bool = True,
    past: bool = True,
    signals: tuple[str, ...] = SIGNALS,
    temporal_top: bool = False,
) -> tuple:
    """Random formulas over every operator (reference tuples); with `temporal_top` the
    outermost operator is a temporal one."""
    leaf_weight = 2 if max_depth >= 3 else 3
    ops = ("leaf",) * leaf_weight + _BOOLEAN + _TEMPORAL
    if temporal_top and max_depth > 0:
        ops = _TEMPORAL
    op = "leaf" if max_depth == 0 else draw(st.sampled_from(ops))
    if not past and op in ("O", "H", "S"):
        op = {"O": "F", "H": "G", "S": "U"}[op]
    if op == "leaf":
        if constants and draw(st.integers(0, 9)) == 0:
            return ("const", draw(st.booleans()))
        return draw(predicates(signals))

    def sub() -> tuple:
        return draw(formulas(dt, max_depth - 1, constants, past, signals))

    if op == "not":
        return ("not", sub())
    if op in ("and", "or"):
        arity = draw(st.integers(2, 3))
        return (op, *[sub() for _ in range(arity)])
    if op in ("implies", "iff"):
        return (op, sub(), sub())
    if op in ("F", "G", "O", "H"):
        return (op, draw(intervals(dt)), sub())
    return (op, draw(intervals(dt)), sub(), sub())


# ----------------------------------------------------------------------------- traces


#: Values drawn often, so that samples tie with each other and with predicate thresholds.
GRID = (-1.0, -0.5, 0.0, 0.2, 0.3, 0.5, 1.0, 1.5)


def traces(n: int, signals: tuple[str, ...] = SIGNALS, lo: float = -2.0, hi: float = 2.0):
    """A dict of float64 signals of length n with values in [lo, hi]; about half the samples
    come from a small grid, so ties (between samples, and with thresholds) are common."""
    elements = st.one_of(
        st.floats(lo, hi, allow_nan=False, allow_infinity=False, width=64),
        st.sampled_from([v for v in GRID if lo <= v <= hi]),
    )
    return st.fixed_dictionaries(
        {name: hnp.arrays(np.float64, (n,), elements=elements) for name in signals}
    )


def random_trace(seed: int, n: int, signals: tuple[str, ...] = SIGNALS) -> dict[str, np.ndarray]:
    """A trace of continuous uniform values (ties have probability zero): for gradient checks."""
    rng = np.random.default_rng(seed)
    return {name: rng.uniform(-2.0, 2.0, n) for name in signals}


def stack(signals: dict[str, np.ndarray], order: tuple[str, ...] | list[str]) -> np.ndarray:
    """The (N, n_signals) array that `compile_formula(..., signals=order)` takes."""
    return np.stack([np.asarray(signals[s], dtype=np.float64) for s in order], axis=1)


# ----------------------------------------------------------------------------- scenarios


@dataclass(frozen=True)
class Scenario:
    node: tuple
    text: str
    dt: float
    signals: dict
    n: int

    @property
    def expected(self) -> np.ndarray:
        return exact_trace(self.node, self.signals, self.dt)

    def __repr__(self) -> str:  # what hypothesis prints for a falsifying example
        sig = {k: v.tolist() for k, v in self.signals.items()}
        return f"Scenario(text={self.text!r}, dt={self.dt}, n={self.n}, signals={sig})"


@st.composite
def scenarios(
    draw,
    min_n: int = 1,
    max_n: int = 25,
    max_depth: int = 4,
    constants: bool = True,
    past: bool = True,
    dts: tuple[float, ...] = DTS,
    temporal_top: bool = False,
) -> Scenario:
    """A random formula, its surface text (random aliases), a sample period and a trace."""
    dt = draw(st.sampled_from(dts))
    node = draw(formulas(dt, max_depth, constants, past, temporal_top=temporal_top))
    text = to_text(node, draw(st.randoms(use_true_random=False)))
    n = draw(st.integers(min_n, max_n))
    signals = draw(traces(n))
    return Scenario(node=node, text=text, dt=dt, signals=signals, n=n)


def examples(n: int) -> int:
    """`n` examples under the default profile, scaled with the loaded profile's max_examples
    (so HYPOTHESIS_PROFILE=thorough also deepens tests that set their own count)."""
    from hypothesis import settings

    return max(1, round(n * settings.default.max_examples / 60))
