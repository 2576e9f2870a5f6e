"""The expert files are pinned by sha256: a download is verified before it is cached."""

import io
import urllib.error

import pytest
from support import dapg_file

from lfs_lerobot.oracles import dapg_download
from lfs_lerobot.oracles.factory import make_oracle


def test_a_file_with_another_sha256_is_refused(tmp_path):
    path = tmp_path / "pen-v0.pickle"
    path.write_bytes(b"not the expert")
    with pytest.raises(ValueError, match="sha256 .* refusing to load"):
        make_oracle({"kind": "dapg", "task": "pen", "path": str(path)})


def test_a_missing_cache_file_is_downloaded_and_its_failure_names_the_url(tmp_path, monkeypatch):
    monkeypatch.setenv("HF_LEROBOT_HOME", str(tmp_path))

    def offline(url, timeout):
        raise urllib.error.URLError("network is unreachable")

    monkeypatch.setattr(dapg_download, "urlopen", offline)
    with pytest.raises(RuntimeError) as error:
        make_oracle({"kind": "dapg", "task": "pen"})
    message = str(error.value)
    assert dapg_download.policy_url("pen") in message and dapg_download.HAND_DAPG_COMMIT in message
    assert "path" in message and str(tmp_path / "lfs/oracles/dapg/pen-v0.pickle") in message
    assert not dapg_download.cache_path("pen").exists()


def test_a_download_is_verified_before_it_is_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("HF_LEROBOT_HOME", str(tmp_path))
    served = {"data": b"tampered"}
    monkeypatch.setattr(dapg_download, "urlopen", lambda url, timeout: io.BytesIO(served["data"]))
    with pytest.raises(ValueError, match="not saved"):
        make_oracle({"kind": "dapg", "task": "pen"})
    assert not dapg_download.cache_path("pen").exists()
    served["data"] = dapg_file("pen").read_bytes()
    oracle = make_oracle({"kind": "dapg", "task": "pen"})
    assert dapg_download.cache_path("pen").is_file()
    assert oracle.describe()["sha256"] == dapg_download.SHA256["pen"]
