"""``stlcg_cli.jaxsetup``: host values put on the device without compiling anything."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import jax
import jax.numpy as jnp
import numpy as np

from stlcg_cli.jaxsetup import put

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


def test_loop_options_are_used_exactly_where_this_xla_takes_them() -> None:
    from stlcg_cli.jaxsetup import LOOP_OPTIONS, loop_options

    try:
        jax.jit(jnp.sin, compiler_options=LOOP_OPTIONS).lower(1.0).compile()
        taken = jax.default_backend() == "cpu"
    except Exception:
        taken = False
    assert loop_options() == (LOOP_OPTIONS if taken else {})


def test_programs_compiled_with_the_loop_options_agree_with_the_default() -> None:
    from stlcg_cli.jaxsetup import loop_options

    def program(x: jax.Array) -> jax.Array:
        def step(carry: jax.Array, row: jax.Array) -> tuple[jax.Array, jax.Array]:
            out = jnp.logaddexp(carry, row) - jax.nn.softplus(row - carry)
            return out, out

        _, ys = jax.lax.scan(step, jnp.zeros(x.shape[1:], x.dtype), x)
        return jnp.sum(jnp.tanh(ys) * jnp.exp(-(ys**2)))

    x = jnp.asarray(np.random.default_rng(0).normal(size=(101, 18)) * 3.0)
    value_and_grad = jax.value_and_grad(program)
    plain = jax.jit(value_and_grad)(x)
    looped = jax.jit(value_and_grad, compiler_options=loop_options())(x)
    np.testing.assert_allclose(float(looped[0]), float(plain[0]), rtol=1e-12)
    np.testing.assert_allclose(np.asarray(looped[1]), np.asarray(plain[1]), rtol=1e-10,
                               atol=1e-14)


def test_a_cache_entry_that_cannot_be_read_is_deleted_and_counts_as_a_miss(tmp_path,
                                                                           monkeypatch):
    from jax._src import compilation_cache

    from stlcg_cli import jaxsetup as _jax

    def damaged(cache_key, *args, **kwargs):
        raise OSError("incomplete or truncated stream")

    monkeypatch.setattr(compilation_cache, "get_executable_and_time", damaged)
    monkeypatch.setattr(_jax, "_cache_folder", lambda: str(tmp_path))
    for suffix in ("-cache", "-atime"):
        (tmp_path / f"jit_f-abc{suffix}").write_bytes(b"half")
    (tmp_path / "jit_g-def-cache").write_bytes(b"whole")
    _jax._evict_damaged_entries()
    _jax._evict_damaged_entries()  # wrapped once
    guarded = compilation_cache.get_executable_and_time
    assert guarded is not damaged and guarded.__closure__[0].cell_contents is damaged
    assert guarded("jit_f-abc", None, None, None) == (None, None)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["jit_g-def-cache"]
    assert guarded("../escape", None, None, None) == (None, None)  # never outside the folder
