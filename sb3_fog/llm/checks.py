"""Static checks of an LLM-written score function: parsed with ``ast``, never executed here.

The checks are an **allowlist** (:mod:`sb3_fog.llm.allowlist`): a file may hold a docstring,
imports of listed names from ``math`` and ``numpy`` (``import numpy as np``, ``from math import
cos``), constants and plain functions, and exactly one function of the declared name. Inside a
function only listed statement and expression types may appear; every name must be a local, a
module-level name or a listed builtin; ``module.name`` must be a listed function or constant of
that module, a module never travels as a value, and any other ``value.attr`` must name a listed
data attribute (the check cannot know types). Names and attributes starting with ``_``, decorators,
annotations, classes, nested functions, lambdas with defaults, ``try`` / ``raise`` / ``with`` /
``import`` in functions, f-strings and module-level code beyond imports and constants are rejected.

These checks are the first layer only: the function always runs in a confined worker process
(:mod:`sb3_fog.llm.worker`), which does not rely on them.
"""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass, field
from typing import Any

from sb3_fog.llm.allowlist import MODULE_CONSTANTS, MODULES
from sb3_fog.llm.function_rules import Scope, check_constant_expression, check_function, has_text, is_literal

#: The module-level constant that names the score function in a saved file.
FUNCTION_VARIABLE = "SB3_FOG_SCORE_FUNCTION"
#: Larger sources are not parsed (a saved file with its prompt header is a few kB); with the
#: linear walk of :class:`~sb3_fog.llm.function_rules.Scope` the check of the largest takes well under a second.
MAX_SOURCE_CHARS = 100_000
_CODE_BLOCK = re.compile(r"```(?:python|py)?[ \t]*\n(.*?)```", re.DOTALL)


@dataclass
class CheckReport:
    """The result of the static checks: ``ok`` with the function's name, or the reasons for rejection.

    ``constants`` holds the literal module-level constants (e.g. ``ALPHA``), read without running
    the file.
    """

    reasons: list[str] = field(default_factory=list)
    function_name: str | None = None
    constants: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return not self.reasons


def extract_code(response: str) -> str:
    """The Python code of an LLM answer: the longest fenced block, or the whole text if there is none."""
    blocks = _CODE_BLOCK.findall(response)
    return max(blocks, key=len).strip() + "\n" if blocks else response.strip() + "\n"


def _parse(source: str, report: CheckReport) -> ast.Module | None:
    if len(source) > MAX_SOURCE_CHARS:
        report.reasons.append(f"the code is longer than {MAX_SOURCE_CHARS} characters")
        return None
    try:
        return ast.parse(source)
    except SyntaxError as error:
        report.reasons.append(f"the code does not parse: {error.msg} (line {error.lineno})")
    except (ValueError, RecursionError, MemoryError) as error:  # null bytes, absurd nesting
        report.reasons.append(f"the code does not parse ({type(error).__name__})")
    return None


def _bind(scope: Scope, name: str, kind: str | None, line: int, report: CheckReport) -> None:
    """Bind a module-level name once: a second binding would make the check and the run disagree."""
    if name.startswith("_"):
        report.reasons.append(f"line {line}: the name {name!r} starts with an underscore")
    elif name in scope.module_names or name in scope.builtins:
        report.reasons.append(f"line {line}: {name!r} is bound twice or shadows a builtin (each name once)")
    else:
        scope.module_names.add(name)
        if kind is not None:
            scope.modules[name] = kind


def _check_import(node: ast.Import | ast.ImportFrom, scope: Scope, report: CheckReport) -> None:
    if isinstance(node, ast.Import):
        for alias in node.names:
            if alias.name not in MODULES:
                report.reasons.append(f"line {node.lineno}: import of {alias.name!r} (only math, numpy and numpy.linalg)")
                continue
            bound = alias.asname or alias.name.split(".")[0]
            _bind(scope, bound, alias.name if alias.asname else bound, node.lineno, report)
        return
    module = node.module or ""
    if node.level or module not in MODULES:
        report.reasons.append(f"line {node.lineno}: import from {module!r} (only math, numpy and numpy.linalg)")
        return
    for alias in node.names:
        if alias.name not in MODULES[module]:
            report.reasons.append(f"line {node.lineno}: {module} offers no allowed name {alias.name!r}")
        else:
            bound = alias.asname or alias.name
            _bind(scope, bound, MODULES[module][alias.name], node.lineno, report)
            if alias.name in MODULE_CONSTANTS:
                scope.constants.add(bound)


