"""The registry's builders for encoders from elsewhere: a timm model, a transformers vision model, a
researcher's own factory. Each returns a spec.Built: the network, its preprocessing read from its own
config (never typed by the user), its feature size and what the record says about it.

Weights: `load=False` leaves the network as built (random_weights, or a checkpoint about to overwrite
it); `weights` (encoder_weights=) is a state-dict file read without running code (weights.py);
otherwise the source's own weights (timm's / the Hub's download, cached; a local folder; the factory's).
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import logging
import math
import sys
from functools import partial
from pathlib import Path
from typing import Any

import torch
from torch import nn

from lfs_lerobot.encoders.preprocess import IMAGENET_MEAN, IMAGENET_STD, INTERPOLATIONS
from lfs_lerobot.encoders.spec import FEATURES, Built, EncoderError, EncoderRef, Preprocessing
from lfs_lerobot.encoders.weights import load_weights, plain_state_dict
from lfs_lerobot.hashing import sha256_file

HF_EXTRA = "pip install 'lerobot_policy_lfs[hf]' (or pip install transformers)"
STATE_DICT_FORMAT = ("a state dict of the model (torch.save(model.state_dict()) or a .safetensors file; "
                     "nested under 'state_dict' / 'model' and 'module.' prefixes are accepted)")


def first_line(error: BaseException) -> str:
    text = str(error).strip().splitlines()
    return (text[0] if text else type(error).__name__)[:300]


def _drop(prefixes: tuple[str, ...], checkpoint: Any) -> dict[str, torch.Tensor]:
    return {k: v for k, v in plain_state_dict(checkpoint).items() if not k.startswith(prefixes)}


def load_state_file(module: nn.Module, path: str, what: str, drop: tuple[str, ...] = ()) -> None:
    file = Path(path).expanduser()
    if not file.is_file():
        raise FileNotFoundError(f"encoder_weights: {file} does not exist (the weights of {what}).")
    load_weights(module, file, partial(_drop, drop), f"{what}: {STATE_DICT_FORMAT}")


# ----------------------------------------------------------------------------- timm


def check_timm(name: str) -> None:
    import timm

    if not timm.is_model(name):
        arch = name.split(".")[0]
        similar = timm.list_models(f"*{arch[:4]}*")[:6]
        hint = f" Similar names: {', '.join(similar)}." if similar else ""
        raise EncoderError(f"timm {timm.__version__} has no model '{name}'.{hint} `timm.list_models()` "
                           "lists them.")


def timm_has_pretrained(name: str) -> bool:
    import timm

    return bool(timm.models.is_model_pretrained(name))


def timm_encoder(ref: EncoderRef, weights: str | None, load: bool, feature: str | None,
                 saved: dict[str, Any] | None) -> Built:
    """`timm.create_model(name, num_classes=0)`: the pooled pre-logits feature (`head_hidden_size`, else
    `num_features`); input size, mean / std, crop_pct and interpolation from `resolve_model_data_config`."""
    import timm
    from timm.data import resolve_model_data_config

    check_timm(ref.name)
    pretrained = load and weights is None
    try:
        model = timm.create_model(ref.name, pretrained=pretrained, num_classes=0)
    except Exception as error:
        if not pretrained:
            raise EncoderError(f"timm could not build {ref.name}: {first_line(error)}") from error
        raise EncoderError(f"timm could not load the pretrained weights of {ref.name} ({first_line(error)})"
                           "; pass encoder_weights=FILE (a state dict of it) or random_weights=true."
                           ) from error
    cfg = dict(model.pretrained_cfg or {})
    if load and weights is not None:
        classifier = cfg.get("classifier") or ()
        heads = (classifier,) if isinstance(classifier, str) else tuple(classifier)
        load_state_file(model, weights, f"timm {ref.name}", tuple(f"{h}." for h in heads))
    data = resolve_model_data_config(model)
    crop = int(data["input_size"][-1])
    resize = max(crop, math.floor(crop / float(data.get("crop_pct") or 1.0)))
    interpolation = data.get("interpolation", "bilinear")
    prep = Preprocessing(crop, resize, tuple(data["mean"]), tuple(data["std"]),
                         interpolation if interpolation in INTERPOLATIONS else "bilinear")
    tag = f"{cfg['architecture']}.{cfg['tag']}" if cfg.get("architecture") and cfg.get("tag") else None
    info = {"license": cfg.get("license"), "versions": {"timm": timm.__version__},
            "pretrained": tag if pretrained else None}
    dim = getattr(model, "head_hidden_size", None) or model.num_features
    return Built(model, prep, int(dim), info)


# ----------------------------------------------------------------------------- transformers (hf)


def require_transformers() -> None:
    if importlib.util.find_spec("transformers") is None:
        raise EncoderError(f"hf: encoders need the Python package transformers, which is not installed: "
                           f"{HF_EXTRA}.")


def hf_source(name: str) -> str:
    """A local folder (absolute) or the Hub repo id as given."""
    path = Path(name).expanduser()
    return str(path.resolve()) if path.is_dir() else name


def check_hf(name: str) -> None:
    require_transformers()
    path = Path(name).expanduser()
    if path.is_dir():
        if not (path / "config.json").is_file():
            raise EncoderError(f"{path} has no config.json: pass a folder saved with save_pretrained, or a "
                               "Hub repo id.")
    elif name.startswith((".", "/", "~")) or name.count("/") > 1:
        raise EncoderError(f"no such folder {name} (and not a Hub repo id owner/name).")


class HfFeatures(nn.Module):
    """A transformers vision model -> (N, D): its `pooler_output` (flattened), the first token (`cls`) or
    the mean of all tokens (`mean`) of `last_hidden_state`."""

    def __init__(self, model: nn.Module, feature: str):
        super().__init__()
        self.model, self.feature = model, feature

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        out = self.model(pixel_values=images)
        if self.feature == "pooler_output":
            pooled = getattr(out, "pooler_output", None)
            if pooled is None:
                raise EncoderError(f"{type(self.model).__name__} returns no pooler_output: use "
                                   "encoder_feature=cls or mean.")
            return pooled.flatten(1)
        hidden = out.last_hidden_state
        if hidden.dim() != 3:
            raise EncoderError(f"{type(self.model).__name__}'s last_hidden_state is {tuple(hidden.shape)}, "
                               "not tokens: use encoder_feature=pooler_output.")
        return hidden[:, 0] if self.feature == "cls" else hidden.mean(1)


def _side(value: Any) -> int | None:
    if isinstance(value, int):
        return value
    if isinstance(value, dict):
        return value.get("shortest_edge") or value.get("height")
    return None


def hf_preprocessing(source: str, vision_config: Any) -> tuple[Preprocessing, str]:
    """From the model's preprocessor_config.json (image_mean / image_std / size / crop_size / resample),
    or, without one, its config's image_size with ImageNet mean/std (said in the log and the record)."""
    from transformers.image_processing_base import ImageProcessingMixin

    try:
        proc, _ = ImageProcessingMixin.get_image_processor_dict(source)
    except Exception:  # no preprocessor_config.json there
        proc = {}
    if proc:
        crop = _side(proc.get("crop_size")) if proc.get("do_center_crop") else None
        resize = _side(proc.get("size")) if proc.get("do_resize", True) else None
        crop = crop or resize or getattr(vision_config, "image_size", 224)
        normalize = proc.get("do_normalize", True)
        mean = tuple(proc.get("image_mean", IMAGENET_MEAN)) if normalize else (0.0, 0.0, 0.0)
        std = tuple(proc.get("image_std", IMAGENET_STD)) if normalize else (1.0, 1.0, 1.0)
        interpolation = "bicubic" if proc.get("resample") == 3 else "bilinear"
        return Preprocessing(int(crop), int(max(resize or crop, crop)), mean, std, interpolation), \
            "preprocessor_config.json"
    size = getattr(vision_config, "image_size", 224)
    size = size if isinstance(size, int) else _side(size) or 224
    logging.warning("%s has no preprocessor_config.json: %d px from its config, ImageNet mean/std.", source,
                    size)
    return Preprocessing(int(size), int(size), IMAGENET_MEAN, IMAGENET_STD, "bilinear"), \
        "config.json image_size, ImageNet mean/std (no preprocessor_config.json)"


