"""`lerobot train` and `lerobot collect` print their plan and an estimate before they start; the estimate
is the arithmetic of lfs_lerobot/estimate.py's table, redone here by hand from docs/results/speed.md's
figures."""

import math

import pytest

import lerobot_policy_lfs  # noqa: F401  (registers our policy types)
from lfs_lerobot import estimate
from lfs_lerobot.cli import main
from lfs_lerobot.cli.train import RunSettings, planned_schedule, preset_frames, run_estimate

# docs/results/speed.md (batch 256, frame stack 3) and the table's other entries, typed in again.
STEP_S = {("fp32", 84): 0.524, ("fp32", 256): 8.188, ("compiled", 84): 0.409, ("compiled", 256): 7.302,
          ("bf16", 84): 0.348, ("bf16", 256): 3.381}
LOADER = 1.16
EVAL_SPEEDUP = 1.88
START_S = 30.0
COMPILE_S = 20.0
WORKER_START_S = 6.6  # the collection's worker processes, started together
ENV_START_S = 8.9  # an evaluation's asynchronous envs
MARGIN = 1.18  # training and evaluation, +18%
RENDER = {("reacher_easy", 84, "fast"): 315.2, ("pen", 256, "default"): 16.5, ("pen", 84, "fast"): 225.3}


def estimated(values: dict[str, str]) -> float:
    settings = RunSettings(values)
    frames, env = preset_frames(values)
    config = settings.protocol_config()
    run = run_estimate(settings, env, planned_schedule(settings, config, frames, values), config)
    return run.total_s


def test_the_table2_reacher_plan_is_the_tables_arithmetic():
    # 100 episodes x 500 steps = 50000 frames, batch 256: 195.3 steps an epoch; 6 epochs, an evaluation
    # every epoch: 6 x ceil(1172 / 6) = 1176 steps, compiled (>= 1000 steps), 6 x 10 episodes x 500 steps.
    values = {"policy": "lfs_aug", "dataset": "dmc_reacher_easy", "image_size": "84",
              "render_quality": "fast", "epochs": "6", "eval_every_epochs": "1"}
    by_hand = MARGIN * (1176 * STEP_S["compiled", 84] * LOADER
                        + 6 * 10 * 500 / (RENDER["reacher_easy", 84, "fast"] * EVAL_SPEEDUP))
    by_hand += START_S + COMPILE_S
    assert estimated(values) == pytest.approx(by_hand)


def test_side_batch_frames_and_precision_scale_the_measured_step():
    # 170 px lies between the measured sides: linear in pixels; batch 128 of 1 frame is 1/6 of the work.
    fraction = (170**2 - 84**2) / (256**2 - 84**2)
    at_170 = STEP_S["fp32", 84] + fraction * (STEP_S["fp32", 256] - STEP_S["fp32", 84])
    assert estimate.step_seconds(170, 128, 1, "fp32") == pytest.approx(at_170 * 128 / (256 * 3) * LOADER)
    assert estimate.step_seconds(512, 256, 3, "bf16") == pytest.approx(STEP_S["bf16", 256] * 4 * LOADER)
    # precision=bf16 on the command line picks the bf16 step (100 steps: not compiled either way)
    values = {"policy": "lfs", "dataset": "dmc_reacher_easy", "image_size": "84", "render_quality": "fast",
              "steps": "100", "eval_every_epochs": "1000", "precision": "bf16"}
    one_evaluation = 10 * 500 / (RENDER["reacher_easy", 84, "fast"] * EVAL_SPEEDUP)
    assert estimated(values) == pytest.approx(MARGIN * (100 * STEP_S["bf16", 84] * LOADER + one_evaluation)
                                              + START_S)  # not compiled: no compile time


def test_the_paper_scale_pen_plan_says_try_the_smaller_variant_first(capsys):
    """Before collection (no dataset here): the preset's 100 episodes x 100 steps, 100 epochs at 256 px."""
    assert main(["train", "policy=lfs_aug", "dataset=adroit_pen", "device=cpu", "explain=true"]) == 0
    out = capsys.readouterr().out
    # 10000 frames / 256 = 39.06 steps an epoch, 50 evaluations of 79 steps: 3950 steps, compiled
    assert "plan: 3950 steps (10000 frames / batch 256 = 39.06 steps per epoch), a checkpoint every 79 " \
           "steps, 50 evaluation(s) x 25 episodes (protocol=paper)" in out
    total = MARGIN * (3950 * STEP_S["compiled", 256] * LOADER
                      + 50 * 25 * 100 / (RENDER["pen", 256, "default"] * EVAL_SPEEDUP)) + START_S + COMPILE_S
    assert f"estimate on this project's 2-core CPU, rates in lfs_lerobot/estimate.py: {total / 3600:.1f} h" \
        in out
    small = MARGIN * (3950 * STEP_S["compiled", 84] * LOADER
                      + 50 * 25 * 100 / (RENDER["pen", 84, "fast"] * EVAL_SPEEDUP)) + START_S + COMPILE_S
    assert small < 3600  # 84 px with fast rendering fits the hour: the epochs stay
    assert (f"longer than an hour on a CPU: try the smaller variant first: image_size=84 render_quality=fast "
            f"(estimate {small / 60:.1f} min; its dataset: `lerobot collect dataset=adroit_pen image_size=84 "
            f"render_quality=fast`)") in out


def test_a_variant_still_over_an_hour_at_84_px_trains_fewer_epochs(capsys):
    assert main(["train", "policy=lfs_aug", "dataset=adroit_pen", "image_size=84", "render_quality=fast",
                 "epochs=400", "device=cpu", "explain=true"]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("longer than an hour"))
    epochs = int(line.split("epochs=")[1].split()[0])
    assert "image_size" not in line and 1 <= epochs < 400
    small = estimated({"policy": "lfs_aug", "dataset": "adroit_pen", "image_size": "84",
                       "render_quality": "fast", "epochs": str(epochs),
                       "eval_every_epochs": str(max(1, round(epochs / 6)))})
    assert small < 3600 and f"(estimate {small / 60:.1f} min)" in line


