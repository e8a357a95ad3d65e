"""examples/python/quickstart.py runs and shows what its comments promise."""

import os
import subprocess
import sys

from conftest import SOURCE_DIR


def test_quickstart_runs():
    script = SOURCE_DIR / "examples" / "python" / "quickstart.py"
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=dict(os.environ))
    assert r.returncode == 0, r.stderr
    out = r.stdout
    assert "answer.md:9:41: error[E0101]: unknown name `copter_angvel`" in out
    assert "rewards: shape (4096,)" in out
    assert "spin_penalty = 0.2 * np.sum(np.abs(copter_angvels))" in out
    assert "episodes ended 0" in out  # the hover controller keeps every copter up
