"""LeRobot's scripts forked from the script server (lfs_lerobot/script_server.py, what the suite's
in-process runs use) against the same scripts as plain subprocesses (what `lerobot` does by default)."""

import json

import pytest

from lfs_lerobot import lerobot_scripts
from lfs_lerobot.cli import main

pytestmark = pytest.mark.slow


@pytest.fixture
def server_mode():
    """Switch this process between the two paths; the suite's own setting is restored after."""
    wanted, per_run = lerobot_scripts._server_wanted, lerobot_scripts._also_per_run
    yield lambda on: lerobot_scripts.use_script_server(on, per_run)
    lerobot_scripts.use_script_server(wanted, per_run)


def losses(run_dir):
    return [json.loads(line) for line in (run_dir / "train_loss.jsonl").read_text().splitlines()]


def test_a_run_through_the_server_trains_exactly_as_a_subprocess(tmp_path, tiny_reacher_dataset, server_mode):
    """Same settings and seed: the same loss at every step (the plugin's per-run hook, LFS_TRAIN_LOSS, set
    in the forked child) and the same weights, through either path."""
    from safetensors.torch import load_file

    runs = {}
    for on in (False, True, True):  # the second server run is forked from a warm server
        server_mode(on)
        run_dir = tmp_path / f"run{len(runs)}"
        code = main(["train", "policy=lfs_aug", "dataset=dmc_reacher_easy", f"root={tiny_reacher_dataset}",
                     "steps=3", "batch_size=4", "num_workers=0", f"output_dir={run_dir}", "protocol=final",
                     "eval_episodes=1", "device=cpu", "seed=7"])
        assert code == 0
        runs[run_dir] = load_file(run_dir / "checkpoints" / "last" / "pretrained_model" / "model.safetensors")
    (plain, plain_weights), *served = runs.items()
    assert [s["step"] for s in losses(plain)] == [1, 2, 3]
    for run_dir, weights in served:
        assert losses(run_dir) == losses(plain)
        assert weights.keys() == plain_weights.keys()
        assert all((weights[k] == plain_weights[k]).all() for k in weights)


def test_exit_code_and_streams_are_the_scripts(capfd, server_mode):
    """A bad flag: lerobot-train's argparse error (exit 2) on the caller's stderr; --help on its stdout."""
    server_mode(True)
    assert lerobot_scripts.run_script("lerobot-train", ["--no_such_flag=1"]) == 2
    assert "unrecognized arguments: --no_such_flag=1" in capfd.readouterr().err
    assert lerobot_scripts.run_script("lerobot-train", ["--help"]) == 0
    assert "usage:" in capfd.readouterr().out


def test_another_environment_gets_another_server(tmp_path, monkeypatch, server_mode, capfd):
    """What the server's imports may have read is its environment: a run asking for another gets a
    server started with it; a per-run variable (LFS_TRAIN_LOSS, which the first test shows reaching the
    run) starts none. Three servers are kept, so a switch back reuses the first; a fourth environment
    ends the least recently used. The script is a light one (tqdm's, a console script like LeRobot's), so
    the servers start in a second; the suite's own warm servers are set aside and come back after."""
    server_mode(True)
    monkeypatch.setattr(lerobot_scripts, "_servers", [])

    def run(**mark):
        for name, value in mark.items():
            monkeypatch.setenv(name, value)
        assert lerobot_scripts.run_script("tqdm", ["--version"], per_run) == 0
        return lerobot_scripts._servers[-1]

    per_run = {}
    first = run()
    per_run = {"LFS_TRAIN_LOSS": str(tmp_path / "x")}
    assert run() is first
    second = run(LFS_SCRIPT_SERVER_TEST_MARK="b")
    assert second is not first and second.key["LFS_SCRIPT_SERVER_TEST_MARK"] == "b"
    assert first.process.poll() is None  # kept
    monkeypatch.delenv("LFS_SCRIPT_SERVER_TEST_MARK")
    assert run() is first  # back to the first environment: its server, warm
    third = run(LFS_SCRIPT_SERVER_TEST_MARK="c")
    assert lerobot_scripts.KEPT_SERVERS == 3 and lerobot_scripts._servers == [second, first, third]
    fourth = run(LFS_SCRIPT_SERVER_TEST_MARK="d")
    assert second.process.wait(timeout=30) == 0  # the least recently used returned when its stdin closed
    assert lerobot_scripts._servers == [first, third, fourth] and first.process.poll() is None
    from tqdm import __version__

    printed = capfd.readouterr().out.splitlines()
    assert printed.count(__version__) == 6  # each run wrote to this process's stdout
    for server in (first, third, fourth):
        server.close()
        assert server.process.returncode == 0
