import pytest

from lfs_lerobot.protocol import report, summarize


def evaluations(values, metric):
    return [{"step": 10 * i, "epoch": i, "return": v if metric == "return" else 0.0,
             "success": v if metric == "success" else 0.0, "episodes": 10} for i, v in enumerate(values)]


def test_top3_mean_of_returns_and_normalized_return():
    summary = summarize(evaluations([100, 700, 300, 650, 500], "return"), "return", max_return=1000)
    assert summary["top_k_mean"] == pytest.approx((700 + 650 + 500) / 3)
    assert summary["normalized_top_k_mean"] == pytest.approx((700 + 650 + 500) / 3000)
    assert "616.7" in report(summary)


def test_top3_mean_of_success_rates_has_no_normalization():
    summary = summarize(evaluations([0.2, 0.8, 0.4, 0.6], "success"), "success", max_return=None)
    assert summary["top_k_mean"] == pytest.approx((0.8 + 0.6 + 0.4) / 3)
    assert "normalized_top_k_mean" not in summary
    assert "60.0%" in report(summary)
