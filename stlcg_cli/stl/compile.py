"""Compile STL formulas to JAX robustness functions, exact or smooth.

``compile_formula`` walks the formula tree once, at trace time, and returns a function of the
signal table; every operator is a whole-trace array operation (see ``reductions``), so the
result is jit-, grad- and vmap-able and linear in the trace length.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from functools import lru_cache
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import DTypeLike

from ..arrays import FloatArray
from ..errors import SpecError
from . import ast
from ._batching import NUMBER_SLOT, SIGNAL_SLOT, Template, templates
from .analysis import Steps, interval_steps, signal_names
from .expressions import compile_expression
from .numpy_eval import stack_signals
from .parser import parse_formula
from .reductions import (
    BIG,
    CLAMP,
    LOGSUMEXP,
    MAX,
    MIN,
    MOBIUS,
    Elems,
    Monoid,
    clamp_elements,
    future_window,
    mobius_elements,
    past_window,
)
from .relations import margin_of

TraceFn = Callable[[jax.Array], jax.Array]


class _Semantics(NamedTuple):
    """The operations one semantics (exact or smooth) gives each STL operator."""

    smooth: bool
    scale: float | jax.Array  # k; a traced value under compile_smooth_formula
    top: float
    maximum: Callable[[Sequence[jax.Array]], jax.Array]
    minimum: Callable[[Sequence[jax.Array]], jax.Array]
    window_max: Monoid
    chain: Monoid
    step: Callable[[jax.Array, jax.Array], Elems]
    chain_value: Callable[[Elems], jax.Array]
    #: max and min over the leading axis of a stack of traces
    stack_maximum: Callable[[jax.Array], jax.Array]
    stack_minimum: Callable[[jax.Array], jax.Array]


def _stack_max(xs: Sequence[jax.Array]) -> jax.Array:
    out = xs[0]
    for x in xs[1:]:
        out = jnp.maximum(out, x)
    return out


def _stack_min(xs: Sequence[jax.Array]) -> jax.Array:
    out = xs[0]
    for x in xs[1:]:
        out = jnp.minimum(out, x)
    return out


def _soft_max(xs: Sequence[jax.Array]) -> jax.Array:
    if len(xs) == 2:
        return jnp.logaddexp(xs[0], xs[1])
    return jax.nn.logsumexp(jnp.stack(jnp.broadcast_arrays(*xs)), axis=0)


def _soft_min(xs: Sequence[jax.Array]) -> jax.Array:
    return -_soft_max([-x for x in xs])


def _smooth_step(phi: jax.Array, psi: jax.Array) -> Elems:
    return mobius_elements(jnp.clip(phi, -BIG, BIG), jnp.clip(psi, -BIG, BIG))


_EXACT = _Semantics(
    smooth=False,
    scale=1.0,
    top=math.inf,
    maximum=_stack_max,
    minimum=_stack_min,
    window_max=MAX,
    chain=CLAMP,
    step=clamp_elements,
    chain_value=lambda e: e[0],
    stack_maximum=lambda x: jnp.max(x, axis=0),
    stack_minimum=lambda x: jnp.min(x, axis=0),
)


def _smooth(k: float | jax.Array) -> _Semantics:
    return _Semantics(
        smooth=True,
        scale=k,
        top=BIG,
        maximum=_soft_max,
        minimum=_soft_min,
        window_max=LOGSUMEXP,
        chain=MOBIUS,
        step=_smooth_step,
        chain_value=lambda e: e[1],
        stack_maximum=lambda x: jax.nn.logsumexp(x, axis=0),
        stack_minimum=lambda x: -jax.nn.logsumexp(-x, axis=0),
    )


def compile_formula(
    formula: ast.Formula | str,
    signals: Sequence[str],
    dt: float,
    *,
    smoothing: float | None = None,
    at: str = "start",
    text: str | None = None,
    source: str | None = None,
    batch: bool = False,
) -> TraceFn:
    """A JAX function from an (N, len(signals)) array to the robustness of ``formula``.

    Columns follow the order of ``signals``. ``smoothing=None`` gives the exact (max/min)
    semantics; a positive k gives the smooth one, every max and min replaced by
    (1/k) logsumexp(k x) and its negated twin. ``at="start"`` returns the robustness at t = 0,
    ``at="all"`` the whole (N,) robustness trace. ``batch=True`` compiles the operands of a
    conjunction or disjunction that are one formula over different signals and numbers (a
    fleet's per-agent and per-pair copies) once, vmapped over the copies (see
    ``_batching``): the same values up to rounding, in a program that does not grow with the
    number of copies.
    """
    if isinstance(formula, str):
        text = formula
        formula = parse_formula(formula, source=source)
    if at not in ("start", "all"):
        raise ValueError(f"at must be 'start' or 'all', got {at!r}")
    if smoothing is not None and not (smoothing > 0 and math.isfinite(smoothing)):
        raise SpecError(f"the smoothing k must be a positive number, got {smoothing!r}")
    index = {name: i for i, name in enumerate(signals)}
    sem = _EXACT if smoothing is None else _smooth(float(smoothing))
    trace = _Compiler(sem, index, dt, text, source, batch).formula(formula)

    def robustness_of(X: jax.Array) -> jax.Array:
        return _finish(trace(X), sem, at)

    return robustness_of


def compile_smooth_formula(
    formula: ast.Formula | str,
    signals: Sequence[str],
    dt: float,
    *,
    at: str = "start",
    text: str | None = None,
    source: str | None = None,
    batch: bool = False,
) -> Callable[[jax.Array, jax.Array], jax.Array]:
    """Like ``compile_formula`` with the smooth semantics, but k is an argument, (X, k) -> rho.

    k may be a traced value (one compiled program serves every k > 0): the operations are the
    same as for a fixed k, so the values, the error bound and the absence of NaN are too.
    """
    if isinstance(formula, str):
        text = formula
        formula = parse_formula(formula, source=source)
    # Validate (intervals, names) once, with any k; the traced version builds the same tree.
    compile_formula(formula, signals, dt, smoothing=1.0, at=at, text=text, source=source,
                    batch=batch)
    index = {name: i for i, name in enumerate(signals)}

    def robustness_of(X: jax.Array, k: jax.Array) -> jax.Array:
        sem = _smooth(jnp.asarray(k, X.dtype))
        trace = _Compiler(sem, index, dt, text, source, batch).formula(formula)
        return _finish(trace(X), sem, at)

    return robustness_of


def _finish(out: jax.Array, sem: _Semantics, at: str) -> jax.Array:
    """Undo the smooth semantics' scaling (+-BIG/2 and beyond are +-inf); pick t = 0 or all."""
    if sem.smooth:
        out = jnp.where(
            out >= BIG / 2, jnp.inf, jnp.where(out <= -BIG / 2, -jnp.inf, out / sem.scale)
        )
    return out if at == "all" else out[0]