def _hf_license(source: str) -> str | None:
    """The `license:` of the model card's front matter (a local folder's README.md)."""
    readme = Path(source) / "README.md"
    if not readme.is_file():
        return None
    text = readme.read_text(errors="replace")
    if not text.startswith("---"):
        return None
    for line in text.split("---", 2)[1].splitlines():
        key, _, value = line.partition(":")
        if key.strip() == "license" and value.strip():
            return value.strip()
    return None


def hf_encoder(ref: EncoderRef, weights: str | None, load: bool, feature: str | None,
               saved: dict[str, Any] | None) -> Built:
    """`AutoModel` (a dual image-text model: its `vision_model`); rebuilt from the checkpoint's saved
    config when `saved` has it, so evaluation needs neither the folder nor the Hub."""
    if saved and "hf_config" in saved:
        require_transformers()  # the folder or repo need not be here: the record has the config
    else:
        check_hf(ref.name)
    import transformers
    from transformers import AutoConfig, AutoModel

    source = hf_source(ref.name)
    try:
        if saved and "hf_config" in saved:
            config_dict = dict(saved["hf_config"])
            config = AutoConfig.for_model(config_dict.pop("model_type"), **config_dict)
        else:
            config = AutoConfig.from_pretrained(source)
        if load and weights is None:
            model = AutoModel.from_pretrained(source, dtype=torch.float32)
        else:
            model = AutoModel.from_config(config)
    except EncoderError:
        raise
    except Exception as error:
        raise EncoderError(f"transformers could not load {ref.name}: {first_line(error)}") from error
    dual = hasattr(config, "vision_config") and hasattr(model, "vision_model")
    vision, vision_config = (model.vision_model, config.vision_config) if dual else (model, config)
    if load and weights is not None:
        load_state_file(vision, weights, f"hf {ref.name}")
    if saved and "preprocessing" in saved:
        p = saved["preprocessing"]
        prep = Preprocessing(p["crop"], p["resize"], tuple(p["mean"]), tuple(p["std"]),
                             p["interpolation"].removesuffix("-antialias"))
        prep_source = "the checkpoint's encoder.json"
    else:
        prep, prep_source = hf_preprocessing(source, vision_config)
    if feature is None:  # the model's own pooled output where it has one, else its first token
        feature = saved.get("feature") if saved else None
    if feature is None:
        with torch.no_grad():
            out = vision.eval()(pixel_values=torch.zeros(1, 3, prep.input_size, prep.input_size))
        feature = "pooler_output" if getattr(out, "pooler_output", None) is not None else "cls"
    if feature not in FEATURES:
        raise EncoderError(f"encoder_feature={feature}: valid are {', '.join(FEATURES)}.")
    info = {"license": _hf_license(source), "versions": {"transformers": transformers.__version__},
            "feature": feature, "model_class": type(vision).__name__, "preprocessing_from": prep_source,
            "hf_config": json.loads(config.to_json_string())}
    return Built(HfFeatures(vision, feature), prep, None, info)


