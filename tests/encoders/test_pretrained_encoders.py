"""R3M / PVR / MVP loaders on random-weight files in the published formats, wrong formats, downloads,
the MVP 12-head ViT, the shared preprocessing and the license notice."""

from __future__ import annotations

import dataclasses
import pickle
from functools import partial

import pytest
import torch
from timm.models.vision_transformer import VisionTransformer
from torch import nn
from weight_files import net, write_r3m

from lfs_lerobot.encoders import pretrained
from lfs_lerobot.encoders.preprocess import ImagenetPreprocess
from lfs_lerobot.encoders.pretrained import ENCODERS
from lfs_lerobot.encoders.registry import PretrainedEncoder
from lfs_lerobot.encoders.weights import WeightFormatError
from lfs_lerobot.hashing import sha256_file
from lfs_lerobot.paths import encoder_weights_dir


def same_state(a: nn.Module, b: nn.Module) -> bool:
    sa, sb = a.state_dict(), b.state_dict()
    return sa.keys() == sb.keys() and all(torch.equal(sa[k], sb[k]) for k in sa)


@pytest.mark.parametrize(("name", "kind", "seed"), [("r3m", "r3m", 0), ("pvr", "pvr", 1), ("mvp", "mvp", 4)])
def test_loader_reads_the_published_format(weight_files, name, kind, seed):
    encoder = PretrainedEncoder(name, str(weight_files[kind]), resize=64, crop=64)  # small: CPU tests
    assert same_state(encoder.backbone, net(kind, seed))  # every tensor from the file, extras dropped
    with torch.no_grad():
        out = encoder.eval()(torch.rand(2, 3, 80, 80))
    assert out.shape == (2, encoder.out_dim) == (2, {"r3m": 2048, "pvr": 2048, "mvp": 384}[name])


def test_pvr_fused_reads_three_files_from_a_folder(weight_files):
    encoder = PretrainedEncoder("pvr_fused", str(weight_files["pvr"].parent), resize=64, crop=64)
    assert PretrainedEncoder("pvr_fused", None, load=False).out_dim == 2156 + 2058 + 2048 == 6262  # at 224
    with torch.no_grad():
        assert encoder.eval()(torch.rand(1, 3, 64, 64)).shape == (1, encoder.out_dim) == (1, 176 + 168 + 2048)
    for part, (kind, seed) in zip(encoder.backbone.parts, [("pvr_l3", 2), ("pvr_l4", 3), ("pvr", 1)],
                                  strict=True):
        assert same_state(part, net(kind, seed))
    with pytest.raises(FileNotFoundError, match="folder holding"):
        PretrainedEncoder("pvr_fused", str(weight_files["pvr"]))


def test_mvp_is_the_12_head_vit_with_the_cls_token_after_the_final_norm(weight_files):
    encoder = PretrainedEncoder("mvp", str(weight_files["mvp"])).eval()
    vit = encoder.backbone
    x = torch.rand(1, 3, 224, 224)
    with torch.no_grad():
        # MVP's own forward: patch_embed -> prepend cls -> + pos_embed -> blocks -> norm -> token 0.
        tokens = vit.patch_embed(x)
        tokens = torch.cat([vit.cls_token, tokens.flatten(1, 2)], dim=1) + vit.pos_embed
        expected = vit.norm(vit.blocks(tokens))[:, 0]
        assert torch.allclose(vit(x), expected, atol=1e-5)
        six = VisionTransformer(patch_size=16, embed_dim=384, depth=12, num_heads=6, qkv_bias=True,
                                norm_layer=partial(nn.LayerNorm, eps=1e-6), num_classes=0).eval()
        six.load_state_dict(vit.state_dict())  # same shapes: loads silently ...
        assert (six(x) - expected).abs().max() > 1e-3  # ... and computes other features


