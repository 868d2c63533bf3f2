"""The code fingerprint covers the plug-ins a mission uses, wherever their files lie."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import pytest
from conftest import PLUGIN

from missionkit import provenance
from missionkit.behaviors import registry


@pytest.mark.parametrize(
    "module",
    [
        "mk_ns_corp.spin",  # a module right in a namespace package (no __init__.py)
        "mk_ns_corp.tools.spin",  # a regular package below a namespace package
    ],
)
def test_a_plugin_below_a_namespace_package_is_fingerprinted(
    module: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A namespace package has no ``__file__``: the plug-in's own files are read below it,
    and only they (another distribution's share of the namespace is not the plug-in)."""
    file = tmp_path.joinpath(*module.split(".")).with_suffix(".py")
    file.parent.mkdir(parents=True)
    if module.count(".") == 2:
        (file.parent / "__init__.py").write_text("")
    file.write_text(PLUGIN.replace("RATE", "0.3"))
    other = tmp_path / "mk_ns_corp" / "unrelated.py"
    other.write_text("X = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    names = [module.rsplit(".", depth)[0] for depth in range(module.count("."), -1, -1)]
    for name in names:
        monkeypatch.delitem(sys.modules, name, raising=False)

    def fingerprint() -> str:
        for name in names:
            sys.modules.pop(name, None)
        importlib.invalidate_caches()
        registry.register("spin", importlib.import_module(module).Spin)
        provenance._fingerprint.cache_clear()
        try:
            return provenance.code_sha256(["spin"])
        finally:
            registry.unregister("spin")
            provenance._fingerprint.cache_clear()

    assert importlib.import_module("mk_ns_corp").__file__ is None  # a namespace package
    first = fingerprint()
    assert first != provenance.code_sha256()  # the plug-in is in it
    other.write_text("X = 2\n")
    assert fingerprint() == first
    file.write_text(PLUGIN.replace("RATE", "0.5"))
    assert fingerprint() != first
    for name in names:
        sys.modules.pop(name, None)
