"""Sweeps: grids and Monte Carlo draws, on executors and a Dask LocalCluster, and the CLI."""

from __future__ import annotations

import concurrent.futures as cf
import math
import multiprocessing as mp

import numpy as np
import pandas as pd
import pytest

import stewart
from stewart.cli import main
from stewart.sweep import build_cases, choice, local_cluster, normal, parse_spec, uniform

KP, KD = 4000.0, 150.0


def base_case(**changes) -> stewart.Case:
    p = stewart.Platform.default().with_ideal_actuators()
    c = stewart.Case(
        platform=p,
        trajectory=stewart.Trajectory.case2_printed(p.home_pose),
        controller=stewart.Controller.pd_plus(KP, KD),
        duration=0.15,
        sensors=stewart.Sensors(length_noise=1e-6, rate_noise=1e-4),
    )
    return c.replace(**changes) if changes else c


def test_a_grid_runs_the_product_of_its_axes_in_order():
    table = stewart.sweep(
        base_case(), {"controller.kp": [1000.0, 4000.0], "controller.kd": [50.0, 100.0, 150.0]}
    )
    assert list(table.index) == list(range(6))
    assert list(table["controller.kp"]) == [1000.0] * 3 + [4000.0] * 3
    assert list(table["controller.kd"]) == [50.0, 100.0, 150.0] * 2
    assert (table["status"] == "completed").all()
    # Row 4 is the run with kp = 4000, kd = 100 done by hand.
    alone = base_case(controller=stewart.Controller.pd_plus(4000.0, 100.0), record="summary").run()
    for k, v in alone.summary.items():
        assert table.loc[4, k] == v, k
    # Stiffer gains track better on this reference.
    assert table.loc[5, "max_joint_error"] < table.loc[2, "max_joint_error"]


def test_monte_carlo_draws_are_reproducible_and_seeded_per_run():
    vary = {"controller.kp": uniform(2000.0, 6000.0), "controller.kd": [100.0, 150.0]}
    a = stewart.sweep(base_case(), vary, samples=3, seed=11)
    b = stewart.sweep(base_case(), vary, samples=3, seed=11)
    c = stewart.sweep(base_case(), vary, samples=3, seed=12)
    pd.testing.assert_frame_equal(a, b)
    assert len(a) == 6 and list(a["controller.kd"]) == [100.0] * 3 + [150.0] * 3
    assert a["seed"].nunique() == 6 and (a["sensors.seed"] == a["seed"]).all()
    assert ((a["controller.kp"] >= 2000) & (a["controller.kp"] < 6000)).all()
    assert not np.allclose(a["controller.kp"], c["controller.kp"])
    # The drawn values and seeds depend on the run number alone: a longer sweep extends it.
    longer = stewart.sweep(
        base_case(), {"controller.kp": vary["controller.kp"]}, samples=4, seed=11
    )
    shorter = stewart.sweep(
        base_case(), {"controller.kp": vary["controller.kp"]}, samples=2, seed=11
    )
    pd.testing.assert_frame_equal(shorter, longer.iloc[:2])


def test_sweep_keys_reach_the_case():
    d = stewart.Platform.default().with_ideal_actuators().to_dict()
    cases, rows = build_cases(
        base_case(),
        {
            "platform.platform.mass": [2.0],
            "sensors.length_noise": [3e-6],
            "disturbance.amplitude": [2.5],
            "duration": [0.05],
            "controller.force_limit": [40.0],
        },
    )
    (c,) = cases
    assert c.platform.to_dict()["platform"]["mass"] == 2.0
    assert c.platform.to_dict()["legs"] == d["legs"]
    assert c.sensors.length_noise == 3e-6 and c.sensors.rate_noise == 1e-4
    np.testing.assert_array_equal(c.disturbance.at(0.0), np.full(6, 2.5))
    assert c.duration == 0.05 and c.controller.force_limit == 40.0 and c.record == "summary"
    assert rows == [
        {
            "run": 0,
            "platform.platform.mass": 2.0,
            "sensors.length_noise": 3e-6,
            "disturbance.amplitude": 2.5,
            "duration": 0.05,
            "controller.force_limit": 40.0,
        }
    ]