# ----------------------------------------------------------------------------- a researcher's factory

FACTORY_FIELDS = ("input_size", "mean", "std", "feature_dim")
FACTORY_OPTIONAL = ("resize_size", "interpolation", "license")
CONTRACT = ("a factory returns an nn.Module mapping (N, 3, H, W) to (N, D) with attributes input_size, "
            "mean, std, feature_dim (optional: resize_size, interpolation, license), or a dict of them "
            "with the module under 'module'")


def _split(name: str) -> tuple[str, str]:
    module, _, factory = name.rpartition(":")
    return module, factory


def import_factory_module(module: str):
    """The module: a .py file (by path) or a dotted name importable here."""
    if module.endswith(".py"):
        path = Path(module).expanduser().resolve()
        if not path.is_file():
            raise EncoderError(f"no such file {module}.")
        key = f"lfs_user_encoder_{sha256_file(path)[:12]}"
        if key in sys.modules:
            return sys.modules[key]
        spec = importlib.util.spec_from_file_location(key, path)
        loaded = importlib.util.module_from_spec(spec)
        sys.modules[key] = loaded
        try:
            spec.loader.exec_module(loaded)
        except Exception as error:
            del sys.modules[key]
            raise EncoderError(f"importing {path} failed: {type(error).__name__}: {first_line(error)}"
                               ) from error
        return loaded
    try:
        if importlib.util.find_spec(module) is None:
            raise ModuleNotFoundError(module)
        return importlib.import_module(module)
    except ModuleNotFoundError as error:
        raise EncoderError(f"no module named {module} here (install it, or put its folder on PYTHONPATH, "
                           "or name its file: path/to/file.py:factory).") from error
    except Exception as error:
        raise EncoderError(f"importing {module} failed: {type(error).__name__}: {first_line(error)}"
                           ) from error


