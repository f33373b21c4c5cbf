"""The README's Python example runs as written (a copy of its code block, run from a folder
holding sample_data/), and makes its plot."""

import os
import re
import subprocess
import sys

from conftest import ROOT


def test_readme_python_example_runs(tmp_path):
    text = (ROOT / "README.md").read_text()
    m = re.search(r"<!-- python-example -->\s*```python\n(.*?)```", text, re.S)
    assert m, "README.md has no python-example block"
    (tmp_path / "example.py").write_text(m.group(1))
    os.symlink(ROOT / "sample_data", tmp_path / "sample_data")
    env = dict(os.environ, MPLBACKEND="Agg")
    r = subprocess.run([sys.executable, "example.py"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert (tmp_path / "out" / "python" / "activation.png").stat().st_size > 10000
    assert "total activation" in r.stdout
