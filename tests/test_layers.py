"""touchlab's modules form layers with no import cycle: each imports only its own layer and those below.

The import graph is read from the source with ``ast`` (every import, also inside functions; those under
``if TYPE_CHECKING:`` are skipped), so a cycle cannot hide behind a function-level import. The same
layer list is drawn in docs/design.md (Layers). A fresh interpreter imports every module leaves first,
so a module that needs another it does not import fails here.
"""
from __future__ import annotations

import ast
import functools
import json
import os
import re
import subprocess
import sys
from fnmatch import fnmatch
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "src"
PACKAGE = "touchlab"

# Bottom to top. ``pkg.*`` is the package and everything in it.
LAYERS: list[tuple[str, list[str]]] = [
    ("base", ["touchlab", "touchlab.errors", "touchlab.validate", "touchlab.pose", "touchlab.contour",
              "touchlab.heightmap", "touchlab.files", "touchlab.step_cache", "touchlab.interrupts",
              "touchlab.render_backend", "touchlab.device", "touchlab.parallel", "touchlab.config_dirs",
              "touchlab.resolvers", "touchlab.hydra_internal", "touchlab.convention",
              "touchlab.image_motion", "touchlab.pose3d", "touchlab.stop_rules"]),
    ("kinds", ["touchlab.plugins", "touchlab.task", "touchlab.schema"]),
    ("parts", ["touchlab.object.*", "touchlab.world", "touchlab.sensor.*", "touchlab.robot.*", "touchlab.motion.*",
               "touchlab.perception.*", "touchlab.policy.*", "touchlab.filters", "touchlab.model.*",
               "touchlab.dataset", "touchlab.dataset_union", "touchlab.torch_dataset", "touchlab.importers.*",
               "touchlab.translation", "touchlab.translation.base", "touchlab.translation.unet",
               "touchlab.translation.store", "touchlab.translation.distance", "touchlab.translation.translated"]),
    ("services", ["touchlab.rig", "touchlab.follow", "touchlab.follow_plugins", "touchlab.training",
                  "touchlab.tracking", "touchlab.calibration", "touchlab.pin_images", "touchlab.plots",
                  "touchlab.report", "touchlab.translation.paired", "touchlab.translation.training",
                  "touchlab.follow3d", "touchlab.plots3d", "touchlab.reading_calibration"]),
    ("configuration", ["touchlab.config", "touchlab.launch", "touchlab.sweep"]),
    ("environments", ["touchlab.envs.*"]),
    ("jobs", ["touchlab.jobs.*"]),
    ("cli", ["touchlab.cli"]),
]


@functools.lru_cache(maxsize=None)
def modules() -> dict[str, Path]:
    """Every module of the package by dotted name (a package by its own name)."""
    found = {}
    for path in sorted((SRC / PACKAGE).rglob("*.py")):
        name = ".".join(path.relative_to(SRC).with_suffix("").parts)
        found[name.removesuffix(".__init__")] = path
    return found


def imports(name: str, path: Path, known: dict[str, Path]) -> list[tuple[str, int]]:
    """(imported module of the package, line) for every import in ``path`` outside ``if TYPE_CHECKING:``."""
    tree = ast.parse(path.read_text(), str(path))
    guarded = [node for node in ast.walk(tree) if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)]
    skipped = {id(node) for top in guarded for node in ast.walk(top)}
    here = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    found = []
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = ".".join(here[:len(here) - node.level + 1]) if node.level else ""
            module = ".".join(p for p in (base, node.module) if p)
            targets = [module] + [f"{module}.{alias.name}" for alias in node.names]
        else:
            continue
        for target in targets:
            while target and target not in known:
                target = target.rpartition(".")[0]
            if target and target not in (name, PACKAGE):
                found.append((target, node.lineno))
    return sorted(set(found), key=lambda t: (t[1], t[0]))


@functools.lru_cache(maxsize=None)
def graph() -> dict[str, list[tuple[str, int]]]:
    known = modules()
    return {name: imports(name, path, known) for name, path in known.items()}


def layer_of(name: str) -> int | None:
    for index, (_, patterns) in enumerate(LAYERS):
        if any(name == p or (p.endswith(".*") and (name == p[:-2] or fnmatch(name, p))) for p in patterns):
            return index
    return None


def where(name: str, line: int) -> str:
    return f"{modules()[name].relative_to(REPO)}:{line}"


