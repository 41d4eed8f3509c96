"""The README's library example runs as written and prints what it says."""
import re
from pathlib import Path

import numpy as np


def _blocks():
    text = (Path(__file__).parents[1] / "README.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, re.S)


def _block(marker):
    """The README's python block that contains ``marker``."""
    return next(b for b in _blocks() if marker in b)


def test_readme_run_example_runs(capsys, tmp_path, monkeypatch):
    """The one-call example: petalsim.run("servo", t_end=0.2) and a plot of one variable."""
    monkeypatch.chdir(tmp_path)
    exec(compile(_block('ps.run("servo", t_end=0.2)'), "README.md", "exec"), {})
    status, angle = capsys.readouterr().out.split()[:2]
    assert status == "completed" and 0.0 < float(angle) < 0.01       # A1 just started to open
    assert (tmp_path / "q0.png").read_bytes()[:4] == b"\x89PNG"


def test_readme_python_example_runs(capsys):
    code = _block("ps.ShellModel(mesh, iso)")
    exec(compile(code, "README.md", "exec"), {})
    first = capsys.readouterr().out.splitlines()[0]
    tip = np.array(first.strip("[] ").split(), dtype=float)
    # Mattiasson's elastica for P L^2 / EI = 4: u/L = -0.32894, w/L = 0.66996
    np.testing.assert_allclose(tip, [-3.2894, 0.0, 6.6996], atol=2e-3)
