"""Every public callable of ``contactsim`` carries type hints (STYLE: type hints on public
functions).

"Public" means: every function named in the ``__all__`` of a public module (no component of
its dotted name starts with ``_``), and every public method, ``__init__``, property getter,
class- and staticmethod defined on a class named in such an ``__all__``. Each must annotate
every parameter except ``self``/``cls``/``*args``/``**kwargs``, and its return (``__init__``
excepted). Names re-exported from other packages (numpy, ...) are not ours and are skipped.

Annotations are only checked for presence: forward references are written as strings
without a runtime import (tests/test_import_graph.py counts ``if TYPE_CHECKING:`` imports
as real ones), so they are not resolved here.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import types
from collections.abc import Callable, Iterator

import contactsim

#: areas (first name below ``contactsim`` of the module that *defines* the callable) not yet
#: held to the rule, because another change is rewriting them; the lead empties this set
#: once that work is merged
NOT_YET: set[str] = set()


def public_modules(package) -> list[str]:
    """Dotted names of ``package`` and of its submodules with no private component."""
    names = [package.__name__]
    for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
        parts = info.name.split(".")[1:]
        if not any(p.startswith("_") for p in parts):
            names.append(info.name)
    return names


def public_callables(module) -> Iterator[tuple[str, Callable]]:
    """``(public name, function)`` for the functions and class members ``module`` exports."""
    for attr in getattr(module, "__all__", []):
        obj = getattr(module, attr)
        qual = f"{module.__name__}.{attr}"
        if inspect.isfunction(obj):
            yield qual, obj
        elif inspect.isclass(obj):
            for key, member in vars(obj).items():
                if key.startswith("_") and key != "__init__":
                    continue
                if isinstance(member, classmethod | staticmethod):
                    member = member.__func__
                elif isinstance(member, property):
                    member = member.fget
                if inspect.isfunction(member):
                    yield f"{qual}.{key}", member


def missing_hints(func: Callable) -> list[str]:
    """Names of the unannotated parameters of ``func``, plus ``"return"`` if needed."""
    sig = inspect.signature(func)
    skip_kinds = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)
    out = [
        p.name
        for p in sig.parameters.values()
        if p.name not in ("self", "cls")
        and p.kind not in skip_kinds
        and p.annotation is inspect.Parameter.empty
    ]
    if sig.return_annotation is inspect.Signature.empty and func.__name__ != "__init__":
        out.append("return")
    return out


def unannotated(package, not_yet=frozenset()) -> dict[str, list[str]]:
    """Defining location -> missing hints, for every public callable of ``package`` that
    lacks some; callables defined in an area of ``not_yet`` are left out."""
    found: dict[str, list[str]] = {}
    seen: set[int] = set()
    for name in public_modules(package):
        module = importlib.import_module(name)  # an import error fails the test
        for public, func in public_callables(module):
            if id(func) in seen:
                continue
            seen.add(id(func))
            where = func.__module__ or ""
            if not where.startswith(package.__name__ + ".") and where != package.__name__:
                continue
            area = where.split(".")[1] if "." in where else ""
            if area in not_yet:
                continue
            gaps = missing_hints(func)
            if gaps:
                found[f"{where}.{func.__qualname__} (as {public})"] = gaps
    return found


def test_public_callables_have_type_hints():
    found = unannotated(contactsim, NOT_YET)
    lines = [f"  {name}: {', '.join(gaps)}" for name, gaps in sorted(found.items())]
    assert not found, f"{len(found)} public callable(s) lack type hints:\n" + "\n".join(lines)


def test_not_yet_names_real_areas():
    """Every area in NOT_YET is a public subpackage that is walked (a typo skips nothing)."""
    walked = {name.split(".")[1] for name in public_modules(contactsim) if "." in name}
    assert NOT_YET <= walked, NOT_YET - walked


def test_checker_flags_each_kind_of_gap():
    """A planted function, method, property, classmethod and ``__init__`` without hints
    are reported; annotated ones, ``*args``/``**kwargs`` and ``__init__``'s return are not."""

    def bare(x, *args, y=1, **kwargs):
        return x

    def hinted(x: int, *args, y: int = 1, **kwargs) -> int:
        return x

    class Thing:
        def __init__(self, a):
            self.a = a

        def method(self, b: int):
            return b

        @property
        def prop(self):
            return self.a

        @classmethod
        def make(cls, a) -> Thing:
            return cls(a)

        @staticmethod
        def ok(a: int) -> int:
            return a

        def _private(self, z):
            return z

    assert missing_hints(bare) == ["x", "y", "return"]
    assert missing_hints(hinted) == []

    module = types.ModuleType("fake")
    module.__all__ = ["bare", "hinted", "Thing"]
    module.bare, module.hinted, module.Thing = bare, hinted, Thing
    got = {name: missing_hints(f) for name, f in public_callables(module)}
    assert got == {
        "fake.bare": ["x", "y", "return"],
        "fake.hinted": [],
        "fake.Thing.__init__": ["a"],
        "fake.Thing.method": ["return"],
        "fake.Thing.prop": ["return"],
        "fake.Thing.make": ["a"],
        "fake.Thing.ok": [],
    }
