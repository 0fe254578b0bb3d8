"""A small sparse mixed-integer linear program builder, and its solution by HiGHS.

Variables are indices with box bounds (binaries are integer variables in [0, 1]); constraints
are rows ``lo <= sum_j a_j x_j <= hi`` kept in coordinate form. ``solve`` hands the whole model
to HiGHS (``highspy``, the optional ``[mip]`` extra) in one call.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import SpecError


class LinExpr:
    """An affine expression ``const + sum coefs[j] * x_j`` over variable indices."""

    __slots__ = ("coefs", "const")

    def __init__(self, coefs: Mapping[int, float] | None = None, const: float = 0.0) -> None:
        self.coefs: dict[int, float] = dict(coefs or {})
        self.const = float(const)

    @staticmethod
    def var(index: int, coef: float = 1.0) -> LinExpr:
        return LinExpr({index: coef})

    def __add__(self, other: LinExpr | float) -> LinExpr:
        if not isinstance(other, LinExpr):
            return LinExpr(self.coefs, self.const + float(other))
        out = dict(self.coefs)
        for j, c in other.coefs.items():
            out[j] = out.get(j, 0.0) + c
        return LinExpr(out, self.const + other.const)

    __radd__ = __add__

    def __neg__(self) -> LinExpr:
        return self * -1.0

    def __sub__(self, other: LinExpr | float) -> LinExpr:
        return self + (-other)

    def __rsub__(self, other: float) -> LinExpr:
        return (-self) + other

    def __mul__(self, scale: float) -> LinExpr:
        s = float(scale)
        return LinExpr({j: c * s for j, c in self.coefs.items()}, self.const * s)

    __rmul__ = __mul__

    @property
    def is_constant(self) -> bool:
        return not any(self.coefs.values())

    def value(self, x: np.ndarray) -> float:
        """The expression's value at the variable values ``x``."""
        return self.const + sum(c * float(x[j]) for j, c in self.coefs.items())

    def __repr__(self) -> str:
        terms = " + ".join(f"{c:g}*x{j}" for j, c in sorted(self.coefs.items()))
        return f"LinExpr({terms or '0'} + {self.const:g})"


@dataclass(frozen=True)
class MilpSolution:
    """What the solver returned."""

    status: str  # optimal | time-limit-feasible | time-limit-no-solution | infeasible | ...
    has_solution: bool
    values: np.ndarray | None  # the variable values, when there is a solution
    objective: float  # of the best solution (nan without one), in the builder's sense
    bound: float  # the best bound on the optimum (the dual bound)
    gap: float  # relative MIP gap |objective - bound| / |objective| (inf without solution)
    seconds: float
    nodes: int
    solver: str


