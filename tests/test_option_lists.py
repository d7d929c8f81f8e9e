"""Comma-separated option lists: a list that names nothing is bad input (one line naming the option and the
value, exit status 2, nothing written), never an empty figure or a silent default."""
from __future__ import annotations

import pytest

from tweenlab.cli import main
from tweenlab.option_lists import OptionListError, comma_separated

BLANK_LISTS = ["", ",", ",,", " , ", " ,\t, "]


@pytest.mark.parametrize("text", BLANK_LISTS)
def test_a_list_naming_nothing_is_refused_with_the_option_and_the_value(text):
    with pytest.raises(OptionListError) as raised:
        comma_separated(text, "--methods")
    assert isinstance(raised.value, ValueError)
    assert str(raised.value).startswith(f"--methods {text!r}: ")


@pytest.mark.parametrize("text, names", [("linear", ("linear",)), (" linear , bspline ,", ("linear", "bspline")),
                                         ("a,,b", ("a", "b"))])
def test_names_are_stripped_and_empty_items_dropped(text, names):
    assert comma_separated(text, "--methods") == names


def _one_line(capsys, command: str) -> str:
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"tweenlab {command}: error: --methods ")
    return lines[0]


@pytest.mark.parametrize("text", BLANK_LISTS)
def test_plot_refuses_a_blank_methods_list_before_making_its_folder(tmp_path, capsys, text):
    pytest.importorskip("matplotlib")  # without it plot stops earlier, at its own one line
    out = tmp_path / "plots"
    assert main(["plot", "--out", str(out), "--bounce", "--no-kernels", f"--methods={text}"]) == 2
    assert repr(text) in _one_line(capsys, "plot")
    assert not out.exists()


@pytest.mark.parametrize("text", [",,", " "])
def test_experiment_refuses_a_blank_methods_list_before_making_its_folder(tmp_path, capsys, text):
    out = tmp_path / "run"
    assert main(["experiment", "--out", str(out), f"--methods={text}", "--width", "32", "--height", "16", "--quiet"]) == 2
    assert repr(text) in _one_line(capsys, "experiment")
    assert not out.exists()
