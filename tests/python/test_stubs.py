"""python/rotorgym/_native.pyi must describe the compiled module exactly: every name, and
every function's and method's signature (parameter names, kinds, order and the defaults the
binary states). ``make lint`` also runs ``mypy.stubtest`` on it."""

import ast
import inspect
from pathlib import Path

from rotorgym import _native

STUB = Path(__file__).parents[2] / "python" / "rotorgym" / "_native.pyi"


def _stub():
    tree = ast.parse(STUB.read_text())
    names, classes, functions = set(), {}, {}
    for node in tree.body:
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, ast.ClassDef) and _is_named_tuple(node):
            names.add(node.name)
        elif isinstance(node, ast.ClassDef):
            classes[node.name] = {n.name: n for n in node.body if isinstance(n, ast.FunctionDef)}
        elif isinstance(node, ast.FunctionDef):
            functions[node.name] = node
    return names, classes, functions


def _is_named_tuple(node: ast.ClassDef) -> bool:
    return any(isinstance(b, ast.Name) and b.id == "NamedTuple" for b in node.bases)


def _named_tuples() -> dict[str, list[tuple[str, str]]]:
    """The stub's NamedTuple classes: (field, annotation) in order."""
    tree = ast.parse(STUB.read_text())
    return {
        node.name: [(n.target.id, ast.unparse(n.annotation)) for n in node.body if isinstance(n, ast.AnnAssign)]
        for node in tree.body
        if isinstance(node, ast.ClassDef) and _is_named_tuple(node)
    }


_NO_DEFAULT = "<required>"
_KINDS = inspect.Parameter


def _params(fn: ast.FunctionDef) -> list[tuple[str, str, str]]:
    """The stub's parameters as (name, kind, default): the kind as ``inspect`` names it,
    the default as the repr of its value (``<required>`` for none)."""
    a = fn.args
    positional = [(arg, _KINDS.POSITIONAL_ONLY) for arg in a.posonlyargs]
    positional += [(arg, _KINDS.POSITIONAL_OR_KEYWORD) for arg in a.args]
    defaults = [None] * (len(positional) - len(a.defaults)) + list(a.defaults)
    out = [(arg.arg, kind, default) for (arg, kind), default in zip(positional, defaults)]
    if a.vararg:
        out.append((a.vararg.arg, _KINDS.VAR_POSITIONAL, None))
    out += [(arg.arg, _KINDS.KEYWORD_ONLY, d) for arg, d in zip(a.kwonlyargs, a.kw_defaults)]
    if a.kwarg:
        out.append((a.kwarg.arg, _KINDS.VAR_KEYWORD, None))
    return [
        (name, kind.name, _NO_DEFAULT if d is None else repr(ast.literal_eval(d)))
        for name, kind, d in out
        if name not in ("self", "cls")
    ]


def _runtime_params(obj) -> list[tuple[str, str, str]] | None:
    """The binary's parameters as :func:`_params` gives the stub's; a default the binary
    does not state (``...``) is taken as the stub's (``None`` where no signature is known)."""
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return None
    return [
        (p.name, p.kind.name, _NO_DEFAULT if p.default is p.empty else repr(p.default))
        for p in sig.parameters.values()
        if p.name not in ("self", "$self", "cls", "$cls")
    ]


def _same_signature(runtime: list[tuple[str, str, str]], stub: list[tuple[str, str, str]]) -> bool:
    """Names, kinds and order equal; defaults equal where the binary states one."""
    if [(n, k) for n, k, _ in runtime] != [(n, k) for n, k, _ in stub]:
        return False
    return all(r == s or r == repr(Ellipsis) for (_, _, r), (_, _, s) in zip(runtime, stub))


def test_every_export_is_stubbed_and_every_stub_exists():
    names, classes, functions = _stub()
    public = {n for n in dir(_native) if not n.startswith("_")} | {"__version__"}
    stubbed = names | set(classes) | set(functions)
    assert public == stubbed, f"missing stubs: {public - stubbed}; stale stubs: {stubbed - public}"


