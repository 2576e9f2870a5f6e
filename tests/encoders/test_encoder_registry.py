"""The encoder registry: `encoder=` strings, a timm model (random weights, a local weight file), a tiny
transformers ViT saved to a folder, researcher factories (a module, a file), their preprocessing read from
each model's own config, the dry-batch shape check, records, and the feature cache keyed by the encoder.
Nothing is downloaded: every model is built from a config with random weights or from a local file."""

from __future__ import annotations

import sys

import pytest
import timm
import torch
from encoder_files import save_tiny_vit, timm_weights, write_factories
from lerobot.datasets import LeRobotDatasetMetadata
from safetensors.torch import save_file
from torch import nn
from weight_files import net, write_r3m

from lfs_lerobot.encoders.registry import PretrainedEncoder, check_options, check_spec
from lfs_lerobot.encoders.spec import EncoderError, absolute, parse_encoder
from lfs_lerobot.encoders.weights import WeightFormatError
from lfs_lerobot.policies.pretrained.feature_cache import load_or_build

TIMM = "timm:test_resnet"  # timm's own 0.4M-parameter test ResNet: 160 px, mean / std 0.5, 96-d


def same_state(a: nn.Module, b: nn.Module) -> bool:
    sa, sb = a.state_dict(), b.state_dict()
    return sa.keys() == sb.keys() and all(torch.equal(sa[k], sb[k]) for k in sa)


def test_the_encoder_string_forms():
    assert [parse_encoder(s).source for s in ("pvr", "r3m", "timm:resnet18", "hf:facebook/dinov2-small",
                                              "mylab.encoders:build", "/tmp/enc.py:make")] == \
        ["builtin", "builtin", "timm", "hf", "module", "module"]
    assert parse_encoder("timm:resnet18.a1_in1k").name == "resnet18.a1_in1k"
    assert parse_encoder("hf:/data/my vit").label == "hf_data_my_vit"
    for bad in ("resnet18", "timm:", "hf:", "mod:", ":make", "mod:1x", ""):
        with pytest.raises(EncoderError, match="expected pvr|names no model"):
            parse_encoder(bad)


def test_timm_model_with_random_weights_reads_its_own_config():
    encoder = PretrainedEncoder(TIMM, load=False)
    cfg = timm.create_model("test_resnet", num_classes=0).pretrained_cfg
    prep = encoder.preprocess
    assert (prep.crop, prep.resize) == (160, int(160 / cfg["crop_pct"])) == (160, 168)
    assert encoder.preprocess.mean_values == cfg["mean"] and encoder.preprocess.std_values == cfg["std"]
    assert encoder.preprocess.interpolation == cfg["interpolation"] == "bilinear"
    assert encoder.out_dim == encoder.backbone.num_features == 96
    record = encoder.record
    assert record["source"] == "timm" and record["license"] == "apache-2.0" and record["random_weights"]
    assert record["versions"]["timm"] == timm.__version__ and len(record["weights_sha256"]) == 64
    assert encoder(torch.rand(2, 3, 32, 32)).shape == (2, 96)  # any frame size: resized to 168, crop 160
    small = PretrainedEncoder(TIMM, load=False, crop=32)  # one override keeps the encoder's ratio
    assert (small.preprocess.crop, small.preprocess.resize) == (32, 34)


@pytest.mark.parametrize("suffix", [".safetensors", ".pth"])
def test_timm_model_loads_a_local_weight_file(tmp_path, suffix):
    path = tmp_path / f"test_resnet{suffix}"
    model = timm_weights(path, seed=1)
    encoder = PretrainedEncoder(TIMM, str(path))
    assert same_state(encoder.backbone, model)
    assert encoder.record["weights_files"][0]["path"] == str(path) and not encoder.record["random_weights"]
    r3m = tmp_path / "r3m.pt"
    write_r3m(r3m, net("r3m", 0))
    with pytest.raises(WeightFormatError, match="a state dict of the model"):
        PretrainedEncoder(TIMM, str(r3m))


def test_unknown_timm_model_and_missing_pretrained_weights_are_clear_errors():
    with pytest.raises(EncoderError, match="timm .* has no model 'resnet_no_such'"):
        check_spec("timm:resnet_no_such")
    check_spec(TIMM)
    with pytest.raises(EncoderError, match="could not load the pretrained weights of test_resnet.*"
                                           "encoder_weights=FILE"):
        PretrainedEncoder(TIMM)  # offline (HF_HUB_OFFLINE=1): timm's download cannot happen
    with pytest.raises(EncoderError, match="encoder_feature= picks an hf: encoder"):
        check_options(TIMM, None, True, "cls")


