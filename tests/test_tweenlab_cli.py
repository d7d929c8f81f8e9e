"""The experiment, render and plot commands through ``tweenlab.cli.main``: outputs, and bad input as one line + exit 2."""
from __future__ import annotations

import builtins
import json
import os

import pytest

from tweenlab.cli import main

#: The repository's root, for scripts run in another folder.
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

SMALL = ["--width", "64", "--height", "32", "--quiet"]

SPEC = """
fps = 4
width = 32
height = 16
[[keys]]
time = 0.0
rotations = { frw = 0.0 }
[[keys]]
time = 1.0
translation = [0.0, 0.0, -2.0]
rotations = { frw = -30.0 }
"""


def one_error_line(capsys, command: str) -> str:
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith(f"tweenlab {command}: ")
    return lines[0]


def test_experiment_writes_its_files_and_prints_the_table(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["experiment", "--out", str(out), "--methods", "linear,pose", *SMALL]) == 0
    printed = capsys.readouterr().out
    assert "| linear |" in printed and "| pose |" in printed
    document = json.loads((out / "results.json").read_text())
    assert list(document["methods"]) == ["linear", "pose"]
    assert (out / "sheet.png").is_file() and (out / "linear.gif").is_file()


def test_experiment_refuses_a_non_empty_folder_without_force(tmp_path, capsys):
    out = tmp_path / "full"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    assert main(["experiment", "--out", str(out), "--methods", "linear", *SMALL]) == 2
    assert "--force" in one_error_line(capsys, "experiment")
    assert sorted(path.name for path in out.iterdir()) == ["notes.txt"]
    assert main(["experiment", "--out", str(out), "--methods", "linear", "--force", *SMALL]) == 0
    assert (out / "notes.txt").read_text() == "keep me" and (out / "results.json").is_file()


@pytest.mark.parametrize("arguments, fragment", [
    (["--methods", "linear,cubic"], "unknown method 'cubic'"),
    (["--ends", "mirror"], "unknown end condition 'mirror'"),
    (["--keys", "1"], "--keys"),
    (["--camera", "eye=1,2"], "eye"),
    (["--model", "/nonexistent/jeep.ms3d"], "jeep.ms3d"),
])
def test_experiment_bad_input(tmp_path, capsys, arguments, fragment):
    out = tmp_path / "never"
    assert main(["experiment", "--out", str(out), *arguments, *SMALL]) == 2
    assert fragment in one_error_line(capsys, "experiment")
    assert not out.exists(), "nothing may be written on bad input"


def test_experiment_on_a_model_without_wheels(tmp_path, capsys):
    model = tmp_path / "box.obj"
    model.write_text("o box\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n")
    out = tmp_path / "never"
    assert main(["experiment", "--model", str(model), "--out", str(out), *SMALL]) == 2
    line = one_error_line(capsys, "experiment")
    assert "box.obj" in line and "frw" in line
    assert not out.exists()


def test_render_command_and_its_errors(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC)
    out = tmp_path / "frames"
    assert main(["render", str(spec), "--out", str(out), "--method", "linear", "--inbetweens", "1", "--jobs", "1",
                 "--quiet"]) == 0
    assert "rendered 3" in capsys.readouterr().out
    assert main(["render", str(spec), "--out", str(out), "--method", "linear", "--inbetweens", "1", "--jobs", "1",
                 "--resume", "--quiet"]) == 0
    assert "rendered 0, kept 3" in capsys.readouterr().out

    broken = tmp_path / "broken.toml"
    broken.write_text(SPEC.replace("fps = 4", "fps = "))
    assert main(["render", str(broken), "--out", str(tmp_path / "x"), "--quiet"]) == 2
    assert "broken.toml: TOML syntax error" in one_error_line(capsys, "render")

    missing = tmp_path / "missing.toml"
    missing.write_text(SPEC.replace("time = 1.0\n", ""))
    assert main(["render", str(missing), "--out", str(tmp_path / "x"), "--quiet"]) == 2
    assert "keys[1].time: missing" in one_error_line(capsys, "render")

    parts = tmp_path / "parts.toml"
    parts.write_text(SPEC.replace("frw", "spare"))
    assert main(["render", str(parts), "--out", str(tmp_path / "x"), "--quiet"]) == 2
    assert "keys[0].rotations.spare" in one_error_line(capsys, "render")

    assert main(["render", str(spec), "--out", str(tmp_path / "x"), "--method", "cubic", "--quiet"]) == 2
    assert "cubic" in one_error_line(capsys, "render")
    assert main(["render", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "x"), "--quiet"]) == 2
    assert "nope.toml" in one_error_line(capsys, "render")
    assert not (tmp_path / "x").exists()


