"""The public namespace: exactly the documented names, loaded on first use."""

import subprocess
import sys

import trajeval_viz as tv


def test_public_names_resolve_and_nothing_else_leaks():
    assert "PackageNotFoundError" not in dir(tv) and "version" not in tv.__all__
    for name in tv.__all__:
        assert getattr(tv, name) is not None
    assert set(tv.__all__) <= set(dir(tv))


def test_a_submodule_import_does_not_hide_the_function_of_the_same_name():
    import trajeval_viz.objective  # noqa: F401 - the module objective.py

    assert callable(tv.objective) and tv.objective.__name__ == "objective"


def test_the_command_line_does_not_import_numpy_or_scipy_for_help():
    code = (
        "import sys\nfrom trajeval_viz.cli import build_parser\nbuild_parser()\n"
        "print(sorted(m for m in ('numpy', 'scipy') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "[]", out.stderr