class _Compiler:
    """Turns formula nodes into trace functions under one semantics."""

    def __init__(
        self,
        sem: _Semantics,
        index: Mapping[str, int],
        dt: float,
        text: str | None,
        source: str | None,
        batch: bool = False,
    ) -> None:
        self.sem = sem
        self.index = index
        self.dt = dt
        self.text = text
        self.source = source
        self.batch = batch

    def steps(self, interval: ast.Interval) -> Steps:
        try:
            return interval_steps(interval, self.dt, text=self.text)
        except SpecError as err:
            raise err.with_source(self.source) if self.source else err from None

    def formula(self, node: ast.Formula) -> TraceFn:
        sem = self.sem
        if isinstance(node, ast.Constant):
            value = sem.top if node.value else -sem.top
            return lambda X: jnp.full(X.shape[:-1], value, X.dtype)
        if isinstance(node, ast.Predicate):
            return self.predicate(node)
        if isinstance(node, ast.FormulaRef):
            raise SpecError(
                f"unresolved formula reference '{node.name}'",
                text=self.text,
                line=node.span.line if node.span else None,
                column=node.span.column if node.span else None,
                source=self.source,
            )
        if isinstance(node, ast.Not):
            inner = self.formula(node.operand)
            return lambda X: -inner(X)
        if isinstance(node, (ast.And, ast.Or)):
            if self.batch:
                found = templates(node.operands)
                if found:
                    return self.junction(node, found)
            parts = [self.formula(op) for op in node.operands]
            reduce = sem.minimum if isinstance(node, ast.And) else sem.maximum
            return lambda X: reduce([p(X) for p in parts])
        if isinstance(node, ast.Implies):
            a, b = self.formula(node.left), self.formula(node.right)
            return lambda X: sem.maximum([-a(X), b(X)])
        if isinstance(node, ast.Iff):
            a, b = self.formula(node.left), self.formula(node.right)

            def iff(X: jax.Array) -> jax.Array:
                x, y = a(X), b(X)
                return sem.minimum([sem.maximum([-x, y]), sem.maximum([x, -y])])

            return iff
        if isinstance(node, ast.UNARY_TEMPORAL):
            inner = self.formula(node.operand)
            steps = self.steps(node.interval)
            future = isinstance(node, (ast.Eventually, ast.Always))
            sign = 1.0 if isinstance(node, (ast.Eventually, ast.Once)) else -1.0
            return lambda X: sign * self.window(sign * inner(X), steps, future)
        if isinstance(node, ast.BINARY_TEMPORAL):
            a, b = self.formula(node.left), self.formula(node.right)
            steps = self.steps(node.interval)
            if isinstance(node, ast.Until):
                return lambda X: self.until(a(X), b(X), steps, future=True)
            if isinstance(node, ast.Since):
                return lambda X: self.until(a(X), b(X), steps, future=False)
            return lambda X: -self.until(-a(X), -b(X), steps, future=True)
        raise TypeError(f"not a formula node: {node!r}")

    def junction(self, node: ast.And | ast.Or, found: Sequence[Template]) -> TraceFn:
        """An and / or whose operands include copies of templates: each template's copies
        as one vmapped trace function, the other operands one by one."""
        sem = self.sem
        grouped = {i for t in found for i in t.positions}
        singles = [self.formula(op) for i, op in enumerate(node.operands) if i not in grouped]
        stacks = [self.copies(t) for t in found]
        conjunction = isinstance(node, ast.And)
        reduce = sem.stack_minimum if conjunction else sem.stack_maximum

        def junction(X: jax.Array) -> jax.Array:
            lead = X.shape[:-1]
            rows = [jnp.broadcast_to(p(X), lead)[None] for p in singles]
            return reduce(jnp.concatenate([*rows, *(s(X) for s in stacks)], axis=0))

        return junction

    def copies(self, template: Template) -> TraceFn:
        """X -> (copies, *X.shape[:-1]): the template's robustness trace for every copy."""
        for copy in template.copies:
            for name in copy.names:  # the error compile_expression would give, unbatched
                if name.name not in self.index:
                    compile_expression(name, self.index, text=self.text, source=self.source)
        columns = np.asarray([[self.index[n.name] for n in c.names] for c in template.copies],
                             dtype=np.int64).reshape(len(template.copies), -1)
        numbers = np.asarray([c.numbers for c in template.copies], float).reshape(
            len(template.copies), -1)
        slots = columns.shape[1]
        index = {SIGNAL_SLOT.format(i): i for i in range(slots)}
        index.update({NUMBER_SLOT.format(j): slots + j for j in range(numbers.shape[1])})
        inner = _Compiler(self.sem, index, self.dt, self.text, self.source,
                          self.batch).formula(template.formula)

        def run(X: jax.Array) -> jax.Array:
            signals = jnp.moveaxis(X[..., columns], -2, 0)  # (copies, *lead, slots)
            shape = (*signals.shape[:-1], numbers.shape[1])
            values = jnp.asarray(numbers, X.dtype).reshape(
                (numbers.shape[0],) + (1,) * (signals.ndim - 2) + (numbers.shape[1],))
            table = jnp.concatenate([signals, jnp.broadcast_to(values, shape)], axis=-1)
            return jax.vmap(inner)(table)

        return run

    def predicate(self, node: ast.Predicate) -> TraceFn:
        left = compile_expression(node.left, self.index, text=self.text, source=self.source)
        right = compile_expression(node.right, self.index, text=self.text, source=self.source)
        relation = margin_of(node.rel)  # one table for both paths (a == b: 0 - |a - b|)
        scale = self.sem.scale
        smooth = self.sem.smooth

        def margin(X: jax.Array) -> jax.Array:
            value = relation(left(X), right(X))
            value = jnp.broadcast_to(value, X.shape[:-1]).astype(X.dtype)
            return jnp.clip(scale * value, -BIG, BIG) if smooth else value

        return margin

    def window(self, x: jax.Array, steps: Steps, future: bool) -> jax.Array:
        """Max over the window (the caller negates around it for a min)."""
        reduce = future_window if future else past_window
        return reduce((x,), steps.lo, steps.hi, self.sem.window_max)[0]

    def window_min(self, x: jax.Array, steps: Steps, future: bool) -> jax.Array:
        if self.sem.smooth:
            return -self.window(-x, steps, future)
        reduce = future_window if future else past_window
        return reduce((x,), steps.lo, steps.hi, MIN)[0]

    def until(self, phi: jax.Array, psi: jax.Array, steps: Steps, future: bool) -> jax.Array:
        """phi U psi (future) or phi S psi (past) over the interval, as a chain of clamps.

        rho(t) = min(min of phi over the first ``lo`` samples, V(t +- lo)), where V(s) composes
        the steps x -> min(phi_i, max(psi_i, x)) over the window and applies them to -inf.
        """
        sem = self.sem
        reduce = future_window if future else past_window
        chain = reduce(sem.step(phi, psi), steps.lo, steps.hi, sem.chain)
        value = sem.chain_value(chain)
        if steps.lo > 0:
            head = self.window_min(phi, Steps(0, steps.lo - 1), future)
            joined = sem.minimum([head, value])
            if future:  # future windows are never empty
                value = joined
            else:  # before sample lo the window is empty: the chain's -inf stands (NaN too)
                n = value.shape[0]
                late = (jnp.arange(n) >= steps.lo).reshape((n,) + (1,) * (value.ndim - 1))
                value = jnp.where(late, joined, value)
        return value


