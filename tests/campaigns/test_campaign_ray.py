"""Campaigns on a local Ray started by the test: the same run directories as local workers and
single runs, and a killed Ray worker costs only time."""

import os
import signal
import threading
import time

import numpy as np
import pytest

from roadevo.campaigns.campaign import load_spec, run_campaign, spec_from_dict
from roadevo.campaigns.multirun import RAY_INSTALL, Backend
from roadevo.evolution.run import evolve

from helpers import assert_same_run
from test_campaign import BASE, SPEC, local_campaign, single_runs, write_spec  # noqa: F401  (fixtures)

ray = pytest.importorskip("ray", reason=f"Ray is not installed: {RAY_INSTALL}")


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_ray_campaign_equals_local_workers_and_single_runs(local_ray, local_campaign, single_runs, tmp_path):  # noqa: F811
    spec_file, local_out = local_campaign
    result = run_campaign(load_spec(spec_file), tmp_path / "out", Backend(ray_address=""), quiet=True)
    for v in ("dynamic", "grey"):
        for s in (4, 5):
            assert_same_run(tmp_path / "out" / v / f"seed-{s}", local_out / v / f"seed-{s}")
            assert_same_run(tmp_path / "out" / v / f"seed-{s}", single_runs / v / f"seed-{s}")
    assert [x.generations for x in result.summaries["grey"]] == [3, 3]
    assert (tmp_path / "out" / "aggregate.csv").read_text() == (local_out / "aggregate.csv").read_text().replace(str(local_out), str(tmp_path / "out"))


def _ray_task_pids():
    pids = []
    for pid in os.listdir("/proc"):
        if pid.isdigit():
            try:
                with open(f"/proc/{pid}/cmdline", "rb") as f:
                    if f.read().startswith(b"ray::_ray_task"):
                        pids.append(int(pid))
            except OSError:
                pass
    return pids


def test_killed_ray_worker_is_retried_and_ends_identical(local_ray, tmp_path):
    generations = 40
    spec = {**SPEC, "base": {**BASE, "generations": generations}, "variants": {"dynamic": {}}, "campaign": {"seeds": [4]}}
    run = tmp_path / "out" / "dynamic" / "seed-4"
    errors = []
    driver = threading.Thread(target=lambda: _catch(errors, run_campaign, spec_from_dict(spec, "spec"), tmp_path / "out",
                                                    Backend(ray_address="", ray_retries=2), True))
    driver.start()
    deadline = time.time() + 240
    while time.time() < deadline and not ((run / "generations.csv").exists() and (run / "generations.csv").read_text().count("\n") > 3):
        time.sleep(0.01)
    pids = _ray_task_pids()
    assert pids, "the run's Ray worker should be running"
    done_at_kill = (run / "generations.csv").read_text().count("\n") - 1
    for pid in pids:
        os.kill(pid, signal.SIGKILL)
    driver.join(timeout=300)
    assert not errors, errors
    assert 0 < done_at_kill < generations, "the kill should land mid-run"
    evolve(spec_from_dict(spec, "spec").run_config("dynamic", 4), tmp_path / "alone")
    assert_same_run(run, tmp_path / "alone")


def _catch(errors, f, *args):
    try:
        f(*args)
    except BaseException as e:  # reported by the test's thread
        errors.append(e)


def test_a_refused_run_on_ray_is_named_and_the_others_complete(local_ray, local_campaign, tmp_path):  # noqa: F811
    import shutil

    from roadevo.errors import CampaignError

    spec_file, finished = local_campaign
    out = tmp_path / "out"
    shutil.copytree(finished, out)
    bad = out / "dynamic" / "seed-5"
    with np.load(bad / "checkpoint.npz") as z:
        arrays = {k: z[k] for k in z.files}
    arrays["population"][2, 0] = np.nan
    (bad / "checkpoint.prev.npz").unlink()
    with open(bad / "checkpoint.npz", "wb") as f:
        np.savez(f, **arrays)
    lines = (bad / "generations.csv").read_text().splitlines(keepends=True)
    (bad / "generations.csv").write_text("".join(lines[:-1]))  # unfinished, so the rerun opens it
    with pytest.raises(CampaignError, match=r"(?s)1 of 4 runs failed.*dynamic/seed-5.*checkpoint.npz: damaged checkpoint: checksum mismatch"):
        run_campaign(load_spec(spec_file), out, Backend(ray_address=""), quiet=True)
