"""What an LLM-written score function may touch: explicit lists, nothing else.

The static check (:mod:`sb3_fog.llm.checks`) accepts a name or an attribute only when it is listed
here, so a dangerous attribute that nobody thought of is rejected by default. The lists are meant
to be generous for ordinary score functions (trigonometry, norms, thresholds, reductions over the
state) and hold no module, file, process or introspection function.
"""

from __future__ import annotations

import builtins

#: Builtins a score may call (the worker's reduced ``__builtins__`` holds exactly these).
BUILTINS = frozenset(
    {
        "abs", "all", "any", "bool", "divmod", "enumerate", "filter", "float", "int", "isinstance", "len",
        "list", "map", "max", "min", "pow", "range", "reversed", "round", "sorted", "sum", "tuple", "zip",
    }
)  # fmt: skip

MATH = frozenset(
    {
        "acos", "acosh", "asin", "asinh", "atan", "atan2", "atanh", "cbrt", "ceil", "copysign", "cos", "cosh",
        "degrees", "dist", "e", "erf", "exp", "exp2", "expm1", "fabs", "floor", "fmod", "fsum", "hypot", "inf",
        "isclose", "isfinite", "isinf", "isnan", "log", "log10", "log1p", "log2", "nan", "pi", "pow", "prod",
        "radians", "remainder", "sin", "sinh", "sqrt", "tan", "tanh", "tau", "trunc",
    }
)  # fmt: skip

NUMPY = frozenset(
    {
        "abs", "absolute", "all", "allclose", "amax", "amin", "any", "arccos", "arccosh", "arcsin", "arcsinh",
        "arctan", "arctan2", "arctanh", "argmax", "argmin", "argsort", "arange", "array", "asarray", "bool_",
        "cbrt", "ceil", "clip", "concatenate", "cos", "cosh", "count_nonzero", "cross", "cumsum", "deg2rad",
        "degrees", "diff", "dot", "e", "equal", "exp", "exp2", "expm1", "fabs", "float32", "float64", "floor",
        "fmax", "fmin", "fmod", "full", "greater", "greater_equal", "hstack", "hypot", "inf", "inner", "int64",
        "interp", "isclose", "isfinite", "isinf", "isnan", "less", "less_equal", "linspace", "log", "log10",
        "log1p", "log2", "logical_and", "logical_not", "logical_or", "logical_xor", "matmul", "max", "maximum",
        "mean", "median", "min", "minimum", "mod", "nan", "newaxis", "nonzero", "not_equal", "ones",
        "ones_like", "outer", "pi", "power", "prod", "rad2deg", "radians", "remainder", "rint", "round", "sign",
        "sin", "sinh", "sort", "sqrt", "square", "stack", "std", "sum", "tan", "tanh", "trunc", "unwrap", "var",
        "vstack", "where", "zeros", "zeros_like",
    }
)  # fmt: skip
NUMPY_LINALG = frozenset({"det", "norm"})

#: Importable modules and what each offers: a name maps to a submodule's dotted name or to ``None``
#: (a function or a constant). Only ``module.name`` chains through this tree are allowed.
MODULES: dict[str, dict[str, str | None]] = {
    "math": dict.fromkeys(MATH),
    "numpy": {**dict.fromkeys(NUMPY), "linalg": "numpy.linalg"},
    "numpy.linalg": dict.fromkeys(NUMPY_LINALG),
}

#: Keyword arguments a call may pass: data and options only. Left out on purpose: ``buffer``,
#: ``offset``, ``strides`` (arrays over given memory), ``out`` (writing into a given array), ``like``
#: (dispatch on another object), ``key`` (callables), ``order`` / ``casting`` (text). ``dtype`` takes
#: only the types of :data:`DTYPES`.
KEYWORDS = frozenset(
    {
        "a_max", "a_min", "append", "atol", "axis", "copy", "ddof", "decimals", "default", "discont", "dtype",
        "endpoint", "equal_nan", "fp", "initial", "keepdims", "left", "max", "min", "n", "num", "ord", "period",
        "prepend", "retstep", "reverse", "right", "rtol", "start", "strict", "where", "xp",
    }
)  # fmt: skip

#: The types a dtype may be given as (``dtype=np.float32``, ``x.astype(float)``): numbers and flags.
#: Text is no dtype here: a score function holds no text literal, so ``"O"`` (object arrays, which
#: with a shared buffer forge pointers) cannot be spelled.
DTYPES = frozenset({"float32", "float64", "int64", "bool_"})
BUILTIN_DTYPES = frozenset({"float", "int", "bool"})

#: Module constants a module-level constant may be computed from (``HALF_PI = math.pi / 2``).
MODULE_CONSTANTS = frozenset({"pi", "e", "tau", "inf", "nan"})

#: Attributes of values (arrays, numpy scalars, floats, lists, dicts), whose types the check cannot
#: know: data and data methods only (no ``format``: its format string walks attributes).
VALUE_ATTRIBUTES = frozenset(
    {
        "T", "all", "any", "append", "argmax", "argmin", "argsort", "astype", "clip", "conjugate", "copy",
        "count", "cumsum", "dot", "dtype", "flatten", "get", "imag", "index", "is_integer", "item", "items",
        "keys", "max", "mean", "min", "ndim", "nonzero", "pop", "prod", "ravel", "real", "reshape", "round",
        "shape", "size", "squeeze", "std", "sum", "tolist", "transpose", "values", "var",
    }
)  # fmt: skip


def exception_names() -> list[str]:
    """The builtin exception types, sorted: a worker reports an exception as an index into this list.

    A type the function defined itself (a name it chose) is reported as its nearest builtin base,
    so that no name the function made up can reach a message.
    """
    return sorted(
        name for name, value in vars(builtins).items()
        if isinstance(value, type) and issubclass(value, BaseException) and not name.startswith("_")
    )
