"""Packaging and README claims that can go stale: the version written once, ``py.typed``
shipped, the README's library snippet runs as printed, and its layering sentence ("Data
flows one way: ...") matches the imports in ``src/suspctl``.

Both README tests read the README when they run, so editing the text is enough to
change what they check.
"""

import importlib.util
import re
import tomllib

from conftest import ROOT

import suspctl

SRC = ROOT / "src" / "suspctl"
README = ROOT / "README.md"


def _import_graph():
    """``tools/import_graph.py`` (the script that prints the cycles), loaded as a module."""
    spec = importlib.util.spec_from_file_location("import_graph", ROOT / "tools" / "import_graph.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


IMPORT_GRAPH = _import_graph()


def _pyproject():
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))


def _readme_section(title: str) -> str:
    text = README.read_text(encoding="utf-8")
    assert f"## {title}" in text, f"README has no section {title!r}"
    return text.split(f"## {title}", 1)[1].split("\n## ", 1)[0]


def test_version_is_written_once():
    project = _pyproject()["project"]
    assert "version" not in project and "version" in project["dynamic"]
    attr = _pyproject()["tool"]["setuptools"]["dynamic"]["version"]["attr"]
    assert attr == "suspctl.__version__"
    assert re.fullmatch(r"\d+\.\d+\.\d+", suspctl.__version__)
    # No second copy anywhere in the package.
    copies = [p for p in SRC.rglob("*.py")
              if re.search(r"__version__\s*=", p.read_text(encoding="utf-8"))]
    assert copies == [SRC / "__init__.py"]


def test_py_typed_is_shipped():
    assert (SRC / "py.typed").is_file()
    assert "py.typed" in _pyproject()["tool"]["setuptools"]["package-data"]["suspctl"]


def test_numpydoc_is_in_the_test_extra():
    extra = _pyproject()["project"]["optional-dependencies"]["test"]
    assert any(re.match(r"numpydoc\b", req) for req in extra)


def test_the_readme_library_snippet_runs(tmp_path, monkeypatch, capsys):
    blocks = re.findall(r"```python\n(.*?)```", _readme_section("Using the library"),
                        flags=re.DOTALL)
    assert blocks, "the README's 'Using the library' section has no python block"
    monkeypatch.chdir(tmp_path)  # whatever it writes goes to a scratch folder
    for block in blocks:
        exec(compile(block, str(README), "exec"), {"__name__": "__readme__"})
    assert capsys.readouterr().out.strip(), "the snippet prints its results"


def _layers(text: str | None = None) -> list[set[str]]:
    """The layering sentence "Data flows one way: `a`/`b` -> `c` -> ..." (the README's
    unless ``text`` is given) as one set of module names per step."""
    if text is None:
        text = " ".join(_readme_section("Using the library").split())
    match = re.search(r"Data flows one way: (.*?)(?:\(|\.\s|\.$)", text)
    assert match, "the README's layering sentence ('Data flows one way: ...') is gone"
    steps = [set(re.findall(r"`([\w.]+)`", step)) for step in match.group(1).split("->")]
    assert len(steps) >= 4 and all(steps), steps
    return steps


def _step_of(module: str, layers: list[set[str]]) -> int | None:
    """The step of ``module`` (``suspctl.sim.batch``): that of the longest name the
    sentence gives that is the module or a package holding it (``sim``), else None."""
    parts = module.split(".")[1:]
    for k in range(len(parts), 0, -1):
        name = ".".join(parts[:k])
        for i, step in enumerate(layers):
            if name in step:
                return i
    return None


def _layering_problems(edges: dict, layers: list[set[str]]) -> list[str]:
    """Everything the sentence gets wrong about ``edges`` (module -> {module: [where]},
    as tools/import_graph.py builds them): a module it does not place, an import of a
    later step (at import time or inside a function alike), and every import loop."""
    problems = []
    for module in sorted(edges):
        if module != "suspctl" and _step_of(module, layers) is None:
            problems.append(f"the layering sentence does not say where {module} stands")
    for here, targets in sorted(edges.items()):
        for target, where in sorted(targets.items()):
            if target == "suspctl":  # the package root, for __version__ (its loaders are lazy)
                continue
            a, b = _step_of(here, layers), _step_of(target, layers)
            if a is not None and b is not None and b > a:
                problems.append(f"{here} (step {a}) imports {target} (step {b}): "
                                f"{', '.join(where)}")
    for cycle in IMPORT_GRAPH.cycles(edges):
        problems.append("import loop among " + ", ".join(cycle))
    return problems


