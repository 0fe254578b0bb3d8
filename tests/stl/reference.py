"""An independent, brute-force reference for discrete-time STL robustness.

Nothing here imports the project: formulas are plain nested tuples, evaluated literally from
the definitions (a window is a *set* of sample indices, every max/min is taken over it), with
loops where that is clearest.  Vectorised only inside one time step, so long traces (N of a
few thousand) stay fast enough.

Expressions
    ("num", value)            value >= 0 (a negative number is ("neg", ("num", v)))
    ("sig", name)
    ("neg", e)
    ("add" | "sub" | "mul" | "div", e1, e2)

Formulas
    ("const", True | False)
    ("pred", e1, rel, e2)     rel in "<", "<=", ">", ">=", "=="
    ("not", f)
    ("and", f1, f2, ...)      two or more operands
    ("or", f1, f2, ...)
    ("implies", f1, f2)
    ("iff", f1, f2)
    (op, interval, f)         op in "F", "G" (future), "O", "H" (past)
    (op, interval, f1, f2)    op in "U", "R" (future), "S" (past)

An interval is None (written without brackets, meaning [0, inf]) or (lo, hi) in seconds, with
hi possibly math.inf.
"""

from __future__ import annotations

import math
import random
from typing import Any

import numpy as np

INF = math.inf

UNARY_TEMPORAL = ("F", "G", "O", "H")
BINARY_TEMPORAL = ("U", "R", "S")
RELATIONS = ("<", "<=", ">", ">=")


# ----------------------------------------------------------------------------- helpers


def signal_names(node: tuple) -> set[str]:
    """The signal names a formula or expression mentions."""
    kind = node[0]
    if kind == "sig":
        return {node[1]}
    if kind in ("num", "const"):
        return set()
    out: set[str] = set()
    for child in node[1:]:
        if isinstance(child, tuple) and child and isinstance(child[0], str):
            out |= signal_names(child)
    return out


def depth(node: tuple) -> int:
    """Nesting depth of formula operators (atoms have depth 0)."""
    kind = node[0]
    if kind in ("const", "pred"):
        return 0
    if kind in UNARY_TEMPORAL:
        return 1 + depth(node[2])
    if kind in BINARY_TEMPORAL:
        return 1 + max(depth(node[2]), depth(node[3]))
    return 1 + max(depth(c) for c in node[1:])


def steps(interval: tuple[float, float] | None, dt: float) -> tuple[int, float]:
    """The interval in samples: (A, B) with A = round(lo/dt), B = round(hi/dt) or inf."""
    if interval is None:
        return 0, INF
    lo, hi = interval
    a = round(lo / dt)
    b = INF if math.isinf(hi) else round(hi / dt)
    assert a <= b, f"bad interval {interval}"
    return a, b


def future_window(t: int, a: int, b: float, n: int) -> np.ndarray:
    """W(t) = { min(t + j, N-1) : a <= j <= b }, sorted, never empty."""
    # for j >= N-1 every index saturates at N-1, so j beyond max(a, N-1) adds nothing new
    j_hi = int(min(b, max(a, n - 1)))
    return np.unique(np.minimum(t + np.arange(a, j_hi + 1), n - 1))


def past_window(t: int, a: int, b: float) -> np.ndarray:
    """P(t) = { t - j : a <= j <= b, t - j >= 0 }, sorted, possibly empty."""
    j = np.arange(a, int(min(b, t)) + 1)
    return np.unique(t - j[t - j >= 0])


# ----------------------------------------------------------------------------- evaluation


def eval_expr(expr: tuple, signals: dict[str, np.ndarray], n: int) -> np.ndarray:
    kind = expr[0]
    if kind == "num":
        return np.full(n, float(expr[1]))
    if kind == "sig":
        return np.asarray(signals[expr[1]], dtype=np.float64)
    if kind == "neg":
        return -eval_expr(expr[1], signals, n)
    left = eval_expr(expr[1], signals, n)
    right = eval_expr(expr[2], signals, n)
    if kind == "add":
        return left + right
    if kind == "sub":
        return left - right
    if kind == "mul":
        return left * right
    if kind == "div":
        return left / right
    raise ValueError(f"unknown expression {expr!r}")


def exact_trace(node: tuple, signals: dict[str, np.ndarray], dt: float) -> np.ndarray:
    """Exact robustness of `node` at every sample t = 0..N-1 (float64, may hold +-inf)."""
    lengths = {len(v) for v in signals.values()}
    assert len(lengths) == 1, "all signals must have the same length"
    (n,) = lengths
    assert n >= 1
    return _trace(node, signals, dt, n)


