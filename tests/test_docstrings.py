"""Every public object documents every parameter, and every module's doctests run.

In the style of python-control's ``test_docstrings.py``: for every public module of
suspctl (packages walked; modules with a ``_private`` part in their name skipped), every
name in ``__all__`` that the module defines -- function, class, and the class's public
methods (static and class methods included) -- has a numpydoc docstring, and every
parameter of its signature appears under ``Parameters`` or ``Other Parameters``
(dataclasses may document their fields under ``Attributes``). A name re-exported from a
private module is checked where it is exported. One test per object, so a failure names
the object and the parameters it leaves out.

The doctests of every module (private ones included) run here too, so an example in a
docstring that stops working fails CI.
"""

from __future__ import annotations

import doctest
import importlib
import inspect
import pkgutil
import warnings

import pytest
from numpydoc.docscrape import ClassDoc, FunctionDoc

import suspctl

DOCTEST_FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def _is_private(module_name: str) -> bool:
    return any(part.startswith("_") for part in module_name.split("."))


def _all_module_names() -> list[str]:
    names = [suspctl.__name__]
    names += [m.name for m in pkgutil.walk_packages(suspctl.__path__, "suspctl.")]
    return sorted(names)


def _public_modules():
    for name in _all_module_names():
        if not _is_private(name):
            yield importlib.import_module(name)


def _methods(cls):
    """The public methods a class defines itself (not inherited), unwrapped."""
    for name, attr in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(attr, (staticmethod, classmethod)):
            attr = attr.__func__
        if inspect.isfunction(attr):
            yield name, attr


def _targets() -> dict[str, object]:
    """Qualified name -> object for every public function, class and method."""
    found: dict[str, object] = {}
    seen: set[int] = set()
    for mod in _public_modules():
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name, None)
            home = getattr(obj, "__module__", None)
            # Checked in the module that defines it, or here when its home is private.
            if home != mod.__name__ and not (
                    home and home.startswith("suspctl.") and _is_private(home)):
                continue
            if not (inspect.isfunction(obj) or inspect.isclass(obj)) or id(obj) in seen:
                continue
            seen.add(id(obj))
            found[f"{mod.__name__}.{name}"] = obj
            if inspect.isclass(obj):
                for mname, meth in _methods(obj):
                    found[f"{mod.__name__}.{name}.{mname}"] = meth
    return found


def _documented(obj) -> set[str]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numpydoc warns on unknown sections
        if inspect.isclass(obj):
            doc = ClassDoc(obj, config={"show_class_members": False})
            sections = ("Parameters", "Other Parameters", "Attributes")
        else:
            doc = FunctionDoc(obj)
            sections = ("Parameters", "Other Parameters")
    names = set()
    for section in sections:
        for param in doc[section]:
            names.update(n.strip().lstrip("*") for n in param.name.split(","))
    return names


def docstring_problem(obj) -> str | None:
    """What is wrong with ``obj``'s docstring, or None when every parameter is documented."""
    if not inspect.getdoc(obj):
        return "no docstring"
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):  # a builtin-backed signature: nothing to compare
        return None
    params = [p.name for p in sig.parameters.values() if p.name not in ("self", "cls")]
    missing = [p for p in params if p not in _documented(obj)]
    return f"undocumented parameters: {', '.join(missing)}" if missing else None


TARGETS = _targets()


def _doctests() -> dict[str, list[doctest.DocTest]]:
    by_module = {}
    finder = doctest.DocTestFinder()
    for name in _all_module_names():
        tests = [t for t in finder.find(importlib.import_module(name)) if t.examples]
        if tests:
            by_module[name] = tests
    return by_module


DOCTESTS = _doctests()


def _run_doctests(module_name: str) -> list[str]:
    """Failure reports of the module's doctests (empty when all pass)."""
    reports = []
    for test in DOCTESTS[module_name]:
        runner = doctest.DocTestRunner(optionflags=DOCTEST_FLAGS)
        out: list[str] = []
        result = runner.run(test, out=out.append, clear_globs=True)
        if result.failed:
            reports.append("".join(out))
    return reports


def test_the_walk_finds_the_public_api():
    # A walk that silently found nothing would make every test below vacuous.
    assert len(TARGETS) > 200
    assert "suspctl.sim.single.simulate" in TARGETS
    assert "suspctl.sim.batch.simulate_batch" in TARGETS


def test_the_check_catches_an_undocumented_parameter():
    def documented(a, b):
        """Add.

        Parameters
        ----------
        a : float
            First term [m].
        """

    def bare(a):
        pass

    assert docstring_problem(documented) == "undocumented parameters: b"
    assert docstring_problem(bare) == "no docstring"


@pytest.mark.parametrize("name", sorted(TARGETS))
def test_every_parameter_documented(name):
    problem = docstring_problem(TARGETS[name])
    assert problem is None, f"{name}: {problem}"


def test_doctests_are_found():
    assert len(DOCTESTS) >= 3, sorted(DOCTESTS)


@pytest.mark.parametrize("module_name", sorted(DOCTESTS))
def test_doctests_pass(module_name):
    failures = _run_doctests(module_name)
    assert not failures, "\n".join(failures)
