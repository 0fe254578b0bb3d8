"""The mixed-integer baseline: the mission as one MILP, solved by HiGHS.

For each example chi the MILP holds one copy of the dynamics, with the exact discretisation
x_{k+1} = A x_k + B u_k + E w_k that the simulator uses (``model.linear``), the control law
u_k = u_ref(k) - K (x_k - x_ref(k)) with the gain K fixed (K x is bilinear otherwise) or the
open-loop inputs, and the robustness of the spec encoded by ``mip_encode``. The references
(or inputs) at the knots are the decision variables, boxed as for the other methods. The
objective is max rho - lambda * mean effort, rho below the spec's robustness on every example.
Big-M constants come from exact bounds of every state and input over the design box: the
closed loop is affine in the design for fixed chi and K, so a Jacobian gives them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from ..errors import SpecError
from ..mission.model import Mission
from ..mission.simulate import formula_fn, reference_lookup, rollout_fn
from ..mission.spaces import Theta, design_space, exogenous_space, split_chi
from ..stl import ast
from ._encode import StlEncoder
from ._milp import LinExpr, Milp, MilpSolution
from ._predicates import NotEncodableError
from ._values import Bounded, Value, value_at


@dataclass(frozen=True)
class MipReport:
    """What the mixed-integer solve did, for the plan file and the bench."""

    status: str
    has_solution: bool
    objective: float
    bound: float
    gap: float
    claimed_rho: float  # the MILP's rho (a lower bound of the true one, up to tolerances)
    resimulated_rho: list[float]  # exact robustness of the plan on each example
    solver_seconds: float
    build_seconds: float
    time_limit: float | None
    continuous: int
    binary: int
    constraints: int
    nonzeros: int
    facets: int
    examples: int
    solver: str
    norm_error: str
    #: the most the tangents under-estimate the quadratic cost (0 without one)
    quadratic_error: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        from ..io import finite_or_none

        out = asdict(self)
        for key in ("objective", "bound", "gap", "claimed_rho"):
            out[key] = finite_or_none(out[key])
        out["resimulated_rho"] = [finite_or_none(v) for v in self.resimulated_rho]
        return out


@dataclass(frozen=True)
class MipPlan:
    theta: dict[str, np.ndarray]
    report: MipReport


#: Tangents per weighted square of the quadratic cost (see ``_Builder.quadratic_cost``).
QUADRATIC_TANGENTS = 9

#: How far inside its bounds the MILP keeps a hard constraint, so that the solver's
#: feasibility tolerance (about 1e-7) never leaves a plan a hair outside.
CONSTRAINT_SLACK = 1e-5


def check_encodable(mission: Mission, *, ignore_quadratic: bool = False) -> None:
    """Refuse, before any work, a mission the MILP cannot represent (SpecError: exit 2).

    Hard constraints are rows of the MILP (a predicate the encoder cannot represent is
    refused when the program is built); quadratic costs enter the objective by tangents
    (``QUADRATIC_TANGENTS``). ``ignore_quadratic`` is kept for callers that leave them out."""
    model = mission.model
    if model.linear is None:
        raise SpecError(f"the mixed-integer baseline needs linear dynamics; model "
                        f"'{model.id}' has none (use cg, dr or nominal for it)")
    if mission.design.kind == "tracking" and mission.design.actuator_limits:
        raise SpecError("the mixed-integer baseline cannot encode design.actuator_limits "
                        "(saturation inside the loop is not linear); use cg, dr or nominal")
    space = design_space(mission)
    for key in space.init:
        if key == "K":
            continue
        if not (np.all(np.isfinite(space.lower[key])) and np.all(np.isfinite(space.upper[key]))):
            raise SpecError("the mixed-integer baseline needs finite design bounds (design."
                            "bounds for a tracking design) to compute its big-M constants")


def fixed_gain(mission: Mission, gain: np.ndarray | None) -> np.ndarray | None:
    """The gain K the MILP keeps fixed: the given one, else the mission's initial K."""
    if mission.design.kind != "tracking":
        return None
    init = design_space(mission).init["K"]
    if gain is None:
        return init
    gain = np.asarray(gain, float)
    if gain.shape != init.shape:
        raise SpecError(f"the gain K must have shape {init.shape}, got {gain.shape}")
    return gain


