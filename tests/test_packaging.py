"""The package declares what it imports, and the fast subset of the tests leaves the slow ones out."""

import ast
import re
import subprocess
import sys
import tomllib
from importlib.metadata import packages_distributions

import pytest

from quadlearn.provenance import ROOT


def declared_distributions() -> set[str]:
    """Return the distributions pyproject.toml names, in its dependencies and its extras (lower case)."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    names = project["dependencies"] + [name for extra in project["optional-dependencies"].values() for name in extra]
    return {normal(re.split(r"[<>=\[ ]", name)[0]) for name in names}


def normal(name: str) -> str:
    """Return a distribution's name as the package index compares them."""
    return re.sub(r"[-_.]+", "-", name).lower()


def test_every_third_party_import_of_the_package_is_declared_in_pyproject():
    modules = set()
    for path in (ROOT / "quadlearn").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                modules |= {alias.name.split(".")[0] for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                modules.add(node.module.split(".")[0])
    third_party = modules - set(sys.stdlib_module_names) - {"quadlearn", "__future__"}
    owners = packages_distributions()
    undeclared = {module: owners.get(module) for module in third_party
                  if not {normal(d) for d in owners.get(module, [module])} & declared_distributions()}
    assert not undeclared, f"imported but not declared in pyproject.toml: {undeclared}"


@pytest.mark.slow
def test_the_fast_subset_leaves_out_the_notebooks_the_browser_the_cluster_and_the_committed_stores():
    listed = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-m", "not slow"], cwd=ROOT,
                            capture_output=True, text=True, check=True).stdout
    tests = [line for line in listed.splitlines() if "::" in line]
    assert len(tests) > 100
    for slow in ("test_notebook_runs_under_the_quick_profile", "test_the_page_shows_the_robot", "test_dask_executor",
                 "test_committed_results.py", "read_the_committed_studies_without_simulating"):
        assert not any(slow in test for test in tests), f"{slow} is in the fast subset"


SHARED = {"provenance", "validation"}  # modules every layer may import


def readme_layers() -> list[str]:
    """Return the package's layers in the order README.md's layout table lists them."""
    return re.findall(r"^\| `quadlearn/(\w+)/` \|", (ROOT / "README.md").read_text(), flags=re.MULTILINE)


def imported_parts(source: str) -> set[str]:
    """Return the parts of quadlearn (a subpackage or top-level module; "" for the package itself) that a module's
    source imports, at any depth of the code."""
    parts = set()
    for node in ast.walk(ast.parse(source)):
        names = ([alias.name for alias in node.names] if isinstance(node, ast.Import)
                 else [node.module] if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module else [])
        for name in names:
            if name == "quadlearn" or name.startswith("quadlearn."):
                parts.add(name.split(".")[1] if "." in name else "")
    return parts


def layer_violations(source: str, layer: str, layers: list[str]) -> set[str]:
    """Return what a module of `layer` imports against the layer order: a later layer, a top-level module that is not
    shared, or the package itself."""
    return imported_parts(source) - set(layers[:layers.index(layer) + 1]) - SHARED


def test_each_layer_imports_only_the_layers_above_it_in_the_readme():
    layers = readme_layers()
    packages = {path.parent.name for path in (ROOT / "quadlearn").glob("*/__init__.py")}
    assert sorted(layers) == sorted(packages), "README.md's layout table must list every subpackage once"
    for layer in layers:
        for path in (ROOT / "quadlearn" / layer).rglob("*.py"):
            wrong = layer_violations(path.read_text(), layer, layers)
            assert not wrong, f"{path.relative_to(ROOT)} imports {wrong}, against README.md's layer order {layers}"
    for shared in SHARED:
        assert imported_parts((ROOT / "quadlearn" / f"{shared}.py").read_text()) <= SHARED


def test_an_import_against_the_layer_order_is_found():
    layers = ["simulation", "learning", "studies"]
    assert layer_violations("from quadlearn.studies import STUDIES", "simulation", layers) == {"studies"}
    assert layer_violations("def f():\n    import quadlearn.learning.search\n", "simulation", layers) == {"learning"}
    assert layer_violations("import quadlearn as ql", "learning", layers) == {""}
    assert layer_violations("from quadlearn.simulation import gait\nfrom quadlearn.provenance import ROOT",
                            "learning", layers) == set()
