"""An outside master for the FMUs `wishbone fmu` writes: fmpy (PyPI) validates them, simulates
them with a road step given as its input table, and drives two instances, saved states and bad
inputs through its FMI 2.0 and 3.0 wrappers. Prints one JSON object of measured figures;
tests/fmu.rs holds them to their bounds.

usage: fmu_fmpy.py FMU2 FMU3 CSV CASE STEP_AT_S HEIGHT_M STOP_S
  CSV: `wishbone simulate` of the same scene (its road the same step); CASE: the FMUs' case.
"""

import csv as csvlib
import json
import sys

import numpy as np
import fmpy
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi3 import FMU3Slave, fmi3FMUState
from fmpy.validation import validate_fmu

fmu2, fmu3, csv_path, case, step_at, height, stop = sys.argv[1:8]
step_at, height, stop = float(step_at), float(height), float(stop)
out = {}

# --- validate_fmu reports nothing -------------------------------------------------------------
out["validate"] = {"fmi2": validate_fmu(fmu2), "fmi3": validate_fmu(fmu3)}

# --- simulate_fmu with the step as fmpy's input table reproduces `wishbone simulate` ------------
with open(csv_path) as f:
    table = list(csvlib.reader(f))
head, rows = table[0], [r for r in table[1:] if r[0] == case]
# (A column of another case only is empty in this case's rows.)
csv = {h: np.array([float(r[i]) for r in rows]) for i, h in enumerate(head)
       if h != "case" and all(r[i] != "" for r in rows)}
md2 = read_model_description(fmu2)
dt = float(md2.defaultExperiment.stepSize)
# The road input table: the height steps at step_at (two rows at one time: fmpy's event);
# the rate and the actuator's force stay 0.
road = np.array(
    [(0.0, 0.0, 0.0, 0.0), (step_at, 0.0, 0.0, 0.0), (step_at, height, 0.0, 0.0),
     (stop, height, 0.0, 0.0)],
    dtype=[("time", np.float64), ("in.road_z_m", np.float64), ("in.road_vz_mps", np.float64),
           ("in.actuator_force_n", np.float64)],
)
outputs = [v.name for v in md2.modelVariables if v.causality == "output"]


def simulate(path, interval):
    return fmpy.simulate_fmu(path, start_time=0.0, stop_time=stop, output_interval=interval,
                             input=road, output=outputs)


def against_csv(res):
    """The worst |FMU − CSV| of a signal over its peak, at the CSV's times."""
    t = res["time"]
    rows = [int(np.argmin(np.abs(t - tc))) for tc in csv["time_s"]]
    assert np.allclose(t[rows], csv["time_s"], atol=1e-12, rtol=0)
    worst, where = 0.0, None
    for name in outputs:
        ref = csv[name]
        peak = max(np.max(np.abs(ref)), 1e-300)
        e = float(np.max(np.abs(res[name][rows] - ref)) / peak)
        if e >= worst:
            worst, where = e, name
    return {"worst": worst, "signal": where, "rows": len(rows), "signals": len(outputs)}


runs = {"fmi2": simulate(fmu2, dt), "fmi3": simulate(fmu3, dt)}
out["reproduce"] = {k: against_csv(r) for k, r in runs.items()}
out["fmi2_vs_fmi3"] = max(float(np.max(np.abs(runs["fmi2"][n] - runs["fmi3"][n]))) for n in outputs)
# A communication step of 7 internal steps gives the 1-step run's samples at its points (the
# step at 0.301 s falls on one).
coarse = simulate(fmu2, 7 * dt)
fine = runs["fmi2"]
idx = [int(round(t / dt)) for t in coarse["time"]]
out["coarse_step"] = {
    "steps": 7,
    "worst": max(float(np.max(np.abs(coarse[n] - fine[n][idx]))) for n in outputs),
    "points": len(idx),
}


