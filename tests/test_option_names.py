"""The rasterizer's option names are defined once (raster.option_names) and the command line offers exactly
those, without importing numba when it builds its parser."""
from __future__ import annotations

import argparse
import ast
import subprocess
import sys
from pathlib import Path

import pytest

import raster.option_names as option_names
from tweenlab.cli import build_parser, main
from tweenlab.lazy_names import ImportedNames


def subcommand(parser: argparse.ArgumentParser, name: str) -> argparse.ArgumentParser:
    (commands,) = [action for action in parser._actions if isinstance(action, argparse._SubParsersAction)]
    return commands.choices[name]


def option(parser: argparse.ArgumentParser, flag: str) -> argparse.Action:
    (found,) = [action for action in parser._actions if flag in action.option_strings]
    return found


def test_building_the_command_line_imports_neither_numba_nor_raster():
    script = ("import sys, tweenlab.cli\n"
              "tweenlab.cli.build_parser()\n"
              "loaded = sorted(name for name in sys.modules if name.split('.')[0] in ('numba', 'raster', 'llvmlite'))\n"
              "assert not loaded, loaded\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize("command, flag, vocabulary", [
    ("render-model", "--texture-filter", "FILTERS"),
    ("render-model", "--texture-wrap", "WRAPS"),
    ("render-model", "--shading", "SHADINGS"),
    ("experiment", "--shading", "SHADINGS"),
])
def test_the_command_line_offers_exactly_the_vocabulary(command, flag, vocabulary):
    action = option(subcommand(build_parser(), command), flag)
    assert tuple(action.choices) == getattr(option_names, vocabulary)
    # the help lists them too (argparse's expansion of %(choices)s, before line wrapping)
    assert ", ".join(getattr(option_names, vocabulary)) in argparse.HelpFormatter(command)._expand_help(action)


def test_a_name_outside_the_vocabulary_is_one_line_naming_it_and_the_choices(tmp_path, capsys):
    with pytest.raises(SystemExit) as stopped:
        main(["render-model", "--out", str(tmp_path / "x.png"), "--texture-filter", "cubic"])
    assert stopped.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "'cubic'" in lines[0]
    assert all(repr(name) in lines[0] for name in option_names.FILTERS)
    assert not (tmp_path / "x.png").exists()


def test_the_rasterizer_uses_the_one_definition():
    import raster.render
    import raster.texture

    assert raster.texture.FILTERS is option_names.FILTERS and raster.texture.WRAPS is option_names.WRAPS
    assert raster.render.FILTERS is option_names.FILTERS
    assert raster.render.SHADINGS is option_names.SHADINGS
    assert raster.render.NORMAL_SHADINGS is option_names.NORMAL_SHADINGS
    assert set(option_names.NORMAL_SHADINGS) < set(option_names.SHADINGS)
    # the kernels' filter/wrap codes are the names' positions
    assert option_names.FILTERS.index("trilinear") == raster.texture.FILTER_TRILINEAR
    assert option_names.WRAPS.index("clamp") == raster.texture.WRAP_CLAMP


def test_the_vocabulary_module_imports_nothing():
    tree = ast.parse(Path(option_names.__file__).read_text(encoding="utf-8"))
    assert not [node for node in ast.walk(tree) if isinstance(node, (ast.Import, ast.ImportFrom))]


def test_imported_names_read_as_the_tuple():
    names = ImportedNames("raster.option_names", "WRAPS")
    assert names == option_names.WRAPS and tuple(names) == option_names.WRAPS and len(names) == 2
    assert names[0] == "repeat" and names[-1] == "clamp" and list(names) == ["repeat", "clamp"]
    assert "clamp" in names and "mirror" not in names and names.index("clamp") == 1
    assert names != ["repeat", "clamp"] and names != option_names.FILTERS
    assert "raster.option_names" in repr(names)
    with pytest.raises(TypeError):
        hash(names)
