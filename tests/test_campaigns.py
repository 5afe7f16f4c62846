"""Campaigns (issue 7): validated files, Parquet shards + manifest, resume after a kill equals an
uninterrupted run, a failed run is a row, and a Dask cluster on loopback gives the same table."""

import json
import os
import signal
import subprocess
import sys
import time

import pyarrow.parquet as pq
import pytest

from adaptflight.campaigns import CampaignConfig, load_campaign, load_results, run_campaign
from adaptflight.scenarios.cases import ConfigError

MC = """name = "mc"
case = "pitch-loss-mrac"
runs = 60
shard_size = 20
seed = 7
[set]
"scenario.t_end" = 10.0
"""


def _file(tmp_path, text, name="c.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_monte_carlo_rows_manifest_and_determinism(tmp_path):
    cfg = load_campaign(_file(tmp_path, MC))
    res = run_campaign(cfg, tmp_path / "a")
    tab = res.table()
    assert tab.num_rows == 60 and tab.column("run_id").to_pylist() == list(range(60))
    assert set(tab.column("status").to_pylist()) == {"ok"}
    man = json.loads((tmp_path / "a" / "manifest.json").read_text())
    assert man["config_sha256"] == cfg.digest and man["seed"] == 7
    assert man["versions"]["adaptflight"] and len(man["shards"]) == 3
    # the thesis's 5-sigma truncated model (Sec. 12.1): inertia within 0.035 +- 5 * 12e-4
    inertia = tab.column("vehicle_inertia").to_numpy()
    assert inertia.min() >= 0.035 - 5 * 12e-4 and inertia.max() <= 0.035 + 5 * 12e-4
    # hard check of issue 6 carried to the uncertain fleet: the MRAC peak stays well below the
    # nominal controller's 14.25 deg of S4 on every vehicle
    assert tab.column("max_error_deg").to_numpy().max() < 0.5 * 14.25
    again = run_campaign(cfg, tmp_path / "b").table()
    assert again.equals(tab)  # same seed, same rows (the shards are pure)


def test_partial_then_resume_equals_uninterrupted(tmp_path):
    cfg = load_campaign(_file(tmp_path, MC))
    full = run_campaign(cfg, tmp_path / "full").table()
    part = run_campaign(cfg, tmp_path / "p", max_shards=1)
    assert not part.complete and load_results(tmp_path / "p").num_rows == 20
    with pytest.raises(ConfigError, match="pass --resume"):
        run_campaign(cfg, tmp_path / "p")
    other = CampaignConfig(**{**cfg.as_dict(), "seed": 8})
    with pytest.raises(ConfigError, match="holds a different campaign"):
        run_campaign(other, tmp_path / "p", resume=True)
    assert run_campaign(cfg, tmp_path / "p", resume=True).table().equals(full)


def test_killed_campaign_resumes_to_the_same_result(tmp_path):
    # a real interruption: SIGKILL the CLI after its first shard lands, then --resume
    text = MC.replace("runs = 60", "runs = 200").replace("shard_size = 20", "shard_size = 25")
    f = _file(tmp_path, text)
    out = tmp_path / "k"
    cmd = [sys.executable, "-m", "adaptflight.cli", "campaign", str(f), "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def done_shards():
        try:  # the manifest is replaced atomically: a read sees the old or the new one
            man = json.loads((out / "manifest.json").read_text())
        except (OSError, ValueError):
            return 0
        return sum(s.get("state") == "done" for s in man.get("shards", []))

    # kill once the manifest records a first shard (waiting for the shard's file alone raced
    # the manifest update under load: killed in between, no shard was done yet)
    deadline = time.time() + 120
    while time.time() < deadline and done_shards() < 1:
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    man = json.loads((out / "manifest.json").read_text())
    done = sum(s["state"] == "done" for s in man["shards"])
    assert 1 <= done < 8, "the kill should land mid-way"
    res = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    ref = run_campaign(load_campaign(f), tmp_path / "ref").table()
    assert load_results(out).equals(ref)


def test_a_failed_run_is_a_row(tmp_path):
    # sweep of the L1 filter gain: K = 1e5 with u_a' = -K eta at 100 Hz is numerically unstable
    # (ts K = 1000 >> 2): that run diverges and is recorded, the others complete
    text = """name = "sw"
case = "pitch-load-l1"
kind = "sweep"
shard_size = 2
[set]
"scenario.t_end" = 8.0
[sweep]
"design.K" = [9.0, 100000.0, 5.0]
"""
    res = run_campaign(load_campaign(_file(tmp_path, text)), tmp_path / "s")
    tab = res.table()
    assert tab.column("design.K").to_pylist() == [9.0, 100000.0, 5.0]
    assert tab.column("status").to_pylist()[0] == "ok" and tab.column("status")[1].as_py() != "ok"
    assert res.manifest["shards"][0]["failed"] == 1 and res.complete


@pytest.mark.parametrize(
    "text, message",
    [
        ("colour = 1\n" + MC, "colour is not a known field"),
        (MC + "colour = 1\n", "set: colour: unknown setting"),
        (MC.replace("runs = 60", 'runs = "many"'), "runs must be an integer; got 'many'"),
        (MC.replace("runs = 60", "runs = 0"), "runs must be a number >= 1; got 0"),
        (MC.replace("pitch-loss-mrac", "aircraft-l1-k300"), "a pitch disturbance case"),
        (MC.replace('"scenario.t_end" = 10.0', '"design.L" = 3.0'), "A + L must be Hurwitz"),
        (MC.replace('kind = "monte_carlo"', "") + '[sweep]\n"design.K" = [1.0]\n', "sweep: value"),
        ('name = "x"\ncase = "pitch-load-l1"\nkind = "sweep"\n[sweep]\n"design.K" = 3\n',
         "sweep.design.K must be a list; got 3"),
        ('case = "pitch-load-l1"\n', "name is required"),
    ],
)  # fmt: skip
def test_bad_campaign_files(tmp_path, text, message):
    p = _file(tmp_path, text)
    with pytest.raises(ConfigError) as exc:
        load_campaign(p)
    assert str(p) in str(exc.value) and message in str(exc.value)


def test_dask_local_cluster_gives_the_same_table(tmp_path):
    distributed = pytest.importorskip("distributed")
    cfg = load_campaign(_file(tmp_path, MC))
    ref = run_campaign(cfg, tmp_path / "local").table()
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address=None, silence_logs=50,
    ) as cluster:  # fmt: skip
        res = run_campaign(cfg, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert res.complete and res.table().equals(ref)
    assert pq.read_table(tmp_path / "dask" / "shard-00002.parquet").num_rows == 20


def test_an_exception_in_one_shard_is_recorded_not_fatal(tmp_path, monkeypatch):
    # a numerical exception escaping the engine (here injected for run 20-39) becomes rows with
    # an "error: ..." status; the other shards complete and the campaign is complete
    import numpy as np

    import adaptflight.scenarios.pitch as pitch  # the scenario's batch (PitchScenario.run_batch)

    real = pitch.run_pitch_batch
    calls = {"n": 0}

    def flaky(sc, ctrl, veh):
        calls["n"] += 1
        if calls["n"] == 2:
            raise np.linalg.LinAlgError("singular matrix (injected)")
        return real(sc, ctrl, veh)

    monkeypatch.setattr(pitch, "run_pitch_batch", flaky)
    res = run_campaign(load_campaign(_file(tmp_path, MC)), tmp_path / "e")
    st = res.table().column("status").to_pylist()
    assert res.complete and st[:20] == ["ok"] * 20 and st[40:] == ["ok"] * 20
    assert all(s.startswith("error: LinAlgError: singular matrix") for s in st[20:40])
    assert res.manifest["shards"][1]["failed"] == 20