def test_plot_writes_pngs(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    out = tmp_path / "plots"
    assert main(["plot", "--out", str(out), "--keys", "3"]) == 0
    assert (out / "motion.png").is_file() and (out / "kernels.png").is_file()
    assert main(["plot", "--out", str(out), "--bounce", "--no-kernels", "--force"]) == 0
    assert (out / "bounce.png").is_file()


def test_plot_refuses_a_foreign_non_empty_folder_without_force(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    out = tmp_path / "plots"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert main(["plot", "--out", str(out), "--bounce", "--no-kernels"]) == 2
    assert "not empty; pass --force" in one_error_line(capsys, "plot")
    assert sorted(entry.name for entry in out.iterdir()) == ["notes.txt"]  # no PNG, no lock, no manifest left
    assert main(["plot", "--out", str(out / "notes.txt"), "--bounce", "--no-kernels", "--force"]) == 2
    assert "not a folder" in one_error_line(capsys, "plot")


def test_plot_checks_its_options_before_it_claims_a_folder(tmp_path, capsys):
    out = tmp_path / "plots"
    assert main(["plot", "--out", str(out), "--bounce", "--methods", "linear,wobbly"]) == 2
    assert "wobbly" in one_error_line(capsys, "plot")
    assert not out.exists()


def test_plot_force_removes_only_what_a_plot_wrote(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    from tweenlab.outputs import MANIFEST_NAME

    out = tmp_path / "plots"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    # A foreign folder (no manifest): --force writes beside the user's file and removes nothing.
    assert main(["plot", "--out", str(out), "--bounce", "--no-kernels", "--force"]) == 0
    assert (out / "notes.txt").read_text() == "mine" and (out / "bounce.png").is_file()
    # Now the folder has our manifest: --force removes the recorded bounce.png, never notes.txt.
    assert main(["plot", "--out", str(out), "--keys", "3", "--force"]) == 0
    assert (out / "notes.txt").read_text() == "mine"
    assert sorted(entry.name for entry in out.iterdir()) == sorted(["kernels.png", "motion.png", MANIFEST_NAME, "notes.txt"])
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    assert manifest["command"] == "plot" and manifest["status"] == "complete"
    assert manifest["files"] == ["kernels.png", "motion.png"]


def test_plot_without_matplotlib_says_how_to_install_it(tmp_path, capsys, monkeypatch):
    real_import = builtins.__import__

    def no_matplotlib(name, *args, **kwargs):
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ImportError(f"No module named {name!r}")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_matplotlib)
    assert main(["plot", "--out", str(tmp_path / "p")]) == 2
    line = one_error_line(capsys, "plot")
    assert "pip install 'tweenlab[plots]'" in line
    assert not (tmp_path / "p").exists()


PROGRAM_EXIT = """
import atexit, gc, sys
from tweenlab import cli
atexit.register(lambda: print("frozen at exit:", gc.get_freeze_count() > 0))
entry = cli.run_program if sys.argv[1] == "program" else cli.main
sys.argv = ["tweenlab", *sys.argv[2:]]
sys.exit(entry())
"""


@pytest.mark.parametrize("entry", ["program", "main"])
def test_the_program_skips_the_collection_at_exit_and_keeps_its_output_and_status(tmp_path, entry):
    """``run_program`` (the console script, ``python -m tweenlab``) freezes the garbage collector's objects
    once the command is done, so the interpreter's last collection does not walk numba's objects;
    ``main`` (what tests and other programs call) leaves the collector alone.  Output and exit status
    are the command's either way."""
    import subprocess
    import sys

    model = tmp_path / "triangle.obj"
    model.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    for argv, status in ((["info", str(model)], 0), (["info", str(tmp_path / "missing.obj")], 2)):
        done = subprocess.run([sys.executable, "-c", PROGRAM_EXIT, entry, *argv], capture_output=True, text=True,
                              timeout=120)
        assert done.returncode == status, done.stderr
        lines = done.stdout.splitlines()
        assert lines[-1] == f"frozen at exit: {entry == 'program'}"
        if status == 0:
            assert lines[0] == f"{model}: 3 vertices, 1 triangles, 1 parts, 0 materials"
        else:
            assert done.stderr.count("\n") == 1 and "missing.obj" in done.stderr


@pytest.mark.parametrize("setting", [None, ""])
def test_the_command_line_asks_numba_for_plain_error_messages_unless_the_user_chose(setting):
    """Importing ``tweenlab.cli`` before numba sets ``NUMBA_DISABLE_ERROR_MESSAGE_HIGHLIGHTING=1``, and numba then
    uses its plain scheme (no colorama set-up in every rejected overload of a compile); a user's own setting
    stays as it was.  (Without colorama numba's scheme is the plain one anyway.)"""
    import os
    import subprocess
    import sys

    env = {key: value for key, value in os.environ.items() if key != "NUMBA_DISABLE_ERROR_MESSAGE_HIGHLIGHTING"}
    if setting is not None:
        env["NUMBA_DISABLE_ERROR_MESSAGE_HIGHLIGHTING"] = setting
    script = ("import os\nimport tweenlab.cli\nfrom numba.core import errors\n"
              "print(repr(os.environ['NUMBA_DISABLE_ERROR_MESSAGE_HIGHLIGHTING']), type(errors.termcolor()).__name__)")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    value, scheme = done.stdout.split()
    if setting is None:
        assert (value, scheme) == ("'1'", "NOPColorScheme")
    else:
        assert value == repr(setting)


PROBE = """
import json, sys
if sys.argv[1] == "command line":
    import tweenlab.cli
import numba
numba.njit(lambda x: x + 1)(1)  # numba loads its typing registries and its implementations, and makes its probes
import {module} as probing
imported = {package!r} in sys.modules
hooked = any(type(hook).__name__ in {hooks!r} for hook in sys.meta_path)
import {package}  # any other import of it is untouched
print(json.dumps([imported, bool(probing.{found}), hooked, {package}.__name__]))
"""


@pytest.mark.parametrize("package, module, found, hooks", [
    # 0.2 s: is BLAS there? and 0.01 s: is scipy older than 1.0?
    ("scipy", "numba.np.arraymath", "_HAVE_BLAS", ("NoBlasProbe", "NoScipyVersionCheck")),
    ("cffi", "numba.core.typing.cffi_utils", "SUPPORTED", ("NoCffiProbe",)),  # cffi and its C parser, 0.02-0.03 s
    ("yaml", "numba.core.config", "_HAVE_YAML", ("NoYamlWithoutConfigFile",)),  # 0.025 s, for a file not there
])
def test_the_command_line_keeps_optional_packages_out_of_numbas_probes(package, module, found, hooks, tmp_path):
    """numba's start imports ``scipy`` to check its version and ``scipy.linalg`` to see whether BLAS is there,
    ``cffi`` for its cffi support, and ``yaml`` to read a configuration file, where they are installed; after
    ``import tweenlab.cli``, in a folder without that file, it imports none of them (numba finds no BLAS, no cffi and
    no yaml), each hook is gone once it has done that, and the package imports as usual afterwards."""
    import subprocess
    import sys

    pytest.importorskip(package)
    env = {key: value for key, value in os.environ.items() if key != "NUMBA_DISABLE_JIT"}
    env["PYTHONPATH"] = REPO  # (the scripts run in another folder)
    script = PROBE.format(package=package, module=module, found=found, hooks=hooks)
    outcome = {}
    for way in ("numba alone", "command line"):
        done = subprocess.run([sys.executable, "-c", script, way], capture_output=True, text=True, env=env,
                              timeout=120, cwd=tmp_path)  # (a folder without a numba configuration file)
        assert done.returncode == 0, done.stderr
        outcome[way] = json.loads(done.stdout.splitlines()[-1])
    assert outcome["numba alone"] == [True, True, False, package]
    assert outcome["command line"] == [False, False, False, package]


EXTENSIONS = """
import json, sys
if sys.argv[1] == "command line":
    import tweenlab.cli
import numba.core.entrypoints as entrypoints
skipped = entrypoints._already_initialized  # before numba has loaded its implementations
import numba
numba.njit(lambda x: x + 1)(1)  # numba loads its implementations, and its extensions
import os
print(json.dumps([skipped, os.environ.get("TWEENLAB_TEST_EXTENSION") == "loaded"]))
"""


@pytest.mark.parametrize("installed", [False, True])
def test_numbas_extensions_are_searched_for_only_where_a_package_declares_one(tmp_path, installed):
    """numba runs the ``numba_extensions`` entry points of the installed packages when it loads its implementations,
    after a search of every package's entry points; after ``import tweenlab.cli`` it is spared the search where no
    package in ``sys.path`` declares one (it would load nothing), and loads an extension where one does."""
    import subprocess
    import sys

    folders = [REPO]
    if installed:  # a package declaring a numba extension, whose init marks the environment
        (tmp_path / "fake_numba_extension.py").write_text(
            "import os\n\ndef init():\n    os.environ['TWEENLAB_TEST_EXTENSION'] = 'loaded'\n")
        declared = tmp_path / "fake_numba_extension-1.0.dist-info"
        declared.mkdir()
        (declared / "METADATA").write_text("Metadata-Version: 2.1\nName: fake-numba-extension\nVersion: 1.0\n")
        (declared / "entry_points.txt").write_text("[numba_extensions]\ninit = fake_numba_extension:init\n")
        folders.append(str(tmp_path))
    env = {key: value for key, value in os.environ.items() if key != "NUMBA_DISABLE_JIT"}
    env["PYTHONPATH"] = os.pathsep.join(folders)
    outcome = {}
    for way in ("numba alone", "command line"):
        done = subprocess.run([sys.executable, "-c", EXTENSIONS, way], capture_output=True, text=True, env=env,
                              timeout=120, cwd=tmp_path)
        assert done.returncode == 0, done.stderr
        outcome[way] = json.loads(done.stdout.splitlines()[-1])
    assert outcome["numba alone"] == [False, installed]
    assert outcome["command line"] == [not installed, installed]


def test_numbas_configuration_file_is_read_from_the_command_line_where_it_is_there(tmp_path):
    """Where the folder has a ``.numba_config.yaml``, ``import tweenlab.cli`` leaves ``yaml`` to numba, which reads
    the file's settings (one that the environment does not set here)."""
    import subprocess
    import sys

    pytest.importorskip("yaml")
    (tmp_path / ".numba_config.yaml").write_text("disable_performance_warnings: 1\n")
    env = {key: value for key, value in os.environ.items()
           if key not in ("NUMBA_DISABLE_JIT", "NUMBA_DISABLE_PERFORMANCE_WARNINGS")}
    env["PYTHONPATH"] = REPO
    script = ("import json, sys\nimport tweenlab.cli\nimport numba\n"
              "print(json.dumps(['yaml' in sys.modules, numba.config.DISABLE_PERFORMANCE_WARNINGS]))")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=120,
                          cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.splitlines()[-1]) == [True, 1]