class ExactOperators(NamedTuple):
    """The exact semantics' whole-trace operators, for semantics built on top of them (the
    certifier evaluates them on lower and upper bound traces)."""

    steps: Callable[[ast.Interval], Steps]  # an interval in seconds -> sample offsets
    window: Callable[[jax.Array, Steps, bool], jax.Array]  # max over a (future?) window
    until: Callable[[jax.Array, jax.Array, Steps, bool], jax.Array]  # phi U psi / phi S psi
    minimum: Callable[[Sequence[jax.Array]], jax.Array]
    maximum: Callable[[Sequence[jax.Array]], jax.Array]


def exact_operators(
    dt: float, *, text: str | None = None, source: str | None = None
) -> ExactOperators:
    """The exact semantics' operators for traces sampled every ``dt`` seconds (``text`` and
    ``source`` locate interval errors)."""
    comp = _Compiler(_EXACT, {}, dt, text, source)
    return ExactOperators(comp.steps, comp.window, comp.until, _EXACT.minimum, _EXACT.maximum)


def _default_dtype() -> type[jnp.floating]:
    return jnp.float64 if jax.config.read("jax_enable_x64") else jnp.float32


@lru_cache(maxsize=256)
def _jitted(
    formula: ast.Formula, names: tuple[str, ...], dt: float, smoothing: float | None, at: str
) -> TraceFn:
    return jax.jit(compile_formula(formula, names, dt, smoothing=smoothing, at=at))