def _trace(node: tuple, signals: dict[str, np.ndarray], dt: float, n: int) -> np.ndarray:
    kind = node[0]
    if kind == "const":
        return np.full(n, INF if node[1] else -INF)
    if kind == "pred":
        _, e1, rel, e2 = node
        v1 = eval_expr(e1, signals, n)
        v2 = eval_expr(e2, signals, n)
        if rel in (">=", ">"):
            return v1 - v2
        if rel in ("<=", "<"):
            return v2 - v1
        if rel == "==":
            return -np.abs(v1 - v2)
        raise ValueError(f"unknown relation {rel!r}")
    if kind == "not":
        return -_trace(node[1], signals, dt, n)
    if kind in ("and", "or"):
        subs = [_trace(c, signals, dt, n) for c in node[1:]]
        assert len(subs) >= 2
        out = subs[0]
        for s in subs[1:]:
            out = np.minimum(out, s) if kind == "and" else np.maximum(out, s)
        return out
    if kind == "implies":
        a = _trace(node[1], signals, dt, n)
        b = _trace(node[2], signals, dt, n)
        return np.maximum(-a, b)
    if kind == "iff":
        a = _trace(node[1], signals, dt, n)
        b = _trace(node[2], signals, dt, n)
        return np.minimum(np.maximum(-a, b), np.maximum(a, -b))

    if kind in UNARY_TEMPORAL:
        _, interval, sub = node
        a, b = steps(interval, dt)
        phi = _trace(sub, signals, dt, n)
        out = np.empty(n)
        for t in range(n):
            if kind in ("F", "G"):
                w = future_window(t, a, b, n)
                out[t] = phi[w].max() if kind == "F" else phi[w].min()
            else:
                w = past_window(t, a, b)
                if len(w) == 0:
                    out[t] = -INF if kind == "O" else INF
                else:
                    out[t] = phi[w].max() if kind == "O" else phi[w].min()
        return out

    if kind in BINARY_TEMPORAL:
        _, interval, left, right = node
        a, b = steps(interval, dt)
        phi = _trace(left, signals, dt, n)
        psi = _trace(right, signals, dt, n)
        out = np.empty(n)
        for t in range(n):
            if kind == "U":
                # max_{t' in W(t)} min(psi(t'), min_{t'' in [t, t']} phi(t''))
                w = future_window(t, a, b, n)
                running_min = np.minimum.accumulate(phi[t:])  # [i] = min phi[t .. t+i]
                out[t] = np.minimum(psi[w], running_min[w - t]).max()
            elif kind == "R":
                # min_{t' in W(t)} max(psi(t'), max_{t'' in [t, t']} phi(t''))
                w = future_window(t, a, b, n)
                running_max = np.maximum.accumulate(phi[t:])
                out[t] = np.maximum(psi[w], running_max[w - t]).min()
            else:  # "S"
                # max_{t' in P(t)} min(psi(t'), min_{t'' in [t', t]} phi(t''))
                w = past_window(t, a, b)
                if len(w) == 0:
                    out[t] = -INF
                    continue
                back_min = np.minimum.accumulate(phi[t::-1])  # [i] = min phi[t-i .. t]
                out[t] = np.minimum(psi[w], back_min[t - w]).max()
        return out

    raise ValueError(f"unknown formula {node!r}")


def exact_trace_slow(node: tuple, signals: dict[str, np.ndarray], dt: float) -> np.ndarray:
    """The same definitions with pure-Python loops everywhere (for cross-checking `exact_trace`
    on small traces only)."""
    (n,) = {len(v) for v in signals.values()}

    def rho(f: tuple, t: int) -> float:
        kind = f[0]
        if kind == "const":
            return INF if f[1] else -INF
        if kind == "pred":
            v1 = eval_expr(f[1], signals, n)[t]
            v2 = eval_expr(f[3], signals, n)[t]
            if f[2] == "==":
                return -abs(float(v1 - v2))
            return float(v1 - v2) if f[2] in (">=", ">") else float(v2 - v1)
        if kind == "not":
            return -rho(f[1], t)
        if kind == "and":
            return min(rho(c, t) for c in f[1:])
        if kind == "or":
            return max(rho(c, t) for c in f[1:])
        if kind == "implies":
            return max(-rho(f[1], t), rho(f[2], t))
        if kind == "iff":
            x, y = rho(f[1], t), rho(f[2], t)
            return min(max(-x, y), max(x, -y))
        a, b = steps(f[1], dt)
        if kind in ("F", "G", "U", "R"):
            window = set()
            j = a
            while j <= b:
                window.add(min(t + j, n - 1))
                if t + j >= n - 1:
                    break
                j += 1
        else:
            window = {t - j for j in range(a, int(min(b, t)) + 1) if t - j >= 0}
        if kind == "F":
            return max(rho(f[2], s) for s in window)
        if kind == "G":
            return min(rho(f[2], s) for s in window)
        if kind == "O":
            return max((rho(f[2], s) for s in window), default=-INF)
        if kind == "H":
            return min((rho(f[2], s) for s in window), default=INF)
        if kind == "U":
            return max(
                min([rho(f[3], s)] + [rho(f[2], u) for u in range(t, s + 1)]) for s in window
            )
        if kind == "R":
            return min(
                max([rho(f[3], s)] + [rho(f[2], u) for u in range(t, s + 1)]) for s in window
            )
        if kind == "S":
            return max(
                (min([rho(f[3], s)] + [rho(f[2], u) for u in range(s, t + 1)]) for s in window),
                default=-INF,
            )
        raise ValueError(f"unknown formula {f!r}")

    return np.array([rho(node, t) for t in range(n)], dtype=np.float64)


