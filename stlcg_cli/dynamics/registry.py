"""The registry of dynamics models: built-ins plus third-party entry points, loaded lazily.

Third-party packages register models under the entry-point group ``stlplan.dynamics``; each
entry point names a :class:`~stlcg_cli.dynamics.base.Model` object (``"pkg.mod:MODEL"``). They
are imported only when a mission names them or ``stlplan models`` lists everything; a plugin
that fails to load is reported as a warning and never breaks anything else.
"""

from __future__ import annotations

import importlib
import warnings
from dataclasses import dataclass
from importlib.metadata import entry_points

from ..errors import SpecError, did_you_mean
from .base import Model

ENTRY_POINT_GROUP = "stlplan.dynamics"


@dataclass(frozen=True)
class ModelEntry:
    """A registered model: its id and where to import it from (``"module:attribute"``)."""

    id: str
    target: str


BUILTINS: dict[str, ModelEntry] = {
    e.id: e
    for e in (
        ModelEntry("cw-satellite", "stlcg_cli.dynamics.linear:CW_SATELLITE"),
        ModelEntry("dubins", "stlcg_cli.dynamics.dubins:DUBINS"),
        ModelEntry("double-integrator-2d", "stlcg_cli.dynamics.linear:DOUBLE_INTEGRATOR_2D"),
        ModelEntry("double-integrator-3d", "stlcg_cli.dynamics.linear:DOUBLE_INTEGRATOR_3D"),
        ModelEntry("single-integrator", "stlcg_cli.dynamics.linear:SINGLE_INTEGRATOR"),
    )
}


class PluginWarning(UserWarning):
    """A third-party dynamics plugin could not be loaded."""


def _plugin_entries() -> dict[str, ModelEntry]:
    found: dict[str, ModelEntry] = {}
    try:
        eps = entry_points(group=ENTRY_POINT_GROUP)
    except Exception as err:  # a broken environment must not break the tool
        warnings.warn(f"could not list {ENTRY_POINT_GROUP} plugins: {err}", PluginWarning,
                      stacklevel=2)
        return found
    for ep in eps:
        if ep.name in BUILTINS:
            warnings.warn(f"plugin model '{ep.name}' ({ep.value}) is shadowed by the built-in",
                          PluginWarning, stacklevel=2)
            continue
        found[ep.name] = ModelEntry(ep.name, ep.value)
    return found


def model_ids() -> list[str]:
    """Every registered model id: built-ins first, then plugins (not imported)."""
    return [*BUILTINS, *(i for i in _plugin_entries() if i not in BUILTINS)]


class PluginExitError(Exception):
    """A plugin called ``sys.exit`` (or raised SystemExit) while being imported."""


def _load(entry: ModelEntry) -> Model:
    module_name, _, attribute = entry.target.partition(":")
    try:
        module = importlib.import_module(module_name)
    except SystemExit as err:  # a plugin must not end the process (or fake its exit code)
        raise PluginExitError(f"it called sys.exit({err.code!r}) on import") from None
    model = getattr(module, attribute) if attribute else module
    if callable(model) and not isinstance(model, Model):
        model = model()
    if not isinstance(model, Model):
        raise TypeError(f"{entry.target} is a {type(model).__name__}, not a stlplan Model")
    if model.id != entry.id:
        raise TypeError(f"{entry.target} has id '{model.id}' but is registered as '{entry.id}'")
    return model


def get_model(model_id: str) -> Model:
    """The model registered under ``model_id``; SpecError with 'did you mean' if unknown."""
    if model_id in BUILTINS:
        return _load(BUILTINS[model_id])
    plugins = _plugin_entries()
    if model_id in plugins:
        try:
            return _load(plugins[model_id])
        except Exception as err:
            raise SpecError(
                f"dynamics plugin '{model_id}' ({plugins[model_id].target}) failed to load: "
                f"{type(err).__name__}: {err}"
            ) from None
    known = [*BUILTINS, *plugins]
    raise SpecError(
        f"unknown dynamics model '{model_id}'{did_you_mean(model_id, known)}; "
        f"known models: {', '.join(known)}"
    )


def all_models() -> list[Model]:
    """Every model that loads; plugins that fail are skipped with a PluginWarning."""
    out = [_load(e) for e in BUILTINS.values()]
    for entry in _plugin_entries().values():
        try:
            out.append(_load(entry))
        except Exception as err:
            warnings.warn(f"dynamics plugin '{entry.id}' ({entry.target}) failed to load: "
                          f"{type(err).__name__}: {err}", PluginWarning, stacklevel=2)
    return out