@pytest.mark.parametrize(("name", "kind", "expected"), [
    ("pvr", "r3m", "MoCo checkpoint"),  # R3M file where MoCo is expected
    ("r3m", "mvp", "'r3m'"),
    ("mvp", "pvr", "MAE/timm checkpoint"),
    ("pvr_fused", "pvr", "layer-3 compressed"),  # conv5 weights under the l3 name: keys do not match
])
def test_wrong_format_names_the_expected_one(weight_files, tmp_path, name, kind, expected):
    weights = weight_files[kind]
    if name == "pvr_fused":
        for target in ("moco_aug_l3.pth", "moco_aug_l4.pth", "moco_aug.pth.tar"):
            (tmp_path / target).symlink_to(weights)
        weights = tmp_path
    with pytest.raises(WeightFormatError, match=expected):
        PretrainedEncoder(name, str(weights))


class Evil:
    def __reduce__(self):
        return (print, ("code ran",))


def test_files_with_code_are_refused(tmp_path, capsys):
    path = tmp_path / "evil.pt"
    with open(path, "wb") as f:
        pickle.dump({"r3m": Evil()}, f)
    with pytest.raises(WeightFormatError, match="weights-only"):
        PretrainedEncoder("r3m", str(path))
    assert "code ran" not in capsys.readouterr().out


def test_missing_local_file_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        PretrainedEncoder("r3m", str(tmp_path / "nope.pt"))


def test_download_on_demand_with_sha256(weight_files, tmp_path, monkeypatch):
    source = weight_files["r3m"]
    part = ENCODERS["r3m"].parts[0]
    monkeypatch.setenv("HF_LEROBOT_HOME", str(tmp_path / "home"))
    home = encoder_weights_dir()

    def publish(url: str, sha256: str | None) -> None:
        changed = dataclasses.replace(part, url=url, sha256=sha256)
        monkeypatch.setitem(ENCODERS, "r3m", dataclasses.replace(ENCODERS["r3m"], parts=(changed,)))

    publish(source.as_uri(), "0" * 64)
    with pytest.raises(WeightFormatError, match="does not match the published"):
        PretrainedEncoder("r3m", None)
    assert not any(home.iterdir())  # nothing half-downloaded left behind
    publish(source.as_uri(), sha256_file(source))
    encoder = PretrainedEncoder("r3m", None)
    assert (home / part.filename).is_file() and same_state(encoder.backbone, net("r3m", 0))
    publish((tmp_path / "dead-link").as_uri(), sha256_file(source))  # later runs read the cached copy
    assert same_state(PretrainedEncoder("r3m", None).backbone, encoder.backbone)


def test_unreachable_download_says_how_to_pass_the_file(tmp_path, monkeypatch):
    monkeypatch.setenv("HF_LEROBOT_HOME", str(tmp_path))
    part = dataclasses.replace(ENCODERS["mvp"].parts[0], url=(tmp_path / "dead-link").as_uri())
    monkeypatch.setitem(ENCODERS, "mvp", dataclasses.replace(ENCODERS["mvp"], parts=(part,)))
    with pytest.raises(FileNotFoundError, match="encoder_weights=PATH"):
        PretrainedEncoder("mvp", None)


def test_license_is_printed_once_per_encoder(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(pretrained, "_LICENSES_SHOWN", set())
    path = tmp_path / "r3m.pt"
    write_r3m(path, net("r3m", 0))
    PretrainedEncoder("r3m", str(path))
    PretrainedEncoder("r3m", str(path))
    PretrainedEncoder("mvp", None, load=False)
    err = capsys.readouterr().err
    assert err.count("MIT license") == 1 and err.count("non-commercial") == 1


def test_preprocess_resize_crop_normalize():
    prep = ImagenetPreprocess(256, 224)
    gray = torch.full((1, 3, 256, 256), 0.5)
    out = prep(gray)
    assert out.shape == (1, 3, 224, 224)
    expected = (0.5 - torch.tensor([0.485, 0.456, 0.406])) / torch.tensor([0.229, 0.224, 0.225])
    assert torch.allclose(out[0, :, 0, 0], expected, atol=1e-6)
    assert prep(torch.rand(2, 3, 32, 32)).shape == (2, 3, 224, 224)  # small frames are resized up first
    assert prep(torch.rand(1, 3, 256, 320)).shape == (1, 3, 224, 224)  # short side to 256, then the crop
    ramp = torch.linspace(0, 1, 256).expand(1, 3, 256, 256)
    assert torch.allclose(prep(ramp), (ramp[..., 16:240, 16:240] - prep.mean) / prep.std)
