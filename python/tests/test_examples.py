"""The examples run, and do what they say: the LQR designed on the equivalent 2-DOF rides
better than passive on the multibody corner; random search improves on passive."""

import re
import subprocess
import sys


def _run(root, *args):
    p = subprocess.run([sys.executable, *map(str, args)], cwd=root, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_lqr_on_the_multibody_corner_beats_passive(root):
    out = _run(root, root / "python/examples/lqr_corner.py")
    rms = {m.group(1): float(m.group(2)) for m in re.finditer(r"^(passive|skyhook|lqr)\s+([0-9.]+)", out, re.M)}
    assert set(rms) == {"passive", "skyhook", "lqr"}, out
    assert rms["lqr"] < 0.95 * rms["passive"], out


def test_random_search_improves_on_passive(root):
    out = _run(root, root / "python/examples/random_search_corner.py", "--iterations", "6", "--episode-s", "0.5")
    m = re.search(r"passive (-?[0-9.]+), trained linear policy (-?[0-9.]+)", out)
    assert m, out
    assert float(m.group(2)) > float(m.group(1)), out


def test_the_readme_snippet_runs(root, monkeypatch):
    text = (root / "README.md").read_text()
    block = text.split("```python\n", 1)[1].split("```", 1)[0]
    monkeypatch.chdir(root)
    scope = {}
    exec(compile(block, "README.md", "exec"), scope)
    sim, df = scope["sim"], scope["df"]
    assert abs(sim.time - sim.duration) < 1e-9 and len(df) > 0
    # The Python skyhook acted: the actuator carried force over the bump.
    assert abs(sim.forces[0]) > 0 or sim["actuator_force_n"] != 0
