"""The dynamics registry: built-ins, 'did you mean', and lazily loaded entry-point plugins."""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import sys
import types
import warnings
from types import SimpleNamespace

import jax.numpy as jnp
import numpy as np
import pytest

import stlcg_cli
from stlcg_cli.dynamics import all_models, get_model, model_ids
from stlcg_cli.dynamics import registry as reg
from stlcg_cli.dynamics.base import Model
from stlcg_cli.dynamics.registry import ENTRY_POINT_GROUP, PluginWarning

BUILTIN_IDS = [
    "cw-satellite",
    "dubins",
    "double-integrator-2d",
    "double-integrator-3d",
    "single-integrator",
]

GOOD_MODULE = "stlplan_test_fake_plugin_good"
BROKEN_MODULE = "stlplan_test_fake_plugin_broken"
EXITING_MODULE = "stlplan_test_fake_plugin_exits"
GOOD_ID = "fake-integrator-1d"


# ---------------------------------------------------------------------------- built-ins


def test_entry_point_group_name():
    assert ENTRY_POINT_GROUP == "stlplan.dynamics"


@pytest.mark.parametrize("model_id", BUILTIN_IDS)
def test_get_builtin(model_id):
    model = get_model(model_id)
    assert isinstance(model, Model)
    assert model.id == model_id
    assert model_id in model_ids()


def test_builtins_listed_first_and_all_load():
    ids = model_ids()
    assert ids[: len(reg.BUILTINS)] == list(reg.BUILTINS)
    assert set(BUILTIN_IDS) <= set(ids)
    loaded = [m.id for m in all_models()]
    assert loaded[: len(reg.BUILTINS)] == list(reg.BUILTINS)


def test_unknown_model_did_you_mean():
    with pytest.raises(stlcg_cli.SpecError) as info:
        get_model("cw-satelite")
    msg = str(info.value)
    assert "did you mean" in msg
    assert "'cw-satellite'" in msg
    assert "cw-satelite" in msg


def test_unknown_model_without_close_match_lists_known():
    with pytest.raises(stlcg_cli.SpecError) as info:
        get_model("zzzz")
    msg = str(info.value)
    assert "did you mean" not in msg
    for mid in BUILTIN_IDS:
        assert mid in msg


# ------------------------------------------------------------------------- fake plugins


def _make_good_model() -> Model:
    def linear(params, dt):
        one = jnp.ones((1, 1))
        return one, dt * one / params["gain"], dt * one

    def discretize(params, dt):
        A, B, E = linear(params, dt)
        return lambda x, u, w: A @ x + B @ u + E @ w

    return Model(
        id=GOOD_ID,
        summary="1-D single integrator with an input gain (test plugin)",
        states=("p",),
        inputs=("v",),
        disturbances=("w",),
        params={"gain": 2.0},
        discretize=discretize,
        linear=linear,
    )