def test_bad_sweep_arguments_are_refused_by_name():
    with pytest.raises(stewart.InputError, match="bogus"):
        stewart.sweep(base_case(), {"bogus": [1]})
    with pytest.raises(stewart.InputError, match="samples"):
        stewart.sweep(base_case(), {"controller.kp": normal(4000, 10)})
    with pytest.raises(stewart.InputError, match="controller.lambda"):
        stewart.sweep(base_case(), {"controller.lambda": [3.0]})
    with pytest.raises(stewart.InputError, match="platform.platform.nope"):
        stewart.sweep(base_case(), {"platform.platform.nope": [3.0]})
    with pytest.raises(stewart.ParameterError, match="sweep run 1"):
        stewart.sweep(base_case(), {"platform.platform.mass": [1.0, -1.0]})


@pytest.mark.skipif(not hasattr(stewart.Platform, "perturbed"), reason="needs Platform.perturbed")
def test_monte_carlo_through_perturbed_platforms_and_payloads():
    spec = {"geometry.base_joints": {"absolute": 0.5e-3}, "platform.mass": 0.1}
    vary = {"payload.mass": uniform(0.0, 1.0)}
    table = stewart.sweep(base_case(), vary, samples=4, seed=3, perturb=spec)
    cases, _ = build_cases(base_case(), vary, samples=4, seed=3, perturb=spec)
    nominal = base_case().platform
    for (_, row), c in zip(table.iterrows(), cases, strict=True):
        drawn = nominal.perturbed(int(row["seed"]), spec)
        assert c.platform == drawn.with_payload(row["payload.mass"])
    assert (table["status"] == "completed").all()
    assert table["max_joint_error"].nunique() == 4


def test_an_executor_gives_the_local_table():
    vary = {"controller.kp": uniform(2000.0, 6000.0)}
    local = stewart.sweep(base_case(), vary, samples=6, seed=5)
    # spawn: no fork of a process that has run thread pools
    with cf.ProcessPoolExecutor(max_workers=2, mp_context=mp.get_context("spawn")) as pool:
        remote = stewart.sweep(base_case(), vary, samples=6, seed=5, executor=pool, chunk_size=2)
    pd.testing.assert_frame_equal(local, remote)


def test_an_unpicklable_case_is_refused_before_anything_is_sent():
    class Counting(cf.ThreadPoolExecutor):
        submitted = 0

        def submit(self, *args, **kwargs):
            Counting.submitted += 1
            return super().submit(*args, **kwargs)

    base = base_case(params={"callback": lambda: None})
    with Counting(max_workers=1) as pool, pytest.raises(stewart.InputError, match=r"cases\[0\]"):
        stewart.sweep(base, {"controller.kp": [1000.0, 2000.0]}, executor=pool)
    assert Counting.submitted == 0


def test_a_failing_executor_returns_the_failure_with_its_runs():
    pool = cf.ThreadPoolExecutor(max_workers=1)
    pool.shutdown()
    table = stewart.sweep(
        base_case(), {"controller.kp": [1000.0, 2000.0, 3000.0]}, executor=pool, chunk_size=2
    )
    assert list(table["status"]) == ["failed"] * 3
    assert table.loc[0, "stop_reason"].startswith("executor refused the chunk of runs 0-1")
    assert "runs 2-2" in table.loc[2, "stop_reason"]
    assert table["max_joint_error"].isna().all()


def test_sweep_stats_counts_failures_and_takes_quantiles():
    table = stewart.sweep(
        base_case(),
        {"controller.kp": [500.0, 1000.0, 2000.0, 4000.0], "controller.kd": [50.0, 150.0]},
    )
    table.loc[1, "status"] = "stopped"  # as an event would
    stats = stewart.sweep_stats(table, ["max_joint_error"], quantiles=(0.0, 0.5, 1.0))
    row = stats.loc["max_joint_error"]
    assert (row["runs"], row["completed"], row["stopped"], row["failed"]) == (8, 7, 1, 0)
    x = table["max_joint_error"]
    assert row["q0"] == x.min() and row["q1"] == row["max"] == x.max()
    assert row["q0.5"] == pytest.approx(np.median(x), rel=1e-15)
    by = stewart.sweep_stats(table, ["max_force"], by="controller.kd")
    assert (
        by.loc[(150.0, "max_force"), "max"]
        == table.loc[table["controller.kd"] == 150.0, "max_force"].max()
    )


