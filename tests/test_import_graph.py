"""No import cycle among sb3_fog's modules: the graph of module-level imports, built from the source."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "sb3_fog"


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def module_level_imports(tree: ast.Module) -> list[ast.Import | ast.ImportFrom]:
    """Imports that run when the module is imported (not in functions, not under TYPE_CHECKING)."""
    found: list[ast.Import | ast.ImportFrom] = []

    def visit(body: list[ast.stmt]) -> None:
        for node in body:
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                found.append(node)
            elif isinstance(node, ast.If) and not is_type_checking(node):
                visit(node.body)
                visit(node.orelse)
            elif isinstance(node, ast.Try):
                visit(node.body)
                for handler in node.handlers:
                    visit(handler.body)
                visit(node.orelse)
                visit(node.finalbody)

    visit(tree.body)
    return found


def every_import(tree: ast.Module) -> list[ast.Import | ast.ImportFrom]:
    """Every import of a file, inside functions and under TYPE_CHECKING too: what the layers are judged by."""
    return [node for node in ast.walk(tree) if isinstance(node, (ast.Import, ast.ImportFrom))]


def import_graph(anywhere: bool = False) -> dict[str, set[str]]:
    """Module -> the sb3_fog modules it imports: at import time, or (``anywhere``) anywhere in its file."""
    paths = {module_name(path): path for path in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    imports_of = every_import if anywhere else module_level_imports
    for name, path in paths.items():
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        targets: set[str] = set()
        for node in imports_of(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                candidates = [alias.name for alias in node.names]
            else:
                base = node.module or ""
                if node.level:
                    base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1] + ([base] if base else []))
                # "from a.b import c": the submodule a.b.c if there is one, else the module a.b
                candidates = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in paths else base for alias in node.names]
            targets.update(candidate for candidate in candidates if candidate in paths and candidate != name)
        graph[name] = targets
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for target in sorted(graph[node]):
            if state.get(target) == 1:
                return path[path.index(target) :] + [target]
            if target not in state and (cycle := visit(target)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def test_the_graph_sees_the_package():
    graph = import_graph()
    assert len(graph) > 60 and "sb3_fog.envs.layout" in graph["sb3_fog.envs"]
    assert "sb3_fog.phi" in graph["sb3_fog.metra.metra"] and "sb3_fog.metra.metra" in graph["sb3_fog.fog.fog"]


def test_the_kitchen_and_pixel_envs_share_one_base_and_not_each_other():
    graph = import_graph()
    kitchen = {name for name in graph if name == "sb3_fog.envs.kitchen" or name.startswith("sb3_fog.envs.kitchen.")}
    pixel = {name for name in graph if name == "sb3_fog.envs.pixel" or name.startswith("sb3_fog.envs.pixel.")}
    assert kitchen == {f"sb3_fog.envs.kitchen{part}" for part in ("", ".envs", ".joint_type_fix", ".rendering", ".tasks")}
    assert "sb3_fog.envs.mujoco_env" in graph["sb3_fog.envs.kitchen.envs"] & graph["sb3_fog.envs.pixel.envs"]
    assert graph["sb3_fog.envs.kitchen"] >= kitchen - {"sb3_fog.envs.kitchen"}  # it re-exports every part
    assert not any(graph[name] & pixel for name in kitchen) and not any(graph[name] & kitchen for name in pixel)
    assert not graph["sb3_fog.envs.mujoco_env"] & (kitchen | pixel)


def test_the_cycle_finder_finds_cycles():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_cycle_among_the_modules():
    cycle = find_cycle(import_graph())
    assert cycle is None, " -> ".join(cycle)


# --- the layers (docs/architecture.md): core <- evaluation <- applications; llm beside evaluation -------
#: The packages (and the one module) outside the core, by layer: a module belongs to the layer of the
#: package it lies in; every other module of sb3_fog is the core's.
LAYER_PACKAGES = {
    "sb3_fog.evaluation": "evaluation",
    "sb3_fog.applications": "applications",
    "sb3_fog.experiments": "applications",
    "sb3_fog.judge": "applications",
    "sb3_fog.__main__": "applications",
    "sb3_fog.llm": "llm",
}
#: What each layer may import. The package itself (``sb3_fog``: the public names of every layer) is
#: imported only by applications.
MAY_IMPORT = {
    "core": {"core"},
    "llm": {"core", "llm"},
    "evaluation": {"core", "evaluation"},
    "applications": {"core", "llm", "evaluation", "applications", "package"},
    "package": {"core", "llm", "evaluation", "applications", "package"},
}


def layer_of(module: str) -> str:
    if module == "sb3_fog":
        return "package"
    for package, layer in LAYER_PACKAGES.items():
        if module == package or module.startswith(f"{package}."):
            return layer
    return "core"


def test_every_named_part_exists():
    graph = import_graph()
    for package in LAYER_PACKAGES:
        assert package in graph, package
    # the layer packages hold the modules that were once top-level parts of their layer
    for module in ("rollouts", "metrics", "plotting", "video", "callbacks", "diagnostics", "reevaluation"):
        assert f"sb3_fog.evaluation.{module}" in graph, module
    for module in ("demo", "saved_models", "notebook", "downstream", "cli_errors"):
        assert f"sb3_fog.applications.{module}" in graph, module


def test_the_core_imports_neither_evaluation_applications_nor_llm():
    graph = import_graph(anywhere=True)
    broken = sorted(
        f"{module} ({layer_of(module)}) imports {target} ({layer_of(target)})"
        for module, targets in graph.items()
        for target in targets
        if layer_of(target) not in MAY_IMPORT[layer_of(module)]
    )
    assert not broken, "\n".join(broken)


#: Packages whose modules and subpackages are each a part of their own (the layers' packages);
#: every other top-level package or module of sb3_fog is one part.
SPLIT_PACKAGES = ("evaluation", "applications")


def part_of(module: str) -> str | None:
    """The part of sb3_fog ``module`` belongs to: ``X`` for ``sb3_fog.X...``, ``X.Y`` for
    ``sb3_fog.X.Y...`` where X is a layer's package; None for the package itself."""
    parts = module.split(".")
    if len(parts) == 1:
        return None
    if parts[1] in SPLIT_PACKAGES and len(parts) > 2:
        return ".".join(parts[1:3])
    return parts[1]


