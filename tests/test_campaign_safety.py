"""Campaign directories under concurrency, damage and a full disk (issue 14, item 4).

The reference for every comparison is the same campaign run once, uninterrupted, in a fresh
directory: shards are pure functions of (configuration, index), so a repaired or resumed
campaign must give the identical table (``pyarrow.Table.equals``).
"""

from __future__ import annotations

import errno
import json
import subprocess
import sys
import time

import pytest
from filelock import FileLock
from typer.testing import CliRunner

from adaptflight.campaigns import load_campaign, run_campaign
from adaptflight.campaigns import runner as campaign_runner
from adaptflight.campaigns.runner import CampaignError
from adaptflight.cli import app

MC = """name = "safe"
case = "pitch-loss-mrac"
runs = 6
shard_size = 2
seed = 11
[set]
"scenario.t_end" = 8.0
"""


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    d = tmp_path_factory.mktemp("ref")
    (d / "c.toml").write_text(MC)
    cfg = load_campaign(d / "c.toml")
    return cfg, run_campaign(cfg, d / "out").table(), d / "c.toml"


def test_manifest_records_a_checksum_per_shard(reference, tmp_path):
    cfg, _, _ = reference
    res = run_campaign(cfg, tmp_path / "o")
    for s in res.manifest["shards"]:
        assert len(s["sha256"]) == 64 and s["rows"] == 2
    assert not list((tmp_path / "o").glob("*.tmp"))  # no temporary file is left behind


def test_a_locked_directory_is_refused(reference, tmp_path):
    cfg, _, _ = reference
    out = tmp_path / "o"
    out.mkdir()
    with FileLock(out / ".campaign.lock"):  # another campaign holds the directory
        with pytest.raises(CampaignError, match="another campaign is running"):
            run_campaign(cfg, out)
    assert not (out / "manifest.json").exists()  # nothing was started


