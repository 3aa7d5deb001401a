"""Your own controller in the loop: the simulation object steps the CLI's loop, so a controller
written in Python that computes what a built-in one computes gives the built-in run."""

import math
import re
import time

import numpy as np
import pytest

import wishbone

SEED002 = "scenes/seed002_wishbone_bump.toml"


class PythonPid:
    """The PID of the manual's controller chapter, written here apart from the Rust one:
    e = setpoint − y, F = Kp e + Ki ∫e dt + D with D = Kd s/(T_f s + 1) e by backward Euler,
    the integral frozen while the output saturates in the direction the error drives it."""

    def __init__(self, kp, ki, kd, tf=0.0, limit=math.inf):
        self.kp, self.ki, self.kd, self.tf, self.limit = kp, ki, kd, tf, limit
        self.integral, self.deriv, self.prev = 0.0, 0.0, None

    def __call__(self, y, dt):
        e = 0.0 - y
        de = e - (e if self.prev is None else self.prev)
        self.prev = e
        self.deriv = (self.tf * self.deriv + self.kd * de) / (self.tf + dt)
        p = self.kp * e
        trial = self.integral + self.ki * e * dt
        v = p + trial + self.deriv
        if not (abs(v) > self.limit and math.copysign(1, v) == math.copysign(1, self.ki * e)):
            self.integral = trial
        return min(max(p + self.integral + self.deriv, -self.limit), self.limit)


def _closed_loop(sim, controllers, signals):
    """Step `sim` to its duration with each actuator's force from its Python controller."""
    idx = [sim.names.index(s) for s in signals]
    rows = [sim.values]
    for _ in range(int(round(sim.duration / sim.dt))):
        v = sim.values
        sim.step([c(v[i], sim.dt) for c, i in zip(controllers, idx)])
        rows.append(sim.values)
    return np.array(rows)


def test_the_papers_pid_written_in_python_is_the_built_in_run(root):
    """Seed 002's PID (Kp 0.8, Ki 0.375, Kd 0.114, T_f 0.01 s) on body acceleration, on the
    multibody corner over the 2 cm step: the built-in case and the Python controller (on the
    passive case, so the Rust PID does not act) agree to 1e-9 in every signal."""
    sets = {"sim.duration_s": 2.0}
    built_in = wishbone.simulate(root / SEED002, sets)
    built_in = built_in[built_in["case"] == "active"].drop(columns="case")
    sim = wishbone.Simulation(root / SEED002, case="passive", overrides=sets)
    got = _closed_loop(sim, [PythonPid(0.8, 0.375, 0.114, tf=0.01)], ["body_az_mps2"])
    want = built_in[sim.names].to_numpy()
    assert got.shape == want.shape
    # The step reaches the body and the controller acts (the paper's gains are weak: under 1 N).
    assert np.max(np.abs(built_in["actuator_force_n"])) > 0.1
    scale = np.maximum(np.max(np.abs(want), axis=0), 1e-12)
    worst = np.max(np.abs(got - want) / scale)
    assert worst <= 1e-9, worst


def test_a_skyhook_per_corner_on_the_car_is_the_built_in_case(root, tmp_path):
    """Four Python skyhooks (F = −c·v_body, clamped) on the whole car's four actuators against
    the car scene's own skyhook case."""
    scene = tmp_path / "car.toml"
    scene.write_text(
        f'[model]\ntype = "car"\ncar = "{root / "cars/passenger.toml"}"\n'
        "[sim]\nduration_s = 0.6\ndt_s = 0.001\n"
        '[road]\ntype = "half_sine"\nspeed_kmh = 36.0\nheight_m = 0.03\nat_m = 1.0\nlength_m = 0.5\n'
        '[[case]]\nname = "passive"\n'
        '[[case]]\nname = "skyhook"\ncontroller = { type = "skyhook", c_sky_ns_per_m = 2000.0, limit_n = 800.0 }\n'
    )
    built_in = wishbone.simulate(scene)
    built_in = built_in[built_in["case"] == "skyhook"].drop(columns="case")
    sim = wishbone.Simulation(scene, case="passive")
    assert len(sim.actuators) == 4

    def sky(v, dt):
        return min(max(2000.0 * (0.0 - v), -800.0), 800.0)

    got = _closed_loop(sim, [sky] * 4, [f"{a}_body_vz_mps" for a in sim.actuators])
    want = built_in[sim.names].to_numpy()
    assert np.max(np.abs(built_in[[f"{a}_actuator_force_n" for a in sim.actuators]].to_numpy())) > 10.0
    scale = np.maximum(np.max(np.abs(want), axis=0), 1e-12)
    assert np.max(np.abs(got - want) / scale) <= 1e-9


