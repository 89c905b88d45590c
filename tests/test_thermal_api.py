"""Policing the thermal package's public API: documented parameters, runnable examples."""

import importlib
import inspect

import pytest

MODULES = ["jitterlab.thermal", "jitterlab.thermal.network", "jitterlab.thermal.bistem",
           "jitterlab.thermal.viewfactors", "jitterlab.thermal.materials", "jitterlab.thermal.metrics",
           "jitterlab.thermal.figures"]
NO_EXAMPLE = {"write_figures"}  # plots: exercised once by the CLI --out test instead


def _public_functions():
    for modname in MODULES:
        mod = importlib.import_module(modname)
        for name in mod.__all__:
            obj = getattr(mod, name)
            if inspect.isfunction(obj):
                yield f"{modname}.{name}", obj


@pytest.mark.parametrize("qualname, fn", list(_public_functions()))
def test_public_function_documents_every_parameter_and_has_an_example(qualname, fn):
    doc = inspect.getdoc(fn) or ""
    missing = [p for p in inspect.signature(fn).parameters if p not in doc]
    assert not missing, f"{qualname}: parameters not documented: {missing}"
    if fn.__name__ not in NO_EXAMPLE:
        assert "Examples" in doc and ">>>" in doc, f"{qualname}: no runnable Examples section"


def test_config_fields_are_documented():
    import dataclasses

    from jitterlab.thermal import config

    for cls in (config.ThermalConfig, config.SleeveConfig, config.SurfaceConfig, config.ContactConfig,
                config.ShieldConfig, config.SolverConfig):
        for f in dataclasses.fields(cls):
            assert f.metadata.get("doc"), f"{cls.__name__}.{f.name} has no doc"
            if f.metadata.get("estimate"):
                assert f.metadata.get("source", "").startswith("EST"), f"{cls.__name__}.{f.name}: EST without reasoning"
