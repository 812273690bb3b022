"""The state generator's rules: small expressions kept as data, evaluated safely.

A rule computes one state value from measured values, earlier values of the same snapshot and
the percept history, e.g. ``fridge_handle.reachable = fridge_handle.range_m <= agent.reach_m``.
Expressions are a subset of Python read with :mod:`ast` and evaluated by this module (never
``eval``): numbers, strings, booleans, dotted names, ``and``/``or``/``not``, comparisons,
``+ - * /``, ``a if c else b`` and the functions of :data:`FUNCTIONS`. A name whose value is
unknown (not measured this snapshot) makes the rule give no value, unless ``and``/``or`` or
``known()`` decide without it.
"""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

Value = bool | int | float | str
Snapshot = Mapping[str, Value]


#: Longest rule text, and deepest nesting: parsing and evaluation recurse on nesting.
MAX_RULE_CHARS = 1000
MAX_DEPTH = 40


class UnknownValueError(LookupError):
    """A name the expression needs has no value now."""


class RuleError(ValueError):
    """A rule that is not a valid expression; the message names it."""


@dataclass(frozen=True)
class Scope:
    """What an expression can read: this snapshot's values, the parameters, the history."""

    now: Mapping[str, Value]
    params: Mapping[str, float]
    #: Earlier snapshots (measured and derived values together), oldest first.
    history: Sequence[Snapshot]
    objects: Sequence[str]


_BINARY: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
}
_COMPARE: dict[type, Callable[[Any, Any], bool]] = {
    ast.Lt: operator.lt,
    ast.LtE: operator.le,
    ast.Gt: operator.gt,
    ast.GtE: operator.ge,
    ast.Eq: operator.eq,
    ast.NotEq: operator.ne,
}


def dotted(node: ast.expr) -> str | None:
    """``a.b`` for an attribute chain on a name, ``a`` for a name; None for anything else."""
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        base = dotted(node.value)
        return None if base is None else f"{base}.{node.attr}"
    return None


def _lookup(scope: Scope, name: str) -> Value:
    if name in scope.now:
        return scope.now[name]
    if name in scope.params:
        return scope.params[name]
    raise UnknownValueError(name)


def _series(scope: Scope, name: str, n: int) -> list[Value]:
    """The last ``n`` values of ``name`` (this snapshot's last), only where known."""
    past = [s[name] for s in scope.history[-(n - 1) :] if name in s] if n > 1 else []
    return past + ([scope.now[name]] if name in scope.now else [])


def _shrinking(scope: Scope, name: str, args: list[Any]) -> bool:
    n, by = int(args[0]), float(args[1]) if len(args) > 1 else 0.0
    values = [float(v) for v in _series(scope, name, n)]
    return len(values) == n and values[-1] < values[0] - by


def _ever(scope: Scope, name: str, _args: list[Any]) -> bool:
    return any(bool(s.get(name, False)) for s in scope.history) or bool(scope.now.get(name, False))


def _prev(scope: Scope, name: str, args: list[Any]) -> Value:
    for snapshot in reversed(scope.history):
        if name in snapshot:
            return snapshot[name]
    if args:
        return args[0]  # type: ignore[no-any-return]
    raise UnknownValueError(name)


def _known(scope: Scope, name: str, _args: list[Any]) -> bool:
    return name in scope.now


def _any(scope: Scope, prop: str, _args: list[Any]) -> bool:
    return any(bool(scope.now.get(f"{obj}.{prop}", False)) for obj in scope.objects)


#: Functions whose first argument is a name (read as a key, not as its value).
NAMED: dict[str, Callable[[Scope, str, list[Any]], Value]] = {
    "shrinking": _shrinking,  # shrinking(name, n, by=0): fell by more than `by` over n snapshots
    "ever": _ever,  # ever(name): true in some snapshot of the history, or now
    "prev": _prev,  # prev(name, default?): its value in the last snapshot that had it
    "known": _known,  # known(name): it has a value now
    "any": _any,  # any(property): true now for some object, e.g. any(held)
}
#: Plain functions of values.
FUNCTIONS: dict[str, Callable[..., Value]] = {
    "abs": abs,
    "min": min,
    "max": max,
    "asin": math.asin,
    "sqrt": math.sqrt,
}


