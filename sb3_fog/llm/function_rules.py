"""The allowlist rules for the inside of a score function (used by :mod:`sb3_fog.llm.checks`)."""

from __future__ import annotations

import ast
from dataclasses import dataclass, field

from sb3_fog.llm.allowlist import BUILTIN_DTYPES, BUILTINS, DTYPES, KEYWORDS, MODULE_CONSTANTS, MODULES, VALUE_ATTRIBUTES

STATEMENTS = (
    ast.Expr, ast.Assign, ast.AugAssign, ast.Return, ast.If, ast.For, ast.While, ast.Break, ast.Continue,
    ast.Pass, ast.Assert,
)  # fmt: skip
EXPRESSIONS = (
    ast.BoolOp, ast.BinOp, ast.UnaryOp, ast.Compare, ast.IfExp, ast.Call, ast.Constant, ast.Name, ast.Attribute,
    ast.Subscript, ast.Slice, ast.Tuple, ast.List, ast.Set, ast.Dict, ast.ListComp, ast.SetComp, ast.DictComp,
    ast.GeneratorExp, ast.Starred, ast.Lambda,
)  # fmt: skip
HELPERS = (
    ast.comprehension, ast.keyword, ast.arguments, ast.arg, ast.expr_context, ast.operator, ast.boolop,
    ast.unaryop, ast.cmpop,
)  # fmt: skip
CONSTANT_TYPES = (int, float, complex, bool, str, type(None), type(Ellipsis))


@dataclass
class Scope:
    """The names a module binds: all of them, the module aliases (name -> dotted module), the constants.

    ``hidden`` holds module-level names that functions may not use (the text constant naming the
    score function).
    """

    module_names: set[str] = field(default_factory=set)
    modules: dict[str, str] = field(default_factory=dict)
    constants: set[str] = field(default_factory=set)
    hidden: set[str] = field(default_factory=set)
    builtins: frozenset[str] = BUILTINS
    _module_of: dict[int, str | None] = field(default_factory=dict)

    def module_of(self, node: ast.expr) -> str | None:
        """The allowlisted module ``node`` denotes (``np``, ``np.linalg``), or ``None`` for a value.

        Remembered per node: every link of an attribute chain asks about the link below it, so
        without the memory a chain of depth d would cost d^2 steps (linear with it).
        """
        key = id(node)
        if key not in self._module_of:
            if isinstance(node, ast.Name):
                self._module_of[key] = self.modules.get(node.id)
            elif isinstance(node, ast.Attribute):
                parent = self.module_of(node.value)
                self._module_of[key] = MODULES[parent].get(node.attr) if parent is not None else None
            else:
                self._module_of[key] = None
        return self._module_of[key]


def is_literal(node: ast.expr) -> bool:
    """Whether ``node`` is a literal that :func:`ast.literal_eval` reads (numbers, strings, containers)."""
    try:
        ast.literal_eval(node)
    except (ValueError, TypeError, SyntaxError, MemoryError, RecursionError):
        return False
    return True


def has_text(node: ast.AST) -> bool:
    """Whether a text literal stands anywhere in ``node``."""
    return any(isinstance(n, ast.Constant) and isinstance(n.value, str) for n in ast.walk(node))


def _line(node: ast.AST, default: int) -> int:
    return getattr(node, "lineno", default)


def _constant_problem(node: ast.expr, scope: Scope) -> str | None:
    if isinstance(node, ast.Constant):
        return None if isinstance(node.value, CONSTANT_TYPES) else f"{type(node.value).__name__} literals are not allowed"
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        parts: list[ast.expr | None] = list(node.elts)
    elif isinstance(node, ast.Dict):
        parts = [*node.keys, *node.values]
    elif isinstance(node, ast.UnaryOp):
        parts = [node.operand]
    elif isinstance(node, ast.BinOp):
        parts = [node.left, node.right]
    elif isinstance(node, ast.Name):
        return None if node.id in scope.constants else f"only literals and earlier constants, not {node.id!r}"
    elif isinstance(node, ast.Attribute):
        module = scope.module_of(node.value)
        if module is None or node.attr not in MODULE_CONSTANTS or node.attr not in MODULES[module]:
            return f"of a module only the constants {', '.join(sorted(MODULE_CONSTANTS))}"
        return None
    else:
        return f"only literals and arithmetic (found {type(node).__name__})"
    return next((p for p in (_constant_problem(part, scope) for part in parts if part is not None) if p), None)


def check_constant_expression(node: ast.expr, scope: Scope, reasons: list[str]) -> None:
    """A module-level constant: literals, arithmetic, earlier constants and ``math.pi``-like constants."""
    problem = _constant_problem(node, scope)
    if problem is not None:
        reasons.append(f"line {node.lineno}: a module-level constant may use {problem}")


def _check_signature(function: ast.FunctionDef, reasons: list[str]) -> None:
    line = function.lineno
    if function.decorator_list:
        reasons.append(f"line {line}: decorators are not allowed (they run code when the file loads)")
    arguments = function.args
    if function.returns is not None or any(a.annotation is not None for a in arguments.posonlyargs + arguments.args):
        reasons.append(f"line {line}: annotations are not allowed (they are evaluated when the file loads)")
    if arguments.vararg or arguments.kwarg or arguments.kwonlyargs:
        reasons.append(f"line {line}: {function.name}() may take only positional arguments")
    for default in arguments.defaults:
        mutable = any(isinstance(n, (ast.List, ast.Set, ast.Dict)) for n in ast.walk(default))
        if mutable or has_text(default) or not is_literal(default):
            reasons.append(f"line {line}: default arguments must be number or tuple literals")


