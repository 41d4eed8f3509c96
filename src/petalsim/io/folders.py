"""Output folders: the checks every writer makes before it writes anything, and the clearing of
an earlier run's files."""
from __future__ import annotations

import shutil
from pathlib import Path

from ..errors import InputError


def output_folder(out, field: str = "out") -> tuple[Path, bool]:
    """``(path, exists)`` of an output folder that is usable: an existing directory, or a new one
    whose parent exists (not created here). InputError (one line naming ``field``) otherwise."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"{field}: {out} exists and is not a directory")
    if not out.exists() and not out.parent.is_dir():
        raise InputError(f"{field}: the parent directory of {out} does not exist")
    return out, out.exists()


def check_output_folder(out, *, force: bool = False, field: str = "out", resumable: str | None = None,
                        hint: str = "replace its results with force=True (--force)") -> Path:
    """:func:`output_folder`, refusing a folder with files in it unless ``force`` or, with
    ``resumable`` (a name such as ``"runs"``), unless it holds that sub-folder of an earlier
    run to resume. The InputError names ``field`` and ends with ``hint``."""
    out, exists = output_folder(out, field)
    if not exists or force or not any(out.iterdir()):
        return out
    if resumable is not None:
        if (out / resumable).is_dir():
            return out
        raise InputError(f"{field}: {out} is not empty and holds no earlier {resumable}/; choose "
                         f"another folder or {hint}")
    raise InputError(f"{field}: {out} is not empty; choose another folder or {hint}")


def prepare_output(out, outputs, force: bool = False) -> Path:
    """The output folder (checked by :func:`check_output_folder`), created if needed; with
    ``force`` the files and folders named in ``outputs`` (what an earlier run wrote there) are
    removed, nothing else."""
    out = check_output_folder(out, force=force)
    if not out.exists():
        out.mkdir()
        return out
    for name in outputs:
        p = out / name
        if p.is_dir():
            shutil.rmtree(p)
        elif p.exists():
            p.unlink()
    return out