def test_hf_vision_model_from_a_local_folder(tmp_path):
    folder = tmp_path / "tiny-vit"
    model = save_tiny_vit(folder)
    encoder = PretrainedEncoder(f"hf:{folder}").eval()
    prep = encoder.preprocess
    assert (prep.crop, prep.resize, prep.interpolation) == (32, 32, "bicubic")
    assert prep.mean_values == (0.4, 0.5, 0.6) and prep.std_values == (0.2, 0.3, 0.4)
    assert encoder.out_dim == 32 and encoder.record["feature"] == "pooler_output"
    assert encoder.record["license"] == "apache-2.0" and encoder.record["model_class"] == "ViTModel"
    x = torch.rand(2, 3, 32, 32)
    with torch.no_grad():
        expected = model(pixel_values=encoder.preprocess(x))
        assert torch.allclose(encoder(x), expected.pooler_output, atol=1e-5)
        cls = PretrainedEncoder(f"hf:{folder}", feature="cls").eval()
        assert torch.allclose(cls(x), expected.last_hidden_state[:, 0], atol=1e-5)
        mean = PretrainedEncoder(f"hf:{folder}", feature="mean").eval()
        assert torch.allclose(mean(x), expected.last_hidden_state.mean(1), atol=1e-5)
    # Rebuilt from the record alone (as a checkpoint does), the folder gone: the same architecture.
    record, state = encoder.record, encoder.state_dict()
    for file in folder.iterdir():
        file.unlink()
    folder.rmdir()
    rebuilt = PretrainedEncoder(f"hf:{folder}", load=False, saved=record)
    rebuilt.load_state_dict(state)
    assert rebuilt.preprocess.identity() == prep.identity()
    with pytest.raises(EncoderError, match="no such folder"):
        check_spec("hf:./no/such/folder")


def test_hf_folder_without_a_processor_config_uses_its_image_size(tmp_path):
    save_tiny_vit(tmp_path / "vit", processor=False)
    encoder = PretrainedEncoder(f"hf:{tmp_path / 'vit'}", load=False)
    assert encoder.preprocess.crop == 32
    assert "no preprocessor_config.json" in encoder.record["preprocessing_from"]


@pytest.fixture
def factory_module(tmp_path, monkeypatch):
    write_factories(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    yield "lab_encoders"
    sys.modules.pop("lab_encoders", None)


def test_factory_contract_both_forms(factory_module, tmp_path, monkeypatch):
    encoder = PretrainedEncoder(f"{factory_module}:make")
    assert encoder.out_dim == 8 and encoder.preprocess.crop == encoder.preprocess.resize == 24
    assert encoder.record["license"] == "MIT" and encoder.record["code_sha256"]
    assert encoder(torch.rand(3, 3, 40, 40)).shape == (3, 8)
    attrs = PretrainedEncoder(f"{factory_module}:make_module")
    assert (attrs.out_dim, attrs.preprocess.crop, attrs.preprocess.resize) == (4, 16, 20)
    by_file = PretrainedEncoder(f"{tmp_path / 'lab_encoders.py'}:make")
    assert by_file.out_dim == 8
    monkeypatch.chdir(tmp_path)  # the command line makes a file's path absolute: every process finds it
    assert absolute("lab_encoders.py:make") == f"{tmp_path / 'lab_encoders.py'}:make"
    weights = tmp_path / "pool.safetensors"
    torch.manual_seed(5)
    trained = nn.Linear(3, 8)
    save_file({"proj.weight": trained.weight.detach(), "proj.bias": trained.bias.detach()}, weights)
    assert torch.equal(PretrainedEncoder(f"{factory_module}:make", str(weights)).backbone.proj.weight,
                       trained.weight)


@pytest.mark.parametrize(("factory", "message"), [
    ("wrong_shape", r"maps a \(2, 3, 16, 16\) batch to \(2, 2, 14, 14\), not \(2, 2\)"),
    ("wrong_dim", r"to \(2, 5\), not \(2, 6\)"),
    ("incomplete", "missing mean, std, feature_dim"),
    ("not_a_module", "returned a str, not an nn.Module"),
    ("no_such_factory", "has no function no_such_factory"),
])
def test_factory_contract_violations_are_one_clear_error(factory_module, factory, message):
    with pytest.raises(EncoderError, match=message):
        PretrainedEncoder(f"{factory_module}:{factory}")
    with pytest.raises(EncoderError, match="no module named lab_nowhere"):
        check_spec("lab_nowhere:make")


REPO, CAMERA = "lfs/dmc_reacher_easy", "observation.images.fixed"


def test_the_feature_cache_is_keyed_by_the_encoder_and_its_weights(tiny_reacher_dataset, tmp_path):
    meta = LeRobotDatasetMetadata(REPO, root=tiny_reacher_dataset)

    def cache(encoder):
        return load_or_build(meta, CAMERA, encoder.eval(), encoder.cache_identity(), tmp_path / "cache")

    a, b = tmp_path / "a.safetensors", tmp_path / "b.safetensors"
    timm_weights(a, seed=1)
    timm_weights(b, seed=2)
    first = cache(PretrainedEncoder(TIMM, str(a), crop=32))
    assert not first.hit and first.features.shape == (24, 96)
    assert cache(PretrainedEncoder(TIMM, str(a), crop=32)).hit  # the same weights: the stored features
    identity = PretrainedEncoder(TIMM, str(a), crop=32).cache_identity()
    assert identity["encoder"] == TIMM and identity["source"] == "timm" and "timm" in identity["versions"]
    changed = cache(PretrainedEncoder(TIMM, str(b), crop=32))  # another weight file: re-embedded
    assert not changed.hit and changed.path != first.path
    b.write_bytes(a.read_bytes())  # that file changed back: its hash, so the first folder again
    assert cache(PretrainedEncoder(TIMM, str(b), crop=32)).path == first.path
    random = cache(PretrainedEncoder(TIMM, load=False, crop=32))
    assert not random.hit and random.path not in (first.path, changed.path)
