"""No god modules: every module of ``workbench`` stays at most :data:`MAX_LINES` lines (DESIGN.md).

A module that grows past the limit is split along a real seam (one concept per module; a
stage's helpers go into a sibling module named for what they hold), not trimmed to pass.
"""

from __future__ import annotations

from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "workbench"

MAX_LINES = 400

#: Modules over the limit that another engineer is splitting in the same session, with the
#: length they may not exceed meanwhile. Delete an entry once its module is split.
BEING_SPLIT: dict[str, int] = {
}


def module_lengths(root: Path = PACKAGE) -> dict[str, int]:
    """Lines of every ``.py`` file under ``root`` (as ``wc -l`` counts them), by path relative to ``root``."""
    return {p.relative_to(root).as_posix(): len(p.read_text(encoding="utf-8").splitlines())
            for p in sorted(root.rglob("*.py"))}


def too_long(lengths: dict[str, int]) -> list[str]:
    return [f"{path}: {n} lines (limit {BEING_SPLIT.get(path, MAX_LINES)})" for path, n in lengths.items()
            if n > BEING_SPLIT.get(path, MAX_LINES)]


def test_no_module_is_over_the_line_limit():
    bad = too_long(module_lengths())
    assert not bad, "modules over the line limit (split them along a seam):\n" + "\n".join(bad)


def test_the_check_sees_a_long_module(tmp_path):
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "big.py").write_text("x = 1\n" * (MAX_LINES + 1))
    (tmp_path / "pkg" / "small.py").write_text("x = 1\n" * MAX_LINES)
    lengths = module_lengths(tmp_path)
    assert lengths == {"pkg/big.py": MAX_LINES + 1, "pkg/small.py": MAX_LINES}
    assert too_long(lengths) == [f"pkg/big.py: {MAX_LINES + 1} lines (limit {MAX_LINES})"]