def find_cycle(edges: dict[str, list[tuple[str, int]]]) -> list[tuple[str, str, int]]:
    """One import cycle as its edges (module, imported module, line), or [] when there is none."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[tuple[str, str, int]] = []

    def visit(module: str) -> list[tuple[str, str, int]]:
        state[module] = 1
        for target, line in edges[module]:
            path.append((module, target, line))
            if state.get(target) == 1:
                start = next(i for i, (source, _, _) in enumerate(path) if source == target)
                return path[start:]
            if target not in state:
                cycle = visit(target)
                if cycle:
                    return cycle
            path.pop()
        state[module] = 2
        return []

    for module in edges:
        if module not in state:
            cycle = visit(module)
            if cycle:
                return cycle
    return []


def leaves_first(edges: dict[str, list[tuple[str, int]]]) -> list[str]:
    """Every module after all the modules it imports."""
    order: list[str] = []
    seen: set[str] = set()

    def visit(module: str) -> None:
        seen.add(module)
        for target, _ in edges[module]:
            if target not in seen:
                visit(target)
        order.append(module)

    for module in sorted(edges):
        if module not in seen:
            visit(module)
    return order


def test_every_module_is_in_one_layer():
    placed = {name: [layer for layer, patterns in LAYERS
                     if any(name == p or (p.endswith(".*") and (name == p[:-2] or fnmatch(name, p))) for p in patterns)]
              for name in modules()}
    unplaced = sorted(name for name, layers in placed.items() if not layers)
    doubled = sorted(f"{name} ({', '.join(layers)})" for name, layers in placed.items() if len(layers) > 1)
    assert not unplaced, f"modules in no layer of tests/test_layers.py LAYERS (add each to one): {unplaced}"
    assert not doubled, f"modules in several layers: {doubled}"


def test_the_import_graph_has_no_cycle():
    cycle = find_cycle(graph())
    assert not cycle, "import cycle: " + " -> ".join(
        f"{source} ({where(source, line)} imports {target})" for source, target, line in cycle)


def test_no_module_imports_a_higher_layer():
    names = [name for name, _ in LAYERS]
    upward = [f"{where(source, line)}: {source} ({names[layer_of(source)]}) imports {target} "
              f"({names[layer_of(target)]})"
              for source, targets in graph().items() for target, line in targets
              if None not in (layer_of(source), layer_of(target)) and layer_of(target) > layer_of(source)]
    assert not upward, "imports of a higher layer (layers: " + " < ".join(names) + "):\n" + "\n".join(upward)


def test_the_library_never_imports_the_jobs():
    jobs = [index for index, (name, _) in enumerate(LAYERS) if name == "jobs"][0]
    assert all(layer_of(name) >= jobs for name in modules() if name.startswith("touchlab.jobs"))
    assert [name for name, _ in LAYERS[jobs + 1:]] == ["cli"]  # only the command sits above the jobs


def test_design_doc_draws_the_same_layers():
    text = (REPO / "docs" / "design.md").read_text()
    block = re.search(r"## Layers\n.*?```\n(.*?)```", text, re.S)
    assert block, "docs/design.md lacks its '## Layers' section with the layer list in a ``` block"
    drawn: dict[str, list[str]] = {}
    name = None
    for line in block.group(1).splitlines():
        if not line.strip():
            continue
        if not line.startswith(" "):
            name, _, line = line.partition(" ")
            drawn[name] = []
        drawn[name] += [m.strip() for m in line.split(",") if m.strip()]
    expected = {layer: patterns for layer, patterns in reversed(LAYERS)}
    assert list(drawn) == list(expected) and drawn == expected, (
        "docs/design.md's layer list (top first) differs from tests/test_layers.py LAYERS:\n"
        + "\n".join(f"{layer} {', '.join(patterns)}" for layer, patterns in expected.items()))


IMPORT_IN_ORDER = """
import importlib, json, sys
order, allowed = json.loads(sys.argv[1]), json.loads(sys.argv[2])
for module in order:
    before = {m for m in sys.modules if m.split(".")[0] == "touchlab"}
    importlib.import_module(module)
    extra = sorted({m for m in sys.modules if m.split(".")[0] == "touchlab"} - before - set(allowed[module]))
    if extra:
        sys.exit(f"importing {module} also imported {extra}, which it does not import itself")
importlib.import_module("hydra_plugins.touchlab_sweeper.touchlab_sweeper")
print(len(order), "modules imported")
"""


def test_every_module_imports_leaves_first_in_a_fresh_interpreter(tmp_path):
    """Each module imports with only what it imports loaded before it, and loads nothing else (its
    packages' ``__init__`` and what those import aside)."""
    edges = graph()
    order = leaves_first(edges)

    def reach(module: str, seen: set[str]) -> set[str]:
        parts = module.split(".")
        for step in [t for t, _ in edges[module]] + [".".join(parts[:k]) for k in range(1, len(parts))]:
            if step not in seen:
                seen.add(step)
                reach(step, seen)
        return seen

    allowed = {module: sorted(reach(module, {module})) for module in order}
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    done = subprocess.run([sys.executable, "-c", IMPORT_IN_ORDER, json.dumps(order), json.dumps(allowed)],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-4000:]
    assert f"{len(order)} modules imported" in done.stdout
