"""A study's `policies:` entries (presets, encoders, their own keys) and the reports' rows labelled with
the encoder's name, weights hash and license (fabricated records: no training here)."""

from __future__ import annotations

import pytest

from lfs_lerobot import report
from lfs_lerobot.cli.entries import check_entries, entry_args, parse_entry

SHA = "ab" * 32


def test_entries_are_presets_or_encoders_with_their_own_keys():
    assert parse_entry("lfs_aug").keys == {"policy": "lfs_aug"} and parse_entry("lfs_aug").folder == "lfs_aug"
    timm = parse_entry("timm:resnet18")
    assert timm.keys == {"policy": "frozen", "encoder": "timm:resnet18"} and timm.folder == "timm_resnet18"
    own = parse_entry("timm:resnet18 random_weights=true")
    assert own.keys["random_weights"] == "true" and own.folder == "timm_resnet18_random_weights_true"
    ft = parse_entry("frozen_ft_aug encoder=timm:resnet18")
    assert ft.keys == {"policy": "frozen_ft_aug", "encoder": "timm:resnet18"} and ft.pretrained
    shared = {"epochs": "1", "random_weights": "true"}  # the study's train: keys
    assert entry_args("lfs_aug", shared) == {"epochs": "1", "policy": "lfs_aug"}  # no encoder keys for LfS
    assert entry_args("timm:resnet18", shared) == {**shared, "policy": "frozen", "encoder": "timm:resnet18"}
    assert entry_args("timm:resnet18 random_weights=false", shared)["random_weights"] == "false"
    assert [e.folder for e in check_entries("s", ["lfs_aug", "timm:resnet18", "pvr"])] == \
        ["lfs_aug", "timm_resnet18", "pvr"]


@pytest.mark.parametrize(("entries", "message"), [
    (["lfs_aug seed=3"], "not key=value of a `lerobot train` key the entry may set"),
    (["timm:resnet18 bogus"], "'bogus' is not key=value"),
    (["lfs_aug lr=fast"], "lr=fast: expected a finite number"),
    (["timm:no_such_net_x"], "has no model 'no_such_net_x'"),
    (["timm:resnet18", "timm:resnet18"], "the same run folder twice"),
    (["no_such_policy"], "Unknown policy preset 'no_such_policy'"),
    ([], "policies must be a list"),
])
def test_bad_entries_name_what_is_wrong(entries, message):
    with pytest.raises(ValueError, match=message):
        check_entries("s", entries)


def run(value: float, encoder: dict | None = None) -> dict:
    provenance = {"eval_seeds": [1000], **({"encoder": encoder} if encoder else {})}
    return {"metric": "return", "top_k": 3, "top_k_mean": value, "wall_s": 60.0, "provenance": provenance,
            "evaluations": [{"step": 10, "epoch": 1.0, "episodes": 1, "return": value, "success": 0.0}]}


def test_report_rows_name_the_encoder_its_weights_hash_and_license():
    timm = {"encoder": "timm:resnet18", "weights_sha256": SHA, "random_weights": True,
            "license": "apache-2.0"}
    study = {"study": {"dataset": "dmc_reacher_easy", "description": "d"}, "oracle": None,
             "results": {"lfs_aug": [run(500.0), run(520.0)], "timm:resnet18": [run(300.0, timm)] * 2,
                         "mine": [run(100.0, {"encoder": "pvr", "weights_sha256": None})]}}
    text = report.table([report.task_rows(study)], "tiny")
    timm_label = "timm:resnet18 (random weights sha256 abababababab; license: apache-2.0)"
    # against lfs_aug [500, 520]: -210 with Welch's interval, df = 1 (t 12.706), se = 10 (by hand)
    assert f"| dmc_reacher_easy | - | {timm_label} | 300.0 [300.0, 300.0] | -210.0 [-337.1, -82.9] | 2 |" \
        in text
    assert "| dmc_reacher_easy | - | mine (pvr; weights unknown; license: unknown) | 100.0 | -410.0 | 1 |" \
        in text
    assert "Random weights: the encoder as initialised, never trained" in text
    assert report.policy_labels([study]) == {"timm:resnet18": timm_label,
                                             "mine": "mine (pvr; weights unknown; license: unknown)"}
    assert "| lfs_aug |" not in text.split("Other policies")[1]  # LfS stays in the main columns
