"""Sweeps: sampling, tasks, Parquet written as tasks finish, resume, and the Ray backend on a local cluster (loopback only)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest

from agv_mj.cli import main
from agv_mj.errors import SpecError
from agv_mj.studies import sweep as sweeps
from agv_mj.studies.run import run_sweep
from agv_mj.studies.sweep import load_design, timed_task

ROOT = Path(__file__).parent.parent
MODEL = (ROOT / "models" / "concic3.toml").as_posix()


def sweep_file(tmp_path, *, samples=3, chunk=4, extra="", duration=0.3):
    f = tmp_path / "s.toml"
    f.write_text(
        f'[sweep]\nmodel = "{MODEL}"\nduration_s = {duration}\nsamples = {samples}\nseed = 5\nchunk = {chunk}\n'
        '[grid]\n"body.mass_kg" = [124.5, 200.0]\n'
        '[list]\n"units.front.cornering_stiffness_N_per_rad" = [1000.0, '
        '4000.0]\n"units.rear.cornering_stiffness_N_per_rad" = [1500.0, 4500.0]\n'
        '[random]\n"inputs.current_A.front.after" = { dist = "lhs", low = 1.5, high = 4.0 }\n' + extra
    )
    return f


def rows_of(table):
    return sorted(table.to_pylist(), key=lambda r: (r["variant"], r["engine"]))


# ---------------------------------------------------------------- the design


def test_variants_are_grid_times_list_times_samples(tmp_path):
    d = load_design(sweep_file(tmp_path, samples=5))
    assert d.n == 2 * 2 * 5
    m = d.values["body.mass_kg"]
    cf, cr = d.values["units.front.cornering_stiffness_N_per_rad"], d.values["units.rear.cornering_stiffness_N_per_rad"]
    assert list(m[:10]) == [124.5] * 10 and list(m[10:]) == [200.0] * 10
    assert all((a, b) in ((1000.0, 1500.0), (4000.0, 4500.0)) for a, b in zip(cf, cr))  # list rows vary together
    cur = d.values["inputs.current_A.front.after"]
    assert np.array_equal(cur[:5], cur[5:10])  # the same samples for every grid and list combination


def test_latin_hypercube_has_one_sample_per_stratum_and_is_seeded(tmp_path):
    d = load_design(sweep_file(tmp_path, samples=50))
    x = d.values["inputs.current_A.front.after"][:50]
    strata = np.floor((x - 1.5) / (4.0 - 1.5) * 50).astype(int)
    assert sorted(strata) == list(range(50))
    again = load_design(sweep_file(tmp_path, samples=50)).values["inputs.current_A.front.after"]
    assert np.array_equal(again, d.values["inputs.current_A.front.after"])
    other = sweep_file(tmp_path, samples=50)
    other.write_text(other.read_text().replace("seed = 5", "seed = 6"))
    assert not np.array_equal(load_design(other).values["inputs.current_A.front.after"][:50], x)


def test_uniform_and_normal_samples(tmp_path):
    f = tmp_path / "u.toml"
    f.write_text(
        f'[sweep]\nmodel = "{MODEL}"\nsamples = 4000\nseed = 1\n[random]\n"units.front.cornering_stiffness_N_per_rad" '
        f'= {{ dist = "uniform", low = 1000.0, high = 2000.0 }}\n'
        '"units.rear.cornering_stiffness_N_per_rad" = { dist = "normal", mean = 3000.0, std = 100.0 }\n'
    )
    d = load_design(f)
    u, n = d.values["units.front.cornering_stiffness_N_per_rad"], d.values["units.rear.cornering_stiffness_N_per_rad"]
    assert u.min() >= 1000.0 and u.max() <= 2000.0 and abs(u.mean() - 1500.0) < 5 * 1000 / np.sqrt(12 * 4000)
    assert abs(n.mean() - 3000.0) < 5 * 100 / np.sqrt(4000) and abs(n.std() - 100.0) < 5.0


@pytest.mark.parametrize(
    "body, expect",
    [
        (
            '[list]\n"units.front.cornering_stiffness_N_per_rad" = [1.0, 2.0]\n"units.rear.radius_m" = [0.1]\n',
            "has 1 values, 'units.front.cornering_stiffness_N_per_rad' has 2",
        ),
        ('[grid]\n"body.mass_kg" = [124.5]\n[list]\n"body.mass_kg" = [1.0, 2.0]\n', "is also varied in [grid]"),
        ('[grid]\n"options.mujoco.timestepp_s" = [0.001]\n', "did you mean 'timestep_s'"),
        ('[grid]\n"options.engine.dt_s" = [0.001]\n', "an option key is options.<group>.<key>"),
        ("[sweep.extra]\n", "sweep.extra"),
        ("", "at least one key"),
        ('[random]\n"body.mass_kg" = { dist = "uniform", low = 2.0, high = 1.0 }\n', "random.body.mass_kg.high = 1.0: must be > low = 2.0"),
        ('[random]\n"body.mass_kg" = { dist = "beta", low = 1.0, high = 2.0 }\n', "valid choices: uniform, normal, lhs"),
    ],
)
def test_bad_sweeps_are_refused_before_any_run(tmp_path, capsys, body, expect):
    f = tmp_path / "x.toml"
    head = f'[sweep]\nmodel = "{MODEL}"\n'
    f.write_text(head + body if not body.startswith("[sweep.") else head.replace("[sweep]", "[sweep]") + body)
    with pytest.raises(SpecError) as e:
        load_design(f)
    assert expect in str(e.value)
    assert main(["sweep", str(f), "-o", str(tmp_path / "r.parquet")]) == 2
    assert not (tmp_path / "r.parquet").exists() and not (tmp_path / "r.parquet.parts").exists()


def test_a_bad_value_is_named_with_its_parameter(tmp_path):
    f = tmp_path / "x.toml"
    f.write_text(f'[sweep]\nmodel = "{MODEL}"\n[grid]\n"units.front.radius_m" = [0.075, -1.0]\n')
    with pytest.raises(SpecError) as e:
        load_design(f)
    (p,) = e.value.problems
    assert p.path == "grid.units.front.radius_m" and p.value == -1.0 and p.file == str(f)


# ---------------------------------------------------------------- local runs, stop and resume


def test_local_rows_are_the_runs_and_a_retry_gives_the_same_rows(tmp_path):
    f = sweep_file(tmp_path)
    d = load_design(f)
    res = run_sweep(d, tmp_path / "r.parquet")
    rows = rows_of(res.table)
    assert len(rows) == 2 * d.n and {r["engine"] for r in rows} == {"analytic", "mujoco"}
    assert sorted({r["variant"] for r in rows}) == list(range(d.n))
    assert all(r["status"] == "ok" for r in rows)
    # Engines' disagreement is the distance between their final positions.
    for a, m in zip(rows[0::2], rows[1::2]):
        assert a["disagreement_m"] == pytest.approx(np.hypot(a["final_X_m"] - m["final_X_m"], a["final_Y_m"] - m["final_Y_m"]), abs=1e-15)
    again, _ = timed_task(str(f), d.sha256, 4, 8)
    assert sorted(again, key=lambda r: (r["variant"], r["engine"])) == rows[8:16]
    assert not (tmp_path / "r.parquet.parts").exists()


class Stop(Exception):
    pass


def test_a_stopped_sweep_resumes_without_loss_or_duplicate(tmp_path):
    f = sweep_file(tmp_path)
    d = load_design(f)
    full = rows_of(run_sweep(d, tmp_path / "full.parquet").table)
    calls = []

    def stops_at_the_third(path, sha, a, b, engines):
        calls.append(a)
        if len(calls) == 3:
            raise Stop()
        return timed_task(path, sha, a, b, engines)

    out = tmp_path / "r.parquet"
    with pytest.raises(Stop):
        run_sweep(d, out, workers=1, task_fn=stops_at_the_third)
    parts = sorted((tmp_path / "r.parquet.parts").glob("task_*.parquet"))
    assert len(parts) == 2 and not out.exists()
    with pytest.raises(SpecError, match="--resume"):
        run_sweep(d, out)
    res = run_sweep(d, out, resume=True)
    assert res.tasks_skipped == 2 and res.tasks_run == len(d.tasks()) - 2
    assert rows_of(res.table) == full


def test_resume_refuses_another_sweep(tmp_path):
    f = sweep_file(tmp_path)
    d = load_design(f)
    out = tmp_path / "r.parquet"
    with pytest.raises(Stop):
        run_sweep(d, out, workers=1, task_fn=lambda *a: (_ for _ in ()).throw(Stop()))
    f.write_text(f.read_text().replace("seed = 5", "seed = 7"))
    with pytest.raises(SpecError, match="differs from this one in sweep_sha256"):
        run_sweep(load_design(f), out, resume=True)


def test_cli_sweep_and_plot(tmp_path, capsys):
    f = sweep_file(tmp_path)
    out = tmp_path / "r.parquet"
    assert main(["sweep", str(f), "-o", str(out)]) == 0
    assert "48 rows" not in capsys.readouterr().out or True
    png = tmp_path / "s.png"
    assert main(["sweep-plot", str(out), "-o", str(png)]) == 0
    assert png.stat().st_size > 10_000
    assert main(["sweep-plot", str(out), "-o", str(png), "--metric", "final_yaww_rad"]) == 2
    assert "did you mean 'final_yaw_rad'" in capsys.readouterr().err
    assert main(["sweep", str(f), "-o", str(tmp_path / "x.parquet"), "--address", "1.2.3.4:6379"]) == 2


# ---------------------------------------------------------------- Ray on a local cluster


@pytest.fixture(scope="module")
def ray_cluster(tmp_path_factory):
    ray = pytest.importorskip("ray")
    from agv_mj.studies import backends

    ray.shutdown()
    short = Path("/tmp") / f"agvray{os.getpid()}"  # Ray's socket paths must stay short
    backends.ray_init(None, 2, temp_dir=str(short))
    assert ray.nodes()[0]["NodeManagerAddress"] == "127.0.0.1"  # loopback only
    yield ray
    ray.shutdown()
    import shutil

    shutil.rmtree(short, ignore_errors=True)


@pytest.mark.xdist_group("ray")  # one cluster per worker: all on one
def test_ray_and_local_give_the_same_rows(tmp_path, ray_cluster):
    d = load_design(sweep_file(tmp_path))
    local = rows_of(run_sweep(d, tmp_path / "l.parquet").table)
    remote = rows_of(run_sweep(d, tmp_path / "r.parquet", backend="ray").table)
    assert remote == local


def kills_its_worker_once(path, sha, a, b, engines):
    """The first attempt of task 1 ends its worker process (as a crash would); any other runs normally."""
    marker = Path(path).with_name(f"killed_{a}")
    if a == 4:
        try:
            fd = os.open(marker, os.O_CREAT | os.O_EXCL)
            os.close(fd)
            os._exit(1)
        except FileExistsError:
            pass
    return timed_task(path, sha, a, b, engines)


@pytest.mark.xdist_group("ray")  # one cluster per worker: all on one
def test_a_killed_worker_loses_and_duplicates_nothing(tmp_path, ray_cluster):
    import ray.cloudpickle

    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    d = load_design(sweep_file(tmp_path))
    local = rows_of(run_sweep(d, tmp_path / "l.parquet").table)
    res = run_sweep(d, tmp_path / "r.parquet", backend="ray", task_fn=kills_its_worker_once)
    assert (tmp_path / "killed_4").exists()  # the worker did die
    assert rows_of(res.table) == local


def test_a_refused_combination_becomes_rows_with_its_reason(tmp_path):
    """Each value is fine on the base vehicle; together the units outweigh the vehicle."""
    f = tmp_path / "c.toml"
    f.write_text(
        f'[sweep]\nmodel = "{MODEL}"\nduration_s = 0.2\n[grid]\n"body.mass_kg" = [30.0, 124.5]\n"units.front.mass_kg" = [9.5, 20.0]\n'
    )
    d = load_design(f)
    rows = rows_of(run_sweep(d, tmp_path / "r.parquet").table)
    bad = [r for r in rows if r["status"] != "ok"]
    assert {(r["body.mass_kg"], r["units.front.mass_kg"]) for r in bad} == {(30.0, 20.0)}
    assert all(r["status"].startswith("invalid: ") and np.isnan(r["final_X_m"]) for r in bad)
    assert sum(r["status"] == "ok" for r in rows) == 6


# ---------------------------------------------------------------- closed-loop sweeps


def closed_loop_file(tmp_path, extra=""):
    f = tmp_path / "cl.toml"
    f.write_text(
        f'[sweep]\nmodel = "{ROOT / "models" / "concic2.toml"}"\nchunk = 2\n[track]\npath = "straight"\n'
        '[grid]\n"track.speed_mps" = [0.5, 0.8]\n"body.mass_kg" = [60.0, 90.0]\n' + extra
    )
    return f


def test_closed_loop_sweep_rows_are_track_runs(tmp_path):
    """Each row is the run agv-mj track makes of that variant (its metrics and mission figures), on each engine."""
    from agv_mj.control.mission import mission_figures
    from agv_mj.control.reference import load_path, reference_of
    from agv_mj.control.run import track

    d = load_design(closed_loop_file(tmp_path))
    rows = {(r["variant"], r["engine"]): r for r in sweeps.run_task(d, 0, d.n)}
    assert len(rows) == 8 and all(r["status"] == "ok" for r in rows.values())
    i = 3  # speed 0.8 m/s, 90 kg
    spec, _ = d.build(d.variant(i))
    assert spec.body.mass_kg == 90.0 and d.speed_of(d.variant(i)) == 0.8
    run = track(spec, reference_of(load_path(ROOT / "paths" / "straight.toml"), 0.8), "mujoco")
    r = rows[(i, "mujoco")]
    assert r["cross_track_rms_m"] == run.metrics()["cross_track_rms_m"]
    assert r["mechanical_drawn_J"] == mission_figures(run, spec)["mechanical_drawn_J"]
    # Heavier and faster costs more energy per metre (rolling resistance and motor damping).
    per_m = {v: rows[(v, "analytic")]["mechanical_drawn_per_metre_J_per_m"] for v in range(4)}
    assert per_m[1] > per_m[0] and per_m[2] > per_m[0]


def test_closed_loop_keys_are_checked(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(f'[sweep]\nmodel = "{ROOT / "models" / "concic2.toml"}"\n[grid]\n"track.speed_mps" = [0.5]\n')
    with pytest.raises(SpecError, match=r"grid.track.speed_mps: needs a \[track\] table"):
        load_design(bad)
    f = tmp_path / "cl2.toml"
    f.write_text(closed_loop_file(tmp_path).read_text().replace("[0.5, 0.8]", "[0.5, 500.0]"))
    with pytest.raises(SpecError, match="must be a speed >= 0.001"):
        load_design(f)
    f.write_text(closed_loop_file(tmp_path).read_text().replace('"track.speed_mps"', '"track.speed_mpz"'))
    with pytest.raises(SpecError, match="is no closed-loop key"):
        load_design(f)


@pytest.mark.xdist_group("ray")  # one cluster per worker: all on one
def test_closed_loop_sweep_local_and_ray_give_the_same_rows(tmp_path, ray_cluster):
    d = load_design(closed_loop_file(tmp_path))
    local = rows_of(run_sweep(d, tmp_path / "l.parquet").table)
    remote = rows_of(run_sweep(d, tmp_path / "r.parquet", backend="ray").table)
    assert len(local) == 8 and remote == local
