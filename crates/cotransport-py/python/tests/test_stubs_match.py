"""The stubs (`_cotransport.pyi`) describe the module: every public name in the stubs exists in
the module and every public name of the module is in the stubs, with the same parameters for
functions and methods (from their text signatures), and every public function, class and
method has a docstring; the names the package adds in Python (`_PYTHON_NAMES`: the Dask path)
have docstrings too. (`python -m mypy.stubtest cotransport._cotransport` agrees: run once by
hand, mypy is not among the pinned test packages.)"""

from __future__ import annotations

import ast
import inspect
import pathlib

import cotransport
import cotransport._cotransport as ext

STUB = pathlib.Path(cotransport.__file__).with_name("_cotransport.pyi")


def stub_tree() -> dict[str, object]:
    tree = ast.parse(STUB.read_text())
    names: dict[str, object] = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            names[node.name] = {
                n.name: n for n in node.body if isinstance(n, ast.FunctionDef)
            }
        elif isinstance(node, ast.FunctionDef):
            names[node.name] = node
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names[node.target.id] = node
        elif isinstance(node, ast.Assign) and isinstance(node.targets[0], ast.Name):
            names[node.targets[0].id] = node
    return {k: v for k, v in names.items() if not k.startswith("_") or k in ("__version__", "__all__")}


def params(fn: ast.FunctionDef) -> list[str]:
    return [a.arg for a in fn.args.args + fn.args.kwonlyargs if a.arg not in ("self", "cls")]


def runtime_params(obj: object) -> list[str] | None:
    try:
        sig = inspect.signature(obj)  # type: ignore[arg-type]
    except (ValueError, TypeError):
        return None
    return [p for p in sig.parameters if p not in ("self", "cls", "$self", "$cls")]


def test_every_name_is_in_both() -> None:
    stubs = stub_tree()
    public = {n for n in dir(ext) if not n.startswith("_")} | {"__version__"}
    assert set(stubs) == public | {"__all__"}
    assert public == set(ext.__all__)
    # The package adds what is written in Python around the module (the Dask path).
    assert set(cotransport.__all__) == public | set(cotransport._PYTHON_NAMES)
    assert not public & set(cotransport._PYTHON_NAMES)


def test_python_names_have_docstrings() -> None:
    for name in cotransport._PYTHON_NAMES:
        obj = getattr(cotransport, name)
        assert obj.__doc__, name
        for m, attr in vars(obj).items() if isinstance(obj, type) else ():
            if callable(attr) and not m.startswith("_"):
                assert attr.__doc__, f"{name}.{m}"


def test_signatures_and_docstrings_match() -> None:
    for name, stub in stub_tree().items():
        obj = getattr(ext, name)
        if isinstance(stub, ast.FunctionDef):
            assert runtime_params(obj) == params(stub), name
            assert obj.__doc__, name
        elif isinstance(stub, dict):
            assert obj.__doc__, name
            runtime = {m for m in vars(obj) if not m.startswith("_")}
            stubbed = {m for m in stub if not m.startswith("_")}
            assert runtime == stubbed, (name, runtime ^ stubbed)
            for m, fn in stub.items():
                attr = inspect.getattr_static(obj, m)
                if m == "__new__":
                    got = runtime_params(obj)
                    if got is not None:
                        assert got == params(fn), (name, got)
                    continue
                if m.startswith("_"):
                    continue
                assert getattr(attr, "__doc__", None), f"{name}.{m}"
                is_property = any(isinstance(d, ast.Name) and d.id == "property" for d in fn.decorator_list)
                if not is_property:
                    target = getattr(obj, m)
                    got = runtime_params(target)
                    assert got is not None and got == params(fn), (f"{name}.{m}", got, params(fn))
