"""Every example of the documentation runs as written.

- the ``>>>`` examples of every docstring of the installed package (doctest, ELLIPSIS and
  NORMALIZE_WHITESPACE), module by module;
- the code blocks of every page of ``docs/`` in order, one namespace per page: ``pycon``
  blocks as doctests (their output checked), ``python`` blocks executed, and in ``console``
  blocks every ``$ kds ...`` command run through :func:`kds.cli.main`, its exit status 0 (2 when
  the expected output is a ``kds: error``) and each expected output line found in what it
  printed. Not run there: ``pip`` and ``python -m sphinx`` lines (CI runs them itself) and the
  ``kds reproduce`` and ``kds study`` commands, whose full runs take minutes;
  ``tests/test_reproduce.py`` and ``tests/test_study.py`` run them on small inputs. ``toml``
  blocks must parse, and a study spec among them must validate.
"""

from __future__ import annotations

import contextlib
import doctest
import importlib
import io
import pkgutil
import re
import shlex
import shutil
import tomllib
from pathlib import Path

import pytest

import kds
from kds import study
from kds.cli import main

DOCS = Path(__file__).resolve().parent.parent / "docs"
PAGES = sorted(
    p.relative_to(DOCS).as_posix()
    for p in DOCS.rglob("*.md")
    if not {"_build", "generated"} & set(p.relative_to(DOCS).parts)
)
MODULES = sorted(
    name
    for _, name, _ in pkgutil.walk_packages(kds.__path__, "kds.")
    if not name.endswith("__main__")  # running it is the CLI itself
)
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE  # as pyproject's doctest_optionflags
#: Commands of console blocks that are not run here (see the module docstring).
SLOW_COMMANDS = {"reproduce", "study"}
FENCE = re.compile(r"^```([\w{}-]*)[^\n]*\n(.*?)^```", re.S | re.M)


def _run_doctest(test: doctest.DocTest) -> None:
    out = io.StringIO()
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    runner.run(test, out=out.write, clear_globs=False)
    assert runner.failures == 0, out.getvalue()


@pytest.mark.parametrize("module_name", ["kds", *MODULES])
def test_docstring_examples_run(module_name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # an example may write files
    module = importlib.import_module(module_name)
    for test in doctest.DocTestFinder().find(module, module_name):
        if test.examples:
            _run_doctest(test)


def _run_console(block: str, where: str) -> None:
    lines = block.splitlines()
    for i, line in enumerate(lines):
        if not line.startswith("$ kds"):
            continue
        argv = shlex.split(line[2:], comments=True)[1:]
        expected = []
        for following in lines[i + 1 :]:
            if following.startswith("$"):
                break
            if following.strip():
                expected.append(following.strip())
        if argv and argv[0] in SLOW_COMMANDS:
            continue
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                status = main(argv)
            except SystemExit as exc:  # --version and --help exit from argparse
                status = int(exc.code or 0)
        printed = out.getvalue() + err.getvalue()
        wanted = 2 if any(e.startswith("kds: error") for e in expected) else 0
        assert status == wanted, f"{where}: `{line}` exited {status}:\n{printed}"
        for text in expected:
            assert text in printed, f"{where}: `{line}` did not print {text!r}:\n{printed}"


@pytest.mark.parametrize("page", PAGES)
def test_page_examples_run(page, tmp_path, monkeypatch):
    # The outputs of long documented runs that a page reads back (docs/data) are in its cwd.
    if (DOCS / "data").is_dir():
        shutil.copytree(DOCS / "data", tmp_path, dirs_exist_ok=True)
    monkeypatch.chdir(tmp_path)
    source = (DOCS / page).read_text(encoding="utf-8")
    namespace: dict[str, object] = {"__name__": f"docs/{page}"}
    parser = doctest.DocTestParser()
    for match in FENCE.finditer(source):
        kind, block = match.group(1), match.group(2)
        line = source.count("\n", 0, match.start()) + 1
        where = f"docs/{page}:{line}"
        if kind == "pycon":
            test = parser.get_doctest(block, namespace, where, str(DOCS / page), line)
            _run_doctest(test)
            namespace.update(test.globs)
        elif kind == "python":
            exec(compile(block, where, "exec"), namespace)
        elif kind == "console":
            _run_console(block, where)
        elif kind == "toml":  # a file's content: valid TOML, and a valid study spec if it is one
            document = tomllib.loads(block)
            if "study" in document:
                study.Study.from_dict(document)


def test_the_model_specification_is_installed_with_the_package():
    from importlib.resources import files

    text = files("kds").joinpath("MODEL.md").read_text(encoding="utf-8")
    assert text.startswith("# The KDS full-car model")


def test_every_page_is_in_the_table_of_contents():
    index = (DOCS / "index.md").read_text(encoding="utf-8")
    toctree = index.split("```{toctree}", 1)[1].split("```", 1)[0]
    entries = [e.strip() for e in toctree.splitlines() if e.strip() and not e.startswith(":")]
    assert "*" in entries  # every top-level page joins by the glob
    for page in PAGES:
        name = page.removesuffix(".md")
        if "/" in name and name != "index":
            assert name in entries, f"{page} is not listed in docs/index.md"
