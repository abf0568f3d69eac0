"""The public API is documented: every exported name has a docstring and a type stub."""

import ast
import pathlib

import arching


def stub_names():
    stub = pathlib.Path(arching.__file__).with_name("__init__.pyi")
    tree = ast.parse(stub.read_text())
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return names, tree


def test_every_export_has_a_stub_and_a_docstring():
    names, _ = stub_names()
    for name in arching.__all__:
        assert name in names, f"{name} has no stub"
        obj = getattr(arching, name)
        if callable(obj):
            assert obj.__doc__ and obj.__doc__.strip(), f"{name} has no docstring"
    assert (pathlib.Path(arching.__file__).with_name("py.typed")).exists()


def test_stubbed_methods_exist():
    _, tree = stub_names()
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            cls = getattr(arching, node.name)
            for item in node.body:
                if isinstance(item, ast.FunctionDef) and not item.name.startswith("__"):
                    assert hasattr(cls, item.name), f"{node.name}.{item.name}"
