"""The throughput benchmark (``python -m benchmarks.throughput``): its quick run, the
Before/after section of ``--against REV`` and the self-contained timing child."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from benchmarks.throughput import against, headline, report
from benchmarks.throughput.naive import naive_agreement

ROOT = Path(__file__).resolve().parents[1]
PAGE = """# Performance

intro

## Memory

numbers
"""


def _run(*args, timeout=300):
    cmd = [sys.executable, "-m", "benchmarks.throughput", *map(str, args)]
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout)


def _worktrees() -> str:
    return against.git("worktree", "list", "--porcelain")


def test_quick_run_writes_its_table_and_keeps_a_before_after_section(tmp_path):
    """The benchmark runs end to end (tiny sizes: this checks it, not the speed)."""
    out = tmp_path / "PERFORMANCE.md"
    out.write_text(PAGE + "\n## Before/after\n\nkept table\n")
    done = _run("--quick", "--no-ppo", "--output", out)
    assert done.returncode == 0, done.stderr
    text = out.read_text()
    assert "python -m benchmarks.throughput" in text and "intro" not in text
    for row in ("naive reference", "scalar env + NSSTC", "vector env + NSSTC", "N=1024"):
        assert row in text
    assert "## Memory" in text and "| RSS [MiB] |" in text
    assert "## The benchmark itself" in text
    for policy in ("NSSTC (paper controller)", "shipped tuning agent"):
        assert f"| {policy} | vector | 4 |" in text and f"| {policy} | scalar | 1 |" in text
        assert f"| benchmark, {policy}: vector / scalar episodes/s |" in text
    assert text.endswith("## Before/after\n\nkept table\n")


def test_benchmark_only_prints_the_benchmark_rows_and_writes_no_page(tmp_path, capsys):
    from benchmarks.throughput.__main__ import main

    assert main(["--benchmark-only", "--quick", "--output", str(tmp_path / "P.md")]) == 0
    out = capsys.readouterr().out
    assert "NSSTC (paper controller)     vector         4" in out
    assert "shipped tuning agent         scalar         1" in out
    assert "vector / scalar episodes/s" in out and "(target 30:" in out
    assert not (tmp_path / "P.md").exists()


def test_naive_reference_is_the_same_model():
    assert naive_agreement() < 1e-12


def test_before_after_section_is_replaced_not_duplicated():
    first = report.merge_section(PAGE, "## Before/after\n\none\n")
    assert first == PAGE + "\n## Before/after\n\none\n"
    second = report.merge_section(first, "## Before/after\n\ntwo\n")
    assert second.count("## Before/after") == 1 and "one" not in second and "two" in second
    middle = PAGE.replace("## Memory", "## Before/after\n\nold\n\n## Memory")
    rest, section = report.split_section(middle)
    assert section == "## Before/after\n\nold\n" and rest == PAGE
    assert report.merge_section("", "## Before/after\n\nx\n").startswith("\n## Before/after")


def _old_layout_revision() -> str:
    """The last commit whose benchmarks/throughput.py is the single-file script."""
    removed = against.git("log", "-1", "--format=%H", "--diff-filter=D", "--",
                          "benchmarks/throughput.py")  # fmt: skip
    if not removed:
        pytest.skip("no commit with the single-file benchmark in this clone's history")
    return removed + "^"


def test_against_an_old_revision_writes_before_after_and_removes_its_worktree(tmp_path):
    rev = _old_layout_revision()
    out = tmp_path / "PERFORMANCE.md"
    out.write_text(PAGE)
    before = _worktrees()
    done = _run("--against", rev, "--quick", "--output", out)
    assert done.returncode == 0, done.stderr
    assert _worktrees() == before
    text = out.read_text()
    assert text.startswith(PAGE) and text.count("## Before/after") == 1
    commit = against.git("rev-parse", rev)
    assert f"`python -m benchmarks.throughput --against {rev}`" in text
    assert f"`{commit[:10]}`" in text and "the working tree (HEAD" in text
    for quantity in ("scalar env DPCrane-v0: env steps/s",
                     "vector env + NSSTC (DPCraneResidual-v0), N=1024: substeps/s",
                     "vector + NSSTC / scalar env (substeps/s)"):  # fmt: skip
        assert f"| {quantity} |" in text


def test_against_an_unknown_revision_names_the_flag():
    before = _worktrees()
    done = _run("--against", "no-such-revision-xyz", "--quick")
    assert done.returncode != 0 and "--against" in done.stderr
    assert "no-such-revision-xyz" in done.stderr
    assert _worktrees() == before


def test_a_revision_without_the_headline_envs_fails_with_the_childs_error(tmp_path):
    first = against.git("rev-list", "--max-parents=0", "HEAD").split()[0]
    try:  # git grep fails when nothing matches
        against.git("grep", "-l", "DPCraneResidual-v0", first, "--", "crane_gym")
        pytest.skip("this history's first commit already has the residual env")
    except RuntimeError:
        pass
    before = _worktrees()
    done = _run("--against", first, "--quick", "--output", tmp_path / "PERFORMANCE.md")
    assert done.returncode != 0 and "the headline child stopped" in done.stderr
    assert "DPCraneResidual" in done.stderr  # the first commit predates the residual env
    assert _worktrees() == before and not (tmp_path / "PERFORMANCE.md").exists()


def test_a_child_that_imports_crane_gym_from_elsewhere_is_refused(tmp_path):
    """An empty tree: its child cannot time that side's code, so the run stops."""
    side = against.Revision("empty", "0" * 40, "", tmp_path)
    with pytest.raises(RuntimeError, match="crane_gym"):
        against.Child(side, tmp_path / "child.log").close()


def test_the_timing_child_uses_only_gymnasium_numpy_and_crane_gym():
    """So it runs unchanged against any revision (none has to ship this package)."""
    tree = ast.parse(Path(headline.__file__).read_text())
    modules = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            assert node.level == 0, "no relative imports: it runs as a plain script"
            modules.add(node.module.split(".")[0])
        elif isinstance(node, ast.Import):
            modules.update(a.name.split(".")[0] for a in node.names)
    third_party = modules - set(sys.stdlib_module_names)
    assert third_party == {"gymnasium", "numpy", "crane_gym"}, third_party
