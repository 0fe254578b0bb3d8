"""compile_kept: a lowering kept between processes gives the same program, is found only
under the same key, and a damaged file is traced again."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax import export

from stlcg_cli import lowerings as _lowerings
from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.problem import ThetaResult
from tests.helpers import SMALL


def _program():
    def f(theta, x):
        y = jnp.sum(theta["a"] * x) + theta["b"]
        return ThetaResult({"a": theta["a"] * 2}, y, jnp.cumsum(x))

    return jax.jit(f)


ARGS = ({"a": jnp.arange(3.0), "b": jnp.asarray(1.5)}, jnp.asarray([1.0, 2.0, 4.0]))


@pytest.fixture
def kept_dir(tmp_path, monkeypatch):
    monkeypatch.setattr(_lowerings, "lowerings_dir", lambda: tmp_path / "lowerings")
    return tmp_path / "lowerings"


def _same(a: ThetaResult, b: ThetaResult) -> None:
    np.testing.assert_array_equal(a.theta["a"], b.theta["a"])
    np.testing.assert_array_equal(a.loss, b.loss)
    np.testing.assert_array_equal(a.losses, b.losses)


def test_a_kept_lowering_is_written_then_used_without_tracing(kept_dir, monkeypatch):
    direct = _program().lower(*ARGS).compile()(*ARGS)
    first = _lowerings.compile_kept(_program(), ARGS, "id-1")(*ARGS)
    files = list(kept_dir.iterdir())
    assert len(files) == 1 and files[0].suffix == ".jaxexport"
    _same(first, direct)

    def no_trace(*args, **kwargs):
        raise AssertionError("traced although a kept lowering exists")

    monkeypatch.setattr(export, "export", no_trace)
    second = _lowerings.compile_kept(_program(), ARGS, "id-1")(*ARGS)
    _same(second, direct)
    # another identity or other shapes are another key: traced (and refused here)
    with pytest.raises(AssertionError, match="traced"):
        _lowerings.compile_kept(_program(), ARGS, "id-2")
    with pytest.raises(AssertionError, match="traced"):
        _lowerings.compile_kept(_program(), (ARGS[0], jnp.asarray([1.0, 2.0, 4.0, 8.0])),
                                "id-1")


def test_a_damaged_file_is_traced_again_and_replaced(kept_dir):
    _lowerings.compile_kept(_program(), ARGS, "id-1")
    (path,) = kept_dir.iterdir()
    path.write_bytes(b"not a lowering")
    again = _lowerings.compile_kept(_program(), ARGS, "id-1")(*ARGS)
    _same(again, _program()(*ARGS))
    assert path.read_bytes() != b"not a lowering"


def test_without_an_identity_or_a_cache_nothing_is_kept(kept_dir, monkeypatch):
    _lowerings.compile_kept(_program(), ARGS, None)
    assert not kept_dir.exists()
    monkeypatch.setattr(_lowerings, "lowerings_dir", lambda: None)
    _same(_lowerings.compile_kept(_program(), ARGS, "id-1")(*ARGS), _program()(*ARGS))
    assert not kept_dir.exists()


def test_a_mission_is_named_by_its_text_and_settings_only_with_built_in_dynamics():
    mission = parse_mission(SMALL, "small.yaml")
    one = _lowerings.mission_identity(mission, "optimizer", 1000.0)
    assert one == _lowerings.mission_identity(mission, "optimizer", 1000.0)
    assert one != _lowerings.mission_identity(mission, "optimizer", 100.0)
    edited = parse_mission(SMALL.replace("horizon:", "# edited\nhorizon:", 1), "small.yaml")
    assert _lowerings.mission_identity(edited, "optimizer", 1000.0) not in (None, one)
    from dataclasses import replace

    assert _lowerings.mission_identity(replace(mission, text=""), "optimizer") is None

    def plugin_step(params, dt):  # a dynamics model from outside the package
        raise NotImplementedError

    plugin_step.__module__ = "someone_elses.dynamics"
    foreign = replace(mission, model=replace(mission.model, discretize=plugin_step))
    assert _lowerings.mission_identity(foreign, "optimizer") is None


def test_the_source_digest_names_the_package_source():
    digest = _lowerings.source_digest()
    assert len(digest) == 64 and digest == _lowerings.source_digest()


def test_kept_once_compiles_once_per_signature_and_keeps_the_lowering(kept_dir):
    calls: list[int] = []

    def f(x):
        calls.append(0)  # runs while tracing only
        return jnp.cumsum(x) * 2

    program = _lowerings.KeptOnce(f, "once")
    np.testing.assert_array_equal(program(jnp.arange(3.0)), [0.0, 2.0, 6.0])
    np.testing.assert_array_equal(program(jnp.arange(3.0) + 1), [2.0, 6.0, 12.0])
    assert len(calls) == 1 and len(list(kept_dir.iterdir())) == 1
    np.testing.assert_array_equal(program(jnp.arange(4.0)), [0.0, 2.0, 6.0, 12.0])
    assert len(calls) == 2 and len(list(kept_dir.iterdir())) == 2
    # a new process (a new KeptOnce) finds both lowerings and traces nothing
    again = _lowerings.KeptOnce(f, "once")
    np.testing.assert_array_equal(again(jnp.arange(4.0)), [0.0, 2.0, 6.0, 12.0])
    assert len(calls) == 2


def test_kept_once_compiles_with_the_options_it_is_given(kept_dir):
    from stlcg_cli.jaxsetup import ONCE_OPTIONS, report_options

    def f(x):
        return jnp.exp(x) - 1

    plain = _lowerings.KeptOnce(f, "opts")(jnp.arange(3.0))
    other = _lowerings.KeptOnce(f, "opts", report_options())(jnp.arange(3.0))
    np.testing.assert_allclose(np.asarray(other), np.asarray(plain), rtol=1e-14)
    # the options reach XLA (and name the kept lowering: two files, one per option set)
    assert len(list(kept_dir.iterdir())) == (1 if report_options() == ONCE_OPTIONS else 2)
    with pytest.raises(Exception, match="xla_cpu_no_such_option"):
        _lowerings.KeptOnce(f, "opts", {"xla_cpu_no_such_option": True})(jnp.arange(3.0))


def _header_and_payload(path):
    data = path.read_bytes()
    head = len(_lowerings._MAGIC) + 32
    return data[:head], data[head:]


def _is_checked(path) -> bool:
    """The file holds a lowering with a correct checksum (the bytes of a new export may
    differ from an older one's)."""
    import hashlib

    head, payload = _header_and_payload(path)
    return head == _lowerings._MAGIC + hashlib.sha256(payload).digest() and len(payload) > 100


@pytest.mark.parametrize("where", ["payload", "checksum", "magic", "truncated", "empty"])
def test_a_kept_file_that_fails_its_checksum_is_dropped_and_kept_again(kept_dir, where):
    direct = _program()(*ARGS)
    _lowerings.compile_kept(_program(), ARGS, "id-1")
    (path,) = kept_dir.iterdir()
    good = path.read_bytes()
    head, payload = _header_and_payload(path)
    data = bytearray(good)
    if where == "payload":  # one flipped byte: the file still parses as a flatbuffer
        data[len(head) + len(payload) // 2] ^= 0x01
    elif where == "checksum":
        data[len(head) - 1] ^= 0x01
    elif where == "magic":
        data[0] ^= 0x01
    elif where == "truncated":
        data = data[: len(data) // 2]
    else:
        data = bytearray()
    path.write_bytes(bytes(data))
    _same(_lowerings.compile_kept(_program(), ARGS, "id-1")(*ARGS), direct)
    assert path.read_bytes() != bytes(data) and _is_checked(path)  # kept again, whole
    del good


def test_a_checked_lowering_that_does_not_compile_is_dropped(kept_dir, monkeypatch):
    """A file whose checksum holds but whose program fails to lower (here: a program for
    other shapes put under this key) is a miss, never an error."""
    _lowerings.compile_kept(_program(), ARGS, "id-1")
    (path,) = kept_dir.iterdir()
    other = export.export(_program())({"a": jnp.arange(4.0), "b": ARGS[0]["b"]},
                                       jnp.ones(4)).serialize()
    path.write_bytes(_lowerings._MAGIC + __import__("hashlib").sha256(other).digest() + other)
    _same(_lowerings.compile_kept(_program(), ARGS, "id-1")(*ARGS), _program()(*ARGS))
    assert _header_and_payload(path)[1] != other and _is_checked(path)  # this program's


def test_damaged_cache_entries_of_a_cli_process_heal_in_one_run(tmp_path):
    """A real process, as the CLI runs: every JAX cache entry truncated (a run killed while
    JAX wrote it) and one byte flipped in every kept lowering. The next run gives the same
    answer without a warning and rewrites the entries; the run after it reads them."""
    import os
    import subprocess
    import sys

    from tests.helpers import CERTIFY_MISSION

    mission = tmp_path / "m.yaml"
    mission.write_text(CERTIFY_MISSION)
    cache = tmp_path / "cache"
    env = {**os.environ, "STLPLAN_CACHE_DIR": str(cache)}
    env.pop("STLPLAN_NO_CACHE", None)
    command = [sys.executable, "-c", "from stlcg_cli.cli.app import main; main()",
               "simulate", str(mission), "--json"]

    def run():
        proc = subprocess.run(command, capture_output=True, text=True, env=env, timeout=300)
        assert proc.returncode in (0, 1), proc.stderr
        return proc

    first = run()
    entries = sorted(cache.glob("*-cache"))
    kept = sorted((cache / "lowerings").iterdir())
    assert entries and kept
    whole = {p: p.read_bytes() for p in [*entries, *kept]}
    for path in entries:
        path.write_bytes(whole[path][: len(whole[path]) // 2])
    for path in kept:
        data = bytearray(whole[path])
        data[len(data) // 2] ^= 0xFF
        path.write_bytes(bytes(data))
    second = run()
    assert second.stdout == first.stdout
    assert "Error reading persistent compilation cache" not in second.stderr, second.stderr
    assert "deserialize" not in second.stderr
    for path in entries:  # rewritten whole (an executable's bytes may differ between runs)
        assert path.exists() and path.stat().st_size >= len(whole[path]) // 2 + 1
    assert all(_is_checked(p) for p in kept)
    third = run()
    assert third.stdout == first.stdout and "Error reading" not in third.stderr
