"""The README says what the code does: its layout names what is there, and the figures it
quotes are what the commands print today."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import cablelift

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _layout() -> list[str]:
    block = README.split("## Layout", 1)[1].split("## ", 1)[0]
    paths: list[str] = []
    parent = ""
    for line in block.splitlines():
        m = re.match(r"^    (\s*)(\S+/|\S+\.(?:toml|md)|scripts/test)\s", line + " ")
        if not m:
            continue
        indent, path = m.groups()
        if indent:
            paths.append(parent + path)
        else:
            parent = path
            paths.append(path)
    return paths


def test_every_path_of_the_layout_exists_and_every_core_module_is_in_it() -> None:
    paths = _layout()
    assert len(paths) > 10, paths
    for p in paths:
        assert (ROOT / p).exists(), f"the README's layout names {p}, which does not exist"
    core = ROOT / "crates" / "cablelift-core" / "src"
    for module in sorted(d.name for d in core.iterdir() if d.is_dir()):
        assert f"crates/cablelift-core/src/{module}/" in paths, f"src/{module}/ is missing from the layout"


def test_the_quoted_lissajous_errors_are_what_fly_returns() -> None:
    line = next(l for l in README.splitlines() if l.startswith("summary.rmse"))
    quoted = {k: float(v) for k, v in re.findall(r'"(\w+)": ([0-9.]+)', line)}
    assert set(quoted) >= {"x", "y", "z"}
    rmse = cablelift.fly(cablelift.load_config("lissajous")).rmse
    for axis, value in quoted.items():
        assert f"{rmse[axis]:.4f}" == f"{value:.4f}", f"README says {axis} {value}, fly gives {rmse[axis]:.4f}"


@pytest.mark.parametrize(("mass", "share", "accepted"), [(None, "77 %", True), ("0.5", "96.8 %", True),
                                                         ("0.53", "99.1 %", False)])
def test_the_quoted_thrust_shares_are_what_validation_finds(mass: str | None, share: str, accepted: bool) -> None:
    assert share in README
    config = cablelift.load_config("circle")
    if mass is None:
        assert not config.warnings  # 77 % at hover: below the warning
        return
    if accepted:
        assert share in config.with_overrides({"payload.mass": float(mass)}).warnings[0]
    else:
        with pytest.raises(cablelift.ModelError, match=share.replace(" ", " ").replace("%", "%")):
            config.with_overrides({"payload.mass": float(mass)})
