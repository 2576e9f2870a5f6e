"""`key=value` arguments of the `lerobot` subcommands, and their help text."""

from __future__ import annotations

import os
import re
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from lfs_lerobot.presets import PRESET_KINDS, PresetError, load_preset, preset_names

# Frames below 25 px crash LeRobot's video encoder (SVT-AV1) with SIGFPE, killing the process.
MIN_IMAGE_SIZE, MAX_IMAGE_SIZE = 25, 4096
DEVICES = ("cpu", "cuda", "mps")


@dataclass(frozen=True)
class Value:
    """What a key accepts: `check(text)` returns normally or raises ValueError saying what is wrong."""

    expected: str
    check: Callable[[str], object]


def integer(low: int | None = None, high: int | None = None, why: str = "") -> Value:
    def check(text: str) -> None:
        number = int(text)
        if (low is not None and number < low) or (high is not None and number > high):
            raise ValueError
    bounds = f" >= {low}" if high is None else f" from {low} to {high}"
    return Value(f"a whole number{bounds if low is not None else ''}{why}", check)


def number(low: float, strict: bool = False) -> Value:
    def check(text: str) -> None:
        value = float(text)
        if not (value > low if strict else value >= low) or value != value or value == float("inf"):
            raise ValueError
    return Value(f"a finite number {'>' if strict else '>='} {low:g}", check)


def _boolean(text: str) -> None:
    if text.lower() not in ("true", "false", "1", "0", "yes", "no"):
        raise ValueError


def one_of(*choices: str) -> Value:
    def check(text: str) -> None:
        if text not in choices:
            raise ValueError
    return Value(f"one of {', '.join(choices)}", check)


def _device(text: str) -> None:
    if not re.fullmatch(r"cpu|mps|cuda(:\d+)?", text):
        raise ValueError


def preset(kind: str) -> Value:
    def check(text: str) -> None:
        load_preset(kind, text)  # PresetError names the valid presets

    return Value(f"a {kind} preset", check)


def dataset_preset_or_hub_id() -> Value:
    """`dataset=`: a dataset preset, or a Hub dataset id owner/name (LeRobot's datasets; docs/hub.md)."""
    def check(text: str) -> None:
        if "/" not in text:
            load_preset("dataset", text)  # PresetError names the valid presets
            return
        from lfs_lerobot.hub import is_repo_id  # deferred: huggingface_hub, for a repo id only

        if not is_repo_id(text):
            raise ValueError("not a dataset preset, nor a Hub dataset id owner/name")
    return Value("a dataset preset, or a Hub dataset id owner/name", check)


def existing(what: str = "file or folder") -> Value:
    def check(text: str) -> None:
        path = Path(text).expanduser()
        if not (path.is_dir() if what == "folder" else path.is_file() if what == "file" else path.exists()):
            raise ValueError(f"no such {what}")
    return Value(f"an existing {what}", check)


def folder_path() -> Value:
    """A folder to use or create: anything but an existing file."""
    def check(text: str) -> None:
        if not text or Path(text).expanduser().is_file():
            raise ValueError("a file is there, not a folder")
    return Value("a folder path (it may not exist yet)", check)


def unwritable(path: Path) -> str | None:
    """Why no folder can be made at `path`, or nothing written in it; None when both can. Tried, not
    read from permission bits (root ignores those; /proc and read-only mounts do not): a folder is made
    and removed again in the nearest folder that exists."""
    path = path.expanduser().absolute()
    existing = next(p for p in (path, *path.parents) if os.path.lexists(p))
    if not existing.is_dir():
        return f"{existing} is not a folder, so no folder can be made in it"
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".lerobot-write-check-", dir=existing))
    except OSError as error:
        return f"nothing can be written in {existing} ({error.strerror or error})"
    return None


def writable_folder() -> Value:
    """A folder the command writes: one that exists or can be made, and can be written in."""
    def check(text: str) -> None:
        folder_path().check(text)
        problem = unwritable(Path(text))
        if problem:
            raise ValueError(problem)
    return Value("a folder you can create and write in (it may not exist yet)", check)


def new_file(suffix: str) -> Value:
    def check(text: str) -> None:
        path = Path(text).expanduser()
        if path.suffix != suffix:
            raise ValueError(f"the file name must end in {suffix}")
        folder = path.resolve().parent
        if not folder.is_dir():
            raise ValueError(f"{folder} is not a folder" if os.path.lexists(folder) else
                             f"its folder {folder} does not exist")
        if path.is_dir():
            raise ValueError("a folder is there, not a file")
        problem = unwritable(folder)
        if problem:
            raise ValueError(problem)
    return Value(f"a {suffix} file path in an existing folder you can write in", check)


