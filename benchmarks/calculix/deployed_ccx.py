"""CalculiX reference for the deployed, center-fixed F-DST mirror with locked hinges.

Writes the decks of :mod:`ccx_mirror` for nested mesh levels, runs ``ccx`` on each, and prints
and saves (``benchmarks/results/calculix_deployed.json``) per level: the lowest natural
frequencies and the z deflection per newton at Q0 and JQ0 under a point load and under the
load spread over a 5 mm disk; with three levels, the observed order and the Richardson
estimate. ``--shear-factor 100`` raises G13 and G23 100-fold (isolates transverse shear).

    python benchmarks/calculix/deployed_ccx.py [--levels 1 2 3] [--shear-factor 1 100]
        [--element S8R|S8] [--per-ply] [--frames tangent|global] [--no-thickness-poisson]
        [--work DIR] [--reuse] [--append] [--json FILE]
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys


HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from ccx_mirror import MeshLevel, MirrorSpec, mirror_deck  # noqa: E402
from run_ccx import ccx_seconds, parse_displacements, parse_frequencies, run_ccx  # noqa: E402
from petalsim.fdst.convergence import richardson  # noqa: E402

QUANTITIES = ("Q0 point", "Q0 patch", "JQ0 point", "JQ0 patch")


def solve_level(work: pathlib.Path, spec: MirrorSpec, level: int, element: str, per_ply: bool,
                n_modes: int, tag: str, frames: str = "tangent", reuse: bool = False) -> dict:
    """One mesh level through ccx: frequencies [Hz], deflections [m/N], sizes and ccx's run time."""
    lv = MeshLevel(level)
    deck, parts, cases = mirror_deck(spec, lv, element, n_modes, merge_plies=not per_ply, frames=frames)
    dat = run_ccx(work, f"{tag}_L{level}", deck, reuse=reuse)
    wall = ccx_seconds(work, f"{tag}_L{level}")
    steps = parse_displacements(dat)
    deflection = {c.name: sum(f * steps[i][n][2] for n, f in c.forces.items()) for i, c in enumerate(cases)}
    return dict(level=level, elements=int(sum(len(p.elements) for p in parts)),
                nodes=int(len({int(n) for p in parts for n in p.elements.ravel()})),
                ccx_s=wall, frequency_hz=parse_frequencies(dat)[:n_modes],
                deflection_m_per_n=deflection)


def convergence(rows: list[dict]) -> dict:
    """Observed order and Richardson estimate from the first three levels (h, h/2, h/4)."""
    if len(rows) < 3:
        return {}
    out = {}
    for i in range(len(rows[0]["frequency_hz"])):
        p, est = richardson(*(r["frequency_hz"][i] for r in rows[:3]))
        out[f"f{i + 1}"] = dict(order=p, estimate_hz=est)
    for q in QUANTITIES:
        p, est = richardson(*(r["deflection_m_per_n"][q] for r in rows[:3]))
        out[q] = dict(order=p, estimate_m_per_n=est)
    return out


def print_table(label: str, rows: list[dict], conv: dict) -> None:
    print(f"\n{label}")
    head = "quantity     " + "".join(f"  L{r['level']} ({r['elements']} el.)" for r in rows)
    print(head + ("   order   estimate" if conv else ""))
    names = [f"f{i + 1} [Hz]" for i in range(len(rows[0]["frequency_hz"]))] + [f"{q} [mm/N]" for q in QUANTITIES]
    for j, name in enumerate(names):
        if j < len(rows[0]["frequency_hz"]):
            vals, key, scale = [r["frequency_hz"][j] for r in rows], f"f{j + 1}", 1.0
        else:
            q = QUANTITIES[j - len(rows[0]["frequency_hz"])]
            vals, key, scale = [r["deflection_m_per_n"][q] for r in rows], q, 1e3
        line = f"{name:16s}" + "".join(f"{v * scale:16.6g}" for v in vals)
        if conv:
            c = conv[key]
            est = c.get("estimate_hz", c.get("estimate_m_per_n"))
            line += f"   {c['order']:5.2f}  {est * scale:10.6g}"
        print(line)
    print("ccx time [s]    " + "".join(f"{r['ccx_s'] or float('nan'):16.1f}" for r in rows))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--shear-factor", type=float, nargs="+", default=[1.0, 100.0])
    ap.add_argument("--element", choices=("S8R", "S8"), default="S8R")
    ap.add_argument("--per-ply", action="store_true", help="one composite layer per ply (else one per run of equal angles)")
    ap.add_argument("--no-thickness-poisson", action="store_true", help="nu13 = nu23 = 0 (see MirrorSpec.from_scenario)")
    ap.add_argument("--frames", choices=("tangent", "global"), default="tangent",
                    help="ply axes: per-element tangent frames, or a cylindrical system (petals) and the global axes (center)")
    ap.add_argument("--modes", type=int, default=8)
    ap.add_argument("--reuse", action="store_true", help="read completed runs of the same decks in --work")
    ap.add_argument("--append", action="store_true", help="add these cases to the --json file's (same settings)")
    ap.add_argument("--work", default="/tmp/ccx-deployed")
    ap.add_argument("--json", default=str(HERE.parent / "results" / "calculix_deployed.json"))
    a = ap.parse_args(argv)
    results = dict(element=a.element, layers="per ply" if a.per_ply else "merged",
                   thickness_poisson=not a.no_thickness_poisson, frames=a.frames, cases=[])
    for factor in a.shear_factor:
        spec = MirrorSpec.from_scenario(shear_factor=factor, thickness_poisson=not a.no_thickness_poisson)
        tag = (f"{a.element}_G{factor:g}{'_plies' if a.per_ply else ''}{'_nu0' if a.no_thickness_poisson else ''}"
               f"{'_global' if a.frames == 'global' else ''}")
        rows = []
        for level in a.levels:
            rows.append(solve_level(pathlib.Path(a.work), spec, level, a.element, a.per_ply, a.modes, tag,
                                    a.frames, a.reuse))
            print(f"{tag} level {level}: ccx {rows[-1]['ccx_s']} s", flush=True)
        conv = convergence(rows)
        print_table(f"{a.element}, G13 and G23 x {factor:g}", rows, conv)
        results["cases"].append(dict(shear_factor=factor, levels=rows, convergence=conv))
    if a.append and pathlib.Path(a.json).exists():
        earlier = json.loads(pathlib.Path(a.json).read_text())
        factors = {c["shear_factor"] for c in results["cases"]}
        results["cases"] = [c for c in earlier["cases"] if c["shear_factor"] not in factors] + results["cases"]
    pathlib.Path(a.json).write_text(json.dumps(results, indent=1) + "\n")
    print(f"\nwrote {a.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