def test_stub_all_is_the_binarys():
    tree = ast.parse(STUB.read_text())
    (listed,) = [
        ast.literal_eval(node.value)
        for node in tree.body
        if isinstance(node, ast.Assign) and [t.id for t in node.targets if isinstance(t, ast.Name)] == ["__all__"]
    ]
    assert sorted(listed) == sorted(_native.__all__)


def test_signatures_differing_in_a_default_or_a_kind_do_not_match():
    stub = [("seed", "POSITIONAL_OR_KEYWORD", "0")]
    assert _same_signature([("seed", "POSITIONAL_OR_KEYWORD", "0")], stub)
    assert _same_signature([("seed", "POSITIONAL_OR_KEYWORD", "Ellipsis")], stub)
    assert not _same_signature([("seed", "POSITIONAL_OR_KEYWORD", "1")], stub)
    assert not _same_signature([("seed", "KEYWORD_ONLY", "0")], stub)
    assert not _same_signature([("seed", "POSITIONAL_OR_KEYWORD", "<required>")], stub)


def test_stubbed_signatures_match_the_binary():
    _, classes, functions = _stub()
    for name, fn in functions.items():
        got = _runtime_params(getattr(_native, name))
        assert got is not None and _same_signature(got, _params(fn)), f"{name}: binary {got}, stub {_params(fn)}"
    for cls_name, members in classes.items():
        cls = getattr(_native, cls_name)
        runtime = {n for n in dir(cls) if not n.startswith("_")}
        stubbed = {n for n in members if not n.startswith("_")}
        assert runtime == stubbed, f"{cls_name}: missing {runtime - stubbed}, stale {stubbed - runtime}"
        for member, fn in members.items():
            if member in ("__init__", "__new__"):
                got = _runtime_params(cls)
            elif any(isinstance(d, ast.Name) and d.id == "property" for d in fn.decorator_list):
                assert isinstance(getattr(cls, member), property) or not callable(getattr(cls, member)), member
                continue
            elif type(getattr(cls, member)).__name__ == "wrapper_descriptor":
                # A type slot such as __call__: the binary states no signature to compare.
                got = None
            else:
                got = _runtime_params(getattr(cls, member))
            if got is not None:
                assert _same_signature(got, _params(fn)), f"{cls_name}.{member}: binary {got}, stub {_params(fn)}"


_DTYPES_BY_NAME = {"float32": "_F32", "float64": "_F64", "bool": "_BOOL"}


def test_stubbed_batch_records_are_the_binary_field_list():
    """BatchStep and BatchReset in the stub: the fields, order and dtypes of BATCH_FIELDS."""
    stubbed = _named_tuples()
    fields = _native.BATCH_FIELDS
    wanted = {
        "BatchStep": fields,
        "BatchReset": [f for f in fields if f[3] != "step"],
    }
    assert set(stubbed) == set(wanted)
    for name, want in wanted.items():
        assert getattr(_native, name)._fields == tuple(f[0] for f in want), name
        expected = [
            (f[0], _DTYPES_BY_NAME[f[1]] + (" | None" if f[3] == "optional" else "")) for f in want
        ]
        assert stubbed[name] == expected, name


def test_batch_records_hold_arrays_of_the_listed_dtypes_and_widths():
    import numpy as np

    env = _native.NativeBatchEnv("hover", 3)
    reset = env.reset([0, 1, 2])
    step = env.step(np.zeros((3, 4), dtype=np.float32))
    for record in (reset, step):
        for name, dtype, width, kind in _native.BATCH_FIELDS:
            if name not in record._fields:
                assert kind == "step" and record is reset
                continue
            value = getattr(record, name)
            if kind == "optional" and value is None:
                continue
            assert value.dtype == np.dtype(dtype), name
            assert value.shape == ((3,) if width == 1 else (3, width)), name