def check_factory(name: str):
    module, factory = _split(name)
    loaded = import_factory_module(module)
    found = getattr(loaded, factory, None)
    if not callable(found):
        raise EncoderError(f"{module} has no function {factory}.")
    return loaded, found


def _number_triple(value: Any) -> bool:
    return isinstance(value, list | tuple) and len(value) == 3 and all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in value)


def module_encoder(ref: EncoderRef, weights: str | None, load: bool, feature: str | None,
                   saved: dict[str, Any] | None) -> Built:
    loaded, factory = check_factory(ref.name)
    try:
        result = factory()
    except Exception as error:
        raise EncoderError(f"{ref.name}() raised {type(error).__name__}: {first_line(error)}") from error
    if isinstance(result, dict):
        net, meta = result.get("module"), result
    else:
        net, meta = result, {k: getattr(result, k) for k in FACTORY_FIELDS + FACTORY_OPTIONAL
                             if hasattr(result, k)}
    missing = [k for k in FACTORY_FIELDS if k not in meta]
    if not isinstance(net, nn.Module) or missing:
        got = f"missing {', '.join(missing)}" if isinstance(net, nn.Module) else \
            f"returned a {type(net).__name__}, not an nn.Module"
        raise EncoderError(f"{ref.name}: {got}; {CONTRACT}.")
    size, dim = meta["input_size"], meta["feature_dim"]
    resize = meta.get("resize_size", size)
    interpolation = meta.get("interpolation", "bilinear")
    problems = [k for k, ok in (("input_size", isinstance(size, int) and size > 0),
                                ("feature_dim", isinstance(dim, int) and dim > 0),
                                ("mean", _number_triple(meta["mean"])), ("std", _number_triple(meta["std"])),
                                ("resize_size", isinstance(resize, int) and resize >= size),
                                ("interpolation", interpolation in INTERPOLATIONS)) if not ok]
    if problems:
        raise EncoderError(f"{ref.name}: bad {', '.join(problems)}; input_size and feature_dim are whole "
                           "numbers > 0, mean and std 3 numbers, resize_size >= input_size, interpolation "
                           f"one of {', '.join(INTERPOLATIONS)}.")
    if load and weights is not None:
        load_state_file(net, weights, ref.name)
    code = getattr(loaded, "__file__", None)
    info = {"license": meta.get("license"), "code": code, "code_sha256": sha256_file(code) if code else None}
    prep = Preprocessing(size, resize, tuple(meta["mean"]), tuple(meta["std"]), interpolation)
    return Built(net, prep, dim, info)