def _local_names(function: ast.FunctionDef, scope: Scope, reasons: list[str]) -> set[str]:
    """Every name the function binds (arguments, assignments, loop and comprehension variables, lambda arguments)."""
    names = {a.arg for a in function.args.posonlyargs + function.args.args}
    for node in ast.walk(function):
        if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            names.add(node.id)
        elif isinstance(node, ast.arg):
            names.add(node.arg)
    for name in sorted(names):
        if name.startswith("_"):
            reasons.append(f"line {function.lineno}: the name {name!r} starts with an underscore")
        elif name in scope.module_names or name in scope.builtins:
            reasons.append(f"line {function.lineno}: {function.name}() rebinds the module-level name or builtin {name!r}")
    return names


def _check_attribute(node: ast.Attribute, scope: Scope, chained: set[int], reasons: list[str]) -> None:
    line = node.lineno
    if node.attr.startswith("_"):
        reasons.append(f"line {line}: access to the attribute {node.attr!r} is not allowed")
        return
    if not isinstance(node.ctx, ast.Load):
        reasons.append(f"line {line}: attributes cannot be assigned ({node.attr!r})")
        return
    module = scope.module_of(node.value)
    if module is not None:
        chained.add(id(node.value))
        if node.attr not in MODULES[module]:
            reasons.append(f"line {line}: {module}.{node.attr} is not in the allowed list")
    elif node.attr not in VALUE_ATTRIBUTES:
        reasons.append(f"line {line}: the attribute {node.attr!r} is not in the allowed list of value attributes")


def _is_dtype(node: ast.expr, scope: Scope) -> bool:
    """A dtype the check allows: ``np.float32``-like types, ``float`` / ``int`` / ``bool``, or an array's ``.dtype``."""
    if isinstance(node, ast.Name):
        return node.id in BUILTIN_DTYPES
    if isinstance(node, ast.Attribute):
        return (scope.module_of(node.value) == "numpy" and node.attr in DTYPES) or (
            node.attr == "dtype" and scope.module_of(node.value) is None
        )
    return False


def _check_call(node: ast.Call, scope: Scope, line: int, reasons: list[str]) -> None:
    """Keywords from :data:`KEYWORDS` only, and a dtype (keyword or ``.astype``'s argument) only from :data:`DTYPES`."""
    for keyword in node.keywords:
        if keyword.arg is None:
            reasons.append(f"line {line}: keyword unpacking (**) is not allowed in calls")
        elif keyword.arg not in KEYWORDS:
            reasons.append(f"line {line}: the keyword argument {keyword.arg!r} is not in the allowed list")
        elif keyword.arg == "dtype" and not _is_dtype(keyword.value, scope):
            reasons.append(f"line {line}: dtype may only be {_DTYPE_WORDS}")
    if isinstance(node.func, ast.Attribute) and node.func.attr == "astype" and scope.module_of(node.func.value) is None:
        if not node.args or not _is_dtype(node.args[0], scope) or any(isinstance(a, ast.Starred) for a in node.args):
            reasons.append(f"line {line}: astype() may only take {_DTYPE_WORDS}")


_DTYPE_WORDS = ", ".join([*(f"np.{name}" for name in sorted(DTYPES)), *sorted(BUILTIN_DTYPES), "an array's .dtype"])


def _docstring(function: ast.FunctionDef) -> ast.AST | None:
    first = function.body[0] if function.body else None
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
        return first.value
    return None


def check_function(function: ast.FunctionDef, scope: Scope, reasons: list[str]) -> None:
    """Check one module-level function against the allowlists, appending a reason per problem."""
    found: list[str] = []
    _check_signature(function, found)
    names = _local_names(function, scope, found) | scope.module_names | scope.builtins
    chained: set[int] = set()  # module expressions used as ``module.name`` (breadth first: parents come first)
    docstring = _docstring(function)
    nodes = [n for n in ast.walk(function) if n is not function]
    for node in nodes:
        line = _line(node, function.lineno)
        if isinstance(node, ast.FunctionDef) or not isinstance(node, STATEMENTS + EXPRESSIONS + HELPERS):
            found.append(f"line {line}: {type(node).__name__} is not allowed in a score function")
        elif isinstance(node, ast.Attribute):
            _check_attribute(node, scope, chained, found)
        elif isinstance(node, ast.Name):
            if node.id.startswith("_") or node.id not in names or node.id in scope.hidden:
                found.append(f"line {line}: the name {node.id!r} is not defined or not allowed")
        elif isinstance(node, ast.Call):
            _check_call(node, scope, line, found)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and node is not docstring:
            # numpy reads text as a dtype ("O": object arrays, which over a shared buffer forge pointers)
            found.append(f"line {line}: text literals are not allowed in a score function (only its docstring)")
        elif isinstance(node, ast.Constant) and not isinstance(node.value, CONSTANT_TYPES):
            found.append(f"line {line}: {type(node.value).__name__} literals are not allowed")
        elif isinstance(node, ast.Lambda) and (node.args.defaults or node.args.kw_defaults or node.args.vararg
                                               or node.args.kwarg or node.args.kwonlyargs):
            found.append(f"line {line}: a lambda may take only plain arguments (no defaults)")
        elif isinstance(node, ast.comprehension) and node.is_async:
            found.append(f"line {line}: async comprehensions are not allowed")
    for node in nodes:  # a module may only be the left side of ``module.name``
        if isinstance(node, (ast.Name, ast.Attribute)) and scope.module_of(node) is not None and id(node) not in chained:
            found.append(f"line {_line(node, function.lineno)}: a module cannot be used as a value")
    reasons.extend(dict.fromkeys(found))  # one line per distinct problem