def solve_mip(
    mission: Mission,
    examples: np.ndarray,
    *,
    gain: np.ndarray | None = None,
    time_limit: float | None = 60.0,
    facets: int = 16,
    seed: int = 0,
    relative_gap: float = 1e-4,
    feasibility_tolerance: float | None = None,
    ignore_quadratic: bool = False,
    surrogates: bool = False,
    constraint_slack: float | np.ndarray = CONSTRAINT_SLACK,
    coarsen: int = 1,
    start: Mapping[str, np.ndarray] | None = None,
    tube: tuple[Mapping[str, np.ndarray], float] | None = None,
    robust: bool = False,
    relax: bool = False,
    effort: bool = True,
    interrupt: Callable[[float, float], bool] | None = None,
    cpu_limit: float | None = None,
    floor: float | None = None,
) -> MipPlan:
    """Build and solve the MILP for ``examples`` (rows of chi); the plan and a report.

    Every hard constraint of the mission holds at every step of its window on every example
    (its margin's encoded lower bound is >= 0, so the true margin is too). ``surrogates``
    encodes region tests by their piecewise-affine surrogates (a seed for another optimiser:
    the claimed robustness is then not a bound of the exact one). Hard constraints are kept
    ``constraint_slack`` inside their bounds: one number, or one per constraint and step,
    shape (n_constraints, steps + 1). ``cpu_limit``: HiGHS's search stops after that many
    CPU seconds of its thread, as at ``time_limit`` (which still caps the wall clock).
    ``floor``: the robustness is kept at or above it (a cut), so the MILP is infeasible when
    no design reaches it, which HiGHS often proves at once where closing the gap of the
    unconstrained problem takes minutes."""
    check_encodable(mission, ignore_quadratic=ignore_quadratic)
    if robust and mission.exogenous.params:
        raise SpecError("the robust encoding needs the exogenous parameters to enter the "
                        "closed loop affinely (initial states and disturbances, not model "
                        "parameters)")
    build_start = time.perf_counter()
    K = fixed_gain(mission, gain)
    builder = _Builder(mission, K, facets, surrogates=surrogates, slack=constraint_slack,
                       coarsen=coarsen, tube=tube, robust=robust, relax=relax)
    tops = [builder.example(np.asarray(chi, float)) for chi in np.atleast_2d(examples)]
    rho = builder.robustness_variable(tops)
    milp = builder.milp
    if floor is not None and rho is not None:
        milp.lower[rho] = max(milp.lower[rho], float(floor))
    weight = float(mission.cost.effort_weight) * mission.dt / len(tops) if effort else 0.0
    objective = LinExpr() if rho is None else LinExpr.var(rho)
    for e in builder.effort_vars:
        objective = objective - weight * LinExpr.var(e)
    quadratic_error = 0.0
    if effort and not ignore_quadratic and mission.cost.quadratic:
        terms, quadratic_error = builder.quadratic_cost()
        objective = objective - terms * (1.0 / len(tops))
        quadratic_error /= len(tops)
    milp.set_objective(objective, maximize=True)
    build_seconds = time.perf_counter() - build_start

    solution = milp.solve(time_limit=time_limit, seed=seed, relative_gap=relative_gap,
                          feasibility_tolerance=feasibility_tolerance,
                          mip_start=None if start is None else builder.start_values(start),
                          interrupt=interrupt, cpu_limit=cpu_limit)
    theta = builder.theta(solution)
    claimed = math.nan
    if solution.values is not None:  # there is a solution
        claimed = math.inf if rho is None else float(solution.values[rho])
        claimed = min(claimed, *(value_at(v, solution.values) for v in tops))
    resimulated = builder.resimulate(theta, np.atleast_2d(examples))
    report = MipReport(
        status=solution.status,
        has_solution=solution.has_solution,
        objective=solution.objective,
        bound=solution.bound,
        gap=solution.gap,
        claimed_rho=claimed,
        resimulated_rho=resimulated,
        solver_seconds=solution.seconds,
        build_seconds=build_seconds,
        time_limit=time_limit,
        continuous=milp.num_continuous,
        binary=milp.num_binary,
        constraints=milp.num_rows,
        nonzeros=milp.num_nonzeros,
        facets=facets,
        examples=len(tops),
        solver=solution.solver,
        norm_error=(f"norms are polygons with {facets} sides per plane: a norm of d arguments "
                    f"is over- or under-estimated by at most a factor cos(pi/{facets})^(d-1) "
                    f"= {math.cos(math.pi / facets) ** 2:.5f} for d = 3, always "
                    "in the direction that keeps the MILP's robustness a lower bound"),
        quadratic_error=quadratic_error,
    )
    return MipPlan(theta, report)