def test_on_a_gpu_the_estimate_is_this_cpus_and_suggests_nothing(capsys):
    assert main(["train", "policy=lfs_aug", "dataset=adroit_pen", "device=cuda", "explain=true"]) == 0
    out = capsys.readouterr().out
    assert "estimate for this project's 2-core CPU only (not measured on cuda)" in out
    assert "smaller variant" not in out


def test_a_policy_without_measured_rates_gets_no_estimate(capsys):
    assert main(["train", "policy=r3m", "dataset=dmc_reacher_easy", "explain=true"]) == 0
    assert "estimate: none; lfs_lerobot/estimate.py has the rates of the LfS ConvNet only, not r3m's" in \
        capsys.readouterr().out


def test_the_collection_plan_is_rendering_and_writing(tmp_path):
    from lfs_lerobot.collect import CollectionPlan, collection_plan

    env = {"type": "lfs_adroit", "task": "pen", "cameras": ["fixed", "vil_camera"], "image_size": 84,
           "episode_length": 100, "render_quality": "fast"}
    plan = CollectionPlan(preset="adroit_pen", env=env, oracle={"kind": "dapg", "task": "pen"}, episodes=10,
                          keep_only_successful=True, root=tmp_path / "pen", workers=4)
    lines = collection_plan(plan)
    assert lines[0] == "plan: 10 of 10 episodes to collect x 100 steps, 2 camera(s) at 84 px (fast " \
                       "rendering), 4 worker(s)"
    frames = 10 * 100 * 2  # two cameras each step; 2 processes (2 cores), 1.05x a process each
    by_hand = frames / (RENDER["pen", 84, "fast"] * 2 * 1.05) + frames * 0.005 + WORKER_START_S
    assert lines[1].endswith(estimate.duration(by_hand))
    assert math.ceil(by_hand) == int(lines[1].split(": ")[1].split()[0])
    assert "keep_only_successful" in lines[-1]


def test_the_default_collection_runs_in_process_below_the_frames_that_repay_the_workers_start_up():
    # One process at r frames/s against two at 2 x 1.05 r plus the workers' start-up: the two are faster
    # once frames / r x (1 - 1 / 2.1) > 6.6 s, i.e. beyond 6.6 x 2.1 / 1.1 x r frames (writing is the same).
    rate = RENDER["reacher_easy", 84, "fast"]
    crossover = WORKER_START_S * 2.1 / 1.1 * rate  # 3971.5 frames
    below, above = math.floor(crossover / 100), math.ceil(crossover / 100)  # episodes of 100 steps

    def workers(cores, episodes, length=100, cameras=1):
        return estimate.collect_workers(cores, episodes, length, cameras, "reacher_easy", 84, "fast")

    assert (below, above) == (39, 40)
    assert workers(2, below) == 1 and workers(2, above) == 2
    assert workers(2, 24, cameras=2) == 2  # 4800 frames: two cameras count twice
    assert workers(8, 500) == 8 and workers(8, 3, length=10_000) == 3  # one per core, at most one per episode
    assert workers(1, 500) == 1 and workers(2, 1, length=10**6) == 1


def test_the_default_evaluation_steps_one_env_below_the_frames_that_repay_the_env_workers():
    # the same arithmetic with the envs' start-up: 2 envs win beyond 8.9 x 2.1 / 1.1 x r rendered frames
    rate = RENDER["pen", 84, "fast"]
    crossover = ENV_START_S * 2.1 / 1.1 * rate  # 3828.1 frames: 38 episodes of pen's 100 steps

    def envs(cores, episodes, length=100, cameras=1, evaluations=1):
        return estimate.eval_envs(cores, episodes, length, cameras, "pen", 84, "fast", evaluations)

    assert math.floor(crossover / 100) == 38
    assert envs(2, 38) == 1 and envs(2, 39) == 2
    assert envs(2, 2) == 1  # a test's 2-episode evaluation: one env, no workers to start
    # table2_pen's run: the same envs serve its 6 evaluations of 25 episodes (15000 frames)
    assert envs(2, 25) == 1 and envs(2, 25, evaluations=6) == 2
    assert envs(4, 25, length=1000) == 4 and envs(2, 1, length=10**6) == 1


INTEL_AMX = {"cpu": "Intel(R) Xeon(R) Platinum 8488C", "cores": 2,
             "cpu_flags": ["avx2", "avx512f", "avx512_bf16", "amx_tile"]}
AMD = {"cpu": "AMD EPYC", "cores": 2, "cpu_flags": ["avx2", "avx512f", "avx512_bf16"]}


@pytest.mark.parametrize(("here", "noted"), [(INTEL_AMX, False), (AMD, True),
                                             ({**INTEL_AMX, "cores": 8}, True)])
def test_on_a_machine_unlike_the_rates_one_the_plan_says_so(here, noted, monkeypatch, capsys):
    from lfs_lerobot.cli import train

    monkeypatch.setattr(train, "machine", lambda: here)
    assert main(["train", "policy=lfs_aug", "dataset=adroit_pen", "device=cpu", "explain=true"]) == 0
    out = capsys.readouterr().out
    note = (f"(rates measured on a 2-core Intel Xeon with AMX; this machine: {here['cores']} core(s) of "
            f"{here['cpu']} ({', '.join(here['cpu_flags'])}), so its time may differ several-fold")
    assert (note in out) is noted
    assert "estimate on this project's 2-core CPU" in out  # the estimate itself is printed either way
