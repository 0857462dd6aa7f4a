import subprocess
import sys

import trajeval_viz as tv


def test_module_version_and_help():
    out = subprocess.run(
        [sys.executable, "-m", "trajeval_viz", "--version"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.strip() == f"trajeval-viz {tv.__version__}"
    out = subprocess.run(
        [sys.executable, "-m", "trajeval_viz", "--help"], capture_output=True, text=True, check=True
    )
    assert "usage: trajeval-viz" in out.stdout


def test_readme_example_runs():
    value = tv.interaction(
        tv.Ellipse(0, 0, 5, 1.5, 0.0), tv.Ellipse(4, 1, 5, 1.5, 0.5), method="exact"
    ).value
    assert value > 0