class Milp:
    """Variables, rows and a linear objective, built incrementally."""

    def __init__(self) -> None:
        self.lower: list[float] = []
        self.upper: list[float] = []
        self.integer: list[bool] = []
        self._row_start: list[int] = [0]
        self._index: list[int] = []
        self._value: list[float] = []
        self.row_lower: list[float] = []
        self.row_upper: list[float] = []
        self.objective: dict[int, float] = {}
        self.objective_const = 0.0
        self.maximize = True

    # ------------------------------------------------------------------ building
    def var(self, lo: float = -math.inf, hi: float = math.inf) -> int:
        """A continuous variable in [lo, hi]; returns its index."""
        if lo > hi:
            raise ValueError(f"empty variable bounds [{lo}, {hi}]")
        self.lower.append(float(lo))
        self.upper.append(float(hi))
        self.integer.append(False)
        return len(self.lower) - 1

    def binary(self) -> int:
        """A 0/1 variable; returns its index."""
        j = self.var(0.0, 1.0)
        self.integer[j] = True
        return j

    def constrain(self, expr: LinExpr, lo: float = -math.inf, hi: float = math.inf) -> None:
        """Add the row ``lo <= expr <= hi``."""
        items = [(j, c) for j, c in expr.coefs.items() if c != 0.0]
        if not items:
            if not (lo - 1e-9 <= expr.const <= hi + 1e-9):
                raise ValueError(f"a constant constraint is violated: {lo} <= {expr.const} "
                                 f"<= {hi}")
            return
        for j, c in items:
            self._index.append(j)
            self._value.append(c)
        self._row_start.append(len(self._index))
        self.row_lower.append(lo - expr.const)
        self.row_upper.append(hi - expr.const)

    def at_most(self, expr: LinExpr, hi: float = 0.0) -> None:
        self.constrain(expr, hi=hi)

    def equal(self, expr: LinExpr, value: float = 0.0) -> None:
        self.constrain(expr, value, value)

    def set_objective(self, expr: LinExpr, maximize: bool = True) -> None:
        self.objective = {j: c for j, c in expr.coefs.items() if c != 0.0}
        self.objective_const = expr.const
        self.maximize = maximize

    # ------------------------------------------------------------------ counts
    @property
    def num_vars(self) -> int:
        return len(self.lower)

    @property
    def num_binary(self) -> int:
        return int(sum(self.integer))

    @property
    def num_continuous(self) -> int:
        return self.num_vars - self.num_binary

    @property
    def num_rows(self) -> int:
        return len(self.row_lower)

    @property
    def num_nonzeros(self) -> int:
        return len(self._index)

    # ------------------------------------------------------------------ solving
    def solve(
        self,
        *,
        time_limit: float | None = None,
        seed: int = 0,
        relative_gap: float = 1e-4,
        feasibility_tolerance: float | None = None,
        threads: int | None = None,
        log: bool = False,
        mip_start: Mapping[int, float] | None = None,
        interrupt: Callable[[float, float], bool] | None = None,
        cpu_limit: float | None = None,
    ) -> MilpSolution:
        """Solve with HiGHS; see ``MilpSolution`` for what comes back.

        ``mip_start``: values of some variables (HiGHS completes them into a first solution
        if it can). ``interrupt(primal, dual)``: asked as the search goes, with the best
        solution's objective and the bound so far (in the builder's sense); True stops it.
        ``cpu_limit``: CPU seconds of the solving thread; when they are spent the search
        stops as at ``time_limit`` (which still caps the wall-clock time), so the search
        does not shrink when other work shares the machine.
        """
        highspy = import_highs()
        with _stdout_to_stderr():
            h = highspy.Highs()
        h.setOptionValue("output_flag", bool(log))
        h.setOptionValue("log_to_console", bool(log))
        if time_limit is not None:
            h.setOptionValue("time_limit", float(time_limit))
        h.setOptionValue("random_seed", int(seed) % 2_147_483_647)
        h.setOptionValue("mip_rel_gap", float(relative_gap))
        if feasibility_tolerance is not None:
            h.setOptionValue("mip_feasibility_tolerance", float(feasibility_tolerance))
            h.setOptionValue("primal_feasibility_tolerance", float(feasibility_tolerance))
        if threads is not None:
            h.setOptionValue("threads", int(threads))
        inf = highspy.kHighsInf
        lp = highspy.HighsLp()
        lp.num_col_ = self.num_vars
        lp.num_row_ = self.num_rows
        lp.sense_ = highspy.ObjSense.kMaximize if self.maximize else highspy.ObjSense.kMinimize
        cost = np.zeros(self.num_vars)
        for j, c in self.objective.items():
            cost[j] = c
        lp.col_cost_ = cost
        lp.offset_ = self.objective_const
        lp.col_lower_ = _finite(np.asarray(self.lower, float), inf)
        lp.col_upper_ = _finite(np.asarray(self.upper, float), inf)
        lp.row_lower_ = _finite(np.asarray(self.row_lower, float), inf)
        lp.row_upper_ = _finite(np.asarray(self.row_upper, float), inf)
        lp.a_matrix_.format_ = highspy.MatrixFormat.kRowwise
        lp.a_matrix_.start_ = np.asarray(self._row_start, np.int32)
        lp.a_matrix_.index_ = np.asarray(self._index, np.int32)
        lp.a_matrix_.value_ = np.asarray(self._value, float)
        if any(self.integer):
            lp.integrality_ = [
                highspy.HighsVarType.kInteger if i else highspy.HighsVarType.kContinuous
                for i in self.integer
            ]
        cpu_start = time.thread_time()  # HiGHS searches on the calling thread
        spent: list[bool] = []
        if interrupt is not None or cpu_limit is not None:
            def ask(event: Any) -> None:
                if cpu_limit is not None and time.thread_time() - cpu_start >= cpu_limit:
                    spent.append(True)
                    event.interrupt()
                    return
                out = event.data_out
                if interrupt is not None and interrupt(float(out.mip_primal_bound),
                                                       float(out.mip_dual_bound)):
                    event.interrupt()

            h.cbMipInterrupt.subscribe(ask)
        start = time.perf_counter()
        with _stdout_to_stderr():
            h.passModel(lp)
            if mip_start:
                n = len(mip_start)
                h.setSolution(n, np.fromiter(mip_start.keys(), np.int32, n),
                              np.fromiter(mip_start.values(), float, n))
            h.run()
        seconds = time.perf_counter() - start
        status = h.getModelStatus()
        info = h.getInfo()
        has_solution = int(info.primal_solution_status) == 2  # kSolutionStatusFeasible
        values = np.asarray(h.getSolution().col_value, float) if has_solution else None
        objective = float(info.objective_function_value) if has_solution else math.nan
        bound = float(info.mip_dual_bound) if any(self.integer) else objective
        gap = float(info.mip_gap) if any(self.integer) else 0.0
        if not has_solution:
            gap = math.inf
        name = h.modelStatusToString(status)
        if spent and "interrupt" in name.lower():
            name = "Time limit reached"  # the CPU-time limit: reported as the time limit
        return MilpSolution(
            status=_status_label(name, has_solution),
            has_solution=has_solution,
            values=values,
            objective=objective,
            bound=bound,
            gap=gap,
            seconds=seconds,
            nodes=int(getattr(info, "mip_node_count", 0)),
            solver=f"HiGHS {_highs_version(h)}",
        )


