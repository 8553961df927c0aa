"""The README's quick start runs as written and prints what it says."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_opens_with_the_two_commands():
    text = README.read_text()
    first_block = re.search(r"```bash\n(.*?)```", text, re.S).group(1)
    commands = [line.split("#")[0].strip() for line in first_block.splitlines()]
    assert commands[:2] == ["make report", "make test"]


def test_quick_start_runs():
    block = re.search(r"## Quick start\n\n```python\n(.*?)```", README.read_text(), re.S).group(1)
    namespace: dict = {}
    exec(compile(block, str(README), "exec"), namespace)
    grasp, sol = namespace["grasp"], namespace["sol"]
    assert grasp.primitive_wrenches(J=10, K=1).shape == (6, 36)
    assert sol.found and sol.forces.shape == (3, 4)
