"""The documentation runs as written and agrees with the package.

* Every ```python block of README.md, docs/*.md and the bundled data's README files runs: the blocks of one file in order, in one
  fresh namespace, with the working directory in a temporary directory.  A block that is
  intentionally not runnable is fenced as ```python no-run (kept rare: at most two in all).
* Where a line's trailing comment starts with a number or a list of numbers (``f["Fy"]  # [-2518,
  -6321, -6838] N``), the line's value equals those numbers to the digits written.
* Relative links in the docs point at files that exist; nothing points at ``../shared`` (a user's
  clone does not have it).
* docs/cli.md's command table agrees with ``camber.cli.build_parser()``: every command marked
  available exists with every option listed, every command marked planned does not (yet), and
  every command the parser has is documented.
* Every name in ``camber.__all__`` resolves (the README's ``camber.fit`` was once missing).
"""

from __future__ import annotations

import ast
import math
import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
DOC_FILES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *sorted((ROOT / "camber" / "data").rglob("README.md"))]
FENCE = re.compile(r"^```python([^\n]*)\n(.*?)^```", re.S | re.M)
NUMBER = r"-?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
#: a trailing comment that states the value: "# 7897 N", "# [-2518, -6321, -6838] N", "# 0.090 m"
STATED = re.compile(rf"#\s*(\[\s*{NUMBER}(?:\s*,\s*{NUMBER})*\s*\]|{NUMBER})(?![\w.])")
MAX_NO_RUN = 2


def python_blocks(path: Path) -> list[tuple[int, str, str]]:
    """``(first line number, info string, code)`` of every ```python block of a Markdown file."""
    text = path.read_text()
    return [(text[:m.start()].count("\n") + 2, m.group(1).strip(), m.group(2)) for m in FENCE.finditer(text)]


def _stated_numbers(comment_match: re.Match) -> list[str]:
    return re.findall(NUMBER, comment_match.group(1))


def _tolerance(number: str) -> float:
    """Half a unit in the last digit written (``0.090`` -> 5e-4, ``7897`` -> 0.5, ``1e-14`` -> 0.5e-14)."""
    mantissa, _, exponent = number.lower().partition("e")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return 0.5 * 10.0 ** (-decimals + (int(exponent) if exponent else 0))


def _check_stated(value, numbers: list[str], where: str) -> None:
    got = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
    assert got.size >= len(numbers), f"{where}: documents {len(numbers)} values, the code gives {got.size}"
    for g, n in zip(got, numbers):
        assert math.isfinite(g) and abs(g - float(n)) <= _tolerance(n) * (1 + 1e-9), \
            f"{where}: the docs say {n}, the code gives {g:.6g}"


def run_blocks(path: Path) -> int:
    """Run the file's blocks in order in one namespace; returns how many stated values were checked."""
    namespace: dict = {"__name__": "__main__"}
    checked = 0
    for line0, info, code in python_blocks(path):
        if "no-run" in info:
            continue
        tree = ast.parse(code, filename=f"{path.name}:{line0}")
        lines = code.splitlines()
        for stmt in tree.body:
            where = f"{path.relative_to(ROOT)}:{line0 + stmt.lineno - 1}"
            last = lines[stmt.end_lineno - 1]
            comment = STATED.match(last[last.index("#"):]) if "#" in last else None
            module = ast.Module(body=[stmt], type_ignores=[])
            target = None
            if comment and isinstance(stmt, ast.Expr):
                target = "__doc_value__"
                assign = ast.copy_location(ast.Assign(targets=[ast.Name(target, ast.Store())], value=stmt.value), stmt)
                module = ast.fix_missing_locations(ast.Module(body=[assign], type_ignores=[]))
            elif comment and isinstance(stmt, ast.Assign) and len(stmt.targets) == 1 \
                    and isinstance(stmt.targets[0], ast.Name):
                target = stmt.targets[0].id
            try:
                exec(compile(module, where, "exec"), namespace)
            except Exception as exc:
                raise AssertionError(f"{where}: the documented example fails: {type(exc).__name__}: {exc}") from exc
            if target is not None and namespace.get(target) is not None:
                _check_stated(namespace[target], _stated_numbers(comment), where)
                checked += 1
    return checked


def test_readme_has_python_examples():
    assert len(python_blocks(ROOT / "README.md")) >= 3


def test_no_run_blocks_are_rare():
    marked = [(p.name, line) for p in DOC_FILES for line, info, _ in python_blocks(p) if "no-run" in info]
    assert len(marked) <= MAX_NO_RUN, f"too many ```python no-run blocks: {marked}"


