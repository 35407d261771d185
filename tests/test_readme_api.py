"""The README's Python API example runs as written and its result is usable."""
from __future__ import annotations

import re

from .conftest import REPO


def readme_api_block() -> str:
    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = text.split("## Python API", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_readme_api_example_runs_as_written(tmp_path, monkeypatch, capsys):
    from optcal.model import load_robot

    (tmp_path / "yaml_robots").symlink_to(REPO / "yaml_robots")
    monkeypatch.chdir(tmp_path)
    scope = {}
    exec(compile(readme_api_block(), "README.md", "exec"), scope)
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("<Result gauss-newton / reduced (position): converged")
    assert len(out) == 4  # three repr lines, then the d3~ value
    assert abs(float(out[3]) - 0.2) < 0.15  # d3~ = d3 + d2 = 0.1 + 0.1 mm, up to noise
    cal = load_robot(tmp_path / "calibrated.yaml")
    assert cal.joints[2].d == scope["calibrated"].joints[2].d != scope["robot"].joints[2].d