def test_two_campaigns_started_together_never_mix(reference, tmp_path):
    # two processes with *different* configurations on one directory at the same moment: one
    # runs, the other is refused (locked, or "holds a different campaign"); the manifest and
    # every shard belong to the one that ran
    _, _, path = reference
    other = tmp_path / "other.toml"
    other.write_text(MC.replace("seed = 11", "seed = 12"))
    out = tmp_path / "shared"
    cmd = [sys.executable, "-m", "adaptflight.cli", "campaign", "--out", str(out)]
    pipes = dict(stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    procs = [subprocess.Popen([*cmd[:4], str(f), *cmd[4:]], **pipes) for f in (path, other)]
    results = []
    for p in procs:
        _, err = p.communicate(timeout=300)
        results.append((p.returncode, err))
    codes = sorted(c for c, _ in results)
    assert codes == [0, 2], results
    refused = next(err for c, err in results if c == 2)
    assert "another campaign is running" in refused or "holds a" in refused
    man = json.loads((out / "manifest.json").read_text())
    winner = load_campaign(path if results[0][0] == 0 else other)
    assert man["config_sha256"] == winner.digest
    assert all(s["state"] == "done" for s in man["shards"])


def _damaged_copy(cfg, tmp_path):
    out = tmp_path / "d"
    run_campaign(cfg, out)
    s0, s1, s2 = (out / f"shard-0000{i}.parquet" for i in range(3))
    s0.write_bytes(s0.read_bytes()[:50])  # truncated
    raw = bytearray(s1.read_bytes())
    raw[len(raw) // 2] ^= 0xFF  # one flipped byte: same size, wrong checksum
    s1.write_bytes(bytes(raw))
    s2.unlink()  # missing
    return out


def test_resume_recomputes_missing_truncated_and_corrupt_shards(reference, tmp_path):
    cfg, table, _ = reference
    out = _damaged_copy(cfg, tmp_path)
    res = run_campaign(cfg, out, resume=True)
    assert len(res.repaired) == 3 and all("recomputed" in r for r in res.repaired)
    assert res.complete and res.table().equals(table)


def test_resume_rebuilds_a_truncated_manifest_from_the_shards(reference, tmp_path):
    cfg, table, _ = reference
    out = tmp_path / "m"
    run_campaign(cfg, out, max_shards=2)
    man = out / "manifest.json"
    man.write_text(man.read_text()[:40])  # truncated mid-write (e.g. power loss)
    res = run_campaign(cfg, out, resume=True)
    assert any("rebuilt" in r for r in res.repaired)
    assert res.complete and res.table().equals(table)
    # the two shards that were intact were adopted, not recomputed
    assert not any("shard-00000" in r or "shard-00001" in r for r in res.repaired)


def test_full_disk_mid_campaign_is_a_clear_error_and_resumable(reference, tmp_path, monkeypatch):
    cfg, table, _ = reference
    real = campaign_runner.pq.write_table
    calls = {"n": 0}

    def write_then_fill_disk(tab, where, *a, **k):
        calls["n"] += 1
        if calls["n"] == 2:  # the second shard hits a full disk half-way
            with open(where, "wb") as f:
                f.write(b"PAR1 partial")
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(tab, where, *a, **k)

    monkeypatch.setattr(campaign_runner.pq, "write_table", write_then_fill_disk)
    out = tmp_path / "full"
    with pytest.raises(CampaignError, match="No space left on device.*--resume"):
        run_campaign(cfg, out)
    man = json.loads((out / "manifest.json").read_text())
    assert [s["state"] for s in man["shards"]] == ["done", "pending", "pending"]
    assert not list(out.glob("*.tmp")) and not list(out.glob(".*.tmp"))  # no half file left
    monkeypatch.setattr(campaign_runner.pq, "write_table", real)
    res = run_campaign(cfg, out, resume=True)
    assert res.complete and res.table().equals(table)


def test_full_disk_through_the_cli_exits_2(reference, tmp_path, monkeypatch):
    _, _, path = reference

    def no_space(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(campaign_runner.pq, "write_table", no_space)
    res = CliRunner().invoke(app, ["campaign", str(path), "--out", str(tmp_path / "c")])
    assert res.exit_code == 2 and "No space left on device" in res.output
    assert "Traceback" not in res.output


def test_lock_is_released_after_an_error(reference, tmp_path):
    cfg, _, _ = reference
    out = tmp_path / "o"
    run_campaign(cfg, out, max_shards=1)
    with pytest.raises(CampaignError, match="pass --resume"):
        run_campaign(cfg, out)
    t0 = time.monotonic()
    run_campaign(cfg, out, resume=True)  # not blocked by a stale lock
    assert time.monotonic() - t0 < 120


def test_dask_missing_is_a_clear_error(reference, tmp_path, monkeypatch):
    # Dask is an extra (pip install 'adaptflight[dask]'): without it --scheduler says so
    import sys

    cfg, _, _ = reference
    monkeypatch.setitem(sys.modules, "distributed", None)  # makes the import fail
    with pytest.raises(CampaignError, match=r"adaptflight\[dask\]"):
        run_campaign(cfg, tmp_path / "o", scheduler="tcp://127.0.0.1:8786")
    assert not (tmp_path / "o" / "manifest.json").exists()


def test_a_full_disk_while_writing_a_run_result_exits_2(tmp_path, monkeypatch):
    import pathlib

    def no_space(self, *a, **k):
        raise OSError(errno.ENOSPC, "No space left on device", str(self))

    monkeypatch.setattr(pathlib.Path, "write_text", no_space)
    res = CliRunner().invoke(app, ["run", "pitch-step-nominal", "--out", str(tmp_path / "r")])
    assert res.exit_code == 2 and "No space left on device" in res.output
    assert "Traceback" not in res.output


@pytest.mark.parametrize(
    "damage",
    [
        lambda m: m["shards"][1].pop("state"),  # a shard without its state
        lambda m: m.__setitem__("shards", [0, 1, 2]),  # shards that are integers
        lambda m: m.__setitem__("shards", []),  # no shard at all
        lambda m: m["shards"].pop(),  # one shard fewer than the configuration has
        lambda m: m["shards"][0].__setitem__("state", "finished"),  # an unknown state
        lambda m: m.__setitem__("n_runs", "six"),
    ],
    ids=["no-state", "integer-shards", "zero-shards", "missing-entry", "bad-state", "n_runs"],
)
def test_a_hand_damaged_manifest_is_healed_from_the_shards(reference, tmp_path, damage):
    # the guide says a campaign directory is safe to damage: a manifest that fails its schema
    # is rebuilt from the configuration on --resume and the intact shards are adopted, so the
    # table is the uninterrupted campaign's; reading it before that is a clear error
    cfg, table, _ = reference
    out = tmp_path / "h"
    run_campaign(cfg, out)
    man = json.loads((out / "manifest.json").read_text())
    damage(man)
    (out / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(CampaignError, match="damaged; run the campaign again with --resume"):
        campaign_runner.load_results(out)
    res = run_campaign(cfg, out, resume=True)
    assert any("rebuilt" in r for r in res.repaired)
    assert not any("recomputed" in r for r in res.repaired)  # every shard was intact: adopted
    assert res.complete and res.table().equals(table)


def test_complete_means_every_run_is_in_the_table(reference, tmp_path):
    # all shards "done" but their rows short of n_runs (a manifest edited by hand to say so)
    cfg, _, _ = reference
    out = tmp_path / "c"
    run_campaign(cfg, out)
    res = campaign_runner.CampaignResult(out)
    assert res.complete
    res.manifest["n_runs"] = 8
    assert not res.complete