def _check_assignment(node: ast.Assign, scope: Scope, report: CheckReport) -> None:
    if len(node.targets) != 1 or not isinstance(node.targets[0], ast.Name):
        report.reasons.append(f"line {node.lineno}: a module-level assignment must bind one name")
        return
    name = node.targets[0].id
    check_constant_expression(node.value, scope, report.reasons)
    if name != FUNCTION_VARIABLE and has_text(node.value):
        report.reasons.append(f"line {node.lineno}: a module-level constant may hold no text (only {FUNCTION_VARIABLE})")
    _bind(scope, name, None, node.lineno, report)
    scope.constants.add(name)
    if is_literal(node.value):
        report.constants[name] = ast.literal_eval(node.value)


def _check_module(tree: ast.Module, report: CheckReport) -> tuple[list[ast.FunctionDef], Scope]:
    """Module level: a docstring, imports, constants and functions, each name bound once."""
    scope = Scope(hidden={FUNCTION_VARIABLE})  # text, read from the file only: no function may use it
    functions: list[ast.FunctionDef] = []
    for node in tree.body:
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
            continue  # the docstring (or the code's own, below a saved file's header)
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            _check_import(node, scope, report)
        elif isinstance(node, ast.Assign):
            _check_assignment(node, scope, report)
        elif isinstance(node, ast.FunctionDef):
            if node.name in scope.module_names and any(f.name == node.name for f in functions):
                report.reasons.append(f"line {node.lineno}: a second function {node.name}() (define each function once)")
            else:
                _bind(scope, node.name, None, node.lineno, report)
            functions.append(node)
        else:
            report.reasons.append(
                f"line {node.lineno}: only imports, function definitions and constants may stand at module level "
                f"(found {type(node).__name__})"
            )
    for function in functions:  # after the module level: functions may use names bound below them
        check_function(function, scope, report.reasons)
    return functions, scope


def _choose(functions: list[ast.FunctionDef], declared: str, explicit: bool, report: CheckReport) -> None:
    chosen = [f for f in functions if f.name == declared]
    if not chosen and not explicit and len(functions) == 1:
        chosen = functions
    if not chosen:
        names = [f.name for f in functions]
        report.reasons.append(f"no function named {declared!r} (functions defined: {names or 'none'})")
        return
    function = chosen[0]
    positional = function.args.posonlyargs + function.args.args
    if len(positional) - len(function.args.defaults) != 1:
        report.reasons.append(f"{function.name}() must take exactly one argument, the state")
    report.function_name = function.name


def check_source(source: str, function_name: str | None = None) -> CheckReport:
    """Parse ``source`` and check that it only defines a safe score function of one state.

    :param source: Python source.
    :param function_name: the function to look for; by default the file's ``SB3_FOG_SCORE_FUNCTION``
        constant, else ``"score"``, else the only function the source defines.
    """
    report = CheckReport()
    tree = _parse(source, report)
    if tree is None:
        return report
    try:
        functions, scope = _check_module(tree, report)
    except RecursionError:  # nesting too deep to check is nesting too deep to accept
        report.reasons.append("the code is nested too deeply to check")
        return report
    # both are read from the text, so they must be literals (the file is never run here)
    declared = report.constants.get(FUNCTION_VARIABLE, None if FUNCTION_VARIABLE in scope.module_names else "score")
    if not isinstance(declared, str):
        report.reasons.append(f"{FUNCTION_VARIABLE} must be a string literal")
        return report
    alpha = report.constants.get("ALPHA", None if "ALPHA" in scope.module_names else 0.0)
    if isinstance(alpha, bool) or not isinstance(alpha, (int, float)) or not 0.0 <= alpha <= 1.0:
        report.reasons.append("ALPHA must be a number literal in [0, 1]")
    _choose(functions, function_name or declared, function_name is not None or FUNCTION_VARIABLE in scope.module_names, report)
    return report
