"""Running ``ccx`` on a deck and reading its ``.dat`` file."""
from __future__ import annotations

import os
import pathlib
import re
import shutil
import subprocess

FLOAT = r"[-+]?\d*\.\d+(?:[eE][-+]?\d+)?"


def finished(work: pathlib.Path, job: str, deck: str) -> bool:
    """Whether ``work/job`` holds a completed run of exactly ``deck`` (ccx ends a complete
    ``.frd`` file with the line 9999)."""
    inp, frd = work / f"{job}.inp", work / f"{job}.frd"
    if not (inp.exists() and frd.exists() and inp.read_text() == deck):
        return False
    tail = frd.read_bytes()[-64:].decode(errors="replace").split()
    return bool(tail) and tail[-1] == "9999"


def run_ccx(work: pathlib.Path, job: str, deck: str, threads: int = 1, reuse: bool = False) -> str:
    """Writes ``work/job.inp``, runs ``ccx -i job`` there and returns the ``.dat`` text (with
    ``reuse``, a completed run of the same deck is read instead); ``RuntimeError`` with the
    log's last lines if ccx fails."""
    if reuse and finished(work, job, deck):
        return (work / f"{job}.dat").read_text()
    exe = shutil.which("ccx")
    if exe is None:
        raise RuntimeError("ccx not found: apt-get install calculix-ccx")
    work.mkdir(parents=True, exist_ok=True)
    (work / f"{job}.inp").write_text(deck)
    env = dict(os.environ, OMP_NUM_THREADS=str(threads), CCX_NPROC_STIFFNESS=str(threads),
               CCX_NPROC_EQUATION_SOLVER=str(threads))
    res = subprocess.run([exe, "-i", job], cwd=work, env=env, capture_output=True, text=True)
    (work / f"{job}.log").write_text(res.stdout + res.stderr)
    if res.returncode != 0 or "*ERROR" in res.stdout:
        tail = "\n".join((res.stdout + res.stderr).strip().splitlines()[-5:])
        raise RuntimeError(f"ccx failed on {work / job}.inp (rc {res.returncode}):\n{tail}")
    return (work / f"{job}.dat").read_text()


def parse_frequencies(dat: str) -> list[float]:
    """Natural frequencies [Hz] of the .dat file's eigenvalue table."""
    block = dat.split("E I G E N V A L U E   O U T P U T")[1].split("P A R T I C I P A T I O N")[0]
    rows = re.findall(rf"^\s+\d+\s+({FLOAT})\s+({FLOAT})\s+({FLOAT})\s+{FLOAT}\s*$", block, re.M)
    return [float(r[2]) for r in rows]


def parse_displacements(dat: str) -> list[dict[int, tuple[float, float, float]]]:
    """Per static step, node id -> displacement [m] of the .dat file's *NODE PRINT blocks."""
    out = []
    for block in dat.split("displacements (vx,vy,vz)")[1:]:
        rows = re.findall(rf"^\s+(\d+)\s+({FLOAT})\s+({FLOAT})\s+({FLOAT})\s*$", block.split("\n\n\n")[0], re.M)
        out.append({int(n): (float(x), float(y), float(z)) for n, x, y, z in rows})
    return out


def ccx_seconds(work: pathlib.Path, job: str) -> float | None:
    """The run's own "Total CalculiX Time" [s] from its log (None if not recorded)."""
    log = work / f"{job}.log"
    found = re.findall(rf"Total CalculiX Time:\s*({FLOAT})", log.read_text()) if log.exists() else []
    return float(found[-1]) if found else None
