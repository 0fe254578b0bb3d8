"""``stlcg_cli._jax``: host values put on the device without compiling anything."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import jax
import jax.numpy as jnp
import numpy as np

from stlcg_cli._jax import put

_COMPILE = "/jax/core/compile/backend_compile_duration"


@contextmanager
def compiles() -> Iterator[list[str]]:
    """The XLA compiles that happen inside the block (names of JAX's monitoring events)."""
    seen: list[str] = []
    active = [True]

    def listen(name: str, _seconds: float, **_: object) -> None:
        if active[0] and name == _COMPILE:
            seen.append(name)

    jax.monitoring.register_event_duration_secs_listener(listen)
    try:
        yield seen
    finally:
        active[0] = False


def test_put_matches_jnp_asarray_in_value_dtype_and_weak_type() -> None:
    for value, dtype in [(np.arange(5.0), None), (np.arange(4) < 2, None),
                         ([[1.0, 2.0], [3.0, 4.0]], jnp.float64), (0.2, jnp.float64),
                         (np.ones(3), jnp.float32)]:
        ours, theirs = put(value, dtype), jnp.asarray(np.asarray(value), dtype)
        assert isinstance(ours, jax.Array)
        assert ours.dtype == theirs.dtype and ours.shape == theirs.shape
        assert ours.weak_type is False and theirs.weak_type is False
        np.testing.assert_array_equal(np.asarray(ours), np.asarray(theirs))


def test_put_compiles_nothing_where_jnp_asarray_compiles_a_copy() -> None:
    # a shape no other test uses, so that jnp.asarray's copy program is not cached yet
    with compiles() as seen:
        jnp.asarray(np.zeros((3, 41, 7)))
    assert seen, "jnp.asarray compiled nothing: this test can no longer tell the two apart"
    with compiles() as seen:
        put(np.zeros((3, 43, 7)))
        put(np.arange(17) < 3)
        put(0.5, jnp.float64)
    assert seen == []
