"""Static checks of an LLM-written score function: parsed with ``ast``, never executed here.

A function is accepted only if the whole source uses safe names: imports of ``math`` and ``numpy``
only; no ``exec``/``eval``/``open``/``__import__``/``getattr`` and friends; no attribute or name that
starts with an underscore (dunder tricks such as ``().__class__.__subclasses__()``); no numpy file
or process functions (``np.load``, ``np.fromfile``, ``np.ctypeslib``, ...); at module level only
imports, function definitions, a docstring and constant assignments.
"""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass, field

ALLOWED_MODULES = frozenset({"math", "numpy"})
FORBIDDEN_NAMES = frozenset(
    {
        "open", "exec", "eval", "compile", "__import__", "globals", "locals", "vars", "getattr", "setattr",
        "delattr", "hasattr", "input", "breakpoint", "exit", "quit", "help", "memoryview", "dir", "type",
        "object", "super", "classmethod", "staticmethod", "property", "print", "os", "sys", "subprocess",
    }
)  # fmt: skip
FORBIDDEN_ATTRIBUTES = frozenset(
    {
        "load", "loads", "save", "savez", "savez_compressed", "savetxt", "loadtxt", "genfromtxt", "fromfile",
        "tofile", "memmap", "ctypeslib", "ctypes", "lib", "f2py", "testing", "distutils", "DataSource",
        "fromregex", "system", "popen", "dump", "dumps", "tostring", "frombuffer",
    }
)  # fmt: skip
_CODE_BLOCK = re.compile(r"```(?:python|py)?[ \t]*\n(.*?)```", re.DOTALL)


@dataclass
class CheckReport:
    """The result of the static checks: ``ok`` with the function's name, or the reasons for rejection."""

    reasons: list[str] = field(default_factory=list)
    function_name: str | None = None

    @property
    def ok(self) -> bool:
        return not self.reasons


def extract_code(response: str) -> str:
    """The Python code of an LLM answer: the longest fenced block, or the whole text if there is none."""
    blocks = _CODE_BLOCK.findall(response)
    return max(blocks, key=len).strip() + "\n" if blocks else response.strip() + "\n"


def _is_constant(node: ast.expr) -> bool:
    return all(isinstance(child, (ast.Constant, ast.Tuple, ast.List, ast.UnaryOp, ast.USub, ast.UAdd, ast.Load))
               for child in ast.walk(node))


def check_source(source: str, function_name: str = "score") -> CheckReport:
    """Parse ``source`` and check that it only defines a safe score function of one state.

    :param source: Python source.
    :param function_name: the function to look for; if absent and the source defines exactly one
        top-level function, that one is taken.
    """
    report = CheckReport()
    try:
        tree = ast.parse(source)
    except SyntaxError as error:
        report.reasons.append(f"the code does not parse: {error.msg} (line {error.lineno})")
        return report
    functions = [node for node in tree.body if isinstance(node, ast.FunctionDef)]
    for index, node in enumerate(tree.body):
        docstring = index == 0 and isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)
        constant = isinstance(node, ast.Assign) and all(isinstance(t, ast.Name) for t in node.targets) and _is_constant(node.value)
        if not (docstring or constant or isinstance(node, (ast.Import, ast.ImportFrom, ast.FunctionDef))):
            report.reasons.append(
                f"line {node.lineno}: only imports, function definitions and constants may stand at module level "
                f"(found {type(node).__name__})"
            )
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] not in ALLOWED_MODULES:
                    report.reasons.append(f"line {node.lineno}: import of {alias.name!r} (only math and numpy are allowed)")
        elif isinstance(node, ast.ImportFrom):
            if node.level or (node.module or "").split(".")[0] not in ALLOWED_MODULES:
                report.reasons.append(f"line {node.lineno}: import from {node.module!r} (only math and numpy are allowed)")
        elif isinstance(node, ast.Name) and (node.id in FORBIDDEN_NAMES or node.id.startswith("_")):
            report.reasons.append(f"line {node.lineno}: use of the name {node.id!r} is not allowed")
        elif isinstance(node, ast.Attribute) and (node.attr.startswith("_") or node.attr in FORBIDDEN_ATTRIBUTES):
            report.reasons.append(f"line {node.lineno}: access to the attribute {node.attr!r} is not allowed")
        elif isinstance(node, (ast.Global, ast.Nonlocal)):
            report.reasons.append(f"line {node.lineno}: global / nonlocal state is not allowed")
        elif isinstance(node, (ast.AsyncFunctionDef, ast.Await, ast.Yield, ast.YieldFrom, ast.ClassDef)):
            report.reasons.append(f"line {node.lineno}: {type(node).__name__} is not allowed in a score function")
        elif isinstance(node, (ast.FunctionDef, ast.Lambda)) and node.args.defaults + node.args.kw_defaults:
            # defaults run at definition time; keep definitions free of any computation
            if not all(d is None or _is_constant(d) for d in node.args.defaults + node.args.kw_defaults):
                report.reasons.append(f"line {node.lineno}: default arguments must be constants")
    chosen = next((f for f in functions if f.name == function_name), None)
    if chosen is None and len(functions) == 1:
        chosen = functions[0]
    if chosen is None:
        names = [f.name for f in functions]
        report.reasons.append(f"no function named {function_name!r} (functions defined: {names or 'none'})")
    else:
        positional = chosen.args.posonlyargs + chosen.args.args
        required = len(positional) - len(chosen.args.defaults)
        if required != 1 or chosen.args.vararg or chosen.args.kwonlyargs:
            report.reasons.append(f"{chosen.name}() must take exactly one argument, the state")
        report.function_name = chosen.name
    return report
