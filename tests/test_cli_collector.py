"""The command line's start without garbage collections (``tweenlab.cli.run_program``, ``cli.start_collecting``); each
test leaves the collector as it found it (``conftest.collector_restored``)."""
from __future__ import annotations

import gc

from tweenlab import cli


def test_the_program_starts_its_command_with_the_collector_off(monkeypatch, collector_restored):
    seen = []
    gc.enable()
    monkeypatch.setattr(cli, "main", lambda: seen.append(gc.isenabled()) or 0)
    monkeypatch.setattr(cli, "skip_final_collection", lambda: None)
    assert cli.run_program() == 0
    assert seen == [False]


def test_start_collecting_freezes_what_the_start_made_and_turns_the_collector_on(collector_restored):
    gc.unfreeze()
    gc.disable()
    cli.start_collecting()
    assert gc.isenabled()
    assert gc.get_freeze_count() > 0


def test_start_collecting_leaves_a_collecting_process_alone(collector_restored):
    """``main`` called by a test or another program, the collector on: nothing is frozen."""
    gc.unfreeze()
    gc.enable()
    cli.start_collecting()
    assert gc.isenabled()
    assert gc.get_freeze_count() == 0


def test_a_command_that_compiles_nothing_runs_with_the_collector_on(tmp_path, monkeypatch, collector_restored):
    """``info`` is not marked as compiling: the start ends before it runs."""
    import tweenlab.commands.info as info

    seen = []
    original = info.run
    monkeypatch.setattr(info, "run", lambda args: seen.append(gc.isenabled()) or original(args))
    model = tmp_path / "triangle.obj"
    model.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    gc.disable()
    assert cli.main(["info", str(model)]) == 0
    assert seen == [True]


def test_a_command_that_compiles_ends_its_start_where_it_would_compile(tmp_path, monkeypatch, collector_restored):
    """``render-model`` is marked as compiling: the collector stays off through its imports and checks, and is on
    from where it compiles (with the reference renderer, where it would) to its end."""
    seen = []
    original = cli.start_collecting

    def start_collecting():
        seen.append(gc.isenabled())
        original()

    monkeypatch.setattr(cli, "start_collecting", start_collecting)
    gc.disable()
    assert cli.main(["render-model", "--renderer", "reference", "--width", "16", "--height", "8",
                     "--out", str(tmp_path / "frame.png")]) == 0
    assert seen == [False]
    assert gc.isenabled()