def test_stepping_reset_and_preview(root):
    sim = wishbone.Simulation(root / "scenes/default.toml")
    assert sim.case == "passive" and sim.time == 0.0 and sim.actuators
    start = sim.values.copy()
    sim.run(300)
    assert sim.time == pytest.approx(0.3)
    # The road ahead is the road the wheel then meets: 40 mm half-sine at 5 m, 30 km/h.
    t_bump = 5.3 / (30 / 3.6)
    ahead = sim.road_ahead(t_bump - sim.time)
    assert ahead[0] == pytest.approx(0.04, abs=1e-6)
    sim.reset()
    assert sim.time == 0.0
    assert np.array_equal(sim.values, start)
    assert set(sim.signals) == set(sim.names)
    assert sim["body_az_mps2"] == sim.values[sim.names.index("body_az_mps2")]
    with pytest.raises(KeyError, match="no signal 'nope'"):
        sim["nope"]


def test_bad_input_raises_the_clis_message(root, cli, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[model]\ntype = "quarter_car"\npreset = "passenger"\n[sim]\nduration_s = -1.0\ndt_s = 0.001\n[road]\ntype = "flat"\n')
    code, _, err = cli("simulate", bad)
    assert code == 2
    with pytest.raises(wishbone.WishboneError) as e:
        wishbone.simulate(bad)
    assert isinstance(e.value, ValueError)
    assert err.strip() == f"error: {e.value}"
    with pytest.raises(ValueError, match="cannot read|No such file|not found"):
        wishbone.simulate(tmp_path / "missing.toml")
    with pytest.raises(ValueError, match="nope: no such case"):
        wishbone.Simulation(root / "scenes/default.toml", case="nope")
    sim = wishbone.Simulation(root / "scenes/default.toml")
    with pytest.raises(ValueError, match="2 actuator force"):
        sim.step([1.0, 2.0])
    with pytest.raises(ValueError, match="not finite"):
        sim.step([float("nan")])


def test_a_diverged_run_raises_with_time_and_cause(root, cli):
    scene = root / "scenes/multibody_step_10cm.toml"
    sets = ["road.height_m=0.3", "road.rise_s=0.1"]
    code, _, err = cli("simulate", scene, "--set", sets[0], "--set", sets[1])
    assert code == 1
    with pytest.raises(wishbone.DivergedError) as e:
        wishbone.simulate(scene, sets)
    assert isinstance(e.value, RuntimeError)
    t_cli = float(re.search(r"diverged at t = ([0-9.]+) s", err).group(1))
    assert e.value.time_s == t_cli, err
    assert "beyond its URDF limits" in e.value.cause and e.value.cause in err
    assert err.strip() == f"error: {e.value}"


def test_a_run_ends_at_the_scenes_duration(root):
    """A step or run past the scene's end is refused before any step, in well under a second
    (issue 36: ``run(10**9)`` on the default scene ran for hours past its 3 s), with the steps
    left named; up to the end it runs, and after ``reset()`` it runs again."""
    sim = wishbone.Simulation(root / "scenes/default.toml", overrides={"sim.duration_s": 0.05})
    assert sim.steps_left == 50
    for n in (10**9, 10**30, 51):
        t0 = time.perf_counter()
        with pytest.raises(wishbone.WishboneError, match=r"go past the run's end at sim.duration_s = 0.05 s; 50 step"):
            sim.run(n)
        assert time.perf_counter() - t0 < 1.0
        assert sim.time == 0.0 and sim.steps_left == 50
    for bad, msg in ((-1, "≥ 0"), (2.5, "whole number"), (True, "whole number"), ("3", "whole number")):
        with pytest.raises(wishbone.WishboneError, match=msg):
            sim.run(bad)
    sim.run(np.int64(20))
    sim.run(30)
    assert sim.steps_left == 0 and sim.time == pytest.approx(sim.duration)
    sim.run(0)
    with pytest.raises(wishbone.WishboneError, match="0 step"):
        sim.step()
    with pytest.raises(wishbone.WishboneError, match="go past the run's end"):
        sim.step([0.0])
    sim.reset()
    assert sim.steps_left == 50
    sim.step()
    assert sim.time == pytest.approx(0.001)
    # The same bound as the CLI's run: round(duration / dt) steps.
    whole = wishbone.simulate(root / "scenes/default.toml", {"sim.duration_s": 0.05})
    assert whole[whole["case"] == "passive"]["time_s"].iloc[-1] == pytest.approx(0.05)
    assert len(whole[whole["case"] == "passive"]) == 51