def _repo_id(text: str) -> None:
    from lfs_lerobot.hub import is_repo_id  # deferred, as in dataset_preset_or_hub_id

    if not is_repo_id(text):
        raise ValueError


def _name(text: str) -> None:
    if not text.strip():
        raise ValueError


def listed(each: Value) -> Value:
    """Comma-separated values, each one `each`."""
    def check(text: str) -> None:
        items = text.split(",")
        if not all(items):
            raise ValueError("an empty item")
        for item in items:
            try:
                each.check(item)
            except ValueError as error:
                raise ValueError(f"{item}: {error or 'not ' + each.expected}") from None
    return Value(f"comma-separated: each {each.expected}", check)


def _file_name(text: str) -> None:
    if not re.fullmatch(r"[\w.-]+", text) or text in (".", ".."):
        raise ValueError


def _render_quality(text: str) -> None:
    # deferred: render_quality.py imports MuJoCo (seconds), which parsing key=value must not need
    from lfs_lerobot.envs.render_quality import RENDER_QUALITIES

    if text not in RENDER_QUALITIES:
        raise ValueError(f"valid settings are {', '.join(RENDER_QUALITIES)}")


def _distraction(text: str) -> None:
    from lfs_lerobot.envs.distraction import DISTRACTIONS  # deferred with the env package, as above

    if text not in DISTRACTIONS:
        raise ValueError


def _encoder(text: str) -> None:
    from lfs_lerobot.encoders.registry import check_spec  # deferred: timm, torch (seconds)

    check_spec(text)  # EncoderError (a ValueError) says what is wrong


def _background_dir(text: str) -> None:
    from lfs_lerobot.envs.distraction import background_problem

    problem = background_problem(text)
    if problem:
        raise ValueError(problem)


BOOLEAN = Value("true or false", _boolean)
DISTRACTION = Value("a test domain: none, color_hard or video", _distraction)
DEVICE = Value(f"{', '.join(DEVICES)} or cuda:N", _device)
# Where a command writes (output_dir=, and root= of the commands that make a dataset there); a root=
# that is only read needs a dataset there, which resolve_dataset checks.
WRITABLE_FOLDER = writable_folder()
IMAGE_SIZE = integer(MIN_IMAGE_SIZE, MAX_IMAGE_SIZE, " (pixels; LeRobot's video encoder needs at least 25)")
# What each key accepts, the same in every subcommand unless the command says otherwise (Command.values).
VALUES: dict[str, Value] = {
    "dataset": dataset_preset_or_hub_id(), "policy": preset("policy"), "robot": preset("robot"),
    "study": preset("study"), "augment": preset("policy"),
    "episodes": integer(1), "workers": integer(1), "seed": integer(0), "steps": integer(1),
    "epochs": integer(1), "batch_size": integer(1), "num_workers": integer(0),
    "eval_every_epochs": integer(1), "eval_episodes": integer(1), "trials": integer(1), "episode": integer(0),
    "image_size": IMAGE_SIZE, "episode_length": integer(1),
    "action_noise": number(0.0), "lr": number(0.0, strict=True), "reset_time_s": number(0.0),
    "keep_only_successful": BOOLEAN, "random_weights": BOOLEAN, "serve": BOOLEAN, "push": BOOLEAN,
    "explain": BOOLEAN, "frame_cache": BOOLEAN, "resume": BOOLEAN,
    "device": DEVICE, "protocol": one_of("paper", "final"), "task": one_of("reach", "pick"),
    "root": folder_path(), "output_dir": WRITABLE_FOLDER, "encoder_weights": existing(),
    "oracle_path": existing("file"), "save": new_file(".rrd"), "viz": new_file(".rrd"),
    "repo_id": Value("a Hub id owner/name", _repo_id),
    "camera": Value("a camera name", _name),
    "studies": listed(preset("study")), "study_dirs": listed(folder_path()),
    "name": Value("a file name (letters, digits, _ . -)", _file_name),
    "render_quality": Value("a render setting (default or fast)", _render_quality),
    "distraction": DISTRACTION,
    "background_dir": Value("a folder of videos or images", _background_dir),
    "encoder": Value("pvr, mvp, r3m, timm:<model>, hf:<repo id or folder>, <module>:<factory> or "
                     "<file.py>:<factory>", _encoder),
    "encoder_feature": one_of("pooler_output", "cls", "mean"),
}


