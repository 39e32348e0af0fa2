"""The import graph: the layers hold (import-linter) and no modules import each other in a circle."""
from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import grimp
import networkx as nx

REPO = Path(__file__).resolve().parents[1]
ROOTS = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["importlinter"]["root_packages"]
# lcm-gen's output: each type module imports its package to reach nested types at run time
# (tests/test_lcmtypes.py checks the files are exactly what lcm-gen makes), so its package
# and its modules reach each other by construction. Nothing of ours is in it.
GENERATED = ("lcmtypes",)


def _import_graph() -> nx.DiGraph:
    graph = grimp.build_graph(*ROOTS, cache_dir=None)
    out = nx.DiGraph()
    for module in graph.modules:
        if module.split(".")[0] in GENERATED:
            continue
        out.add_node(module)
        for imported in graph.find_modules_directly_imported_by(module):
            if imported.split(".")[0] not in GENERATED:
                out.add_edge(module, imported)
    return out


def circles(graph: nx.DiGraph) -> list[list[str]]:
    """Every set of modules that reach each other through imports (TYPE_CHECKING ones included)."""
    return sorted(sorted(c) for c in nx.strongly_connected_components(graph) if len(c) > 1)


def test_no_module_imports_itself_through_others():
    found = circles(_import_graph())
    assert not found, "import circles: " + "; ".join(" <-> ".join(c) for c in found)


def test_the_check_sees_a_circle():
    graph = nx.DiGraph([("services.arm.service", "services.arm.tuck"), ("services.arm.tuck", "services.arm.service")])
    assert circles(graph) == [["services.arm.service", "services.arm.tuck"]]


def test_nothing_outside_the_simulator_reaches_into_it():
    graph = grimp.build_graph(*ROOTS, cache_dir=None)
    importers = {m for m in graph.find_downstream_modules("sim_bridge", as_package=True)}
    outside = sorted(m for m in importers if m.split(".")[0] not in ("sim_bridge", "benchmarks"))
    assert not outside, f"modules outside sim_bridge and benchmarks import it: {outside}"


def test_lint_imports_keeps_every_contract():
    done = subprocess.run([str(Path(sys.executable).with_name("lint-imports")), "--no-cache"], cwd=REPO,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]
    assert "0 broken" in done.stdout
