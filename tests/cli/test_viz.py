"""`lerobot viz` writes readable recordings of a dataset episode and of an augmentation preview."""

from support import image, read_rrd

from lfs_lerobot.cli import main


def test_viz_saves_a_dataset_episode(tiny_reacher_dataset, tmp_path, capsys):
    path = tmp_path / "ep1.rrd"
    code = main(["viz", "dataset=dmc_reacher_easy", f"root={tiny_reacher_dataset}", "episode=1",
                 f"save={path}"])
    assert code == 0 and f"rerun {path}" in capsys.readouterr().out
    rows = read_rrd(path, timeline="frame_index")
    assert len(rows["/camera/fixed"]) == 12
    assert "/action/shoulder" in rows and "/next.reward" in rows


def test_viz_previews_a_policy_augmentation(tiny_reacher_dataset, tmp_path):
    path = tmp_path / "aug.rrd"
    code = main(["viz", "dataset=dmc_reacher_easy", f"root={tiny_reacher_dataset}", "augment=lfs_aug",
                 f"save={path}"])
    assert code == 0
    rows = read_rrd(path, timeline="frame_index")
    raw, augmented = rows["/raw/fixed"], rows["/augmented/fixed"]
    assert len(raw) == len(augmented) == 12
    # lfs_aug's center crop (0.875 of 32 px) is what the encoder sees.
    assert image(augmented[0]).shape[:2] == (28, 28) and image(raw[0]).shape[:2] == (32, 32)


def test_viz_episode_out_of_range(tiny_reacher_dataset, tmp_path, capsys):
    code = main(["viz", "dataset=dmc_reacher_easy", f"root={tiny_reacher_dataset}", "episode=5",
                 f"save={tmp_path / 'x.rrd'}"])
    assert code == 2 and "episodes 0..1" in capsys.readouterr().err
