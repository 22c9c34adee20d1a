"""The native module granular._cpp documents itself: every class has a
docstring and every bound function names its arguments (no arg0, arg1 in
the signatures that help() and the documentation show)."""

import inspect

import granular._cpp as native


def members(module, prefix="_cpp"):
    for name in dir(module):
        if name.startswith("__"):
            continue
        obj = getattr(module, name)
        full = f"{prefix}.{name}"
        if inspect.ismodule(obj) and obj.__name__.startswith("granular._cpp"):
            yield from members(obj, full)
        elif inspect.isclass(obj):
            yield full, obj
            for attr, member in vars(obj).items():
                if not attr.startswith("_") or attr == "__init__":
                    yield f"{full}.{attr}", member
        elif callable(obj):
            yield full, obj


def test_every_native_class_has_a_docstring():
    bare = [name for name, obj in members(native) if inspect.isclass(obj) and not (obj.__doc__ or "").strip()]
    assert not bare, bare


def test_every_native_function_names_its_arguments():
    unnamed = [
        name
        for name, obj in members(native)
        if not inspect.isclass(obj) and "arg0" in (getattr(obj, "__doc__", None) or "")
    ]
    assert not unnamed, unnamed