class _FakePluginFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Provides the fake plugin modules on demand and records when they are imported."""

    def __init__(self) -> None:
        self.imported: list[str] = []

    def find_spec(self, fullname, path=None, target=None):
        if fullname in (GOOD_MODULE, BROKEN_MODULE, EXITING_MODULE):
            return importlib.machinery.ModuleSpec(fullname, self)
        return None

    def create_module(self, spec):
        return types.ModuleType(spec.name)

    def exec_module(self, module):
        self.imported.append(module.__name__)
        if module.__name__ == BROKEN_MODULE:
            raise ImportError("No module named 'some_missing_dependency'")
        if module.__name__ == EXITING_MODULE:
            sys.exit(0)
        module.MODEL = _make_good_model()
        module.NOT_A_MODEL = 42
        module.make_model = _make_good_model


@pytest.fixture
def finder(monkeypatch):
    for name in (GOOD_MODULE, BROKEN_MODULE, EXITING_MODULE):
        sys.modules.pop(name, None)
    f = _FakePluginFinder()
    monkeypatch.setattr(sys, "meta_path", [f, *sys.meta_path])
    yield f
    for name in (GOOD_MODULE, BROKEN_MODULE, EXITING_MODULE):
        sys.modules.pop(name, None)


def _install(monkeypatch, *pairs: tuple[str, str]):
    """Make the registry see entry points (name, "module:attr") in group stlplan.dynamics."""
    eps = [SimpleNamespace(name=n, value=v, group=ENTRY_POINT_GROUP) for n, v in pairs]
    calls = []

    def fake_entry_points(**kwargs):
        calls.append(kwargs)
        if kwargs.get("group") == ENTRY_POINT_GROUP:
            return list(eps)
        return []

    monkeypatch.setattr(reg, "entry_points", fake_entry_points)
    return calls


def test_good_plugin_is_listed_without_import_and_loads_on_demand(monkeypatch, finder):
    calls = _install(monkeypatch, (GOOD_ID, f"{GOOD_MODULE}:MODEL"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ids = model_ids()
    assert calls and all(c.get("group") == ENTRY_POINT_GROUP for c in calls)
    assert ids == [*reg.BUILTINS, GOOD_ID]
    assert finder.imported == [], "model_ids() imported the plugin"
    assert GOOD_MODULE not in sys.modules

    # Asking for a built-in does not import plugins either.
    get_model("dubins")
    assert finder.imported == []

    model = get_model(GOOD_ID)
    assert finder.imported == [GOOD_MODULE]
    assert isinstance(model, Model) and model.id == GOOD_ID
    out = model.step(
        jnp.array([1.0]), jnp.array([0.5]), jnp.array([0.1]), {"gain": jnp.asarray(2.0)}, 0.2
    )
    np.testing.assert_allclose(np.asarray(out), [1.0 + 0.2 * 0.5 / 2.0 + 0.2 * 0.1])


def test_good_plugin_in_all_models(monkeypatch, finder):
    _install(monkeypatch, (GOOD_ID, f"{GOOD_MODULE}:MODEL"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        models = all_models()
    ids = [m.id for m in models]
    assert ids[: len(reg.BUILTINS)] == list(reg.BUILTINS)
    assert GOOD_ID in ids
    assert finder.imported == [GOOD_MODULE]


def test_plugin_factory_callable_is_called(monkeypatch, finder):
    _install(monkeypatch, (GOOD_ID, f"{GOOD_MODULE}:make_model"))
    assert get_model(GOOD_ID).id == GOOD_ID


def test_plugin_near_miss_suggests_plugin(monkeypatch, finder):
    _install(monkeypatch, (GOOD_ID, f"{GOOD_MODULE}:MODEL"))
    with pytest.raises(stlcg_cli.SpecError, match="did you mean 'fake-integrator-1d'"):
        get_model("fake-integrater-1d")
    assert finder.imported == []


def test_broken_plugin_warns_in_all_models_and_builtins_survive(monkeypatch, finder):
    _install(
        monkeypatch, ("broken-model", f"{BROKEN_MODULE}:MODEL"), (GOOD_ID, f"{GOOD_MODULE}:MODEL")
    )
    with pytest.warns(PluginWarning, match="broken-model") as record:
        models = all_models()
    assert any("failed to load" in str(r.message) for r in record)
    ids = [m.id for m in models]
    assert ids[: len(reg.BUILTINS)] == list(reg.BUILTINS)
    assert "broken-model" not in ids
    assert GOOD_ID in ids  # one broken plugin does not take the others down
    # listing ids never imports, so the broken plugin is listed without a warning
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert "broken-model" in model_ids()


def test_broken_plugin_get_model_raises_spec_error(monkeypatch, finder):
    _install(monkeypatch, ("broken-model", f"{BROKEN_MODULE}:MODEL"))
    with pytest.raises(stlcg_cli.SpecError) as info:
        get_model("broken-model")
    msg = str(info.value)
    assert "broken-model" in msg
    assert "plugin" in msg
    assert BROKEN_MODULE in msg
    assert "some_missing_dependency" in msg
    # built-ins still work
    assert get_model("cw-satellite").id == "cw-satellite"


def test_missing_plugin_module_raises_spec_error(monkeypatch, finder):
    _install(monkeypatch, ("ghost", "stlplan_test_no_such_module_anywhere:MODEL"))
    with pytest.raises(stlcg_cli.SpecError, match="ghost"):
        get_model("ghost")
    with pytest.warns(PluginWarning, match="ghost"):
        assert [m.id for m in all_models()] == list(reg.BUILTINS)


@pytest.mark.parametrize(
    ("target", "needle"),
    [
        (f"{GOOD_MODULE}:NOT_A_MODEL", "not a stlplan Model"),
        (f"{GOOD_MODULE}:MODEL", "registered as"),  # registered under another id
        (f"{GOOD_MODULE}:NO_SUCH_ATTRIBUTE", "NO_SUCH_ATTRIBUTE"),
    ],
)
def test_bad_plugin_object_raises_spec_error(monkeypatch, finder, target, needle):
    _install(monkeypatch, ("wrong-thing", target))
    with pytest.raises(stlcg_cli.SpecError, match="wrong-thing") as info:
        get_model("wrong-thing")
    assert needle in str(info.value)
    with pytest.warns(PluginWarning, match="wrong-thing"):
        assert [m.id for m in all_models()] == list(reg.BUILTINS)


def test_plugin_shadowing_builtin_warns(monkeypatch, finder):
    _install(monkeypatch, ("dubins", f"{GOOD_MODULE}:MODEL"))
    with pytest.warns(PluginWarning, match="dubins.*shadowed"):
        ids = model_ids()
    assert ids.count("dubins") == 1
    with pytest.warns(PluginWarning, match="shadowed"):
        models = all_models()
    assert [m.id for m in models] == list(reg.BUILTINS)
    model = get_model("dubins")
    assert model is get_model("dubins")
    assert model.id == "dubins" and model.states == ("x", "y", "heading")
    assert finder.imported == []  # the shadowing plugin is never imported


def test_entry_points_failure_warns_and_keeps_builtins(monkeypatch):
    def broken_entry_points(**kwargs):
        raise RuntimeError("corrupt metadata")

    monkeypatch.setattr(reg, "entry_points", broken_entry_points)
    with pytest.warns(PluginWarning, match="corrupt metadata"):
        assert model_ids() == list(reg.BUILTINS)
    with pytest.warns(PluginWarning):
        assert [m.id for m in all_models()] == list(reg.BUILTINS)
    assert get_model("single-integrator").id == "single-integrator"


def test_plugin_calling_sys_exit_is_a_failed_plugin_not_an_exit(monkeypatch, finder):
    """A plugin that calls sys.exit(0) on import must not end the process (nor fake exit 0)."""
    _install(monkeypatch, ("exiting", f"{EXITING_MODULE}:MODEL"), (GOOD_ID, f"{GOOD_MODULE}:MODEL"))
    with pytest.warns(PluginWarning, match=r"exiting.*sys.exit\(0\)"):
        ids = [m.id for m in all_models()]
    assert GOOD_ID in ids and "exiting" not in ids
    with pytest.raises(stlcg_cli.SpecError, match=r"sys.exit\(0\)"):
        get_model("exiting")
