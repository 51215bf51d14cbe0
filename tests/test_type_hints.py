"""The public API of tde_core is annotated: every public function of every module, and every
public method of its public classes (`__init__` included), has a type on each parameter (self, cls
and *args, **kwargs aside) and on its return. A compiled kernel is checked through the Python
function behind it (jit.uncompiled)."""

from __future__ import annotations

import functools
import importlib
import inspect
import pkgutil

import tde_core
from tde_core.jit import uncompiled

EXEMPT_KINDS = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)


def modules() -> list:
    names = ["tde_core"] + sorted(m.name for m in pkgutil.walk_packages(tde_core.__path__, "tde_core."))
    return [importlib.import_module(name) for name in names]


def members(cls: type) -> list:
    """(name, function) of the public methods, properties and `__init__` a class defines itself."""
    out = []
    for name, member in vars(cls).items():
        if name.startswith("_") and name != "__init__":
            continue
        if isinstance(member, (staticmethod, classmethod)):
            member = member.__func__
        elif isinstance(member, property):
            member = member.fget
        elif isinstance(member, functools.cached_property):
            member = member.func
        if inspect.isfunction(member) and member.__module__ == cls.__module__:
            out.append((name, member))
    return out


def public_api(module) -> list:
    """(qualified name, function) of what `module` itself defines (not what it imports)."""
    out = []
    for name, obj in vars(module).items():
        if name.startswith("_"):
            continue
        fn = uncompiled(obj)  # a compiled kernel: its Python function
        if inspect.isfunction(fn) and fn.__module__ == module.__name__:
            out.append((f"{module.__name__}.{name}", fn))
        elif inspect.isclass(obj) and obj.__module__ == module.__name__:
            out += [(f"{module.__name__}.{name}.{attr}", m) for attr, m in members(obj)]
    return out


def missing_annotations(fn) -> list:
    """What of `fn`'s signature has no annotation: parameter names, and 'return'."""
    sig = inspect.signature(fn)
    params = list(sig.parameters.values())
    if params and params[0].name in ("self", "cls"):
        params = params[1:]
    missing = [p.name for p in params if p.kind not in EXEMPT_KINDS and p.annotation is inspect.Parameter.empty]
    if sig.return_annotation is inspect.Signature.empty:
        missing.append("return")
    return missing


def test_the_walk_finds_functions_methods_and_kernels():
    found = {name for module in modules() for name, _ in public_api(module)}
    for name in (
        "tde_core.model.mass_matrix",  # a function
        "tde_core.model.mass_matrix_kernel",  # a compiled kernel
        "tde_core.laws.law.TDELaw.__init__",  # a constructor
        "tde_core.laws.law.TDELaw.update",  # a method
        "tde_core.model.ArmModel.alpha",  # a cached property
    ):
        assert name in found, name
    assert "tde_core.laws.TDELaw.update" not in found  # re-exported, checked where it is defined


def test_every_public_function_and_method_is_annotated():
    problems = [
        f"{name}: {', '.join(missing)}"
        for module in modules()
        for name, fn in public_api(module)
        if (missing := missing_annotations(fn))
    ]
    assert not problems, f"{len(problems)} without annotations:\n" + "\n".join(problems)