def test_parse_spec_forms():
    assert parse_spec("controller.kp", "1000,2000") == [1000.0, 2000.0]
    assert parse_spec("controller.kp", "1:3:3") == [1.0, 2.0, 3.0]
    assert parse_spec("sensors.seed", "1,2") == [1, 2]
    assert parse_spec("controller.kp", "uniform(1,2)") == uniform(1.0, 2.0)
    assert parse_spec("controller.kp", "normal(4000, 50)") == normal(4000.0, 50.0)
    assert parse_spec("x", "choice(1,2)") == choice([1.0, 2.0])
    for bad in ("", "uniform(1)", "a,b", "1:2:x", "1:2:0"):
        with pytest.raises(stewart.InputError):
            parse_spec("controller.kp", bad)


def test_cli_sweep_writes_the_table_and_figures(tmp_path, capsys):
    from conftest import hold_scenario, write_text

    scenario = write_text(tmp_path, hold_scenario(0.1))
    out = tmp_path / "out"
    code = main(
        [
            "sweep",
            str(scenario),
            "--vary",
            "controller.kp=1000:4000:3",
            "--vary",
            "controller.kd=uniform(50,150)",
            "--samples",
            "2",
            "--seed",
            "4",
            "--out",
            str(out),
            "--no-progress",
        ]
    )
    assert code == 0, capsys.readouterr().err
    table = pd.read_csv(out / "sweep.csv", index_col="run")
    assert len(table) == 6 and (table["status"] == "completed").all()
    assert sorted(set(table["controller.kp"])) == [1000.0, 2500.0, 4000.0]
    again = stewart.sweep(
        str(scenario),
        {"controller.kp": [1000.0, 2500.0, 4000.0], "controller.kd": uniform(50.0, 150.0)},
        samples=2,
        seed=4,
    )
    np.testing.assert_allclose(table["max_joint_error"], again["max_joint_error"], rtol=1e-15)
    assert (out / "stats.csv").is_file() and (out / "histograms.png").is_file()
    assert (out / "scatter_controller_kp.png").is_file()
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        pass
    else:
        pd.testing.assert_frame_equal(pd.read_parquet(out / "sweep.parquet"), again)
    assert "6 runs" in capsys.readouterr().out
    assert main(["sweep", str(scenario), "--vary", "controller.kp"]) == 2
    assert main(["sweep", str(scenario), "--vary", "controller.kp=normal(1,2)"]) == 2


def test_sweep_on_a_dask_local_cluster_equals_the_local_run():
    distributed = pytest.importorskip("distributed")
    vary = {"controller.kp": uniform(2000.0, 6000.0)}
    local = stewart.sweep(base_case(), vary, samples=8, seed=9)
    with (
        local_cluster(2) as cluster,
        distributed.Client(cluster, timeout="30s") as client,
    ):
        client.wait_for_workers(2, timeout=60)
        remote = stewart.sweep(
            base_case(),
            vary,
            samples=8,
            seed=9,
            executor=client.get_executor(),
            chunk_size=3,
            timeout=120,
        )
    pd.testing.assert_frame_equal(local, remote)
    assert not math.isnan(remote["max_joint_error"].iloc[0])


def test_cli_sweep_draws_no_seed_scatter_labels_units_and_is_quiet_about_parquet(
    tmp_path, capsys, monkeypatch
):
    from conftest import hold_scenario, write_text
    from stewart.cli import commands as cli
    from stewart.sweep import key_label

    pytest.importorskip("matplotlib")
    assert key_label("controller.kp") == "controller.kp [N/m]"
    assert key_label("platform.platform.mass") == "platform.platform.mass [kg]"
    assert key_label("sensors.seed") == "sensors.seed"
    monkeypatch.setattr(cli, "_has_pyarrow", lambda: False)
    scenario = write_text(tmp_path, hold_scenario(0.05))
    argv = ["sweep", str(scenario), "--vary", "controller.kd=uniform(50,150)", "--samples", "3"]
    out = tmp_path / "out"
    assert main([*argv, "--out", str(out), "--no-progress"]) == 0
    assert (out / "scatter_controller_kd.png").is_file()
    assert not (out / "scatter_seed.png").exists() and not (out / "sweep.parquet").exists()
    assert "parquet" not in capsys.readouterr().err
    assert main([*argv, "--out", str(tmp_path / "o2"), "--no-progress", "--parquet"]) == 0
    assert "sweep.parquet skipped" in capsys.readouterr().err
