"""The expert files are pinned by sha256: a download is verified before it is cached; offline nothing
is downloaded, and every failure is one message naming the URL and `oracle_path=`. Downloads are
served from a local folder (a file:// URL): the real urlopen, no network."""

from pathlib import Path

import pytest
from support import dapg_file

from lfs_lerobot.oracles import dapg_download
from lfs_lerobot.oracles.factory import make_oracle


def test_a_file_with_another_sha256_is_refused(tmp_path):
    path = tmp_path / "pen-v0.pickle"
    path.write_bytes(b"not the expert")
    with pytest.raises(dapg_download.DapgFileRejectedError, match="sha256 .* refusing to load"):
        make_oracle({"kind": "dapg", "task": "pen", "path": str(path)})


def test_offline_a_missing_expert_is_one_message_naming_the_url_and_oracle_path(tmp_path, monkeypatch):
    monkeypatch.setenv("HF_LEROBOT_HOME", str(tmp_path))
    monkeypatch.setenv("HF_HUB_OFFLINE", "1")

    def no_network(url, timeout):
        raise AssertionError("offline: nothing may be downloaded")

    monkeypatch.setattr(dapg_download, "urlopen", no_network)
    with pytest.raises(dapg_download.DapgFileUnavailableError) as error:
        make_oracle({"kind": "dapg", "task": "pen"})
    message = str(error.value)
    assert "offline (HF_HUB_OFFLINE is set)" in message and "oracle_path=<file>" in message
    assert dapg_download.policy_url("pen") in message and dapg_download.SHA256["pen"] in message
    assert str(tmp_path / "lfs/oracles/dapg/pen-v0.pickle") in message
    assert not dapg_download.cache_path("pen").exists()


def _served_from(folder: Path, monkeypatch) -> None:
    monkeypatch.setattr(dapg_download, "URL", folder.as_uri() + "/{commit}/{task}-v0.pickle")
    monkeypatch.delenv("HF_HUB_OFFLINE", raising=False)


def test_an_unreachable_download_names_the_url_and_oracle_path(tmp_path, monkeypatch):
    monkeypatch.setenv("HF_LEROBOT_HOME", str(tmp_path / "home"))
    _served_from(tmp_path / "nothing_here", monkeypatch)
    with pytest.raises(dapg_download.DapgFileUnavailableError,
                       match="downloading it failed.*oracle_path=<file>"):
        make_oracle({"kind": "dapg", "task": "pen"})
    assert not dapg_download.cache_path("pen").exists()


def test_a_download_is_verified_before_it_is_cached(tmp_path, monkeypatch):
    published = dapg_file("pen").read_bytes()
    monkeypatch.setenv("HF_LEROBOT_HOME", str(tmp_path / "home"))
    served = tmp_path / "served" / dapg_download.HAND_DAPG_COMMIT / "pen-v0.pickle"
    served.parent.mkdir(parents=True)
    _served_from(tmp_path / "served", monkeypatch)
    served.write_bytes(published[:-1] + b"X")  # tampered in transit: same size, other content
    with pytest.raises(ValueError, match="not saved"):
        make_oracle({"kind": "dapg", "task": "pen"})
    assert not dapg_download.cache_path("pen").exists()
    served.write_bytes(published)
    oracle = make_oracle({"kind": "dapg", "task": "pen"})
    assert dapg_download.cache_path("pen").read_bytes() == published
    assert oracle.describe()["sha256"] == dapg_download.SHA256["pen"]