def _highs_version(h: object) -> str:
    try:
        return str(h.version())  # type: ignore[attr-defined]
    except Exception:  # older bindings
        return "unknown"


def _status_label(name: str, has_solution: bool) -> str:
    lowered = name.lower()
    if lowered == "optimal":
        return "optimal"
    if "time limit" in lowered:
        return "time-limit-feasible" if has_solution else "time-limit-no-solution"
    if lowered == "infeasible":
        return "infeasible"
    if "unbounded" in lowered:
        return "unbounded"
    return ("feasible" if has_solution else "no-solution") + f" ({name})"


def _finite(values: np.ndarray, inf: float) -> np.ndarray:
    out = values.copy()
    out[np.isposinf(out)] = inf
    out[np.isneginf(out)] = -inf
    return out


def import_highs() -> Any:
    """The highspy module, or a clear error naming the extra to install."""
    try:
        import highspy
    except ImportError:
        raise SpecError("the mixed-integer baseline needs HiGHS: pip install 'stlplan[mip]' "
                        "(or pip install highspy)") from None
    return highspy


@contextlib.contextmanager
def _stdout_to_stderr() -> Iterator[None]:
    """Send what the native solver prints to stdout (its banner) to stderr instead."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        yield
        return
    sys.stdout.flush()
    saved = os.dup(fd)
    try:
        os.dup2(sys.stderr.fileno(), fd)
        yield
    finally:
        with contextlib.suppress(ValueError):
            sys.stdout.flush()
        os.dup2(saved, fd)
        os.close(saved)