@pytest.mark.parametrize("path", [p for p in DOC_FILES if python_blocks(p)], ids=lambda p: str(p.relative_to(ROOT)))
def test_python_examples_run_as_written(path, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    import matplotlib

    backend = matplotlib.get_backend()
    checked = run_blocks(path)
    import matplotlib.pyplot as plt

    plt.close("all")
    assert matplotlib.get_backend() == backend
    if path == ROOT / "README.md":
        assert checked >= 5, "the README's stated numbers are no longer checked"


# --- the checker itself catches stale numbers --------------------------------------------------

def test_stated_number_checker_catches_a_stale_value(tmp_path):
    doc = tmp_path / "stale.md"
    doc.write_text("```python\nx = 2.0 * 3.5      # 7.0\ny = [1.25, 2.5]\ny                # [1.25, 2.6]\n```\n")
    global ROOT
    saved, ROOT = ROOT, tmp_path
    try:
        with pytest.raises(AssertionError, match=r"stale.md:4: the docs say 2.6, the code gives 2.5"):
            run_blocks(doc)
        doc.write_text("```python\nx = 2.0 * 3.5      # 7.0\nx + 0.04           # 7.0 (to the digit written)\n```\n")
        assert run_blocks(doc) == 2
        doc.write_text("```python\nimport camber\ncamber.no_such_function()\n```\n")
        with pytest.raises(AssertionError, match=r"stale.md:3: the documented example fails: AttributeError"):
            run_blocks(doc)
    finally:
        ROOT = saved


@pytest.mark.parametrize("number, tol", [("7897", 0.5), ("0.090", 5e-4), ("-6321", 0.5), ("1e-14", 0.5e-14),
                                         ("1.5e3", 50.0)])
def test_tolerance_is_half_the_last_digit(number, tol):
    assert _tolerance(number) == pytest.approx(tol)


# --- links and the command-line contract --------------------------------------------------------

@pytest.mark.parametrize("path", DOC_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_docs_never_point_outside_the_repository(path):
    text = path.read_text()
    assert "../shared" not in text and "shared/DESIGN" not in text, f"{path.name} points at ../shared"
    assert "/work/" not in text, f"{path.name} names a path of the developers' machine"
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
        if re.match(r"[a-z]+://", target):
            continue
        assert (path.parent / target).exists(), f"{path.name}: link to {target}, which does not exist"


def test_readme_links_the_conventions_and_cli_pages():
    text = (ROOT / "README.md").read_text()
    assert "docs/conventions.md" in text and "docs/cli.md" in text


def _subcommands(parser) -> dict:
    subs = [a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction"]
    return dict(subs[0].choices) if subs else {}


def _options(parser) -> set[str]:
    return {o for a in parser._actions for o in a.option_strings}


def _cli_table() -> list[tuple[list[str], set[str], str]]:
    """(command path, options, status) of every row of docs/cli.md's command table."""
    rows = []
    for line in (ROOT / "docs" / "cli.md").read_text().splitlines():
        m = re.match(r"\|\s*`camber ([^`]*)`\s*\|\s*(available|planned)\s*\|", line)
        if not m:
            continue
        words = m.group(1).split()
        path = []
        for w in words:
            if not re.fullmatch(r"[a-z][a-z0-9_-]*", w):
                break
            path.append(w)
        rows.append((path, set(re.findall(r"--[a-z][a-z-]*", m.group(1))), m.group(2)))
    return rows


def _resolve(parser, path):
    for word in path:
        subs = _subcommands(parser)
        if word not in subs:
            return None
        parser = subs[word]
    return parser


def test_cli_doc_table_matches_the_parser():
    from camber.cli import build_parser

    parser = build_parser()
    rows = _cli_table()
    assert len(rows) >= 10
    documented = set()
    for path, options, status in rows:
        sub = _resolve(parser, path)
        name = " ".join(["camber", *path])
        if status == "available":
            assert sub is not None, f"docs/cli.md: '{name}' is marked available but the CLI has no such command"
            missing = options - _options(sub)
            assert not missing, f"docs/cli.md: '{name}' documents {sorted(missing)}, which the CLI does not accept"
            documented.add(tuple(path))
        else:
            assert sub is None or not options <= _options(sub), \
                f"docs/cli.md: '{name} {' '.join(sorted(options))}' is marked planned but exists: mark it available"
    for name, sub in _subcommands(parser).items():
        children = _subcommands(sub)
        for path in ([(name, c) for c in children] if children else [(name,)]):
            assert path in documented, f"'camber {' '.join(path)}' is not documented in docs/cli.md"


def test_every_public_name_resolves():
    import camber

    for name in camber.__all__:
        assert getattr(camber, name) is not None, name
    assert callable(camber.fit) and camber.fit.__module__ == "camber.fitting"