# ----------------------------------------------------------------------------- surface syntax

_ALIASES: dict[str, tuple[str, ...]] = {
    "not": ("not ", "!", "! "),
    "and": (" and ", " & ", " && "),
    "or": (" or ", " | ", " || "),
    "implies": (" implies ", " -> "),
    "iff": (" iff ", " <-> "),
    "F": ("F", "eventually"),
    "G": ("G", "always"),
    "O": ("O", "once"),
    "H": ("H", "historically"),
    "U": ("U", "until"),
    "R": ("R", "release"),
    "S": ("S", "since"),
}


def _pick(rng: Any, options: tuple[str, ...]) -> str:
    return options[0] if rng is None else rng.choice(options)


def _number(v: float, rng: Any) -> str:
    if math.isinf(v):
        return "inf"
    v = float(v)
    assert v >= 0, "the surface syntax has no negative literals"
    if v.is_integer() and rng is not None and rng.choice((True, False)):
        return str(int(v))
    return repr(v)


def expr_to_text(expr: tuple, rng: Any = None) -> str:
    kind = expr[0]
    if kind == "num":
        return _number(expr[1], rng)
    if kind == "sig":
        return expr[1]
    if kind == "neg":
        return f"(-({expr_to_text(expr[1], rng)}))"
    op = {"add": "+", "sub": "-", "mul": "*", "div": "/"}[kind]
    return f"({expr_to_text(expr[1], rng)} {op} {expr_to_text(expr[2], rng)})"


def _interval_text(interval: tuple[float, float] | None, rng: Any) -> str:
    if interval is None:
        return " "
    lo, hi = interval
    sep = _pick(rng, (", ", ","))
    return f"[{_number(lo, rng)}{sep}{_number(hi, rng)}] "


def to_text(node: tuple, rng: Any = None) -> str:
    """Fully parenthesised surface syntax for a formula.

    `rng` is anything with a `.choice(sequence)` method (random.Random, a hypothesis
    `st.randoms()` draw, ...), used to pick among keyword aliases; None always picks the
    canonical spelling.  An int is taken as a seed.
    """
    if isinstance(rng, int):
        rng = random.Random(rng)
    return "(" + _inner(node, rng) + ")"


def _inner(node: tuple, rng: Any) -> str:
    kind = node[0]
    if kind == "const":
        return "true" if node[1] else "false"
    if kind == "pred":
        _, e1, rel, e2 = node
        return f"{expr_to_text(e1, rng)} {rel} {expr_to_text(e2, rng)}"
    if kind == "not":
        return _pick(rng, _ALIASES["not"]) + to_text(node[1], rng)
    if kind in ("and", "or"):
        parts = [to_text(c, rng) for c in node[1:]]
        out = parts[0]
        for p in parts[1:]:
            out += _pick(rng, _ALIASES[kind]) + p
        return out
    if kind in ("implies", "iff"):
        return to_text(node[1], rng) + _pick(rng, _ALIASES[kind]) + to_text(node[2], rng)
    if kind in UNARY_TEMPORAL:
        _, interval, sub = node
        return _pick(rng, _ALIASES[kind]) + _interval_text(interval, rng) + to_text(sub, rng)
    if kind in BINARY_TEMPORAL:
        _, interval, left, right = node
        keyword = _pick(rng, _ALIASES[kind])
        return (
            to_text(left, rng) + " " + keyword + _interval_text(interval, rng) + to_text(right, rng)
        )
    raise ValueError(f"unknown formula {node!r}")