def compile_rule(text: str, *, where: str) -> ast.expr:
    """Parse ``text`` and check it uses only what this module evaluates.

    Raises:
        RuleError: naming ``where``.
    """
    if len(text) > MAX_RULE_CHARS:
        raise RuleError(f"{where}: a rule of {len(text)} characters; at most {MAX_RULE_CHARS}")
    try:
        tree = ast.parse(text, mode="eval").body
    except SyntaxError as exc:
        raise RuleError(f"{where}: {exc.msg} in {text!r}") from exc
    except (RecursionError, MemoryError) as exc:
        raise RuleError(f"{where}: the expression nests too deep") from exc
    if _depth(tree) > MAX_DEPTH:
        raise RuleError(f"{where}: the expression nests deeper than {MAX_DEPTH}")
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            fname = node.func.id if isinstance(node.func, ast.Name) else ""
            if fname not in NAMED and fname not in FUNCTIONS:
                raise RuleError(f"{where}: unknown function in {text!r}")
            if fname in NAMED and (not node.args or dotted(node.args[0]) is None):
                raise RuleError(f"{where}: {fname}() takes a name first, in {text!r}")
        elif isinstance(node, ast.Constant) and not isinstance(
            node.value, bool | int | float | str
        ):
            raise RuleError(f"{where}: constant {node.value!r} is not a value, in {text!r}")
        elif not isinstance(node, _ALLOWED):
            raise RuleError(f"{where}: {type(node).__name__} is not allowed in {text!r}")
    return tree


_ALLOWED = (
    ast.BoolOp,
    ast.And,
    ast.Or,
    ast.UnaryOp,
    ast.Not,
    ast.USub,
    ast.BinOp,
    ast.Compare,
    ast.IfExp,
    ast.Constant,
    ast.Name,
    ast.Attribute,
    ast.Load,
    *_BINARY,
    *_COMPARE,
)


def _depth(tree: ast.AST) -> int:
    deepest, stack = 0, [(tree, 1)]
    while stack:
        node, depth = stack.pop()
        deepest = max(deepest, depth)
        stack += [(child, depth + 1) for child in ast.iter_child_nodes(node)]
    return deepest


def evaluate(node: ast.expr, scope: Scope) -> Value:
    """The value of a compiled expression.

    Raises:
        UnknownValueError: a name it needs has no value.
    """
    if isinstance(node, ast.Constant):
        if not isinstance(node.value, bool | int | float | str):
            raise RuleError(f"constant {node.value!r} is not a state value")
        return node.value
    if isinstance(node, ast.Name | ast.Attribute):
        return _lookup(scope, dotted(node) or "")
    if isinstance(node, ast.BoolOp):
        return _bool_op(node, scope)
    if isinstance(node, ast.UnaryOp):
        value = evaluate(node.operand, scope)
        return (not value) if isinstance(node.op, ast.Not) else -value  # type: ignore[operator]
    if isinstance(node, ast.BinOp):
        return _BINARY[type(node.op)](evaluate(node.left, scope), evaluate(node.right, scope))  # type: ignore[no-any-return]
    if isinstance(node, ast.Compare):
        left = evaluate(node.left, scope)
        for op, right_node in zip(node.ops, node.comparators, strict=True):
            right = evaluate(right_node, scope)
            if not _COMPARE[type(op)](left, right):
                return False
            left = right
        return True
    if isinstance(node, ast.IfExp):
        chosen = node.body if evaluate(node.test, scope) else node.orelse
        return evaluate(chosen, scope)
    assert isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
    return _call(node, node.func.id, scope)


def _bool_op(node: ast.BoolOp, scope: Scope) -> Value:
    # Python's own short-circuit: `seen and range_m <= reach` is false while unseen.
    want_true = isinstance(node.op, ast.Or)
    value: Value = not want_true
    for item in node.values:
        value = bool(evaluate(item, scope))
        if value == want_true:
            return value
    return value


def _call(node: ast.Call, fname: str, scope: Scope) -> Value:
    if fname in NAMED:
        name = dotted(node.args[0]) or ""
        return NAMED[fname](scope, name, [evaluate(a, scope) for a in node.args[1:]])
    return FUNCTIONS[fname](*[evaluate(a, scope) for a in node.args])
