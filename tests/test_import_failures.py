"""A package the commands need that is missing or broken (numba here): one line on stderr naming it and the pip
command that fixes it, exit status 2, no traceback; whether the import happens while argparse reads a lazily
imported vocabulary (tweenlab.lazy_names) or when the command runs."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tweenlab.import_failures import failed_module, import_failure_line

REPO = Path(__file__).resolve().parents[1]

# render-model's --texture-filter choices come from raster.option_names (an ImportedNames): read while parsing.
AT_PARSE = ["render-model", "--texture-filter", "nearest", "--out", "never.png"]
AT_RUN = ["render-model", "--out", "never.png"]


def _tweenlab(tmp_path, arguments, python_path=(), hide=None):
    """``python -m tweenlab ARGUMENTS`` in a fresh process, with ``python_path`` first on its path and the
    module ``hide`` made unimportable (``sys.modules[hide] = None``: its import raises ModuleNotFoundError)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([*map(str, python_path), str(REPO)]))
    code = "import runpy, sys\n"
    if hide:
        code += f"sys.modules[{hide!r}] = None\n"
    code += "sys.argv = ['tweenlab', *sys.argv[1:]]\nrunpy.run_module('tweenlab', run_name='__main__')\n"
    return subprocess.run([sys.executable, "-c", code, *arguments], capture_output=True, text=True, env=env,
                          cwd=tmp_path, timeout=120)


def _the_line(result, prefix: str) -> str:
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(f"{prefix}: error: numba "), lines[0]
    assert "Traceback" not in result.stderr and result.stdout == ""
    return lines[0]


@pytest.mark.parametrize("arguments, prefix", [(AT_PARSE, "tweenlab"), (AT_RUN, "tweenlab render-model")])
def test_a_broken_numba_is_one_line_naming_it_and_how_to_reinstall_it(tmp_path, arguments, prefix):
    fake = tmp_path / "fake" / "numba"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text('raise ImportError("this numba is broken on purpose")\n')
    line = _the_line(_tweenlab(tmp_path, arguments, python_path=[tmp_path / "fake"]), prefix)
    assert "numba is installed but fails to import (ImportError: this numba is broken on purpose)" in line
    assert line.endswith("python -m pip install --force-reinstall --no-deps numba")
    assert not (tmp_path / "never.png").exists()


@pytest.mark.parametrize("arguments, prefix", [(AT_PARSE, "tweenlab"), (AT_RUN, "tweenlab render-model")])
def test_a_missing_numba_is_one_line_naming_it_and_how_to_install_it(tmp_path, arguments, prefix):
    line = _the_line(_tweenlab(tmp_path, arguments, hide="numba"), prefix)
    assert "numba is not installed" in line and line.endswith("install it: python -m pip install numba")


def test_the_failed_module_is_the_one_named_or_the_one_whose_code_raised():
    assert failed_module(ModuleNotFoundError("No module named 'PIL'", name="PIL")) == "PIL"
    try:
        exec(compile("raise ImportError('no')", "<fake numba>", "exec"), {"__name__": "numba.core.config"})
    except ImportError as error:
        assert failed_module(error) == "numba.core.config"
    assert "python -m pip install Pillow" in import_failure_line(ModuleNotFoundError("gone", name="PIL"))


@pytest.mark.parametrize("name", ["raster", "raster.tiles", "tweenlab.commands.plot", "imaging", "interp.tracks"])
def test_our_own_import_failing_is_a_bug_shown_in_full(name):
    assert import_failure_line(ImportError(f"cannot import name 'x' from {name!r}", name=name)) is None
    assert import_failure_line(ImportError("nothing says which")) is None
