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


def test_each_checkpoint_prints_its_line_as_its_evaluation_finishes(tmp_path, monkeypatch, capsys):
    """A checkpoint evaluated earlier is read back (and says so); a new one is evaluated, then printed."""
    import json

    from lfs_lerobot import protocol

    run_dir = tmp_path / "run"
    for step in (390, 780):
        model = run_dir / "checkpoints" / f"{step:06d}" / "pretrained_model"
        model.mkdir(parents=True)
        (model / "config.json").write_text("{}")

    def info(avg_return: float, success: float) -> str:
        return json.dumps({"overall": {"avg_sum_reward": avg_return, "pc_success": success, "n_episodes": 5}})

    (run_dir / "protocol" / "step_000390").mkdir(parents=True)
    (run_dir / "protocol" / "step_000390" / "eval_info.json").write_text(info(512.34, 0.0))
    printed_before = []

    class Evaluator:  # LeRobot's loop stands in: writes what it would, and records what was printed by then
        def __init__(self, *args, **kwargs):
            pass

        def evaluate(self, model, out):
            printed_before.append(capsys.readouterr().out)
            out.mkdir(parents=True)
            (out / "eval_info.json").write_text(info(700.0, 40.0))

        def close(self):
            pass

    monkeypatch.setattr(protocol, "Evaluator", Evaluator)
    monkeypatch.setattr(protocol, "env_for_policy", lambda env, model: env)
    results = protocol.evaluate_checkpoints(run_dir, {}, 5, FIRST_EVAL_SEED, steps_per_epoch=195.0)
    assert [r["step"] for r in results] == [390, 780]
    assert printed_before == ["checkpoint 000390 (epoch 2.0): return 512.3, success 0% (evaluated earlier)\n"]
    assert capsys.readouterr().out == "checkpoint 000780 (epoch 4.0): return 700.0, success 40%\n"
    # in a test domain: the domain's name where the epoch was
    line = protocol.checkpoint_line({"step": 780, "epoch": 780, "return": 1.0, "success": 0.0},
                                    "protocol_color_hard")
    assert line == "checkpoint 000780 (color_hard): return 1.0, success 0%"


def test_each_training_seed_has_its_own_evaluation_seeds_apart_from_the_fixed_and_the_collections():
    from lfs_lerobot.collect import MAX_ATTEMPTS
    from lfs_lerobot.protocol import own_first_seed

    episodes = 100  # the most any preset evaluates or collects
    collected = set(range(MAX_ATTEMPTS * episodes))  # seed + i + k * episodes, k < MAX_ATTEMPTS
    fixed = set(range(FIRST_EVAL_SEED, FIRST_EVAL_SEED + episodes))
    seen: set[int] = set()
    for seed in range(10):
        own = set(range(own_first_seed(seed), own_first_seed(seed) + episodes))
        assert not own & (collected | fixed | seen), seed
        seen |= own
    assert own_first_seed(1) == 3000
    with pytest.raises(ValueError, match="seed=-1"):
        own_first_seed(-1)
