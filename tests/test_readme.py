"""The README's examples stay true: its Python blocks run, its commands exist, its
table of the code names every module."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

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
    assert namespace["decision"](namespace["fast"].after).first == "ego"
    assert "(goes first → yields)" in namespace["sw"].flip_text()  # as the comments say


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
        assert out.stdout.startswith(f"usage: trajeval-viz {sub} "), out.stdout[:80]


def test_every_command_line_in_the_readme_parses_to_its_command(capsys):
    """Each example command line (a code line, or one in backticks) is accepted by the
    real parser as that command, with the options it shows, e.g. ``top --by max_int``."""
    import shlex

    from trajeval_viz.cli import build_parser

    lines = re.findall(r"^trajeval-viz (.+)$", README, flags=re.M)
    named = re.findall(r"`trajeval-viz ([^`\[]+)`", README)
    lines += [line for line in named if " " in line.strip()]  # not a bare command name
    examples = [shlex.split(line, comments=True) for line in lines]
    examples = [argv for argv in examples if argv and argv[0] != "--help"]
    assert len(examples) >= 10
    parser = build_parser()
    for argv in examples:
        try:
            args = parser.parse_args(argv)
        except SystemExit:
            pytest.fail(f"README: trajeval-viz {shlex.join(argv)}: {capsys.readouterr().err}")
        assert args.command == argv[0]
        for option in (a for a in argv if a.startswith("--")):
            name = option.split("=")[0].lstrip("-").replace("-", "_")
            dest = {"set": "assignments", "from": "t_from", "to": "t_to"}.get(name, name)
            assert getattr(args, dest, None) not in (None, False, []), (argv, option)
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


def test_the_layout_table_names_every_module():
    """Each module of trajeval_viz/ and app/ is named in the README's table of the
    code: a top-level module in the first column, a package's module in the row of
    its package, app/'s in app/'s row (generated protobuf modules aside)."""
    rows = re.findall(r"^\| (`[^|]+`) \| (.+) \|$", README.split("### The code", 1)[1], re.M)

    def named(rel: Path) -> bool:
        name = f"`{rel.name}`"
        if rel.parts[0] == "app":
            return any(where == "`app/`" and name in what for where, what in rows)
        if len(rel.parts) == 2:
            return any(
                where.startswith("`trajeval_viz/")
                and (f"`{rel.as_posix()}`" in where or name in where)
                for where, _ in rows
            )
        home = f"`{rel.parts[0]}/{rel.parts[1]}/`"
        return any(home in where and name in where + what for where, what in rows)

    missing = [
        rel.as_posix()
        for folder in ("trajeval_viz", "app")
        for rel in (m.relative_to(ROOT) for m in sorted((ROOT / folder).rglob("*.py")))
        if rel.name not in ("__init__.py", "__main__.py")
        and "waymo_protos" not in rel.parts
        and not named(rel)
    ]
    assert not missing, f"name these in the row of their folder in README.md's table: {missing}"