def test_the_readme_layering_sentence_names_real_modules():
    for step in _layers():
        for name in step:
            path = SRC.joinpath(*name.split("."))
            assert path.with_suffix(".py").is_file() or (path / "__init__.py").is_file(), (
                f"the README's layering sentence names `{name}`, which is not a module of "
                "suspctl")


def test_the_readme_layering_sentence_is_true():
    """Every module stands in a step, every import -- at import time or inside a function,
    no exemptions -- comes from its own step or an earlier one, and no import loop
    exists (``python3 tools/import_graph.py`` prints the loops and where they are)."""
    problems = _layering_problems(IMPORT_GRAPH.graph(SRC), _layers())
    assert not problems, "the README says data flows one way, but:\n" + "\n".join(problems)


def test_the_import_check_sees_imports():
    # A parser that found nothing would make the layering test vacuous: it sees
    # import-time imports, imports inside functions, relative and absolute ones.
    edges = IMPORT_GRAPH.graph(SRC)
    assert "suspctl.plants.batch" in edges["suspctl.sim.batch"]
    assert any(w.endswith("(lazy)") for w in edges["suspctl.sim.response"]["suspctl.plotting"])
    assert "suspctl.analysis.modes" in edges["suspctl.design.result"]
    assert "suspctl.executor" in edges["suspctl.uncertain.sampling"]
    # importing a submodule runs its parent packages' __init__: those are edges too
    assert any("runs suspctl/design/__init__.py" in w
               for w in edges["suspctl.report.preview_rows"]["suspctl.design"])
    assert len(edges) > 90 and sum(map(len, edges.values())) > 350
    # the PEP 562 loaders import by string: those edges count too
    assert any("(import_module)" in w for w in edges["suspctl"]["suspctl.sim"])
    assert "suspctl.report.document" in edges["suspctl.report"]


def test_the_layering_check_catches_a_loop_and_an_upward_lazy_import(tmp_path):
    """A fake package with a lazy upward import and a loop: both are reported."""
    pkg = tmp_path / "suspctl"
    (pkg / "low").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "low" / "__init__.py").write_text("from .a import f\n")
    (pkg / "low" / "a.py").write_text("def f():\n    from ..high import g\n")
    (pkg / "low" / "b.py").write_text("from . import c\n")
    (pkg / "low" / "c.py").write_text("def h():\n    from suspctl.low import b\n")
    (pkg / "high.py").write_text("from suspctl.low.a import f\n\ndef g():\n    pass\n")
    edges = IMPORT_GRAPH.graph(pkg)
    problems = _layering_problems(edges, _layers("Data flows one way: `x` -> `y` -> `low` -> `high`. "))
    assert any("suspctl.low.a (step 2) imports suspctl.high (step 3)" in p
               and "(lazy)" in p for p in problems), problems
    assert "import loop among suspctl.low.b, suspctl.low.c" in problems, problems
    # (high imports suspctl.low.a, which runs suspctl/low/__init__.py on the way)
    assert "import loop among suspctl.high, suspctl.low, suspctl.low.a" in problems, problems
    # and a module the sentence does not place
    problems = _layering_problems(edges, _layers("Data flows one way: `x` -> `y` -> `low` -> `other`. "))
    assert "the layering sentence does not say where suspctl.high stands" in problems