def signal_table(
    signals: Mapping[str, object], names: Sequence[str], dtype: DTypeLike | None = None
) -> jax.Array:
    """Stack named 1-D signals into the (N, len(names)) table compiled formulas read."""
    return jnp.asarray(stack_signals(signals, names), dtype or _default_dtype())


def robustness(
    formula: ast.Formula | str,
    signals: Mapping[str, object],
    dt: float,
    *,
    smoothing: float | None = None,
    at: str = "start",
) -> float | FloatArray:
    """Robustness of ``formula`` on a trace of named signals sampled every ``dt`` seconds,
    computed by the JAX compiler (exact, or smooth with ``smoothing=k``): a float at t = 0
    (``at="start"``) or the robustness trace (``at="all"``). The public, typed entry point
    is ``stl.evaluate.robustness``, which uses NumPy for the exact semantics."""
    text = formula if isinstance(formula, str) else None
    if isinstance(formula, str):
        formula = parse_formula(formula)
    names = tuple(signal_names(formula))
    compile_formula(formula, names, dt, smoothing=smoothing, at=at, text=text)  # validate now
    table = signal_table(signals, names)
    fn = _jitted(formula, names, float(dt), None if smoothing is None else float(smoothing), at)
    out = np.asarray(fn(table))
    return float(out) if at == "start" else out
