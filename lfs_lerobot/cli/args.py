"""`key=value` arguments of the `lerobot` subcommands, and their help text."""

from __future__ import annotations

from dataclasses import dataclass

from lfs_lerobot.presets import PRESET_KINDS, PresetError, preset_names


@dataclass
class Command:
    name: str
    summary: str
    keys: dict[str, str]  # key -> help
    required: tuple[str, ...] = ()
    passthrough: str | None = None  # the LeRobot script that receives --dotted.flags
    epilog: str = ""  # a closing paragraph of the help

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


def flag_value(value) -> str:
    """A Python value as draccus parses it from the command line."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, list | tuple):
        return "[" + ",".join(flag_value(v) for v in value) + "]"
    return str(value)