class _Programs:
    """The compiled helpers of the MILP builder for one mission and gain (kept for the
    process: the staged seed builds several MILPs of the same mission)."""

    def __init__(self, mission: Mission, K: np.ndarray | None) -> None:
        model = mission.model
        if model.linear is None:
            raise SpecError(f"the mixed-integer baseline needs linear dynamics; model "
                            f"'{model.id}' has none")
        self.rollout = rollout_fn(mission)
        design = design_space(mission)
        width = len(model.states) + len(model.inputs)

        def theta_of(flat: jax.Array) -> Theta:
            theta: Theta = {}
            offset = 0
            for key in design.init:
                if key == "K":
                    theta["K"] = jnp.asarray(K, flat.dtype)
                    continue
                shape = design.init[key].shape
                size = int(np.prod(shape))
                theta[key] = flat[offset:offset + size].reshape(shape)
                offset += size
            return theta

        def base(flat: jax.Array, chi: jax.Array) -> jax.Array:
            return self.rollout(theta_of(flat), chi).table[:, :width]

        def design_jacobian(flat: jax.Array, chi: jax.Array) -> tuple[jax.Array, jax.Array]:
            return base(flat, chi), jax.jacfwd(base)(flat, chi)

        #: (table, d table / d design) at a flat design and chi
        self.design_jacobian = jax.jit(design_jacobian)
        #: d table / d chi (N, width, d) at a flat design and chi
        self.chi_jacobian = jax.jit(jax.jacfwd(base, argnums=1))
        self.linear = jax.jit(model.linear, static_argnums=1)
        spec = formula_fn(mission)

        def robustness(theta: Theta, chi: jax.Array) -> jax.Array:
            return spec(self.rollout(theta, chi).table)

        #: exact robustness of a design on each row of chi
        self.robustness = jax.jit(jax.vmap(robustness, in_axes=(None, 0)))


def _programs(mission: Mission, K: np.ndarray | None) -> _Programs:
    from ..problem import kept

    key = ("mip-builder", None if K is None else np.asarray(K, float).tobytes())
    return kept(mission, key, lambda: _Programs(mission, K))


