"""The README's examples stay true: its Python blocks run, its commands exist."""

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_python_blocks_run(monkeypatch):
    monkeypatch.chdir(ROOT)
    namespace: dict = {}
    blocks = re.findall(r"```python\n(.*?)```", README, flags=re.S)
    assert blocks
    for block in blocks:
        exec(compile(block, "README.md", "exec"), namespace)  # noqa: S102
    assert namespace["r"].overlap and namespace["ev"].worst.other == "opponent"


def test_every_command_in_the_readme_exists():
    commands = set(re.findall(r"^trajeval-viz (\w+)", README, flags=re.M))
    commands |= set(re.findall(r"`trajeval-viz (\w+)", README))
    assert {"app", "evaluate", "optimize", "record", "batch", "top"} <= commands
    env = {**os.environ, "CI": "1"}
    for sub in sorted(commands):
        out = subprocess.run(
            [sys.executable, "-m", "trajeval_viz", sub, "--help"],
            capture_output=True,
            text=True,
            env=env,
        )
        assert out.returncode == 0, (sub, out.stderr)
    assert "pip install -e . && trajeval-viz app" in README
    assert "pip install -e '.[test]' && python -m pytest" in README
    ci = (ROOT / ".ci" / "run").read_text()
    assert "pip install -e '.[test]' && python -m pytest" in ci


def test_the_readme_evaluate_examples_run(monkeypatch, capsys):
    import shlex

    from trajeval_viz.cli import main

    monkeypatch.chdir(ROOT)
    lines = re.findall(r"^trajeval-viz (evaluate.*)$", README, flags=re.M)
    assert len(lines) >= 4
    for line in lines:
        assert main(shlex.split(line, comments=True)) == 0, line
    assert capsys.readouterr().err == ""
