"""The public surface of ``stlcg_cli``: written once, every name importable, JAX on demand."""

from __future__ import annotations

import subprocess
import sys

import stlcg_cli


def test_every_public_name_resolves():
    for name in stlcg_cli.__all__:
        assert getattr(stlcg_cli, name) is not None, name
    assert "plan" in stlcg_cli.__all__ and "SpecError" in stlcg_cli.__all__
    assert sorted(stlcg_cli.__all__) == stlcg_cli.__all__


def test_lazy_names_come_from_package_faces_not_private_modules():
    lazy, _ = stlcg_cli._surface()
    for name, module in lazy.items():
        assert not any(part.startswith("_") for part in module.split(".")), (name, module)
        imported = getattr(__import__(module, fromlist=[name]), name)
        assert getattr(stlcg_cli, name) is imported


def test_the_surface_is_the_lazy_and_the_plain_imports():
    lazy, public = stlcg_cli._surface()
    plain = {"SpecError", "Verdict", "PlanStatus", "parse_formula", "parse_expression",
             "format_formula", "future_horizon", "past_horizon", "signal_names",
             "smoothing_error_bound", "__version__"}
    assert set(public) == set(lazy) | plain


def test_importing_the_package_and_listing_its_surface_does_not_import_jax():
    code = ("import sys, stlcg_cli; names = stlcg_cli.__all__; "
            "print('jax' in sys.modules, len(names))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    loaded, count = out.stdout.split()
    assert loaded == "False" and int(count) > 40