def test_the_layering_check_sees_packages_run_on_the_way_and_imports_by_string(tmp_path):
    """Importing ``suspctl.mid.leaf`` runs ``suspctl/mid/__init__.py``: a loop through it
    is a loop; ``TYPE_CHECKING`` imports and imports by string (absolute, relative) count."""
    pkg = tmp_path / "suspctl"
    (pkg / "mid").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "low.py").write_text("def f():\n    from .mid.leaf import g\n")  # leaf alone is low
    (pkg / "mid" / "__init__.py").write_text("from .user import u\n")
    (pkg / "mid" / "leaf.py").write_text("def g():\n    pass\n")
    (pkg / "mid" / "user.py").write_text("from ..low import f\n\ndef u():\n    pass\n")
    (pkg / "typed.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                                  "    from .high import h\n")
    (pkg / "strings.py").write_text("import importlib\n\ndef s():\n"
                                    "    importlib.import_module('suspctl.high')\n"
                                    "    __import__('suspctl.mid.user')\n")
    (pkg / "relative.py").write_text("import importlib\n\ndef r():\n"
                                     "    importlib.import_module('.high', __package__)\n")
    (pkg / "high.py").write_text("def h():\n    pass\n")
    edges = IMPORT_GRAPH.graph(pkg)
    assert "suspctl.mid" in edges["suspctl.low"]
    assert "import loop among suspctl.low, suspctl.mid, suspctl.mid.user" in \
        _layering_problems(edges, _layers("Data flows one way: `x` -> `y` -> `low`/`mid` -> `high`. "))
    for module in ("typed", "strings", "relative"):
        assert "suspctl.high" in edges[f"suspctl.{module}"], module
    assert "suspctl.mid.user" in edges["suspctl.strings"]
    problems = _layering_problems(edges, _layers(
        "Data flows one way: `x` -> `typed`/`strings`/`relative` -> `low`/`mid` -> `high`. "))
    assert any(p.startswith("suspctl.typed (step 1) imports suspctl.high") for p in problems)
    assert any(p.startswith("suspctl.relative (step 1) imports suspctl.high") for p in problems)


def test_the_package_docstring_states_the_same_layering():
    package = " ".join((suspctl.__doc__ or "").split())
    assert _layers(package) == _layers(), "suspctl/__init__.py and the README disagree"


# ----------------------------------------------------------------- every README block
def _blocks() -> list[tuple[str, str, str]]:
    """Every fenced block of the README: (language, body, the text before it)."""
    text = README.read_text(encoding="utf-8")
    out = []
    for m in re.finditer(r"^```(\w*)\n(.*?)^```", text, flags=re.DOTALL | re.MULTILINE):
        out.append((m.group(1), m.group(2), text[max(0, m.start() - 400):m.start()]))
    return out


def _named_file(before: str, suffix: str):
    names = [n for n in re.findall(r"`([\w/.-]+" + re.escape(suffix) + r")`", before)
             if n.startswith(("examples/", "designs/"))]
    return ROOT / names[-1] if names else None


def test_the_readme_has_only_blocks_the_tests_know():
    kinds = {lang for lang, _, _ in _blocks()}
    assert kinds <= {"python", "sh", "toml", ""}, kinds


def test_every_readme_python_block_runs_or_is_its_files_excerpt(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # whatever a block writes goes to a scratch folder
    ran = excerpts = 0
    for lang, body, before in _blocks():
        if lang != "python":
            continue
        if "\n# ...\n" in body:  # "line for line" excerpt of a file named before it
            path = _named_file(before, ".py")
            assert path and path.is_file(), f"excerpt names no file: {before[-120:]!r}"
            lines = path.read_text(encoding="utf-8").splitlines()
            at = 0
            for line in body.splitlines():
                if line == "# ...":
                    continue
                assert line in lines[at:], (f"README excerpt of {path.name}: {line!r} is not "
                                            "in the file (in order)")
                at = lines.index(line, at) + 1
            excerpts += 1
        else:
            exec(compile(body, str(README), "exec"), {"__name__": "__readme__"})
            ran += 1
    assert ran >= 3 and excerpts >= 1
    assert capsys.readouterr().out.strip()


def test_every_readme_toml_block_is_the_file_it_names():
    import tomllib

    from suspctl import presets

    blocks = [(b, before) for lang, b, before in _blocks() if lang == "toml"]
    assert blocks
    for body, before in blocks:
        path = _named_file(before, ".toml")
        assert path is not None and path.read_text(encoding="utf-8") == body, path
        tomllib.loads(body)
        presets.load(path)  # and it is a valid car


def test_every_readme_shell_line_is_a_valid_command():
    """Shell blocks: every ``suspctl`` line parses with the real CLI, every file a line
    runs exists, every pip extra exists.  (The own-study paths run end to end in
    tests/test_new_user.py and test_the_readme_full_car_path_runs.)"""
    import shlex

    from suspctl.cli import _parser

    extras = _pyproject()["project"]["optional-dependencies"]
    checked = 0
    for lang, body, _ in _blocks():
        if lang != "sh":
            continue
        for raw in body.splitlines():
            for cmd in raw.split("#")[0].split("&&"):
                words = shlex.split(cmd)
                if not words:
                    continue
                if words[0] == "suspctl":
                    _parser().parse_args(words[1:])  # SystemExit on a wrong command
                    checked += 1
                elif words[0] in ("python", "python3") and words[1:2] != ["-m"]:
                    assert (ROOT / words[1]).is_file(), raw
                    checked += 1
                elif words[:4] == ["python3", "-m", "pip", "install"]:
                    for extra in re.findall(r"\[(\w+)\]", words[-1]):
                        assert extra in extras, raw
                    checked += 1
                elif words[:3] == ["python3", "-m", "pytest"]:
                    for w in words[3:]:
                        if w.endswith(".py") and "/" in w:
                            assert (ROOT / w).is_file(), raw
                    checked += 1
    assert checked >= 15


def test_the_readme_layout_names_real_folders():
    layout = next(b for lang, b, _ in _blocks() if lang == "" and "src/suspctl/" in b)
    for name in re.findall(r"^([\w.]+/)", layout, flags=re.MULTILINE):
        assert (ROOT / name).is_dir(), name
    for name in re.findall(r"^  (\w+)/", layout, flags=re.MULTILINE):
        assert (SRC / name).is_dir(), name


def test_the_readme_lists_every_parameter_field():
    import dataclasses

    from suspctl import params

    contracts = " ".join(_readme_section("Contracts (other code relies on these)").split())
    for cls in (params.QuarterCar, params.Corner, params.HalfCarPitch, params.HalfCarRoll,
                params.FullCar, params.Seat, params.Absorber):
        for f in dataclasses.fields(cls):
            assert f"`{f.name}`" in contracts, f"README Contracts do not list {cls.__name__}.{f.name}"


def test_the_readme_names_functions_that_exist():
    """Every dotted ``suspctl.x.y`` name in the README resolves (a module, or a name in
    one): the README once named ``suspctl.report.nonlinear_section`` as a function."""
    import importlib

    text = README.read_text(encoding="utf-8")
    names = set(re.findall(r"`(suspctl(?:\.\w+)+)(?:\(|`)", text))
    assert len(names) > 10
    for name in sorted(names):
        parts = name.split(".")
        for k in range(len(parts), 0, -1):
            try:
                obj = importlib.import_module(".".join(parts[:k]))
            except ModuleNotFoundError:
                continue
            for attr in parts[k:]:
                assert hasattr(obj, attr), f"README names {name}: no {attr!r}"
                obj = getattr(obj, attr)
            break


def _modules_without_a_job_line(root):
    """Modules under ``root`` whose docstring's first line does not say what they do in
    a sentence of its own (no docstring; a first line under 20 characters such as
    ``"Helpers."``; a summary that runs on to the next line, which ``pydoc.synopsis``
    and module indexes cut to a fragment)."""
    import ast

    out = []
    for path in sorted(root.rglob("*.py")):
        doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
        lines = doc.strip().split("\n")
        if (len(lines[0]) < 20 or not lines[0].rstrip().endswith((".", ":"))
                or (len(lines) > 1 and lines[1].strip())):
            out.append(str(path.relative_to(root)))
    return out


def test_every_module_says_its_one_job_in_its_first_line(tmp_path):
    assert _modules_without_a_job_line(SRC) == []
    (tmp_path / "bare.py").write_text("x = 1\n")
    (tmp_path / "vague.py").write_text('"""Helpers."""\n')
    (tmp_path / "fine.py").write_text('"""Exact simulation of linear plants."""\n')
    (tmp_path / "runs_on.py").write_text('"""Exact simulation of linear plants, one at a\n'
                                         'time or in batches."""\n')
    assert _modules_without_a_job_line(tmp_path) == ["bare.py", "runs_on.py", "vague.py"]


def test_the_executor_s_old_path_is_the_same_module():
    import suspctl.executor
    import suspctl.robustness.executor

    assert suspctl.robustness.executor is suspctl.executor


def test_the_readme_s_moved_modules_are_where_it_says():
    text = " ".join(_readme_section("Layout").split())
    moved = text.split("Modules that moved", 1)[1].split("old path still imports", 1)[0]
    pairs = re.findall(r"`([\w.]+)` -> `([\w.]+)`", moved)
    assert len(pairs) == 14, pairs
    for old, new in pairs:
        new = new if new.startswith("suspctl.") else f"suspctl.design.{new}"
        old = old if old.startswith("suspctl.") else f"suspctl.design.{old}"
        assert importlib.util.find_spec(new) is not None, new
        assert not (SRC.parent / (old.replace(".", "/") + ".py")).exists() \
            or old == "suspctl.robustness.executor", old
