"""Test-wide setup: float64 JAX with strict promotion, and the hypothesis profiles.

x64 must be switched on before any JAX array is created, hence at import time here (pytest
imports conftest.py before any test module). Broadcasting arrays of different ranks raises
(``jax_numpy_rank_promotion="raise"``) and mixing dtypes needs an explicit cast (strict
promotion), so shape and precision bugs fail loudly instead of computing something else.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

import jax
import pytest

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_rank_promotion", "raise")
jax.config.update("jax_numpy_dtype_promotion", "strict")

from hypothesis import HealthCheck, settings  # noqa: E402

TESTS = Path(__file__).resolve().parent

#: Test modules that run with JAX's standard (implicit) promotion. Their code paths go through
#: the planner's optimiser (optax's Adam raises a float to its int32 step count) and falsifier
#: and the global search, which still broadcast (n, d) against (d,) and mix integer and float
#: arrays implicitly. "plots/" and "cli/test_certify.py" are here only for that: their fixtures
#: run ``plan``, and certify's upper bound runs the falsifier. Each entry is debt: make those
#: modules broadcast and cast explicitly, then delete the entry.
LOOSE_PROMOTION = (
    "planning/",
    "bench/",
    "plots/",
    "cli/test_plan.py",
    "cli/test_plan_mip.py",
    "cli/test_certify.py",
    "cli/test_constraints_cli.py",
    "cli/test_ci_reports.py",
    "cli/test_outputs.py",
)


@pytest.fixture(autouse=True, scope="module")
def _promotion(request: pytest.FixtureRequest) -> Iterator[None]:
    """Standard promotion for the modules in LOOSE_PROMOTION (module scope, so it also
    covers their module-scoped fixtures), the strict settings above for everything else."""
    path = Path(str(request.module.__file__)).resolve().relative_to(TESTS).as_posix()
    with contextlib.ExitStack() as stack:
        if path.startswith(LOOSE_PROMOTION):
            stack.enter_context(jax.numpy_rank_promotion("allow"))
            stack.enter_context(jax.numpy_dtype_promotion("standard"))
        yield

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
