"""Does a CalculiX *RIGID BODY clamp a shell edge? A flat cantilever strip against beam theory.

The strip (S8R, isotropic, nu = 0 so that a strip is a beam) carries 1 N along z spread over its
free end and is held at x = 0 in four ways: every shell dof fixed (*BOUNDARY 1-6), a rigid body
of the edge nodes (NSET) and a rigid body of the first column of elements (ELSET), each rigid
body's reference and rotation nodes fixed, and by the mirror's hinge bracket: a stiff B32R beam
through the edge nodes, held at one end node. Beam theory with transverse shear gives the mean tip
deflection ``P L^3 / (3 E I) + P L / (k G A)``, ``k = 5/6``; the element-column rigid body
would clamp at ``x = dx`` (the column width) if it held the fibres there, so its reference is
a beam ``L - dx`` long; the edge-node rigid body holds positions only, a hinge (a mechanism).

    python benchmarks/calculix/strip_check.py [--work DIR]
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from ccx_mirror import BRACKET_SIDE, BRACKET_STIFFNESS, lines, number_nodes, s8_elements  # noqa: E402
from run_ccx import parse_displacements, run_ccx  # noqa: E402

LENGTH, WIDTH, THICKNESS = 0.2, 0.02, 2e-3     # [m]
YOUNG = 70e9                                  # [Pa], nu = 0
N_X, N_Y = 20, 2                              # elements along and across


def beam_deflection(length: float) -> float:
    """Mean tip deflection [m] of a cantilever under 1 N: bending plus transverse shear."""
    inertia = WIDTH * THICKNESS ** 3 / 12.0
    shear = 5.0 / 6.0 * 0.5 * YOUNG * WIDTH * THICKNESS
    return length ** 3 / (3.0 * YOUNG * inertia) + length / shear


def bracket_beam(nodes, first_element: int) -> list[str]:
    """The mirror's hinge bracket (:func:`ccx_mirror.bracket_cards`) along ``nodes``."""
    out = ["*ELEMENT, TYPE=B32R, ELSET=BRACKET"]
    out += [f"{first_element + i // 2}, {nodes[i]}, {nodes[i + 1]}, {nodes[i + 2]}" for i in range(0, len(nodes) - 2, 2)]
    return out + ["*MATERIAL, NAME=BRACKET", "*ELASTIC", f"{BRACKET_STIFFNESS:.13g}, 0", "*DENSITY", "1e-06",
                  "*BEAM SECTION, ELSET=BRACKET, MATERIAL=BRACKET, SECTION=RECT",
                  f"{BRACKET_SIDE:.13g}, {BRACKET_SIDE:.13g}", "0, 0, 1"]


def strip_deck(clamp: str) -> tuple[str, np.ndarray, np.ndarray]:
    """Deck text, the tip node ids and their load fractions."""
    x = np.linspace(0.0, LENGTH, 2 * N_X + 1)
    y = np.linspace(0.0, WIDTH, 2 * N_Y + 1)
    ids = number_nodes((len(x), len(y)), 1)
    # s8_elements runs v (here x) before u (here y) for an upward normal: transpose the grid
    elements = s8_elements(ids.T, periodic=False)
    out = ["*HEADING", f"strip, clamp {clamp}", "*NODE"]
    out += [f"{ids[i, j]}, {x[i]:.13g}, {y[j]:.13g}, 0" for i in range(len(x)) for j in range(len(y)) if ids[i, j]]
    out += ["*ELEMENT, TYPE=S8R, ELSET=EALL"] + [f"{e + 1}, " + ", ".join(map(str, c)) for e, c in enumerate(elements)]
    root = ids[0][ids[0] > 0]
    ref, rot = int(ids.max()) + 1, int(ids.max()) + 2
    out += ["*NSET, NSET=ROOT"] + lines(root)
    first_column = [e + 1 for e, c in enumerate(elements) if set(c) & set(root.tolist())]
    out += ["*ELSET, ELSET=FIRST"] + lines(first_column)
    if clamp == "boundary":
        out += ["*BOUNDARY", "ROOT, 1, 6"]
    elif clamp == "bracket":
        out += bracket_beam(root, len(elements) + 1) + ["*BOUNDARY", f"{root[0]}, 1, 6"]
    else:
        target = "ELSET=FIRST" if clamp == "rigid-elements" else "NSET=ROOT"
        out += ["*NODE", f"{ref}, 0, 0, 0", f"{rot}, 0, 0, 0",
                f"*RIGID BODY, {target}, REF NODE={ref}, ROT NODE={rot}", "*BOUNDARY", f"{ref}, 1, 3", f"{rot}, 1, 3"]
    tip = ids[-1][ids[-1] > 0]
    share = np.zeros(len(tip))
    for e in range(N_Y):                     # consistent end load of a quadratic edge: 1/6, 4/6, 1/6
        share[2 * e: 2 * e + 3] += np.array([1.0, 4.0, 1.0]) / (6.0 * N_Y)
    out += ["*MATERIAL, NAME=ISO", "*ELASTIC", f"{YOUNG:.13g}, 0", "*SHELL SECTION, ELSET=EALL, MATERIAL=ISO",
            f"{THICKNESS:.13g}", "*NSET, NSET=TIP"] + lines(tip)
    out += ["*STEP", "*STATIC", "*CLOAD"] + [f"{n}, 3, {f:.13g}" for n, f in zip(tip, share)]
    out += ["*NODE PRINT, NSET=TIP", "U", "*END STEP"]
    return "\n".join(out) + "\n", tip, share


def run_strip(work: pathlib.Path, clamp: str) -> float:
    """Mean tip deflection [m] (load-weighted) computed by ccx."""
    text, tip, share = strip_deck(clamp)
    dat = run_ccx(work, f"strip_{clamp}", text)
    u = parse_displacements(dat)[0]
    return float(sum(f * u[int(n)][2] for n, f in zip(tip, share)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--work", default="/tmp/ccx-strip")
    a = ap.parse_args(argv)
    work = pathlib.Path(a.work)
    dx = LENGTH / N_X
    refs = {"boundary": beam_deflection(LENGTH), "rigid-nodes": beam_deflection(LENGTH),
            "rigid-elements": beam_deflection(LENGTH - dx),
            "bracket": beam_deflection(LENGTH)}
    rows = {}
    for clamp, ref in refs.items():
        w = run_strip(work, clamp)
        rows[clamp] = dict(tip_mm=w * 1e3, beam_mm=ref * 1e3, ratio=w / ref)
        print(f"{clamp:15s} tip {w * 1e3:10.5f} mm, beam theory {ref * 1e3:10.5f} mm, ratio {w / ref:.5f}")
    print(json.dumps(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
