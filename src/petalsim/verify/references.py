"""Published reference values for verifying petalsim's shell elements and solvers (data tables with their provenance).

Every entry carries a ``source`` string citing the publication it comes from and, where the
numbers were read from a secondary transcription rather than from the paper itself, a
``provenance`` string saying so.  Nothing here is computed by petalsim; the closed-form helpers
at the bottom only evaluate textbook formulas.

Contents
--------
* :data:`SZE_CANTILEVER_END_SHEAR`, :data:`SZE_SLIT_ANNULAR_PLATE`,
  :data:`SZE_PINCHED_CYLINDER` -- geometrically nonlinear benchmarks of Sze, Liu & Lo (2004),
  with their load-deflection tables.
* :data:`MACNEAL_HARDER_HEMISPHERE` -- linear pinched hemisphere with an 18 deg hole.
* :data:`TIMOSHENKO_SS_SQUARE_PLATE`, :data:`ROARK_SS_RECTANGULAR_PLATE` -- deflection
  coefficients of simply supported isotropic plates.
* :data:`ZENKOUR_CROSS_PLY_0_90_0` -- 3-D elasticity centre deflections of a simply supported
  [0/90/0] plate (thin-plate limit = CLPT).
* :data:`LEISSA_SS_PLATE_FREQUENCIES`, :data:`BARTON_CANTILEVER_SQUARE_PLATE`,
  :data:`BARTON_FREE_SQUARE_PLATE` -- plate natural-frequency parameters.

Units are those of the publications (consistent but unnamed for the shell benchmarks, which are
dimension-free problems; SI for the closed-form helpers).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

import numpy as np

__all__ = [
    "LoadDeflectionTable",
    "ShellBenchmark",
    "LinearShellReference",
    "SZE_2004",
    "SZE_CANTILEVER_END_SHEAR",
    "SZE_SLIT_ANNULAR_PLATE",
    "SZE_PINCHED_CYLINDER",
    "MACNEAL_HARDER_HEMISPHERE",
    "TIMOSHENKO_SS_SQUARE_PLATE",
    "ROARK_SS_RECTANGULAR_PLATE",
    "ZENKOUR_CROSS_PLY_0_90_0",
    "LEISSA_SS_PLATE_FREQUENCIES",
    "BARTON_CANTILEVER_SQUARE_PLATE",
    "BARTON_FREE_SQUARE_PLATE",
    "ss_square_plate_uniform_center_deflection",
    "ss_square_plate_point_center_deflection",
    "ss_plate_frequency",
    "cantilever_square_plate_frequency",
]


def _frozen(d: Mapping) -> Mapping:
    return MappingProxyType(dict(d))


# ====================================================================== containers
@dataclass(frozen=True)
class LoadDeflectionTable:
    """A load-deflection table: ``columns[0]`` is the load fraction ``P/Pmax``.

    ``rows`` holds the published numbers verbatim (the ``(0, 0, ...)`` origin row included for
    convenience of interpolation; it is not a published value).
    """

    columns: tuple[str, ...]
    rows: tuple[tuple[float, ...], ...]

    def __post_init__(self) -> None:
        if any(len(r) != len(self.columns) for r in self.rows):
            raise ValueError("LoadDeflectionTable: every row needs one value per column")

    def as_array(self) -> np.ndarray:
        """The table as an ``(n_rows, n_columns)`` float array."""
        return np.array(self.rows, dtype=float)

    def column(self, name: str) -> np.ndarray:
        """One column by name, e.g. ``table.column("W_tip")``."""
        try:
            j = self.columns.index(name)
        except ValueError:
            raise KeyError(f"no column {name!r}; columns are {self.columns}") from None
        return self.as_array()[:, j]

    @property
    def load_fraction(self) -> np.ndarray:
        return self.column(self.columns[0])

    def interpolate(self, name: str, load_fraction) -> np.ndarray | float:
        """Piecewise-linear interpolation of column ``name`` at ``load_fraction`` in [0, 1]."""
        lf = np.asarray(load_fraction, dtype=float)
        if np.any(lf < 0.0) or np.any(lf > 1.0):
            raise ValueError(f"load_fraction must lie in [0, 1], got {load_fraction!r}")
        out = np.interp(lf, self.load_fraction, self.column(name))
        return float(out) if out.shape == () else out


@dataclass(frozen=True)
class ShellBenchmark:
    """One geometrically nonlinear shell benchmark with its published reference curve."""

    key: str
    title: str
    source: str
    geometry: Mapping[str, float]
    material: Mapping[str, float]
    load: Mapping[str, float]
    boundary_conditions: str
    loading: str
    reported: str
    mesh: str
    table: LoadDeflectionTable
    provenance: str
    notes: str = ""


@dataclass(frozen=True)
class LinearShellReference:
    """A linear benchmark with a single reference displacement (and its common variants)."""

    key: str
    title: str
    source: str
    geometry: Mapping[str, float]
    material: Mapping[str, float]
    load: Mapping[str, float]
    boundary_conditions: str
    loading: str
    reported: str
    value: float
    alternatives: Mapping[str, float] = field(default_factory=lambda: _frozen({}))
    provenance: str = ""
    notes: str = ""


# ====================================================================== Sze, Liu & Lo (2004)
SZE_2004 = ("K.Y. Sze, X.H. Liu, S.H. Lo (2004), 'Popular benchmark problems for geometric "
            "nonlinear analysis of shells', Finite Elements in Analysis and Design 40(11): "
            "1551-1569, doi:10.1016/j.finel.2003.11.001")

_SZE_PROVENANCE = (
    "The paper itself could not be read here (only its first page is in the search corpus). "
    "Numbers were taken from the transcription of the paper's table in the MBDyn test suite "
    "(zanoni-mbdyn/MBDyn, tests/plates/sze2004/{dir}/{file}, P. Masarati)")

SZE_CANTILEVER_END_SHEAR = ShellBenchmark(
    key="sze2004_3.1_cantilever_end_shear",
    title="Cantilever (strip) subjected to end shear force",
    source=f"{SZE_2004}, section 3.1, tabulated reference solution (ABAQUS S4R, 16x1 mesh)",
    geometry=_frozen({"L": 10.0, "b": 1.0, "h": 0.1}),
    material=_frozen({"E": 1.2e6, "nu": 0.0}),
    load=_frozen({"P0": 1.0, "Pmax": 4.0}),          # P0 = EI/L^2 = 1, Pmax = 4 P0
    boundary_conditions="Flat strip 0 <= x <= L, 0 <= y <= b in the z = 0 plane; edge x = 0 "
                        "fully clamped (all displacements and rotations), other edges free.",
    loading="Transverse dead force P in +z (normal to the undeformed strip) at the free end "
            "x = L, distributed uniformly along that edge (total P); 0 <= P <= Pmax = 4.",
    reported="Tip displacements of the free end: -U_tip = axial shortening (U_tip, along x, is "
             "negative; the table lists its magnitude) and W_tip = transverse deflection along "
             "+z (positive in the load direction).",
    mesh="16x1 ABAQUS S4R elements (the MBDyn transcription notes the 8x1 mesh is very "
         "similar).",
    table=LoadDeflectionTable(
        columns=("P/Pmax", "-U_tip", "W_tip"),
        rows=(
            (0.00, 0.000, 0.000),
            (0.05, 0.026, 0.663), (0.10, 0.103, 1.309), (0.15, 0.224, 1.922),
            (0.20, 0.381, 2.493), (0.25, 0.563, 3.015), (0.30, 0.763, 3.488),
            (0.35, 0.971, 3.912), (0.40, 1.184, 4.292), (0.45, 1.396, 4.631),
            (0.50, 1.604, 4.933), (0.55, 1.807, 5.202), (0.60, 2.002, 5.444),
            (0.65, 2.190, 5.660), (0.70, 2.370, 5.855), (0.75, 2.541, 6.031),
            (0.80, 2.705, 6.190), (0.85, 2.861, 6.335), (0.90, 3.010, 6.467),
            (0.95, 3.151, 6.588), (1.00, 3.286, 6.698),
        )),
    provenance=_SZE_PROVENANCE.format(dir="sze31", file="sze31_ref.dat") + ". Cross-checked: "
               "identical in all 20 rows to an independent transcription in a MATLAB/jive "
               "shell script, and in the rows P/Pmax = 0.1, 0.2, ..., 1.0 to the Project "
               "Chrono FEA shell demo.",
    notes="Pmax L^2 / EI = 4 with EI = E b h^3 / 12 = 100.",
)

SZE_SLIT_ANNULAR_PLATE = ShellBenchmark(
    key="sze2004_3.3_slit_annular_plate",
    title="Slit annular plate subjected to lifting line force",
    source=f"{SZE_2004}, section 3.3, tabulated reference solution (ABAQUS S4R, 10x80 mesh)",
    geometry=_frozen({"R_i": 6.0, "R_o": 10.0, "h": 0.03}),
    material=_frozen({"E": 21e6, "nu": 0.0}),
    load=_frozen({"q_max": 0.8, "Pmax_total": 3.2}),   # line force per unit length x (Ro - Ri)
    boundary_conditions="Flat annulus R_i <= r <= R_o in the z = 0 plane, cut along the radial "
                        "line theta = 0.  One edge of the slit (theta = 2 pi, i.e. one side of "
                        "the cut) is fully clamped; all other edges are free.",
    loading="Transverse dead line force q per unit length in +z (normal to the undeformed "
            "plate), uniform along the other (free) edge of the slit (theta = 0), "
            "0 <= q <= q_max = 0.8, total 3.2 at full load.",
    reported="Transverse displacements (along +z, positive in the load direction) of the two "
             "corners of the loaded slit edge: W_A at the inner radius (r = R_i = 6) and W_B at "
             "the outer radius (r = R_o = 10).",
    mesh="10x80 ABAQUS S4R elements (10 radial x 80 circumferential); the MBDyn transcription "
         "notes that a 6x30 mesh gives quite similar results.",
    table=LoadDeflectionTable(
        columns=("P/Pmax", "W_A", "W_B"),
        rows=(
            (0.000, 0.000, 0.000),
            (0.025, 1.305, 1.789), (0.050, 2.455, 3.370), (0.075, 3.435, 4.720),
            (0.100, 4.277, 5.876), (0.125, 5.007, 6.872), (0.150, 5.649, 7.736),
            (0.200, 6.725, 9.160), (0.250, 7.602, 10.288), (0.300, 8.340, 11.213),
            (0.350, 8.974, 11.992), (0.400, 9.529, 12.661), (0.450, 10.023, 13.247),
            (0.500, 10.468, 13.768), (0.550, 10.876, 14.240), (0.600, 11.257, 14.674),
            (0.650, 11.620, 15.081), (0.700, 11.970, 15.469), (0.750, 12.310, 15.842),
            (0.800, 12.642, 16.202), (0.850, 12.966, 16.550), (0.900, 13.282, 16.886),
            (0.950, 13.590, 17.212), (1.000, 13.891, 17.528),
        )),
    provenance=_SZE_PROVENANCE.format(dir="sze33", file="sze33_ref.dat") + ". Cross-checked: "
               "identical to the Project Chrono FEA shell demo at P/Pmax = 0.025, 0.1, 0.2, "
               "..., 1.0 (11 rows, A = inner and B = outer corner there too).",
)

SZE_PINCHED_CYLINDER = ShellBenchmark(
    key="sze2004_3.6_pinched_cylinder_diaphragms",
    title="Pinched cylindrical shell mounted over rigid diaphragms",
    source=f"{SZE_2004}, section 3.6, tabulated reference solution (ABAQUS S4R, octant model)",
    geometry=_frozen({"L": 200.0, "R": 100.0, "h": 1.0}),
    material=_frozen({"E": 30e3, "nu": 0.3}),
    load=_frozen({"Pmax": 12000.0, "Pmax_octant": 3000.0}),
    boundary_conditions="Circular cylinder of length L and radius R, axis along the cylinder "
                        "length; both ends x = 0 and x = L rest on rigid diaphragms (radial "
                        "and circumferential displacements zero, axial displacement and "
                        "rotations free).  One octant is modelled (0 <= x <= L/2, one quarter "
                        "of the circumference) with symmetry conditions on x = L/2 and on the "
                        "two longitudinal cut planes.",
    loading="A pair of equal and opposite radial dead point forces P pinching the cylinder at "
            "mid-length (x = L/2), at two diametrically opposite points (top and bottom), "
            "directed inward; 0 <= P <= Pmax = 12000.  The octant carries P/4 at point A.",
    reported="-W_A: radial displacement of the loaded point A (x = L/2, under the load), "
             "positive inward (W_A itself is negative); U_B: radial displacement of point B "
             "(x = L/2, 90 deg around the circumference from A, i.e. on the cylinder's side), "
             "positive outward -- slightly negative before the snap at P/Pmax ~ 0.15-0.175, "
             "then positive (ovalisation).",
    mesh="Octant modelled with 48x48 ABAQUS S4R elements according to the MBDyn "
         "transcription; not verified against the paper.",
    table=LoadDeflectionTable(
        columns=("P/Pmax", "-W_A", "U_B"),
        rows=(
            (0.000, 0.000, 0.000),
            (0.050, 9.561, -0.233), (0.075, 15.648, -0.922), (0.100, 23.164, -2.391),
            (0.125, 29.375, -3.872), (0.150, 36.208, -2.154), (0.175, 51.499, 6.792),
            (0.200, 56.373, 10.448), (0.250, 61.877, 14.905), (0.300, 65.498, 17.979),
            (0.350, 68.229, 20.365), (0.400, 70.424, 22.321), (0.450, 72.204, 23.916),
            (0.500, 73.790, 25.381), (0.550, 75.139, 26.631), (0.600, 76.331, 27.735),
            (0.650, 77.472, 28.843), (0.700, 78.451, 29.772), (0.750, 79.339, 30.604),
            (0.800, 80.218, 31.471), (0.850, 81.045, 32.299), (0.900, 81.766, 32.989),
            (0.950, 82.435, 33.619), (1.000, 83.102, 34.272),
        )),
    provenance=_SZE_PROVENANCE.format(dir="sze36", file="sze36_ref.dat") + "; the MBDyn model "
               "(sze36, sze36.awk) applies Pmax/4 on the octant at A and reads -W_A and U_B at "
               "(0, L/2, R) and (R, L/2, 0).  No second independent transcription was found, "
               "so this table is single-sourced.",
    notes="Snap-through between P/Pmax = 0.15 and 0.175; MBDyn reports its own shells do not "
          "converge across it under load control.  Linear small-load check: the classical "
          "linear pinched-cylinder solution for L/R = 2, R/h = 100, nu = 0.3 is "
          "|W_A| = 164.24 P/(E h) (Lindberg, Olson & Cowper 1969, as quoted by the OpenSees "
          "gallery benchmark shell-0002).",
)


# ====================================================================== MacNeal & Harder (1985)
MACNEAL_HARDER_HEMISPHERE = LinearShellReference(
    key="macneal_harder_1985_pinched_hemisphere_18deg_hole",
    title="Pinched hemispherical shell with an 18 deg hole (linear)",
    source="R.H. MacNeal, R.L. Harder (1985), 'A proposed standard set of problems to test "
           "finite element accuracy', Finite Elements in Analysis and Design 1: 3-20, "
           "spherical shell problem (Fig. 9)",
    geometry=_frozen({"R": 10.0, "t": 0.04, "hole_half_angle_deg": 18.0}),
    material=_frozen({"E": 6.825e7, "nu": 0.3}),
    load=_frozen({"F_quarter_model": 1.0, "F_full_hemisphere": 2.0}),
    boundary_conditions="Hemisphere x^2 + y^2 + z^2 = R^2, z >= 0, with a hole of half-angle "
                        "18 deg about the pole (the shell spans latitude 0 to 72 deg); the "
                        "equator and the hole edge are free.  Usually a quarter (x, y >= 0) is "
                        "modelled with symmetry conditions on x = 0 and y = 0 and one node "
                        "restrained in z against rigid motion.",
    loading="Four radial point loads on the equator at 90 deg intervals, alternating in sign: "
            "outward at (+-R, 0, 0), inward at (0, +-R, 0).  Quarter model: F = 1 outward "
            "(+x) at A = (R, 0, 0) and F = 1 inward (-y) at B = (0, R, 0); each load point lies "
            "on one symmetry plane, so this is F = 2 per load point on the full hemisphere.",
    reported="Radial displacement at the load point A (x-displacement, outward positive; B "
             "moves inward by the same amount by symmetry).",
    value=0.094,
    alternatives=_frozen({
        "commonly_used_converged_18deg_hole": 0.093,
        "closed_hemisphere_no_hole": 0.0924,
        "abaqus_8node_extrapolated_18deg_hole": 0.09360,
    }),
    provenance="0.094 and the loading convention (unit forces on the quarter model, +x at A, "
               "-y at B) as restated by several vendors' verification manuals citing MacNeal & "
               "Harder: MIDAS/Gen and SAP2000 example 24 (ref. 0.0940), SkyCiv S3D "
               "(theoretical 0.094000), CATIA V5 ELFINI ('F = 1, outward at A, inward at D', "
               "94 mm).  MacNeal & Harder state their theoretical value was computed for a "
               "slightly different configuration in which the hole at the axis is closed.  "
               "0.093 is the value most FE papers normalise by for the 18 deg hole "
               "configuration (e.g. FinEtoolsFlexStructures hemisphere_open example); 0.0924 "
               "is used for the closed hemisphere (FinEtools pinchsphere); 0.09360 is the "
               "Richardson-extrapolated Abaqus 8-node result quoted in the FinEtools example.",
    notes="Load conventions differ between codes: Code_Aster's validation test of this "
          "geometry applies 0.5 per load point on its quarter model.  Check which convention "
          "a quoted value belongs to before comparing; the response is linear, so scale by "
          "the load on the quarter model.",
)


# ====================================================================== isotropic plates
TIMOSHENKO_SS_SQUARE_PLATE = _frozen({
    "source": "S. Timoshenko, S. Woinowsky-Krieger (1959), Theory of Plates and Shells, 2nd ed., "
              "McGraw-Hill: Table 8 (simply supported rectangular plate under uniform load, "
              "b/a = 1) and Table 23 (central concentrated load, b/a = 1)",
    "uniform_center_deflection_coefficient": 0.00406,   # w_c = alpha q a^4 / D
    "point_center_deflection_coefficient": 0.01160,     # w_c = alpha P a^2 / D
    "fundamental_frequency": "omega_11 = 2 pi^2 / a^2 * sqrt(D / (rho h))",
    "notes": "Kirchhoff plate, nu = 0.3 (the deflection coefficients do not depend on nu; the "
             "moment coefficients do).  The Navier series gives 0.0040624 and 0.0116008.",
})

ROARK_SS_RECTANGULAR_PLATE = _frozen({
    "source": "W.C. Young, R.G. Budynas (2002), Roark's Formulas for Stress and Strain, 7th ed., "
              "McGraw-Hill, Table 11.4 case 1a (all edges simply supported, uniform load) and "
              "case 1b (load W uniform over a small concentric circle), nu = 0.3 (after "
              "Timoshenko & Woinowsky-Krieger)",
    "form": "y_max = alpha q b^4 / (E t^3) (case 1a), y_max = alpha W b^2 / (E t^3) (case 1b); "
            "b = short side, a = long side; divide alpha by 12 (1 - nu^2) = 10.92 to get the "
            "D-based coefficient",
    # (a/b, alpha uniform, alpha concentrated or None)
    "alpha": (
        (1.0, 0.0444, 0.1267), (1.2, 0.0616, 0.1478), (1.4, 0.0770, 0.1621),
        (1.6, 0.0906, 0.1715), (1.8, 0.1017, 0.1770), (2.0, 0.1110, 0.1805),
        (3.0, 0.1335, None), (4.0, 0.1400, None), (5.0, 0.1417, None),
        (math.inf, 0.1421, 0.1851),
    ),
    "nu": 0.3,
    "provenance": "read from a scanned copy of Roark (7th ed.) pp. 507-525 in the search corpus",
    "notes": "Three significant figures; the a/b = 1.4 uniform-load value is 0.5% below the "
             "converged Navier series (0.07737).  Case 1b is the point-load limit for "
             "r0 -> 0 at the centre (the centre deflection is finite).",
})

ZENKOUR_CROSS_PLY_0_90_0 = _frozen({
    "source": "A.M. Zenkour (2007), 'Three-dimensional elasticity solution for uniformly loaded "
              "cross-ply laminates and sandwich plates', Journal of Sandwich Structures and "
              "Materials 9: 213-238, doi:10.1177/1099636207065675, Table 2",
    "laminate": "[0/90/0], three plies of equal thickness h/3, 0 deg along x (side a)",
    "geometry": _frozen({"b_over_a": 3.0}),
    "material": _frozen({"E1/E2": 25.0, "E3/E2": 1.0, "G12/E2": 0.5, "G13/E2": 0.5,
                         "G23/E2": 0.2, "nu12": 0.25, "nu13": 0.25, "nu23": 0.25}),
    "load": "uniform transverse pressure q0 on the top face; all edges simply supported",
    "reported": "w_bar = 100 E2 h^3 w(a/2, b/2) / (q0 a^4), centre deflection",
    # a/h -> w_bar (3-D elasticity)
    "w_bar": _frozen({4: 3.65511, 10: 1.16899, 50: 0.66675, 100: 0.65071}),
    "provenance": "values as transcribed in the FinEtools (MATLAB and Julia) composite-plate "
                  "examples (Z_laminate_u_ss); not read from the paper itself",
    "notes": "For thin plates the 3-D value tends to the CLPT (Navier) value; w_bar(a/h) "
             "~ w_CLPT + k (h/a)^2 extrapolates from a/h = 50 and 100 to 0.64536.",
})


# ====================================================================== plate frequencies
LEISSA_SS_PLATE_FREQUENCIES = _frozen({
    "source": "A.W. Leissa (1969), Vibration of Plates, NASA SP-160, ch. 4 (SS-SS-SS-SS "
              "rectangular plates, exact); also A.W. Leissa (1973), J. Sound Vib. 31(3): 257-293",
    "formula": "omega_mn = pi^2 ((m/a)^2 + (n/b)^2) sqrt(D / (rho h))",
    # frequency parameter lambda = omega a^2 sqrt(rho h / D) for the square plate
    "square_lambda": _frozen({(1, 1): 2 * math.pi ** 2, (1, 2): 5 * math.pi ** 2,
                              (2, 2): 8 * math.pi ** 2, (1, 3): 10 * math.pi ** 2,
                              (2, 3): 13 * math.pi ** 2, (1, 4): 17 * math.pi ** 2}),
    "notes": "lambda_11 = 2 pi^2 = 19.7392 (exact, nu-independent)",
})

BARTON_CANTILEVER_SQUARE_PLATE = _frozen({
    "source": "M.V. Barton (1951), 'Vibration of rectangular and skew cantilever plates', "
              "J. Applied Mechanics 18: 129-134; as used by Code_Aster validation test SDLS01 "
              "(manual V2.03.001, case 1 'plate clamped on one side')",
    "formula": "omega_i = lambda_i^2 / a^2 * sqrt(D / (rho h)),  D = E t^3 / (12 (1 - nu^2))",
    "lambda2": (3.492, 8.525, 21.43, 27.33, 31.11, 54.44),
    "nu": 0.3,
    "notes": "Square plate a x a clamped along one edge, other three free; semi-analytical "
             "(Ritz with beam functions), valid for t/a < 0.1.",
})

BARTON_FREE_SQUARE_PLATE = _frozen({
    "source": BARTON_CANTILEVER_SQUARE_PLATE["source"].replace("case 1 'plate clamped on one "
                                                               "side'", "case 2 'free plate'"),
    "formula": BARTON_CANTILEVER_SQUARE_PLATE["formula"],
    "lambda2": (13.49, 19.79, 24.43, 35.02, 35.02),   # modes 7-11 (1-6 are rigid, 0)
    "nu": 0.3,
})


# ====================================================================== closed-form helpers
def ss_square_plate_uniform_center_deflection(q: float, a: float, D: float) -> float:
    """Timoshenko Table 8: ``w_c = 0.00406 q a^4 / D`` (simply supported square plate)."""
    return TIMOSHENKO_SS_SQUARE_PLATE["uniform_center_deflection_coefficient"] * q * a ** 4 / D


def ss_square_plate_point_center_deflection(P: float, a: float, D: float) -> float:
    """Timoshenko Table 23: ``w_c = 0.01160 P a^2 / D`` (central point load)."""
    return TIMOSHENKO_SS_SQUARE_PLATE["point_center_deflection_coefficient"] * P * a ** 2 / D


def ss_plate_frequency(D: float, rho_h: float, a: float, b: float, m: int = 1,
                       n: int = 1) -> float:
    """Isotropic simply supported plate: ``omega_mn = pi^2 ((m/a)^2 + (n/b)^2) sqrt(D/rho_h)``."""
    return math.pi ** 2 * ((m / a) ** 2 + (n / b) ** 2) * math.sqrt(D / rho_h)


def cantilever_square_plate_frequency(D: float, rho_h: float, a: float, mode: int = 1) -> float:
    """Barton (1951) cantilever square plate (nu = 0.3): ``omega_i = lambda_i^2/a^2 sqrt(D/rho_h)``."""
    lam2 = BARTON_CANTILEVER_SQUARE_PLATE["lambda2"]
    if not 1 <= mode <= len(lam2):
        raise ValueError(f"mode must be in [1, {len(lam2)}], got {mode!r}")
    return lam2[mode - 1] / a ** 2 * math.sqrt(D / rho_h)
