"""The batch API against the CLI: the same scene gives the same numbers, to the last digit the
CLI writes (its CSV holds each number's shortest round-trip form, so equal means bit-equal)."""

import json

import numpy as np
import pandas as pd
import pytest

import wishbone


def _read_csv(path):
    """The CLI's CSV, each number parsed by Python's own float() (exact for shortest forms)."""
    raw = pd.read_csv(path, dtype=str, keep_default_na=False)
    text = {"case", "model"}
    return pd.DataFrame(
        {c: (raw[c] if c in text else raw[c].map(lambda x: float(x) if x else np.nan)) for c in raw.columns}
    )


def _same_table(py: pd.DataFrame, cli: pd.DataFrame):
    assert list(py.columns) == list(cli.columns)
    assert len(py) == len(cli)
    for c in cli.columns:
        if c in ("case", "model"):
            assert list(py[c]) == list(cli[c]), c
        else:
            a, b = py[c].to_numpy(float), cli[c].to_numpy(float)
            same = (a == b) | (np.isnan(a) & np.isnan(b))
            assert same.all(), f"{c}: first difference at row {np.argmin(same)}: {a[~same][:1]} vs {b[~same][:1]}"


@pytest.mark.parametrize(
    "scene, sets",
    [
        ("scenes/default.toml", {}),
        ("scenes/quarter_car_bump.toml", {"sim.duration_s": 2.0}),
        ("scenes/seed002_wishbone_bump.toml", {"sim.duration_s": 1.5}),
    ],
)
def test_simulate_is_the_cli_csv(root, cli, tmp_path, scene, sets):
    out = tmp_path / "run.csv"
    args = ["simulate", scene, "--csv", out]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    code, _, err = cli(*args)
    assert code == 0, err
    _same_table(wishbone.simulate(root / scene, sets), _read_csv(out))


def test_kinematics_is_the_cli_csv(root, cli, tmp_path):
    urdf = root / "urdf/quarter_car_double_wishbone.urdf"
    out = tmp_path / "k.csv"
    code, _, err = cli("kinematics", urdf, "--travel=-0.06:0.07", "--points", "27", "--csv", out)
    assert code == 0, err
    _same_table(wishbone.kinematics(urdf, travel=(-0.06, 0.07), points=27), _read_csv(out))
    out = tmp_path / "r.csv"
    urdf = root / "urdf/corner_separate_damper.urdf"
    code, _, err = cli("kinematics", urdf, "--rack=-0.03:0.03", "--at-travel", "0.02", "--csv", out)
    assert code == 0, err
    _same_table(wishbone.kinematics(urdf, rack=(-0.03, 0.03), at_travel=0.02), _read_csv(out))


def test_compare_is_the_cli(root, cli, tmp_path):
    scene = "scenes/seed002_wishbone_bump.toml"
    out = tmp_path / "c.csv"
    code, stdout, err = cli("compare", scene, "--set", "sim.duration_s=1.5", "--csv", out, "--json")
    assert code == 0, err
    runs, summary = wishbone.compare(root / scene, ["sim.duration_s=1.5"])
    _same_table(runs, _read_csv(out))
    assert summary == json.loads(stdout)
    assert set(runs["model"]) == {"multibody", "quarter_car"}


def test_assemble_and_design_are_the_cli(root, cli, tmp_path):
    car = root / "cars/passenger.toml"
    code, stdout, err = cli("assemble", car, "--json")
    assert code == 0, err
    urdf = tmp_path / "car.urdf"
    got = wishbone.assemble(car, urdf_out=urdf)
    assert got == json.loads(stdout)
    code, _, err = cli("assemble", car, "--urdf", tmp_path / "cli.urdf")
    assert code == 0, err
    assert urdf.read_bytes() == (tmp_path / "cli.urdf").read_bytes()
    # A design study: the outcome and the moved corner, byte for byte.
    study = root / "studies/bump_steer.toml"
    code, stdout, err = cli("design", study, "--json", "--urdf", tmp_path / "cli_moved.urdf")
    assert code == 0, err
    moved = tmp_path / "moved.urdf"
    outcome = wishbone.design(study, urdf_out=moved)
    assert outcome == json.loads(stdout)
    assert outcome["feasible"]
    assert moved.read_bytes() == (tmp_path / "cli_moved.urdf").read_bytes()


def test_check_is_the_cli(root, cli):
    urdf = root / "urdf/quarter_car_double_wishbone.urdf"
    code, stdout, err = cli("check", urdf)
    assert code == 0, err
    c = wishbone.check(urdf)
    first = stdout.splitlines()[0]
    assert f"{len(c['links'])} links ({', '.join(c['links'])})" in first, first
    assert f"{len(c['joints'])} joints" in first and f"{c['dof']} DoF" in first, first


def test_metrics_is_one_row_per_case(root, cli):
    code, stdout, err = cli("simulate", "scenes/default.toml", "--json")
    assert code == 0, err
    m = wishbone.metrics(root / "scenes/default.toml")
    assert list(m["case"]) == wishbone.cases(root / "scenes/default.toml")
    cli_cases = json.loads(stdout)
    assert set(cli_cases) == set(m["case"])
    for _, row in m.iterrows():
        for k in m.columns.drop("case"):
            v = cli_cases[row["case"]][k]
            if v is None:
                assert np.isnan(row[k]), k
            else:
                assert row[k] == v, k
