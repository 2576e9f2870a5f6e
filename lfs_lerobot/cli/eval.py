"""`lerobot eval policy=<run dir | Hub id> [dataset=<preset | Hub id>] episodes=N
[distraction=color_hard|video] [viz=FILE.rrd]`, or on the xArm / its twin:
`lerobot eval policy=<run dir> robot=xarm7|xarm7_sim task=reach|pick trials=N`."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from lerobot.robots.utils import make_robot_from_config
from safetensors import safe_open

from lfs_lerobot import hub
from lfs_lerobot.cli.args import Command, Value, as_int, flag_value
from lfs_lerobot.cli.resolve import resolve_dataset
from lfs_lerobot.evaluation import env_for_policy, trained_env
from lfs_lerobot.lerobot_scripts import run_script
from lfs_lerobot.optional import require_all, robot_packages
from lfs_lerobot.presets import PresetError, UserError
from lfs_lerobot.protocol import FIRST_EVAL_SEED, ProtocolConfig, lerobot_eval_flags
from lfs_lerobot.provenance import eval_seeds_of, provenance, test_domain
from lfs_lerobot.robot.evaluate import (
    PolicyAgent,
    ScriptedAgent,
    Trial,
    format_table,
    run_trials,
    summarize,
    write_report,
)
from lfs_lerobot.robot.robot_preset import make_robot_config, robot_fields

COMMAND = Command(
    name="eval",
    summary="Evaluate a trained policy with `lerobot-eval` in the simulator its dataset was recorded in; "
    "with robot=, run it for trials= trials on the xArm (robot=xarm7) or its twin (robot=xarm7_sim; "
    "policy=scripted evaluates the twin's scripted demonstrator).",
    keys={
        "policy": "a run folder of `lerobot train`, a pretrained_model folder, or a Hub policy id owner/name "
                  "(huggingface_hub's cache, downloaded unless HF_HUB_OFFLINE=1; docs/hub.md)",
        "dataset": "dataset preset (or Hub dataset id) whose recorded env to use (default: the one the "
                   "policy trained on)",
        "root": "dataset folder (with dataset=)",
        "image_size": "with dataset=: select the dataset collected at this frame size",
        "episode_length": "with dataset=: select the dataset collected with this episode length; "
                          "with robot=: commands per trial (default 50)",
        "render_quality": "select the dataset collected with this render setting (default or fast)",
        "episodes": f"evaluation episodes (default {ProtocolConfig.eval_episodes})",
        "batch_size": "parallel envs (default: min(episodes, cores); 1 with viz=)",
        "seed": f"seed of the first evaluation episode (default {FIRST_EVAL_SEED})",
        "output_dir": "where eval_info.json and videos go (default: <run>/eval_<episodes>ep)",
        "device": "cpu, cuda or mps",
        "viz": "write every evaluation episode to this Rerun .rrd file",
        "distraction": "DMControl test domain: none (default), color_hard (random agent, floor and sky "
                       "colors per episode) or video (a moving background; lfs_lerobot/envs/distraction.py)",
        "background_dir": "with distraction=video: a folder of videos or images for the background "
                          "(default: photos shipped by scikit-image and matplotlib)",
        "robot": "robot preset: evaluate on the arm (xarm7) or its twin (xarm7_sim) instead of lerobot-eval",
        "task": "with robot=: reach or pick",
        "trials": "with robot=: trials (default 20)",
    },
    required=("policy",),
    passthrough="lerobot-eval",
)


def find_pretrained(path: Path) -> Path | None:
    for candidate in (path, path / "pretrained_model", path / "checkpoints" / "last" / "pretrained_model"):
        if (candidate / "config.json").is_file():
            return candidate
    return None


def checkpoint_problem(model_dir: Path) -> str | None:
    """Why a pretrained_model folder cannot be loaded (unreadable config, weights missing or damaged)."""
    try:
        config = json.loads((model_dir / "config.json").read_text())
        if not isinstance(config, dict) or "type" not in config:
            return "its config.json names no policy type"
    except (OSError, ValueError) as error:
        return f"its config.json does not read ({error})"
    weights = model_dir / "model.safetensors"
    if not weights.is_file():
        return "it has no model.safetensors"
    try:
        with safe_open(str(weights), framework="pt") as f:
            for key in f.keys():  # noqa: SIM118 - safe_open is not a dict
                f.get_slice(key)  # every tensor's header entry, offsets inside the file
    except Exception as error:  # truncated or overwritten
        return f"its model.safetensors is damaged ({str(error)[:100]})"
    return None


def policy_folder(text: str) -> Path:
    """The folder `policy=` names: a path that exists, else a Hub id's snapshot (downloaded unless
    offline, as `PreTrainedPolicy.from_pretrained` would), else the path."""
    path = Path(text).expanduser()
    if path.exists() or not hub.is_repo_id(text):
        return path
    try:
        return hub.policy_dir(text)
    except PresetError as error:  # "policy=<id>: <why>."
        why = str(error).split(": ", 1)[1].rstrip(".")
        raise ValueError(f"no such folder, and as a Hub id: {why}") from None


def _check_policy(text: str) -> None:
    if text == "scripted":
        return
    path = policy_folder(text)
    model_dir = find_pretrained(path)
    if model_dir is None:
        raise ValueError(f"no trained policy there (no config.json in {path}, {path}/pretrained_model or "
                         f"{path}/checkpoints/last/pretrained_model)")
    problem = checkpoint_problem(model_dir)
    if problem:
        raise ValueError(f"the checkpoint {model_dir} cannot be loaded: {problem}; train it again, or copy "
                         "the whole pretrained_model folder")


COMMAND.values.update(policy=Value("a run folder of `lerobot train`, a pretrained_model folder, a Hub "
                                   "policy id owner/name, or scripted (robot=xarm7_sim)", _check_policy))


def pretrained_dir(policy: str) -> Path:
    try:
        _check_policy(policy)
    except ValueError as error:
        raise PresetError(f"policy={policy}: {error}.") from None
    found = find_pretrained(policy_folder(policy))
    if found is None:
        raise PresetError("policy=scripted is the twin's scripted demonstrator: it has no checkpoint.")
    return found


def run_folder(model_dir: Path) -> Path:
    """<run>/checkpoints/<step>/pretrained_model -> <run>; a Hub policy's snapshot in huggingface_hub's
    cache (.../models--<ns>--<name>/snapshots/<rev>) -> runs/<ns>--<name>, not the cache; any other
    folder -> its parent."""
    parts = model_dir.resolve().parts
    if len(parts) >= 3 and parts[-2] == "snapshots" and parts[-3].startswith("models--"):
        return Path("runs") / parts[-3].removeprefix("models--")
    if "checkpoints" in parts:
        return Path(*parts[: len(parts) - 1 - parts[::-1].index("checkpoints")])
    return model_dir.resolve().parent


def recorded_env(values: dict[str, str], model_dir: Path) -> dict:
    if "dataset" in values:
        return resolve_dataset(values).metadata["env"]
    env = trained_env(model_dir)
    if env is None:
        raise PresetError(f"{model_dir} does not say which env it was trained with (a dataset recorded on "
                          "the real arm has no simulator); pass dataset=<preset>, or evaluate on the robot: "
                          f"`lerobot eval policy={model_dir} robot=xarm7 task=reach|pick`.")
    return env


def with_test_domain(env: dict, values: dict[str, str]) -> dict:
    """The evaluation env settings with `distraction=` / `background_dir=` (DMControl envs only)."""
    if "distraction" not in values and "background_dir" not in values:
        return env
    if env.get("type") != "lfs_dmc":
        raise PresetError(f"distraction= and background_dir= are DMControl test domains (env type lfs_dmc); "
                          f"this policy's env is {env.get('type')}.")
    distraction = values.get("distraction", "none")
    background_dir = str(Path(values["background_dir"]).expanduser().resolve()) \
        if "background_dir" in values else None
    if background_dir is not None and distraction != "video":
        raise PresetError("background_dir= sets the frames of distraction=video; add distraction=video.")
    return {**env, "distraction": distraction, "background_dir": background_dir}


def lerobot_eval_args(values: dict[str, str]) -> list[str]:
    model_dir = pretrained_dir(values["policy"])
    episodes = as_int(values, "episodes", ProtocolConfig.eval_episodes)
    batch_size = as_int(values, "batch_size", 1 if "viz" in values else None)
    if "viz" in values and batch_size != 1:
        raise PresetError("viz= records from one env; leave batch_size= unset (or 1) with viz=.")
    env = with_test_domain(recorded_env(values, model_dir), values)
    domain = "" if env.get("distraction", "none") == "none" else f"_{env['distraction']}"
    output_dir = Path(values.get("output_dir", run_folder(model_dir) / f"eval_{episodes}ep{domain}"))
    inputs = json.loads((model_dir / "config.json").read_text()).get("input_features", {})
    needed = sorted(k for k in inputs if k.startswith("observation.images."))
    rendered = [f"observation.images.{c}" for c in env.get("cameras", [])]
    if any(k not in rendered for k in needed):
        raise PresetError(f"policy={values['policy']} reads {', '.join(needed)}, but the evaluation env "
                          f"renders {', '.join(rendered) or 'no camera'}: evaluate it on the dataset it was "
                          "trained on (leave dataset= out), or on one recorded with those cameras.")
    args = [f"--policy.path={model_dir}"]
    rendered_env = env_for_policy(env, model_dir)
    args += [f"--env.{k}={flag_value(v)}" for k, v in rendered_env.items() if v is not None]
    args += lerobot_eval_flags(episodes, batch_size, as_int(values, "seed", FIRST_EVAL_SEED), rendered_env)
    args.append(f"--output_dir={output_dir}")
    if "device" in values:
        args.append(f"--policy.device={values['device']}")
    if "viz" in values:
        args += [f"--env.rerun_path={Path(values['viz']).resolve()}", "--eval.use_async_envs=false"]
    return args


def run_on_robot(values: dict[str, str]) -> int:
    """N trials on the arm or the twin (lfs_lerobot/robot/evaluate.py); results JSON in the run folder."""
    if "task" not in values:
        raise PresetError("robot= needs task=reach or task=pick.")
    trials = as_int(values, "trials", 20)
    if trials < 1:
        raise PresetError(f"trials={trials}: need at least 1 trial.")
    scripted = values["policy"] == "scripted"
    model_dir = None if scripted else pretrained_dir(values["policy"])
    overrides = {}
    if model_dir is not None:  # frames at the size the policy was trained on
        inputs = json.loads((model_dir / "config.json").read_text()).get("input_features", {})
        sides = [f["shape"][-1] for k, f in inputs.items() if k.startswith("observation.images.")]
        overrides["image_size"] = as_int(values, "image_size", sides[0] if sides else None)
    elif "image_size" in values:
        overrides["image_size"] = as_int(values, "image_size")
    fields = robot_fields(values["robot"], values["task"], {k: v for k, v in overrides.items() if v})
    require_all(robot_packages(fields))  # before anything connects
    if "episode_length" in values and fields["type"] == "xarm_sim":
        fields["episode_length"] = as_int(values, "episode_length")
    config = make_robot_config(fields)
    if scripted and config.type != "xarm_sim":
        raise PresetError("policy=scripted is the twin's privileged demonstrator; use robot=xarm7_sim.")
    default_dir = Path("runs/scripted") if scripted else run_folder(model_dir)
    name = f"robot_eval_{values['robot']}_{values['task']}.json"
    output = Path(values.get("output_dir", default_dir)) / name
    length = getattr(config, "episode_length", None) or as_int(values, "episode_length", 50)
    record = provenance(None, model_dir)
    results: list[Trial] = []

    def report(stopped: str | None = None) -> dict:
        seeds = [r.seed for r in results] if all(r.seed is not None for r in results) else None  # twin only
        info = {"robot": values["robot"], "task": config.task, "policy": values["policy"],
                "episode_length": length, "trials_planned": trials,
                "provenance": {**record, "eval_seeds": seeds}}
        if stopped:
            info["stopped"] = stopped
        return summarize(results, info)

    def keep(trial: Trial) -> None:  # the file holds every finished trial, whatever stops the next one
        results.append(trial)
        write_report(report(), output)

    robot = make_robot_from_config(config)
    stopped: BaseException | None = None
    try:
        robot.connect()
        agent = ScriptedAgent(robot) if scripted else PolicyAgent(model_dir, config.task, config.camera_name,
                                                                  values.get("device"))
        run_trials(robot, agent, trials, length, seed=as_int(values, "seed", FIRST_EVAL_SEED), on_trial=keep)
    except (KeyboardInterrupt, UserError) as error:  # a fault or Ctrl-C has stopped the arm already
        stopped = error
    finally:
        robot.disconnect()
    if results:
        why = None if stopped is None else "interrupted (Ctrl-C)" if isinstance(stopped, KeyboardInterrupt) \
            else str(stopped)
        done = "" if stopped is None else f" (the {len(results)} trials finished before it stopped)"
        print("\n" + format_table(report(why)) + f"\n\nResults{done}: {write_report(report(why), output)}")
    if isinstance(stopped, KeyboardInterrupt):
        print(f"Interrupted: the arm was stopped; {len(results)} of {trials} trials finished.",
              file=sys.stderr)
        return 130
    if stopped is not None:
        raise stopped  # main prints its one line
    return 0


def run(values: dict[str, str], passthrough: list[str]) -> int:
    if "robot" in values:
        if passthrough:
            raise PresetError("robot= evaluates through the Robot API, not lerobot-eval: no --flags.")
        if "distraction" in values or "background_dir" in values:
            raise PresetError("distraction= and background_dir= are DMControl test domains, not robot= ones.")
        return run_on_robot(values)
    args = lerobot_eval_args(values)
    code = run_script("lerobot-eval", args + passthrough)
    output_dir = next(a.split("=", 1)[1] for a in args if a.startswith("--output_dir="))
    info_file = Path(output_dir) / "eval_info.json"
    if code == 0 and info_file.is_file():
        flags = [a for a in args + passthrough if a.startswith(("--seed=", "--eval.n_episodes="))]
        # the test domain as lerobot-eval got it (a --env.distraction= of the user's comes last and wins)
        env = dict(a.removeprefix("--env.").split("=", 1) for a in args + passthrough
                   if a.startswith(("--env.distraction=", "--env.background_dir=")))
        record = provenance(eval_seeds_of(flags), pretrained_dir(values["policy"]),
                            resolve_dataset(values).root if "dataset" in values else None, test_domain(env))
        (Path(output_dir) / "provenance.json").write_text(json.dumps(record, indent=2))
        overall = json.loads(info_file.read_text())["overall"]
        shown = f" in test domain {record['distraction']}" if record["distraction"] != "none" else ""
        print(f"\nEvaluation over {overall['n_episodes']} episodes{shown}: mean return "
              f"{overall['avg_sum_reward']:.1f}, success {overall['pc_success']:.0f}%  ({info_file})")
        if "viz" in values:
            print(f"Rerun recording: {values['viz']}  (open it with: rerun {values['viz']})")
    return code
