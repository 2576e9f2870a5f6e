import pytest

from lfs_lerobot.protocol import (
    FIRST_EVAL_SEED,
    ProtocolConfig,
    lerobot_eval_flags,
    report,
    schedule,
    summarize,
)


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


def test_paper_schedule_spaces_the_evaluations_evenly_and_ends_on_one():
    plan = schedule(ProtocolConfig(epochs=10, eval_every_epochs=2), frames=24, batch_size=5)
    assert plan.steps_per_epoch == 24 / 5
    assert (plan.steps, plan.save_every) == (50, 10)  # ceil(48 / 5 evaluations) = 10, rounded up to 5 x 10
    assert plan.evaluation_steps() == [10, 20, 30, 40, 50]


def test_given_steps_keep_the_interval_in_epochs_and_final_evaluates_once():
    config = ProtocolConfig(epochs=10, eval_every_epochs=2)
    assert schedule(config, frames=24, batch_size=4, steps=30).save_every == 12  # 2 epochs of 6 steps
    final = schedule(ProtocolConfig(protocol="final", epochs=10), frames=24, batch_size=5)
    assert (final.steps, final.evaluation_steps()) == (48, [48])


def test_every_evaluation_uses_the_same_fixed_seeds():
    assert lerobot_eval_flags(3, batch_size=2) == ["--eval.n_episodes=3", "--eval.batch_size=2",
                                                  f"--seed={FIRST_EVAL_SEED}"]
    assert FIRST_EVAL_SEED == 1000  # past every collection seed (0..N-1): no demonstration's scene


@pytest.mark.parametrize(("wrong", "message"), [
    ({"protocol": "best"}, r"^protocol=best: valid protocols are paper, final\.$"),
    ({"metric": "reward"}, r"^metric=reward: valid metrics are .*\breturn\b.*\bsuccess\b"),
    ({"eval_every_epochs": 0}, r"^eval_every_epochs=0: must be at least 1\.$"),
    ({"epochs": 0}, r"^epochs=0: must be at least 1\.$"),
    ({"eval_episodes": -2}, r"^eval_episodes=-2: must be at least 1\.$"),
])
def test_protocol_settings_are_checked(wrong, message):
    with pytest.raises(ValueError, match=message):
        ProtocolConfig(**wrong)
