"""Test-wide setup: float64 JAX with strict promotion, and the hypothesis profiles.

x64 must be switched on before any JAX array is created, hence at import time here (pytest
imports conftest.py before any test module). Broadcasting arrays of different ranks raises
(``jax_numpy_rank_promotion="raise"``) and mixing dtypes needs an explicit cast (strict
promotion), so shape and precision bugs fail loudly instead of computing something else.
"""

from __future__ import annotations

import os

import jax

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_rank_promotion", "raise")
jax.config.update("jax_numpy_dtype_promotion", "strict")

from hypothesis import HealthCheck, settings  # noqa: E402

_COMMON = dict(
    deadline=None,
    database=None,  # no .hypothesis/ folder in the working tree; failures print a repro blob
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

# The default: sized so that the STL suites stay well inside ~90 s on two CPU cores.
# Individual tests scale max_examples down where each example compiles a JAX function.
settings.register_profile("default", max_examples=60, **_COMMON)
# For a local soak: HYPOTHESIS_PROFILE=thorough pytest tests/stl
settings.register_profile("thorough", max_examples=600, **_COMMON)
# A quick smoke run.
settings.register_profile("quick", max_examples=10, **_COMMON)

settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))
