"""ParaView animation of the deforming mirror: ``mirror.pvd`` + one ``mirror_XXXX.vtu`` per frame.

Workflow::

    anim = MirrorAnimation("out")                      # removes stale out/mirror_*.vtu
    anim.set_mesh(quads, submirror)                    # (n_quads, 4) node ids, (n_quads,) ids
    anim.write(t, points, displacement, deformation)   # each (n_nodes, 3) [m]
    anim.close()

Each VTU is an unstructured grid of the quads of all sub-mirrors with point data
``displacement`` and ``deformation`` [m] and cell data ``submirror`` (0 = C, 1..8 = A1..A8).
``points`` are the current positions [m, global frame], so ParaView shows the motion without a
Warp filter. Files are written to a temporary name and moved into place, and the PVD collection
is rewritten after every frame, so the animation is valid up to the last frame after a kill.
"""
from __future__ import annotations

import os
import re
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

__all__ = ["MirrorAnimation", "write_modes"]



class MirrorAnimation:
    """Write a time series of the mirror surface as VTU files collected by a PVD file.

    Parameters
    ----------
    directory
        Output directory (must exist).
    name
        Base name: ``<name>.pvd`` and ``<name>_0000.vtu``, ...
    quads, submirror
        The mesh, if already known (else call :meth:`set_mesh` before the first frame):
        node ids ``(n_quads, 4)`` and the sub-mirror id of each quad ``(n_quads,)``.
    """

    def __init__(self, directory, name: str = "mirror", quads=None, submirror=None):
        self.directory = Path(directory)
        self.name = name
        self.pvd_path = self.directory / f"{name}.pvd"
        self.frames: list[tuple[float, str]] = []
        self.quads = self.submirror = None
        self.part_names = ()
        pattern = re.compile(rf"^{re.escape(name)}_\d+\.vtu$")
        for p in self.directory.glob(f"{name}_*.vtu"):
            if pattern.match(p.name):
                p.unlink()
        if quads is not None:
            self.set_mesh(quads, submirror)
        self._write_pvd()

    @property
    def n_frames(self) -> int:
        return len(self.frames)

    def set_mesh(self, quads, submirror=None, names=()) -> None:
        """Set the connectivity ``(n_quads, 4)``, sub-mirror ids ``(n_quads,)`` and the names of
        the ids (listed in the .pvd header) of all frames."""
        q = np.asarray(quads, dtype=np.int64)
        if q.ndim != 2 or q.shape[1] != 4:
            raise ValueError(f"MirrorAnimation.set_mesh: quads must have shape (n, 4), got {q.shape}")
        s = np.zeros(len(q), dtype=np.int32) if submirror is None else np.asarray(submirror, dtype=np.int32)
        if s.shape != (len(q),):
            raise ValueError(f"MirrorAnimation.set_mesh: submirror must have shape ({len(q)},), got {s.shape}")
        self.quads, self.submirror, self.part_names = q, s, tuple(names)

    def write(self, time: float, points, displacement=None, deformation=None,
              point_data: dict | None = None) -> Path:
        """Write one frame at ``time`` [s]: current ``points`` and optional point data, each
        ``(n_nodes, 3)`` [m]. Returns the VTU path."""
        import meshio
        if self.quads is None:
            raise ValueError("MirrorAnimation.write: call set_mesh(quads, submirror) before the first frame")
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"MirrorAnimation.write: points must have shape (n, 3), got {pts.shape}")
        data = {}
        for key, arr in (("displacement", displacement), ("deformation", deformation),
                         *(point_data or {}).items()):
            if arr is not None:
                a = np.asarray(arr, dtype=float)
                if a.shape[0] != len(pts):
                    raise ValueError(f"MirrorAnimation.write: {key} has {a.shape[0]} rows, "
                                     f"points have {len(pts)}")
                data[key] = a
        fname = f"{self.name}_{len(self.frames):04d}.vtu"
        path = self.directory / fname
        tmp = path.with_name(fname + ".tmp")
        mesh = meshio.Mesh(pts, [("quad", self.quads)], point_data=data,
                           cell_data={"submirror": [self.submirror]})
        meshio.write(tmp, mesh, file_format="vtu")
        os.replace(tmp, path)
        self.frames.append((float(time), fname))
        self._write_pvd()
        return path

    def _write_pvd(self) -> None:
        lines = ['<?xml version="1.0"?>',
                 '<!-- petalsim mirror animation; cell data submirror: '
                 + ", ".join(f"{i} = {n}" for i, n in enumerate(self.part_names)) + " -->",
                 '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
                 "  <Collection>"]
        lines += [f'    <DataSet timestep="{t!r}" group="" part="0" file={quoteattr(f)}/>'
                  for t, f in self.frames]
        lines += ["  </Collection>", "</VTKFile>", ""]
        tmp = self.pvd_path.with_name(self.pvd_path.name + ".tmp")
        tmp.write_text("\n".join(lines))
        os.replace(tmp, self.pvd_path)

    def close(self) -> Path:
        self._write_pvd()
        return self.pvd_path


def write_modes(path, points, quads, submirror, shapes, frequencies) -> Path:
    """One VTU of the mirror at ``points (n_nodes, 3)`` [m] with a point-data vector per mode,
    ``mode_01_7.266Hz`` ... (``shapes (k, n_nodes, 3)``, each scaled to a largest nodal
    displacement of 1; the sign is arbitrary) and cell data ``submirror``. ParaView: Warp By
    Vector with a mode and a scale factor in metres."""
    import meshio
    path = Path(path)
    data = {}
    for i, (phi, f) in enumerate(zip(np.asarray(shapes, float), np.asarray(frequencies, float))):
        top = np.abs(np.linalg.norm(phi, axis=1)).max()
        data[f"mode_{i + 1:02d}_{f:.4g}Hz"] = phi / (top if top > 0 else 1.0)
    mesh = meshio.Mesh(np.asarray(points, float), [("quad", np.asarray(quads, np.int64))],
                       point_data=data, cell_data={"submirror": [np.asarray(submirror, np.int32)]})
    tmp = path.with_name(path.name + ".tmp")
    meshio.write(tmp, mesh, file_format="vtu")
    os.replace(tmp, path)
    return path
