"""One code path for every pre-trained encoder: the `encoder=` string (spec.py) -> its source's builder
-> `PretrainedEncoder` (preprocessing + network, frames in [0, 1] -> (N, D)) with its identity.

Sources: `builtin` (PVR, MVP, R3M: pretrained.py, their published formats and licenses), `timm`, `hf`
and `module` (sources.py). Every encoder is checked on a dry batch: (2, 3, crop, crop) -> (2, D), D the
declared feature size where the source declares one.

Identity: `record` (written to a checkpoint's encoder.json and to provenance) names the encoder, its
source, the sha256 of its weights as built (`state_sha256`: every tensor's bytes), the weight files,
its preprocessing, feature size, license and library versions; a checkpoint's record is read back, so an
evaluation reports the encoder it was trained from. `cache_identity` keys the feature cache.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

import torch
from torch import nn

from lfs_lerobot.encoders import pretrained, sources
from lfs_lerobot.encoders.preprocess import Preprocess
from lfs_lerobot.encoders.spec import (
    FEATURES,
    Built,
    EncoderError,
    EncoderRef,
    parse_encoder,
)
from lfs_lerobot.encoders.weights import state_sha256
from lfs_lerobot.hashing import sha256_file

Builder = Callable[[EncoderRef, str | None, bool, str | None, dict[str, Any] | None], Built]
BUILDERS: dict[str, Builder] = {"builtin": pretrained.builtin_encoder, "timm": sources.timm_encoder,
                                "hf": sources.hf_encoder, "module": sources.module_encoder}
_LICENSES_SHOWN: set[str] = set()


def _show_license(spec: str, license_: str | None) -> None:
    if spec not in _LICENSES_SHOWN:
        _LICENSES_SHOWN.add(spec)
        print(f"[lfs_lerobot] encoder {spec}: license {license_ or 'unknown (not stated by its source)'}",
              file=sys.stderr, flush=True)


def _sizes(native_resize: int, native_crop: int, resize: int | None, crop: int | None) -> tuple[int, int]:
    """The policy's resize_size / crop_size overrides; one alone keeps the encoder's ratio."""
    if crop is None and resize is None:
        return native_resize, native_crop
    if crop is None:
        crop = min(resize, round(resize * native_crop / native_resize))
    if resize is None:
        resize = max(crop, round(crop * native_resize / native_crop))
    if crop > resize:
        raise ValueError(f"crop_size {crop} exceeds resize_size {resize}.")
    return resize, crop


def _measure(spec: str, net: nn.Module, crop: int, declared: int | None) -> int:
    """The feature size on a dry batch, checked against the declared one."""
    was_training = net.training
    net.eval()
    try:
        with torch.no_grad():
            out = net(torch.zeros(2, 3, crop, crop))
    except EncoderError:
        raise
    except Exception as error:
        raise EncoderError(f"encoder {spec} failed on a (2, 3, {crop}, {crop}) batch: "
                           f"{type(error).__name__}: {sources.first_line(error)}") from error
    finally:
        net.train(was_training)
    shape = tuple(out.shape) if isinstance(out, torch.Tensor) else type(out).__name__
    if not isinstance(out, torch.Tensor) or out.dim() != 2 or out.shape[0] != 2 or \
            (declared is not None and out.shape[1] != declared):
        want = f"(2, {declared})" if declared is not None else "(2, D)"
        raise EncoderError(f"encoder {spec} maps a (2, 3, {crop}, {crop}) batch to {shape}, not {want}: an "
                           "encoder maps (N, 3, H, W) images to (N, D) features, D its feature_dim.")
    return int(out.shape[1])


class PretrainedEncoder(nn.Module):
    """Preprocessing + network: frames in [0, 1] -> (N, out_dim).

    `load=False`: the network as built, untrained (random_weights) or about to be overwritten by a
    checkpoint, whose `saved` record (encoder.json) then gives the identity (and an hf model's config).
    `resize` / `crop`: overrides of the encoder's own sizes (tests run small)."""

    def __init__(self, spec: str, weights: str | None = None, load: bool = True, resize: int | None = None,
                 crop: int | None = None, feature: str | None = None, saved: dict[str, Any] | None = None,
                 from_checkpoint: bool = False):
        super().__init__()
        ref = parse_encoder(spec)
        if ref.source == "builtin":
            pretrained.show_license(ref.name)
        built = BUILDERS[ref.source](ref, weights, load, feature, saved)
        prep = built.preprocessing
        resize, crop = _sizes(prep.resize_size, prep.input_size, resize, crop)
        self.ref, self.name = ref, ref.spec
        self.preprocess = Preprocess(resize, crop, prep.mean, prep.std, prep.interpolation)
        self.backbone = built.module
        self.out_dim = _measure(ref.spec, self.backbone, crop, built.feature_dim)
        if ref.source != "builtin":
            _show_license(ref.spec, built.info.get("license"))
        self.record = saved if saved is not None else self._record(built, weights, load, from_checkpoint)

    def _record(self, built: Built, weights: str | None, load: bool, from_checkpoint: bool) -> dict[str, Any]:
        """What was built; from a checkpoint without a record (older ones) the weights are not known."""
        info = {k: v for k, v in built.info.items() if k != "weights_files"}
        files = built.info.get("weights_files") or ([weights] if load and weights else [])
        return {"encoder": self.ref.spec, "source": self.ref.source, "name": self.ref.name,
                "weights_sha256": None if from_checkpoint else state_sha256(self.backbone),
                "random_weights": None if from_checkpoint else not load,
                "weights_files": [{"path": str(f), "sha256": sha256_file(f)} for f in files],
                "preprocessing": self.preprocess.identity(), "feature_dim": self.out_dim, **info}

    def cache_identity(self) -> dict[str, Any]:
        """The feature cache's key fields: the encoder's name, the hash of its weights now, its
        preprocessing (the built-in encoders' keys as before), plus where the features come from."""
        identity = {"encoder": self.ref.spec, "weights_sha256": state_sha256(self.backbone),
                    "preprocessing": self.preprocess.identity()}
        if self.ref.source != "builtin":
            identity |= {"source": self.ref.source, "name": self.ref.name, "feature_dim": self.out_dim,
                         **{k: self.record.get(k) for k in ("versions", "feature", "code_sha256")
                            if self.record.get(k) is not None}}
        return identity

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return self.backbone(self.preprocess(images))


# ----------------------------------------------------------------------------- command-line checks


def check_spec(spec: str) -> EncoderRef:
    """The cheap checks of `encoder=` (the command line's parse): the form, the timm model's name, the
    transformers extra and the folder, the factory's module and function."""
    ref = parse_encoder(spec)
    if ref.source == "timm":
        sources.check_timm(ref.name)
    elif ref.source == "hf":
        sources.check_hf(ref.name)
    elif ref.source == "module":
        sources.check_factory(ref.name)
    return ref


def check_options(spec: str, weights: str | None, random_weights: bool, feature: str | None) -> None:
    """The combinations `lerobot train` refuses before anything starts."""
    ref = parse_encoder(spec)
    if feature is not None and ref.source != "hf":
        raise EncoderError(f"encoder_feature= picks an hf: encoder's output; {spec} has one feature.")
    if feature is not None and feature not in FEATURES:
        raise EncoderError(f"encoder_feature={feature}: valid are {', '.join(FEATURES)}.")
    if random_weights and ref.source == "module":
        raise EncoderError(f"random_weights=true: the weights of {spec} are what its factory builds; "
                           "make the factory build random ones.")
    if ref.source == "timm" and not random_weights and weights is None and \
            not sources.timm_has_pretrained(ref.name):
        raise EncoderError(f"timm has no pretrained weights for {ref.name}: pass encoder_weights=FILE or "
                           "random_weights=true.")


def probe(spec: str, weights: str | None, random_weights: bool, feature: str | None,
          resize: int | None = None, crop: int | None = None) -> PretrainedEncoder:
    """Build the encoder once as the run will (downloads land in the source's cache), so a wrong name,
    weight file or factory contract is one error before training starts."""
    return PretrainedEncoder(spec, weights, load=not random_weights, resize=resize, crop=crop,
                             feature=feature)
