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
#: the certifier, whose affine forms and bound engines still broadcast (n, d) against (d,) and
#: mix integer and float arrays implicitly. Each entry is debt: make those modules broadcast
#: and cast explicitly, then delete the entry.
LOOSE_PROMOTION = (
    "certify/",
    "plots/",
    "cli/test_plan_mip.py",
    "cli/test_certify.py",
)

#: Single tests (module path :: function) that run with standard promotion inside otherwise
#: strict modules: each certifies a plan, and the certifier's affine forms broadcast Phi
#: (N, n, d) against the box radius (d,) (``certify/affine.py``, ``forms``). Debt, as above.
LOOSE_TESTS = (
    "planning/test_constraints.py::test_saturated_loops_are_certified_by_the_interval_engine_soundly",
    "planning/test_constraints.py::test_limits_that_never_bind_keep_the_affine_engine",
    "planning/test_mip_regions.py::test_certify_accepts_the_mip_plan",
    "bench/test_trials.py::test_bench_certify_column_agrees_with_the_judge",
    "cli/test_constraints_cli.py::test_falsify_verify_certify_and_simulate_a_plan_without_uncertainty",
    "cli/test_constraints_cli.py::test_every_command_reports_a_failing_plan_with_exit_1",
    "cli/test_constraints_cli.py::test_a_constraint_violation_alone_fails_the_plan",
    "cli/test_constraints_cli.py::test_bench_runs_a_mission_without_uncertainty",
    "cli/test_constraints_cli.py::test_junit_reports_one_case_per_hard_constraint",
    "cli/test_ci_reports.py::test_certify_junit",
)


def _test_path(request: pytest.FixtureRequest) -> str:
    """The test module's path relative to tests/."""
    return Path(str(request.module.__file__)).resolve().relative_to(TESTS).as_posix()


@contextlib.contextmanager
def _standard_promotion(loose: bool) -> Iterator[None]:
    with contextlib.ExitStack() as stack:
        if loose:
            stack.enter_context(jax.numpy_rank_promotion("allow"))
            stack.enter_context(jax.numpy_dtype_promotion("standard"))
        yield


@pytest.fixture(autouse=True, scope="module")
def _promotion(request: pytest.FixtureRequest) -> Iterator[None]:
    """Standard promotion for the modules in LOOSE_PROMOTION (module scope, so it also
    covers their module-scoped fixtures), the strict settings above for everything else."""
    with _standard_promotion(_test_path(request).startswith(LOOSE_PROMOTION)):
        yield


@pytest.fixture(autouse=True)
def _promotion_per_test(request: pytest.FixtureRequest) -> Iterator[None]:
    """Standard promotion for the single tests in LOOSE_TESTS."""
    name = f"{_test_path(request)}::{request.node.originalname}"
    with _standard_promotion(name in LOOSE_TESTS):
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