class _Builder:
    """Variables and rows of the MILP, one dynamics copy per example."""

    def __init__(
        self,
        mission: Mission,
        K: np.ndarray | None,
        facets: int,
        *,
        surrogates: bool = False,
        slack: float | np.ndarray = CONSTRAINT_SLACK,
        coarsen: int = 1,
        tube: tuple[Mapping[str, np.ndarray], float] | None = None,
        robust: bool = False,
        relax: bool = False,
    ) -> None:
        self.mission = mission
        self.tube = tube
        self.robust = robust
        self.relax = relax
        self.surrogates = surrogates
        self.coarsen = max(1, int(coarsen))
        n_c, n = len(mission.constraints), mission.steps + 1
        self.slack = np.broadcast_to(np.asarray(slack, float), (n_c, n))
        self.K = K
        self.facets = facets
        self.milp = Milp()
        self.space = exogenous_space(mission)
        self.design = design_space(mission)
        self.model = mission.model
        self.effort_vars: list[int] = []
        #: per example: the variables of the states (steps + 1, n) and inputs (steps + 1, m)
        self.traces: list[tuple[np.ndarray, np.ndarray]] = []
        d = mission.design
        self.lookup = reference_lookup(mission.steps, self.design.knots, d.knot_every,
                                       d.interpolation)
        # decision variables: the knots of u_ref and x_ref (tracking) or of u (open loop)
        self.knot_vars: dict[str, np.ndarray] = {}
        for key in self.design.init:
            if key == "K":
                continue
            lo, hi = self.design.lower[key], self.design.upper[key]
            ids = np.empty(lo.shape, int)
            for idx in np.ndindex(lo.shape):
                ids[idx] = self.milp.var(float(lo[idx]), float(hi[idx]))
            self.knot_vars[key] = ids
            # coarsened: knots are held over blocks of ``coarsen`` (rows equal to the first)
            for idx in np.ndindex(ids.shape):
                if idx[0] % self.coarsen:
                    first = (idx[0] - idx[0] % self.coarsen, *idx[1:])
                    self.milp.equal(LinExpr.var(int(ids[idx])) - LinExpr.var(int(ids[first])))
        if self.model.linear is None:  # check_encodable refuses such a mission first
            raise SpecError(f"the mixed-integer baseline needs linear dynamics; model "
                            f"'{self.model.id}' has none")
        self.programs = _programs(mission, K)
        self._rollout = self.programs.rollout

    # -------------------------------------------------------------- bounds from the Jacobian
    def _column_bounds(self, chi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lows = [self.design.lower[k].ravel() for k in self.design.init if k != "K"]
        highs = [self.design.upper[k].ravel() for k in self.design.init if k != "K"]
        lo, hi = np.concatenate(lows), np.concatenate(highs)
        centre, radius = 0.5 * (lo + hi), 0.5 * (hi - lo)
        value, jac = self.programs.design_jacobian(jnp.asarray(centre, jnp.float64),
                                                   jnp.asarray(chi, jnp.float64))
        value, jac = np.asarray(value), np.asarray(jac)
        spread = np.abs(jac) @ radius
        pad = 1e-7 * (1.0 + np.abs(value) + spread)
        return value - spread - pad, value + spread + pad

    # -------------------------------------------------------------- one example
    def example(self, chi: np.ndarray) -> Value:
        """Add one copy of the dynamics for ``chi``; the encoded robustness of the spec."""
        mission, model, milp = self.mission, self.model, self.milp
        n, m, steps = len(model.states), len(model.inputs), mission.steps
        x0_j, params, w_j = split_chi(mission, self.space, jnp.asarray(chi, jnp.float64))
        A, B, E = (np.asarray(a, float) for a in
                   self.programs.linear(params, mission.dt))
        x0, w = np.asarray(x0_j), np.asarray(w_j)
        lo, hi = self._column_bounds(chi)
        x = np.empty((steps + 1, n), int)
        u = np.empty((steps + 1, m), int)
        for k in range(steps + 1):
            for i in range(n):
                if k == 0:
                    x[k, i] = milp.var(float(x0[i]), float(x0[i]))
                else:
                    x[k, i] = milp.var(float(lo[k, i]), float(hi[k, i]))
            for i in range(m):
                u[k, i] = milp.var(float(lo[k, n + i]), float(hi[k, n + i]))
        i0, i1, frac = self.lookup
        for k in range(steps + 1):
            wk = float(frac[k])

            def ref(key: str, i: int, k: int = k, wk: float = wk) -> LinExpr:
                ids = self.knot_vars[key]
                out = LinExpr.var(int(ids[i0[k], i]), 1.0 - wk)
                if wk:
                    out = out + LinExpr.var(int(ids[i1[k], i]), wk)
                return out

            for i in range(m):
                if self.K is None:
                    law = ref("u", i)
                else:
                    law = ref("u_ref", i)
                    for j in range(n):
                        if self.K[i, j]:
                            law = law - self.K[i, j] * (LinExpr.var(int(x[k, j])) - ref("x_ref", j))
                milp.equal(LinExpr.var(int(u[k, i])) - law, 0.0)
            if k < steps:
                for i in range(n):
                    row = LinExpr.var(int(x[k + 1, i]))
                    for j in range(n):
                        if A[i, j]:
                            row = row - A[i, j] * LinExpr.var(int(x[k, j]))
                    for j in range(m):
                        if B[i, j]:
                            row = row - B[i, j] * LinExpr.var(int(u[k, j]))
                    milp.equal(row, float(E[i] @ w[k]))
                for i in range(m):  # effort: e >= |u|
                    bound = max(abs(lo[k, n + i]), abs(hi[k, n + i]))
                    e = milp.var(0.0, bound)
                    milp.at_most(LinExpr.var(int(u[k, i])) - LinExpr.var(e))
                    milp.at_most(-LinExpr.var(int(u[k, i])) - LinExpr.var(e))
                    self.effort_vars.append(e)
        self.traces.append((x, u))
        self._tighten(self._encoder(x, u), x, u, A, B, E @ w.T)
        if self.tube is not None:
            self._narrow_to_tube(x, chi)
        encoder = self._encoder(x, u)  # its cells carry the tightened bounds
        self._constrain(encoder)
        c = self.coarsen  # the spec over every c-th sample only
        if c > 1 or self.robust or self.relax:
            margins = None
            if self.robust:
                margins = {name: list(row[::c]) for name, row in self._margins(chi).items()}
            encoder = self._encoder(x[::c], u[::c], dt=c * mission.dt, margins=margins,
                                    relax=self.relax)
        return encoder.encode(mission.spec, steps=(0,))[0]

    def _margins(self, chi: np.ndarray) -> dict[str, np.ndarray]:
        """Per state and input column, per step: how far the exogenous box can move it,
        |d column / d chi| . half-width (exact for the affine closed loops encoded here:
        the derivative does not depend on the design or on chi)."""
        names = [*self.model.states, *self.model.inputs]
        if self.space.size == 0:
            return {}
        half = 0.5 * (np.asarray(self.space.upper) - np.asarray(self.space.lower))
        flat = np.concatenate([0.5 * (self.design.lower[k] + self.design.upper[k]).ravel()
                               for k in self.design.init if k != "K"])
        jac = np.asarray(self.programs.chi_jacobian(jnp.asarray(flat, jnp.float64),
                                                    jnp.asarray(chi, jnp.float64)))
        spread = np.abs(jac) @ half
        spread = spread * (1 + 1e-9) + 1e-12  # rounding
        return {name: spread[:, i] for i, name in enumerate(names)}

    def quadratic_cost(self) -> tuple[LinExpr, float]:
        """The mission's quadratic cost summed over every example, by tangents: each weighted
        square w (v - r)^2 is a variable t >= 0 above ``QUADRATIC_TANGENTS`` tangents of the
        square, evenly spaced over v's range, so t = max of the tangents at the optimum,
        which under-estimates the square by at most (spacing / 2)^2. The cost (an
        expression to subtract) and the largest total under-estimate."""
        cost, model, milp = self.mission.cost, self.model, self.milp
        dt = self.mission.dt
        total, error = LinExpr(), 0.0
        for x, u in self.traces:
            steps = x.shape[0] - 1
            weighted: list[tuple[int, float, float]] = []  # (variable, weight, target)
            for i, name in enumerate(model.states):
                q = float(cost.state_weights.get(name, 0.0))
                p = float(cost.terminal_weights.get(name, 0.0))
                r = float(cost.state_targets.get(name, 0.0))
                weighted += [(int(x[k, i]), dt * q, r) for k in range(steps) if q]
                if p:
                    weighted.append((int(x[steps, i]), p, r))
            for j, name in enumerate(model.inputs):
                s = float(cost.input_weights.get(name, 0.0))
                weighted += [(int(u[k, j]), dt * s, 0.0) for k in range(steps) if s]
            for var, w, r in weighted:
                lo, hi = milp.lower[var] - r, milp.upper[var] - r
                points = np.linspace(lo, hi, QUADRATIC_TANGENTS)
                t = milp.var(0.0, max(lo * lo, hi * hi))
                for a in points:  # t >= 2 a e - a^2, e = v - r
                    milp.at_most(LinExpr.var(var, 2.0 * a) - LinExpr.var(t),
                                 float(a * a + 2.0 * a * r))
                total = total + LinExpr.var(t, w)
                error += w * ((hi - lo) / (2 * (QUADRATIC_TANGENTS - 1))) ** 2
        return total, error

    def _narrow_to_tube(self, x: np.ndarray, chi: np.ndarray) -> None:
        """Keep every state within a fraction of its range of the reference design's
        trajectory (a trust region: operands of max that the tube rules out need no binary)."""
        if self.tube is None:
            return
        ref_theta, fraction = self.tube
        theta = {k: jnp.asarray(v, jnp.float64) for k, v in ref_theta.items()}
        ref = np.asarray(self._rollout(theta, jnp.asarray(chi, jnp.float64)).states)
        milp = self.milp
        lo, hi = np.asarray(milp.lower)[x], np.asarray(milp.upper)[x]
        radius = fraction * np.max(hi[1:] - lo[1:], axis=0)
        for k in range(1, x.shape[0]):
            for i in range(x.shape[1]):
                j = int(x[k, i])
                a, b = max(milp.lower[j], ref[k, i] - radius[i]), min(milp.upper[j],
                                                                       ref[k, i] + radius[i])
                if a <= b:
                    milp.lower[j], milp.upper[j] = a, b

    def start_values(self, theta: Mapping[str, np.ndarray]) -> dict[int, float]:
        """A partial MIP start: the knot variables at the design ``theta``."""
        out: dict[int, float] = {}
        for key, ids in self.knot_vars.items():
            values = np.asarray(theta[key], float)
            for idx in np.ndindex(ids.shape):
                out[int(ids[idx])] = float(values[idx])
        return out

    def _encoder(self, x: np.ndarray, u: np.ndarray, dt: float | None = None, *,
                 margins: Mapping[str, Sequence[float]] | None = None,
                 relax: bool = False) -> StlEncoder:
        """An encoder over the trace whose state and input variables are ``x`` and ``u``
        (one row per sample, every ``dt``: the mission's by default), with the variables'
        current bounds."""
        mission, model = self.mission, self.model
        dt = mission.dt if dt is None else dt
        samples = x.shape[0]
        columns: dict[str, list[Bounded | float]] = {}
        for i, name in enumerate(model.states):
            columns[name] = [self._cell(int(x[k, i])) for k in range(samples)]
        for i, name in enumerate(model.inputs):
            columns[name] = [self._cell(int(u[k, i])) for k in range(samples)]
        columns["t"] = [k * dt for k in range(samples)]
        return StlEncoder(self.milp, columns, mission.signals, samples, dt,
                          facets=self.facets, text=mission.spec_text, source=mission.source,
                          surrogates=self.surrogates, relax=relax, margins=margins)

    def _tighten(self, encoder: StlEncoder, x: np.ndarray, u: np.ndarray, A: np.ndarray,
                 B: np.ndarray, drift: np.ndarray) -> None:
        """Shrink the state and input variables' boxes to what the hard constraints allow,
        then carry the shrunk boxes forward through the dynamics (interval arithmetic).

        The boxes from the design box alone grow with the horizon (a double integrator's
        position by the sum of the steps squared), and every big-M of the spec's encoding is
        computed from them: a hard constraint on one variable (an arena, a speed limit) bounds
        it far tighter. Only constraints whose margin is affine in a single variable at a step
        are used (a box on that variable); the rows that enforce them stay."""
        milp = self.milp
        for c in self.mission.constraints.values():
            for rel, bound in ((">=", c.lo), ("<=", c.hi)):
                if bound is None:
                    continue
                node = ast.Predicate(c.expr, rel, ast.Number(float(bound)))
                for k in range(c.first, c.last + 1):
                    try:
                        affine, atoms = encoder.predicates.linearize(node.left, 1.0, k, node)
                    except NotEncodableError:
                        break  # refused with its location when the rows are built
                    coefs = [(j, a) for j, a in affine.coefs.items() if a != 0.0]
                    if atoms or len(coefs) != 1:
                        continue
                    (j, a), value = coefs[0], (float(bound) - affine.const) / coefs[0][1]
                    # a x_j + const >= bound (or <=): x_j on one side of value
                    if (rel == ">=") == (a > 0):
                        milp.lower[j] = min(max(milp.lower[j], value), milp.upper[j])
                    else:
                        milp.upper[j] = max(min(milp.upper[j], value), milp.lower[j])
        lo, hi = np.asarray(milp.lower), np.asarray(milp.upper)
        M = np.hstack([A, B])
        for k in range(x.shape[0] - 1):
            ids = np.concatenate([x[k], u[k]])
            centre = 0.5 * (lo[ids] + hi[ids])
            radius = 0.5 * (hi[ids] - lo[ids])
            mid = M @ centre + drift[:, k]
            spread = np.abs(M) @ radius
            pad = 1e-9 * (1.0 + np.abs(mid) + spread)
            nxt = x[k + 1]
            lo[nxt] = np.maximum(lo[nxt], mid - spread - pad)
            hi[nxt] = np.maximum(np.minimum(hi[nxt], mid + spread + pad), lo[nxt])
        milp.lower[:] = lo.tolist()
        milp.upper[:] = hi.tolist()

    def _constrain(self, encoder: StlEncoder) -> None:
        """Rows that keep every hard constraint's margin >= 0 at every step of its window."""
        milp = self.milp
        for ci, c in enumerate(self.mission.constraints.values()):
            sides = [(">=", c.lo), ("<=", c.hi)]
            for rel, bound in sides:
                if bound is None:
                    continue
                node = ast.Predicate(c.expr, rel, ast.Number(float(bound)))
                for k in range(c.first, c.last + 1):
                    try:
                        value = encoder.predicate(node, 1, k)
                    except NotEncodableError as err:
                        raise SpecError(f"constraint '{c.name}': {err.message}") from None
                    if isinstance(value, float):
                        if value < 0:
                            raise SpecError(f"constraint '{c.name}' cannot hold at step {k} "
                                            "whatever the plan")
                        continue
                    for item in value:  # strictly inside, by more than HiGHS's tolerance
                        milp.constrain(item.expr, lo=float(self.slack[ci, k]))

    def _cell(self, j: int) -> Bounded | float:
        lo, hi = self.milp.lower[j], self.milp.upper[j]
        if lo == hi:
            return float(lo)
        return Bounded(LinExpr.var(j), lo, hi)

    def robustness_variable(self, tops: list[Value]) -> int | None:
        """rho <= the spec's encoded robustness on every example (None if +inf on all)."""
        if any(isinstance(v, float) and v == -math.inf for v in tops):
            raise SpecError("the spec's robustness is -inf at t = 0 whatever the plan (for "
                            "example `false`, or a past operator at t = 0): nothing to optimise")
        finite = [v for v in tops if not isinstance(v, float) or math.isfinite(v)]
        if not finite:
            return None
        hi = min(min(b.hi for b in v) if not isinstance(v, float) else v for v in finite)
        rho = self.milp.var(-math.inf, hi)
        for v in finite:
            items = (Bounded(LinExpr(const=v), v, v),) if isinstance(v, float) else v
            for b in items:
                self.milp.at_most(LinExpr.var(rho) - b.expr)
        return rho

    # -------------------------------------------------------------- the plan
    def theta(self, solution: MilpSolution) -> dict[str, np.ndarray]:
        out: dict[str, np.ndarray] = {}
        for key, init in self.design.init.items():
            if key == "K":
                out["K"] = np.asarray(self.K, float)
            elif solution.values is not None:  # there is a solution
                values = solution.values[self.knot_vars[key]]
                out[key] = np.clip(values, self.design.lower[key], self.design.upper[key])
            else:
                out[key] = np.asarray(init, float)
        return out

    def resimulate(self, theta: Mapping[str, np.ndarray], examples: np.ndarray) -> list[float]:
        th = {k: jnp.asarray(v, jnp.float64) for k, v in theta.items()}
        values = self.programs.robustness(th, jnp.asarray(examples, jnp.float64))
        return [float(v) for v in np.asarray(values)]
