"""`lerobot study`'s study.md table: each seed's figure, their mean and spread, in the metric's unit."""

from lfs_lerobot.cli.study import table


def _run(metric: str, top_k_mean: float) -> dict:
    return {"metric": metric, "top_k_mean": top_k_mean}


def test_success_rates_are_tabulated_in_percent():
    study = {"description": "pen", "seeds": [1, 2, 3]}
    # pen's lfs runs: 54.7, 52.0, 48.0% -> mean 51.57, sample std sqrt((3.13^2 + 0.43^2 + 3.57^2) / 2) = 3.37
    results = {"lfs": [_run("success", v) for v in (0.547, 0.52, 0.48)]}
    text = table(study, results)
    row = next(line for line in text.splitlines() if line.startswith("| lfs |"))
    assert row == "| lfs | 54.7 | 52.0 | 48.0 | 51.6 | 3.4 |"
    assert "Metric: success (%)" in text


def test_returns_are_tabulated_as_they_are():
    study = {"description": "reacher", "seeds": [1, 2]}
    results = {"lfs_aug": [_run("return", v) for v in (615.4, 646.6)]}
    # mean 631.0; sample std |646.6 - 615.4| / sqrt(2) = 22.06
    text = table(study, results)
    row = next(line for line in text.splitlines() if line.startswith("| lfs_aug |"))
    assert row == "| lfs_aug | 615.4 | 646.6 | 631.0 | 22.1 |"
    assert "Metric: return," in text
