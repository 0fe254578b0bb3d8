"""Hand-computed robustness traces (shared by the JAX and NumPy semantics tests)."""

from __future__ import annotations

import math

import numpy as np

INF = math.inf


def sig(**columns) -> dict[str, np.ndarray]:
    return {k: np.asarray(v, dtype=np.float64) for k, v in columns.items()}


# ----------------------------------------------------------------------------- hand-computed
#
# (formula text, reference tuple, dt, signals, expected robustness at t = 0..N-1).
# Predicates are written `s >= 0` so that the predicate trace is the signal itself.

X5 = [0.0, 3.0, 1.0, 2.0, 5.0]
X5B = [0.0, 3.0, 1.0, 4.0, 2.0]
P_X = ("pred", ("sig", "x"), ">=", ("num", 0.0))
P_Y = ("pred", ("sig", "y"), ">=", ("num", 0.0))
P_Z = ("pred", ("sig", "z"), ">=", ("num", 0.0))
PHI_U = [-1.0, 2.0, 2.0, 2.0]  # phi violated only before t = 1
PSI_U = [-1.0, -1.0, 1.0, -1.0]

# fmt: off
HAND = [
    # --- predicates and expressions
    ("x >= 0.5", ("pred", ("sig", "x"), ">=", ("num", 0.5)), 1.0,
     sig(x=[0, 1, 2]), [-0.5, 0.5, 1.5]),
    ("x < 0.5", ("pred", ("sig", "x"), "<", ("num", 0.5)), 1.0,
     sig(x=[0, 1, 2]), [0.5, -0.5, -1.5]),
    ("(x + y) > 0.5", ("pred", ("add", ("sig", "x"), ("sig", "y")), ">", ("num", 0.5)), 1.0,
     sig(x=[0, 1], y=[2, -3]), [1.5, -2.5]),
    ("(2 * y) <= z", ("pred", ("mul", ("num", 2.0), ("sig", "y")), "<=", ("sig", "z")), 1.0,
     sig(y=[1, -1], z=[0, 0]), [-2.0, 2.0]),
    ("(x - 0.25) >= 0", ("pred", ("sub", ("sig", "x"), ("num", 0.25)), ">=", ("num", 0.0)), 1.0,
     sig(x=[1, 0]), [0.75, -0.25]),
    ("(-(x)) >= (y / 2)",
     ("pred", ("neg", ("sig", "x")), ">=", ("div", ("sig", "y"), ("num", 2.0))), 1.0,
     sig(x=[1, -1], y=[2, 4]), [-2.0, -1.0]),
    # --- boolean connectives and constants
    ("not (x >= 0)", ("not", P_X), 1.0, sig(x=[1, -2]), [-1.0, 2.0]),
    ("! (x >= 0)", ("not", P_X), 1.0, sig(x=[1, -2]), [-1.0, 2.0]),
    ("(x >= 0) and (y >= 0)", ("and", P_X, P_Y), 1.0,
     sig(x=[1, -2], y=[0.5, 3]), [0.5, -2.0]),
    ("(x >= 0) || (y >= 0)", ("or", P_X, P_Y), 1.0,
     sig(x=[1, -2], y=[0.5, 3]), [1.0, 3.0]),
    ("(x >= 0) & (y >= 0) && (z >= 0)", ("and", P_X, P_Y, P_Z), 1.0,
     sig(x=[1, -2], y=[0.5, 3], z=[0.25, 4]), [0.25, -2.0]),
    ("(x >= 0) | (y >= 0) or (z >= 0)", ("or", P_X, P_Y, P_Z), 1.0,
     sig(x=[1, -2], y=[0.5, 3], z=[0.25, 4]), [1.0, 4.0]),
    ("(x >= 0) implies (y >= 0)", ("implies", P_X, P_Y), 1.0,
     sig(x=[1, -2], y=[0.5, 3]), [0.5, 3.0]),
    ("(x >= 0) <-> (y >= 0)", ("iff", P_X, P_Y), 1.0,
     sig(x=[1, -2], y=[0.5, 3]), [0.5, -2.0]),
    ("true", ("const", True), 1.0, sig(x=[1, -2]), [INF, INF]),
    ("false", ("const", False), 1.0, sig(x=[1, -2]), [-INF, -INF]),
    ("(x >= 0) and true", ("and", P_X, ("const", True)), 1.0, sig(x=[1, -2]), [1.0, -2.0]),
    ("(x >= 0) or true", ("or", P_X, ("const", True)), 1.0, sig(x=[1, -2]), [INF, INF]),
    ("false -> (x >= 0)", ("implies", ("const", False), P_X), 1.0, sig(x=[1, -2]), [INF, INF]),
    ("true -> (x >= 0)", ("implies", ("const", True), P_X), 1.0, sig(x=[1, -2]), [1.0, -2.0]),
    ("(x >= 0) iff true", ("iff", P_X, ("const", True)), 1.0, sig(x=[1, -2]), [1.0, -2.0]),
    ("(x >= 0) iff false", ("iff", P_X, ("const", False)), 1.0, sig(x=[1, -2]), [-1.0, 2.0]),
    # --- F / G, windows running past the end of the trace
    ("F[1, 2] (x >= 0)", ("F", (1.0, 2.0), P_X), 1.0, sig(x=X5), [3.0, 2.0, 5.0, 5.0, 5.0]),
    ("G[1, 2] (x >= 0)", ("G", (1.0, 2.0), P_X), 1.0, sig(x=X5), [1.0, 1.0, 2.0, 5.0, 5.0]),
    ("F[2, 3] (x >= 0)", ("F", (2.0, 3.0), P_X), 1.0, sig(x=X5B), [4.0, 4.0, 2.0, 2.0, 2.0]),
    ("G[2, 3] (x >= 0)", ("G", (2.0, 3.0), P_X), 1.0, sig(x=X5B), [1.0, 2.0, 2.0, 2.0, 2.0]),
    ("F[3, 4] (x >= 0)", ("F", (3.0, 4.0), P_X), 1.0, sig(x=X5B), [4.0, 2.0, 2.0, 2.0, 2.0]),
    ("eventually[7, 9] (x >= 0)", ("F", (7.0, 9.0), P_X), 1.0, sig(x=X5B), [2.0] * 5),
    ("always[2, 2] (x >= 0)", ("G", (2.0, 2.0), P_X), 1.0, sig(x=X5B),
     [1.0, 4.0, 2.0, 2.0, 2.0]),
    ("F (x >= 0)", ("F", None, P_X), 1.0, sig(x=X5B), [4.0, 4.0, 4.0, 4.0, 2.0]),
    ("G (x >= 0)", ("G", None, P_X), 1.0, sig(x=X5B), [0.0, 1.0, 1.0, 2.0, 2.0]),
    ("G[1, inf] (x >= 0)", ("G", (1.0, INF), P_X), 1.0, sig(x=X5B), [1.0, 1.0, 2.0, 2.0, 2.0]),
    ("F[2, inf] (x >= 0)", ("F", (2.0, INF), P_X), 1.0, sig(x=X5B), [4.0, 4.0, 2.0, 2.0, 2.0]),
    ("F[0, inf] (x >= 0)", ("F", (0.0, INF), P_X), 1.0, sig(x=X5B), [4.0, 4.0, 4.0, 4.0, 2.0]),
    # interval bounds in seconds: dt = 0.5 and dt = 0.1 (0.3/0.1 and 0.7/0.1 are not whole
    # numbers in binary: the steps are round(a/dt), round(b/dt) = 3, 7)
    ("F[0.5, 1] (x >= 0)", ("F", (0.5, 1.0), P_X), 0.5, sig(x=X5), [3.0, 2.0, 5.0, 5.0, 5.0]),
    ("F[0.1, 0.2] (x >= 0)", ("F", (0.1, 0.2), P_X), 0.1, sig(x=X5),
     [3.0, 2.0, 5.0, 5.0, 5.0]),
    ("F[0.3, 0.7] (x >= 0)", ("F", (0.3, 0.7), P_X), 0.1,
     sig(x=[5, 0, 1, 9, 2, 3, 4, 8, 6, 7]), [9, 8, 8, 8, 8, 7, 7, 7, 7, 7]),
    ("G[0.3, 0.7] (x >= 0)", ("G", (0.3, 0.7), P_X), 0.1,
     sig(x=[5, 0, 1, 9, 2, 3, 4, 8, 6, 7]), [2, 2, 3, 4, 6, 6, 7, 7, 7, 7]),
    # a single sample: every future window is {0}
    ("F[2, 3] (x >= 0)", ("F", (2.0, 3.0), P_X), 1.0, sig(x=[-0.5]), [-0.5]),
    ("G (x >= 0)", ("G", None, P_X), 1.0, sig(x=[-0.5]), [-0.5]),
    ("(x >= 0) U[1, 2] (y >= 0)", ("U", (1.0, 2.0), P_X, P_Y), 1.0,
     sig(x=[-0.5], y=[0.25]), [-0.5]),
    # --- until (non-strict: phi must hold on [t, t'] including t')
    ("(x >= 0) U (y >= 0)", ("U", None, P_X, P_Y), 1.0,
     sig(x=[1, 2, -1, 3, 4], y=[-1, -2, -3, 0.5, -1]), [-1.0, -1.0, -1.0, 0.5, -1.0]),
    # phi fails only at t = 0: from t = 1 on it must not count (unbounded until at t > 0)
    ("(x >= 0) until (y >= 0)", ("U", None, P_X, P_Y), 1.0,
     sig(x=PHI_U, y=PSI_U), [-1.0, 1.0, 1.0, -1.0]),
    ("(x >= 0) U[0, inf] (y >= 0)", ("U", (0.0, INF), P_X, P_Y), 1.0,
     sig(x=PHI_U, y=PSI_U), [-1.0, 1.0, 1.0, -1.0]),
    ("(x >= 0) U[1, 2] (y >= 0)", ("U", (1.0, 2.0), P_X, P_Y), 1.0,
     sig(x=PHI_U, y=PSI_U), [-1.0, 1.0, -1.0, -1.0]),
    ("(x >= 0) U[1, inf] (y >= 0)", ("U", (1.0, INF), P_X, P_Y), 1.0,
     sig(x=PHI_U, y=PSI_U), [-1.0, 1.0, -1.0, -1.0]),
    # nested until, evaluated at t > 0
    ("((x >= 0) U (y >= 0)) U (z >= 0)", ("U", None, ("U", None, P_X, P_Y), P_Z), 1.0,
     sig(x=PHI_U, y=PSI_U, z=[-2, 0.5, -2, 3]), [-1.0, 0.5, -1.0, -1.0]),
    # --- release
    ("(x >= 0) R (y >= 0)", ("R", None, P_X, P_Y), 1.0,
     sig(x=[-3, 0.5, -1, -2], y=[1, -2, 3, -1]), [0.5, 0.5, -1.0, -1.0]),
    ("(x >= 0) release[1, 2] (y >= 0)", ("R", (1.0, 2.0), P_X, P_Y), 1.0,
     sig(x=[-3, 0.5, -1, -2], y=[1, -2, 3, -1]), [0.5, 0.5, -1.0, -1.0]),
    ("(x >= 0) R (y >= 0)", ("R", None, P_X, P_Y), 1.0,
     sig(x=PHI_U, y=PSI_U), [-1.0, 2.0, 2.0, 2.0]),
    # --- once / historically: empty windows near t = 0
    ("O (x >= 0)", ("O", None, P_X), 1.0, sig(x=[1, 3, 0.5, 4, 2]), [1.0, 3.0, 3.0, 4.0, 4.0]),
    ("H (x >= 0)", ("H", None, P_X), 1.0, sig(x=[1, 3, 0.5, 4, 2]), [1.0, 1.0, 0.5, 0.5, 0.5]),
    ("O[1, 2] (x >= 0)", ("O", (1.0, 2.0), P_X), 1.0, sig(x=[1, 3, 0.5, 4, 2]),
     [-INF, 1.0, 3.0, 3.0, 4.0]),
    ("historically[1, 2] (x >= 0)", ("H", (1.0, 2.0), P_X), 1.0, sig(x=[1, 3, 0.5, 4, 2]),
     [INF, 1.0, 1.0, 0.5, 0.5]),
    ("once[3, inf] (x >= 0)", ("O", (3.0, INF), P_X), 1.0, sig(x=[1, 3, 0.5, 4, 2]),
     [-INF, -INF, -INF, 1.0, 3.0]),
    ("H[0, 10] (x >= 0)", ("H", (0.0, 10.0), P_X), 1.0, sig(x=[1, 3, 0.5, 4, 2]),
     [1.0, 1.0, 0.5, 0.5, 0.5]),
    ("O[2, 3] (x >= 0)", ("O", (2.0, 3.0), P_X), 1.0, sig(x=[-0.5]), [-INF]),
    ("(O[1, 2] (x >= 0)) or (y >= 0)", ("or", ("O", (1.0, 2.0), P_X), P_Y), 1.0,
     sig(x=[5, 1, 2], y=[-1, -2, -3]), [-1.0, 5.0, 5.0]),
    ("G (H[1, 1] (x >= 0))", ("G", None, ("H", (1.0, 1.0), P_X)), 1.0,
     sig(x=[5, 1, 2]), [1.0, 1.0, 1.0]),
    # --- since
    ("(x >= 0) S (y >= 0)", ("S", None, P_X, P_Y), 1.0,
     sig(x=[-1, 2, 2, -0.5], y=[3, 1, -1, -2]), [-1.0, 1.0, 1.0, -0.5]),
    ("(x >= 0) since[1, 2] (y >= 0)", ("S", (1.0, 2.0), P_X, P_Y), 1.0,
     sig(x=[-1, 2, 2, -0.5], y=[3, 1, -1, -2]), [-INF, -1.0, 1.0, -0.5]),
    ("(x >= 0) S[0, inf] (y >= 0)", ("S", (0.0, INF), P_X, P_Y), 1.0,
     sig(x=[-1, 2, 2, -0.5], y=[3, 1, -1, -2]), [-1.0, 1.0, 1.0, -0.5]),
    # --- future of past and past of future
    ("F[1, 2] (O[1, 1] (x >= 0))", ("F", (1.0, 2.0), ("O", (1.0, 1.0), P_X)), 1.0,
     sig(x=[1, 3, 0.5, 4, 2]), [3.0, 3.0, 4.0, 4.0, 4.0]),
    ("O[1, 1] (F[1, 2] (x >= 0))", ("O", (1.0, 1.0), ("F", (1.0, 2.0), P_X)), 1.0,
     sig(x=[1, 3, 0.5, 4, 2]), [-INF, 3.0, 4.0, 4.0, 2.0]),
]
# fmt: on

HAND_IDS = [f"{i}:{case[0]}" for i, case in enumerate(HAND)]