def part_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """The graph between sb3_fog's parts (:func:`part_of`: the top-level packages and modules, and
    those inside the layers' packages); the package itself, which re-exports every part, is left out."""
    parts: dict[str, set[str]] = {}
    for module, targets in graph.items():
        if (source := part_of(module)) is None:
            continue
        parts.setdefault(source, set()).update(
            target_part for target in targets if (target_part := part_of(target)) not in (None, source)
        )
    return parts


def test_no_cycle_between_the_top_level_parts():
    # imports inside functions count: a cycle hidden in a function is still a cycle
    graph = part_graph(import_graph(anywhere=True))
    saved_models = graph["applications.saved_models"]
    assert "experiments" in saved_models or "registry" in saved_models  # it sees the parts
    assert "evaluation.metrics" in graph["evaluation.rollouts"] and "evaluation.rollouts" in graph["evaluation"]
    assert part_of("sb3_fog.envs.kitchen.envs") == "envs" and part_of("sb3_fog.evaluation") == "evaluation"
    cycle = find_cycle(graph)
    assert cycle is None, " -> ".join(cycle)


def test_the_layer_rule_sees_a_breach():
    # the rule as the test applies it: a core module importing evaluation, an evaluation module importing
    # an application, and the core importing the LLM package all break it
    for module, target in [
        ("sb3_fog.metra.metra", "sb3_fog.evaluation"),
        ("sb3_fog.metra.metra", "sb3_fog.evaluation.metrics"),
        ("sb3_fog.evaluation.video", "sb3_fog.experiments.gallery"),
        ("sb3_fog.evaluation.callbacks", "sb3_fog.applications.saved_models"),
        ("sb3_fog.evaluation.plotting", "sb3_fog.llm.runner"),
        ("sb3_fog.scores.library", "sb3_fog.llm.runner"),
        ("sb3_fog.phi", "sb3_fog"),
    ]:
        assert layer_of(target) not in MAY_IMPORT[layer_of(module)], (module, target)
    assert layer_of("sb3_fog.dodont.dodont") == "core" and layer_of("sb3_fog.experiments.dodont_command") == "applications"
    assert layer_of("sb3_fog.evaluation") == "evaluation" and layer_of("sb3_fog.applications.demo") == "applications"
    assert layer_of("sb3_fog.evaluation_extra") == "core"  # a package prefix, not a string prefix
    assert every_import(ast.parse("def f():\n    import sb3_fog.experiments.gallery\n"))  # imports inside functions count