@dataclass
class Command:
    name: str
    summary: str
    keys: dict[str, str]  # key -> help
    required: tuple[str, ...] = ()
    passthrough: str | None = None  # the LeRobot script that receives --dotted.flags
    epilog: str = ""  # a closing paragraph of the help
    values: dict[str, Value] = field(default_factory=dict)  # this command's own meaning of a key

    def value(self, key: str) -> Value | None:
        return self.values.get(key, VALUES.get(key))

    def check(self, key: str, text: str) -> None:
        """Raise a PresetError naming the key, what it accepts and where the help is."""
        kind = self.value(key)
        if kind is None:
            return
        try:
            kind.check(text)
        except PresetError as error:
            raise PresetError(f"{key}={text}: {error}") from None
        except (ValueError, TypeError) as error:
            ours = str(error) and not str(error).startswith(("invalid literal", "could not convert"))
            why = f"{error}; " if ours else ""  # our reason, not int()'s or float()'s
            raise PresetError(f"{key}={text}: {why}expected {kind.expected}. "
                              f"See `lerobot {self.name} --help`.") from None

    def help(self) -> str:
        flags = " [--dotted.flag=value ...]" if self.passthrough else ""
        lines = [f"usage: lerobot {self.name} key=value ...{flags}", "", self.summary, "", "keys:"]
        width = max(len(k) for k in self.keys)
        lines += [f"  {k.ljust(width)}  {v}" + ("  (required)" if k in self.required else "")
                  for k, v in self.keys.items()]
        lines += ["", "presets:"]
        for kind in PRESET_KINDS:
            lines.append(f"  {kind}: {', '.join(preset_names(kind)) or '(none yet)'}")
        if self.passthrough:
            lines += ["", f"Any --dotted.flag=value argument is passed unchanged to `{self.passthrough}`."]
        if self.epilog:
            lines += ["", self.epilog]
        return "\n".join(lines)


@dataclass
class Parsed:
    values: dict[str, str]
    passthrough: list[str]


def parse(command: Command, argv: list[str]) -> Parsed:
    values: dict[str, str] = {}
    passthrough: list[str] = []
    for arg in argv:
        if arg.startswith("--"):
            if not command.passthrough:
                raise PresetError(f"`lerobot {command.name}` takes no --flags (got {arg}); use key=value.")
            passthrough.append(arg)
            continue
        key, sep, value = arg.partition("=")
        if not sep or not key:
            raise PresetError(f"Argument '{arg}' is not key=value. Valid keys for `lerobot {command.name}`: "
                              f"{', '.join(command.keys)}.")
        if key not in command.keys:
            raise PresetError(f"Unknown key '{key}' for `lerobot {command.name}`. Valid keys: "
                              f"{', '.join(command.keys)}. See `lerobot {command.name} --help`.")
        command.check(key, value)
        values[key] = value
    missing = [k for k in command.required if k not in values]
    if missing:
        raise PresetError(f"`lerobot {command.name}` needs {', '.join(f'{k}=...' for k in missing)}. "
                          f"See `lerobot {command.name} --help`.")
    return Parsed(values, passthrough)


def _parsed(values: dict[str, str], key: str, default, parse, kind: str):
    if key not in values:
        return default
    try:
        return parse(values[key])
    except ValueError:
        raise PresetError(f"{key}={values[key]} is not {kind}.") from None


def as_int(values: dict[str, str], key: str, default: int | None = None) -> int | None:
    return _parsed(values, key, default, int, "an integer")


def as_float(values: dict[str, str], key: str, default: float | None = None) -> float | None:
    return _parsed(values, key, default, float, "a number")


def as_bool(values: dict[str, str], key: str, default: bool) -> bool:
    if key not in values:
        return default
    value = values[key].lower()
    if value not in ("true", "false", "1", "0", "yes", "no"):
        raise PresetError(f"{key}={values[key]} is not a boolean (use true or false).")
    return value in ("true", "1", "yes")


PRECISIONS = {"fp32": False, "bf16": True}  # precision= -> LeRobot's use_amp (bf16 autocast on CPU)


def as_precision(values: dict[str, str], key: str, default: bool | None = None) -> bool | None:
    """`precision=fp32|bf16` as the policy's `use_amp`."""
    if key not in values:
        return default
    if values[key] not in PRECISIONS:
        raise PresetError(f"{key}={values[key]}: valid precisions are {', '.join(PRECISIONS)}.")
    return PRECISIONS[values[key]]


def flag_value(value) -> str:
    """A Python value as draccus parses it from the command line."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, list | tuple):
        return "[" + ",".join(flag_value(v) for v in value) + "]"
    return str(value)
