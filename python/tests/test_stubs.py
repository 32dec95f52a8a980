"""The type stub (gairl/_gairl.pyi) covers everything public, and everything has a docstring."""

import ast
import inspect
from pathlib import Path

import gairl
from gairl import _gairl, envs, train, wrappers

STUB = Path(gairl.__file__).with_name("_gairl.pyi")


def stub_names() -> dict:
    tree = ast.parse(STUB.read_text())
    names = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            names[node.name] = {n.name for n in node.body if isinstance(n, ast.FunctionDef)} | {
                n.target.id for n in node.body if isinstance(n, ast.AnnAssign)
            }
        elif isinstance(node, ast.FunctionDef):
            names[node.name] = set()
        elif isinstance(node, ast.AnnAssign):
            names[node.target.id] = set()
    return names


def public(obj):
    return {n for n in dir(obj) if not n.startswith("_")}


def test_stub_lists_every_public_name_of_the_extension():
    stub = stub_names()
    assert public(_gairl) <= set(stub), public(_gairl) - set(stub)
    for name in public(_gairl):
        obj = getattr(_gairl, name)
        if inspect.isclass(obj):
            assert public(obj) <= stub[name], (name, public(obj) - stub[name])


def test_everything_public_has_a_docstring():
    for module in (_gairl, envs, train, wrappers):
        for name in getattr(module, "__all__", public(module)):
            obj = getattr(module, name)
            if callable(obj):
                assert obj.__doc__, f"{module.__name__}.{name}"
            if inspect.isclass(obj):
                own = [m for m in vars(obj) if not m.startswith("_")]
                for m in own:
                    assert inspect.getdoc(getattr(obj, m)), f"{name}.{m}"
