"""Array type aliases: NumPy arrays (host values, reports, the NumPy evaluator) and JAX arrays
(traced or device values) are different types and are named apart.

JAX arrays are annotated ``jax.Array`` directly (importing it here would put JAX on the import
path of modules that must stay JAX-free); the NumPy aliases are below.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

#: A NumPy array of float64 (robustness traces, chi vectors, bounds).
FloatArray = npt.NDArray[np.float64]
#: A NumPy array of booleans (masks, per-example flags).
BoolArray = npt.NDArray[np.bool_]
#: A NumPy array of any dtype (inputs converted with ``np.asarray``).
AnyArray = npt.NDArray[Any]
#: A design read back from a plan file: named float64 NumPy arrays (``Theta`` is JAX's).
ThetaValues = dict[str, FloatArray]
