"""The type stubs (`mmm/_mmm.pyi`) against the native module: every public function, class, method
and property is declared, with the parameters the module takes (editors complete and check
from the stubs, so a stub that drifts misleads them)."""

import ast
import inspect
import pathlib

import pytest

import mmm._mmm as native

STUBS = pathlib.Path(native.__file__).with_name("_mmm.pyi")


def stub_tree():
    tree = ast.parse(STUBS.read_text())
    functions = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    return functions, classes


def parameters(node):
    args = node.args
    return [a.arg for a in args.posonlyargs + args.args + args.kwonlyargs if a.arg != "self"]


def runtime_parameters(obj):
    try:
        return [p for p in inspect.signature(obj).parameters if p != "self"]
    except (TypeError, ValueError):
        pytest.skip(f"{obj!r} has no text signature")


def public(names):
    return {n for n in names if not n.startswith("_")}


def test_every_public_name_is_declared():
    functions, classes = stub_tree()
    exported = public(dir(native))
    missing = exported - set(functions) - set(classes)
    assert not missing, f"not in {STUBS.name}: {sorted(missing)}"


@pytest.mark.parametrize("name", sorted(public(n for n in dir(native)
                                                if inspect.isbuiltin(getattr(native, n)))))
def test_function_parameters_match(name):
    functions, _ = stub_tree()
    # With overloads the last declaration is one of them: every one has the same parameters.
    stub = functions[name]
    assert parameters(stub) == runtime_parameters(getattr(native, name))


@pytest.mark.parametrize("name", sorted(public(n for n in dir(native)
                                                if inspect.isclass(getattr(native, n)))))
def test_class_members_match(name):
    _, classes = stub_tree()
    cls = getattr(native, name)
    stub = {n.name: n for n in classes[name].body if isinstance(n, ast.FunctionDef)}
    members = public(vars(cls))
    missing = members - set(stub)
    assert not missing, f"{name}: not in {STUBS.name}: {sorted(missing)}"
    for member in sorted(members):
        value = vars(cls)[member]
        if callable(value) and not isinstance(value, (staticmethod, classmethod)):
            try:
                signature = inspect.signature(value)
            except (TypeError, ValueError):
                continue
            runtime = [p for p in signature.parameters if p != "self"]
            assert parameters(stub[member]) == runtime, f"{name}.{member}"
