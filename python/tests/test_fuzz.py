"""The Python API under calls drawn from its vocabulary (``fuzz_api.py``): no panic, hang,
crash or unexplained success."""

import queue
import subprocess
import sys
import threading
import time
from pathlib import Path

#: Cases: more than the 360 mutants of the URDF and scene fuzzing (tests/guards.rs).
CASES = 400
#: The longest one call may take, s (the slowest measured 1–2 s: a car built and stepped).
LIMIT_S = 30.0
#: What a call may raise: a clear refusal, a divergence, Python's own for a wrong type or an
#: integer no count can hold, or Gymnasium's own checks (its seeding refuses a seed that is
#: not an int ≥ 0).
ALLOWED = ("WishboneError", "DivergedError", "TypeError", "ValueError", "KeyError", "OverflowError", "gymnasium.Error")


def test_calls_drawn_from_the_python_vocabulary_end_clearly(root, tmp_path):
    """400 calls (batch functions, ``Simulation`` built and stepped, environments made, reset
    and stepped, single and vectorised) with arguments drawn from the API's vocabulary: each
    ends within 30 s, by returning what it should (finite physics, observations inside their
    space) or by raising a clear error (``WishboneError`` in one line, ``DivergedError``, or
    Python's ``TypeError``/``ValueError``/``KeyError``/``OverflowError``); the process
    neither crashes nor stops early. The repros of issue 36 (``run(10**9)``,
    ``make_vec(num_envs=10**9)``) are among the drawn calls' kinds and now end at once."""
    child = subprocess.Popen(
        [sys.executable, str(Path(__file__).with_name("fuzz_api.py")), str(root), "36", str(CASES), str(tmp_path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    lines: "queue.Queue[str | None]" = queue.Queue()

    def read():
        for line in child.stdout:
            lines.put(line.rstrip("\n"))
        lines.put(None)

    threading.Thread(target=read, daemon=True).start()
    started, ended, outcomes, log = {}, {}, [], []
    done = False
    try:
        while True:
            try:
                line = lines.get(timeout=LIMIT_S)
            except queue.Empty:
                running = [started[i] for i in started if i not in ended]
                raise AssertionError(f"no progress for {LIMIT_S} s: hung in {running[-1] if running else '?'}")
            if line is None:
                break
            log.append(line)
            if line.startswith("START "):
                i, desc = line[6:].split(" ", 1)
                started[int(i)] = desc
            elif line.startswith("END "):
                i, secs, outcome = line[4:].split(" ", 2)
                ended[int(i)] = float(secs)
                outcomes.append((started[int(i)], float(secs), outcome))
            elif line == "DONE":
                done = True
    finally:
        if child.poll() is None:
            child.kill()
        child.wait()
    unfinished = [started[i] for i in started if i not in ended]
    assert child.returncode == 0 and done, (
        f"the process ended with {child.returncode} in {unfinished[-1] if unfinished else '?'}:\n" + "\n".join(log[-20:])
    )
    assert len(outcomes) == CASES
    for desc, secs, outcome in outcomes:
        assert secs < LIMIT_S, f"{desc}: {secs} s"
        assert not outcome.startswith("bad"), f"{desc}: {outcome}"
        if outcome != "ok":
            kind = outcome[len("raised "):].split(":", 1)[0]
            assert kind in ALLOWED, f"{desc}: {outcome}"
    ok = sum(o == "ok" for _, _, o in outcomes)
    refused = sum(o.startswith("raised WishboneError") for _, _, o in outcomes)
    # The vocabulary reaches both sides: runs that go through and inputs refused.
    assert ok >= 40 and refused >= 40, (ok, refused)
    slowest = max(outcomes, key=lambda o: o[1])
    print(f"{CASES} calls: {ok} ok, {refused} refused by WishboneError; slowest {slowest[1]:.2f} s ({slowest[0][:120]})")