# --- the FMI functions directly ---------------------------------------------------------------
class Master:
    """One instance of an unzipped FMU, stepped by hand."""

    def __init__(self, version, unzipped, md, name, messages):
        self.v = version
        self.md = md
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.outs = [self.vr[n] for n in outputs]
        kw = dict(guid=md.guid, unzipDirectory=unzipped,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)

        def log(*args):
            # FMI 2.0: (env, instance, status, category, message); 3.0: (env, status, category, message)
            messages.append((int(args[-3]), args[-1].decode()))

        if version == 2:
            self.f = FMU2Slave(**kw)
            self.cb = fmi2CallbackFunctions()
            self.cb.logger = fmi2CallbackLoggerTYPE(log)
            self.f.instantiate(callbacks=self.cb, loggingOn=True)
            self.f.setupExperiment(startTime=0.0)
        else:
            self.f = FMU3Slave(**kw)
            self.f.instantiate(loggingOn=True, logMessage=log)
        self.f.enterInitializationMode()
        self.f.exitInitializationMode()
        self.t = 0.0

    def set(self, name, value):
        if self.v == 2:
            self.f.setReal([self.vr[name]], [value])
        else:
            self.f.setFloat64([self.vr[name]], [value])

    def get(self):
        return list(self.f.getReal(self.outs) if self.v == 2 else self.f.getFloat64(self.outs))

    def step(self, h=None):
        h = dt if h is None else h
        self.f.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h

    def save(self):
        return self.f.getFMUstate() if self.v == 2 else self.f.getFMUState()

    def restore(self, s, t):
        (self.f.setFMUstate if self.v == 2 else self.f.setFMUState)(s)
        self.t = t

    def serialize(self, s):
        return self.f.serializeFMUstate(s) if self.v == 2 else self.f.serializeFMUState(s)

    def deserialize(self, b):
        if self.v == 2:
            return self.f.deSerializeFMUstate(b)
        s = fmi3FMUState()
        self.f.deserializeFMUState(b, s)
        return s

    def close(self):
        self.f.terminate()
        self.f.freeInstance()


def schedule(k):
    """The road height at internal step k: the step at step_at."""
    return height if k * dt >= step_at - 1e-9 else 0.0


def drive(m, n, force=0.0, k0=0):
    """n steps of the step road (and a held actuator force); the outputs after each."""
    rows = []
    m.set("in.actuator_force_n", force)
    for k in range(k0, k0 + n):
        m.set("in.road_z_m", schedule(k))
        m.step()
        rows.append(m.get())
    return rows


n = int(round(0.5 / dt))
for version, path in ((2, fmu2), (3, fmu3)):
    key = f"fmi{version}"
    unzipped = extract(path)
    md = read_model_description(unzipped)
    messages = []
    # Two instances in one process, stepped alternately, against each run alone.
    alone_a = drive(Master(version, unzipped, md, "a", messages), n)
    alone_b = drive(Master(version, unzipped, md, "b", messages), n, force=150.0)
    a = Master(version, unzipped, md, "a2", messages)
    b = Master(version, unzipped, md, "b2", messages)
    a.set("in.actuator_force_n", 0.0)
    b.set("in.actuator_force_n", 150.0)
    worst = 0.0
    for k in range(n):
        for m, alone in ((a, alone_a), (b, alone_b)):
            m.set("in.road_z_m", schedule(k))
            m.step()
            worst = max(worst, max(abs(x - y) for x, y in zip(m.get(), alone[k])))
    differ = max(abs(x - y) for x, y in zip(alone_a[-1], alone_b[-1]))
    out[f"{key}_two_instances"] = {"worst": worst, "a_vs_b": differ}
    # A state got at 0.25 s, set back, and the steps after it again; and the same state
    # serialised and deserialised.
    m = Master(version, unzipped, md, "s", messages)
    k0 = int(round(0.25 / dt))
    drive(m, k0)
    t0 = m.t
    s = m.save()
    first = drive(m, 150, k0=k0)
    m.restore(s, t0)
    again = drive(m, 150, k0=k0)
    b = m.serialize(s)
    s2 = m.deserialize(b)
    m.restore(s2, t0)
    replayed = drive(m, 150, k0=k0)
    out[f"{key}_state"] = {
        "set_back": max(max(abs(x - y) for x, y in zip(r1, r2)) for r1, r2 in zip(first, again)),
        "serialised": max(max(abs(x - y) for x, y in zip(r1, r2)) for r1, r2 in zip(first, replayed)),
        "bytes": len(b),
        "steps": len(first),
    }
    # A NaN input: an error status and the message through the logger; the run goes on.
    messages.clear()
    status = None
    try:
        m.set("in.road_z_m", float("nan"))
    except FMICallException as e:
        status = e.status
    nan_messages = [t for s_, t in messages if s_ == 3]
    m.step()
    out[f"{key}_nan"] = {"status": status, "messages": nan_messages, "steps_on": True}
    # A divergence (a force no corner carries): an error status with the time and the cause.
    messages.clear()
    status = None
    m.set("in.actuator_force_n", 5e7)
    try:
        for _ in range(400):
            m.step()
    except FMICallException as e:
        status = e.status
    out[f"{key}_diverged"] = {"status": status, "messages": [t for s_, t in messages if s_ == 3]}
    for inst in (a, b, m):
        try:
            inst.close()
        except Exception:
            pass

print(json.dumps(out, default=float))