# --- sb3_fog.envs: what a module imports, it imports when it is imported --------------------------
ENVS = PACKAGE / "envs"
#: What sb3_fog.envs imports inside functions on purpose. MuJoCo reads MUJOCO_GL once, when it is first
#: imported, so mujoco and what imports it (Gymnasium's MuJoCo envs, gymnasium-robotics) wait until an
#: env has chosen the GL backend (sb3_fog.envs.rendering): registering the ids imports none of them.
#: triton must load before the first GL context, and only where it is installed.
DEFERRED = ("mujoco", "gymnasium.envs.mujoco", "gymnasium_robotics", "triton")


def _is_deferred(name: str) -> bool:
    return any(name == deferred or name.startswith(f"{deferred}.") for deferred in DEFERRED)


def _imported_names(nodes: list[ast.Import | ast.ImportFrom]) -> set[str]:
    """The absolute module names that ``nodes`` import."""
    names: set[str] = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        else:
            assert node.level == 0, "sb3_fog.envs imports absolutely"
            names.add(node.module or "")
    return names


def _function_level_imports(tree: ast.Module) -> list[ast.Import | ast.ImportFrom]:
    found: dict[int, ast.Import | ast.ImportFrom] = {}
    for function in ast.walk(tree):
        if isinstance(function, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for node in ast.walk(function):
                if isinstance(node, (ast.Import, ast.ImportFrom)):
                    found[id(node)] = node
    return list(found.values())


def test_envs_have_no_module_getattr_and_defer_only_mujoco():
    paths = {module_name(path): path for path in PACKAGE.rglob("*.py")}
    graph = import_graph()

    def imports_deferred(name: str, seen: frozenset[str] = frozenset()) -> bool:
        """Whether importing sb3_fog module ``name`` imports a deferred module (itself or through another)."""
        at_import = _imported_names(module_level_imports(ast.parse(paths[name].read_text())))
        if any(_is_deferred(imported) for imported in at_import):
            return True
        return any(imports_deferred(target, seen | {name}) for target in graph[name] - seen - {name})

    envs = sorted(name for name, path in paths.items() if ENVS == path.parent or ENVS in path.parents)
    assert {"sb3_fog.envs.mujoco_env", "sb3_fog.envs.kitchen.envs", "sb3_fog.envs.pixel.envs"} <= set(envs)
    for name in envs:
        tree = ast.parse(paths[name].read_text())
        lazy = [
            node.name for node in tree.body if isinstance(node, ast.FunctionDef) and node.name in ("__getattr__", "__dir__")
        ]
        assert not lazy, f"{name} defines a module-level {lazy[0]}"
        for imported in sorted(_imported_names(_function_level_imports(tree))):
            own = imported == "sb3_fog" or imported.startswith("sb3_fog.")
            assert _is_deferred(imported) or (own and imports_deferred(imported)), (
                f"{name} imports {imported} inside a function: import it at the top of the module"
            )
