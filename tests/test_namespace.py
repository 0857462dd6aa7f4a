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


def test_every_package_of_the_tree_is_installed():
    """pyproject lists its packages by hand: a folder with an ``__init__.py`` left
    out would be missing from a wheel (an editable install hides it)."""
    import tomllib
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    tool = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]
    homes = {"trajeval_viz": "trajeval_viz"} | {d: n for n, d in tool["package-dir"].items()}
    found = {
        ".".join((name, *init.parent.relative_to(root / folder).parts))
        for folder, name in homes.items()
        for init in (root / folder).rglob("__init__.py")
    }
    assert sorted(found) == sorted(tool["packages"])
