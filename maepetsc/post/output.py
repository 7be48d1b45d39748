"""Files a run writes: JSON results, top-surface CSV, fields for ParaView (VTU); the checks
of every output target before any work (:func:`check_targets`).

A regular file is written under a temporary name in its directory and renamed into place,
so an interrupted run never leaves a half-written file behind. A symbolic link is written
through (the link stays); a target that exists and is not a regular file (a FIFO, a device)
is written directly, never replaced; ``-`` as a JSON target is the standard output.
"""
from __future__ import annotations

import contextlib
import json
import os
import sys
import tempfile

import numpy as np

from maepetsc.fem import meshio_io
from maepetsc.fem.mesh import BEAM, Mesh
from maepetsc.model.config import ConfigError

STDOUT = "-"
# the record file of each command's output directory (its "settings" tell whose results they are)
RESULT_FILES = {"result.json": "solve", "summary.md": "study", "fit.json": "fit", "truth.json": "synthetic",
                "convergence.json": "convergence", "bench.json": "bench scaling",
                "orderings.json": "bench orderings"}


def _nearest_existing(path: str) -> str:
    p = os.path.abspath(path)
    while not os.path.lexists(p):
        p = os.path.dirname(p)
    return os.path.realpath(p)


def _creatable_in(path: str) -> str | None:
    """Why files cannot be created at ``path`` (a directory to be, or made, there), or None."""
    base = _nearest_existing(path)
    if not os.path.isdir(base):
        return f"{base} is not a directory"
    try:
        fd, probe = tempfile.mkstemp(prefix=".maepetsc-probe-", dir=base)
    except OSError as e:
        return f"cannot create files in {base} ({e.strerror or e})"
    os.close(fd)
    os.remove(probe)
    return None


def file_problem(path: str) -> str | None:
    """Why the file target ``path`` cannot be written, or None (no file is created)."""
    if path == STDOUT:
        return None
    real = os.path.realpath(path)                  # through symbolic links
    if os.path.isdir(real):
        return "is a directory"
    if os.path.exists(real):
        if not os.access(real, os.W_OK):
            return "is not writable"
        if not os.path.isfile(real):
            return None                            # a FIFO, a device: written directly
    return _creatable_in(os.path.dirname(real))    # the temporary file goes next to it


def dir_problem(path: str) -> str | None:
    """Why the output directory ``path`` cannot be written (or created), or None."""
    real = os.path.realpath(path)
    if os.path.exists(real) and not os.path.isdir(real):
        return "exists and is not a directory"
    return _creatable_in(real)


def check_targets(files=(), dirs=()) -> str | None:
    """One line naming the first output target that cannot be written and why, or None.

    ``None`` entries are skipped. Checks only (a probe file is created and removed); cheap.
    """
    for kind, paths, fn in (("file", files, file_problem), ("directory", dirs, dir_problem)):
        for p in paths:
            if p is None:
                continue
            why = fn(p)
            if why:
                return f"cannot write the output {kind} {p!r}: {why}"
    return None


def check_on_root(comm, *checks) -> None:
    """Run the ``checks`` (callables returning a problem or None) on rank 0 of the mpi4py
    ``comm``; raise ConfigError with the first problem on every rank."""
    err = None
    if comm.rank == 0:
        for check in checks:
            err = check()
            if err:
                break
    err = comm.bcast(err, root=0)
    if err:
        raise ConfigError(err)


def other_results(d: str, own: str, settings, share=(), key: str = "settings") -> str | None:
    """Why the directory ``d`` must not be written without ``force``: it holds the record file
    of command ``own`` whose ``key`` differs from ``settings`` (not compared if None), or
    another command's results (except those of the commands ``share``)."""
    if not d or not os.path.isdir(d):
        return None
    for name, cmd in RESULT_FILES.items():
        f = os.path.join(d, name)
        if not os.path.isfile(f) or cmd in share or (cmd == own and settings is None):
            continue
        if cmd != own:
            return f"output directory {d!r} holds results of `{cmd}` ({name}); use --force or another directory"
        try:
            with open(f) as fh:
                old = json.load(fh).get(key)
        except (OSError, ValueError, AttributeError):
            old = None
        new = json.loads(json.dumps(settings, default=_jsonable))
        if old != new:
            old = old if isinstance(old, dict) else {}
            diff = sorted(k for k in set(new) | set(old) if old.get(k) != new.get(k))
            return (f"output directory {d!r} holds results of other settings ({', '.join(diff) or 'unknown'} "
                    "differ); use --force or another directory")
    return None


def remove_stale(d: str, patterns, keep) -> list:
    """Remove the files of ``d`` matching the glob ``patterns`` that are not in ``keep`` (an
    earlier run's outputs that this run did not write); returns them."""
    import glob

    keep = {os.path.abspath(k) for k in keep}
    gone = []
    for pat in patterns:
        for f in glob.glob(os.path.join(d, pat)):
            if os.path.isfile(f) and os.path.abspath(f) not in keep:
                os.remove(f)
                gone.append(f)
    return gone


@contextlib.contextmanager
def atomic_path(path: str):
    """Yield a temporary path next to ``path``; rename it to ``path`` on success, remove it on error.

    ``path`` is resolved through symbolic links; an existing target that is not a regular file
    (a FIFO, a device) is yielded itself: written directly, never replaced.
    """
    path = os.path.realpath(os.fspath(path))
    if os.path.exists(path) and not os.path.isfile(path) and not os.path.isdir(path):
        yield path
        return
    d = os.path.dirname(path)
    os.makedirs(d, exist_ok=True)
    base, ext = os.path.splitext(os.path.basename(path))
    tmp = os.path.join(d, f".{base}.tmp{os.getpid()}{ext}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def remove_stale_temporaries(directory: str) -> list:
    """Delete temporaries left by a killed run (``.NAME.tmpPID.EXT`` below ``directory``)."""
    import re

    pat = re.compile(r"^\..+\.tmp\d+(\.[^.]+)?$")
    removed = []
    if os.path.isdir(directory):
        for root, _, files in os.walk(directory):
            for f in files:
                if pat.match(f):
                    os.remove(os.path.join(root, f))
                    removed.append(os.path.join(root, f))
    return removed


def write_json(path: str, obj) -> None:
    """``obj`` as indented JSON into ``path`` (atomically), or to the standard output for ``-``."""
    if path == STDOUT:
        json.dump(obj, sys.stdout, indent=1, default=_jsonable)
        sys.stdout.write("\n")
        sys.stdout.flush()
        return
    with atomic_path(path) as tmp:
        with open(tmp, "w") as f:
            json.dump(obj, f, indent=1, default=_jsonable)
            f.write("\n")


def _jsonable(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def write_top_surface_csv(path: str, top_mm) -> None:
    """Deformed top surface z = a/2 as ``x_mm,z_mm`` rows."""
    with atomic_path(path) as tmp:
        np.savetxt(tmp, np.asarray(top_mm), delimiter=",", header="x_mm,z_mm", comments="", fmt="%.9g")


def write_columns_csv(path: str, columns: dict) -> None:
    """Equal-length columns ``{name: values}`` as CSV with a header row."""
    with atomic_path(path) as tmp:
        np.savetxt(tmp, np.column_stack([np.asarray(v, dtype=float) for v in columns.values()]), delimiter=",",
                   header=",".join(columns), comments="", fmt="%.10g")


def write_fields_vtu(path: str, mesh, point_data: dict, cell_data: dict) -> None:
    """Reference mesh (mm) with point and cell fields (:func:`maepetsc.fem.meshio_io.write_vtu`:
    2D in the VTU's xy plane, 3D as tetrahedra in (x, y, z)); warp by ``u_mm`` in ParaView to deform."""
    with atomic_path(path) as tmp:
        meshio_io.write_vtu(tmp, mesh, point_data, cell_data, scale=1e3)   # uncompressed: zlib is 8x slower


def write_pvd(path: str, entries) -> None:
    """A ParaView collection (``.pvd``, atomically): ``entries`` = ``[(time, file), ...]``, each
    file relative to the collection's directory; ParaView's time slider steps through them."""
    from xml.sax.saxutils import quoteattr

    rows = "".join(f'    <DataSet timestep="{float(t):.10g}" group="" part="0" file={quoteattr(str(f))}/>\n'
                   for t, f in entries)
    with atomic_path(path) as tmp:
        with open(tmp, "w") as f:
            f.write('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
                    f"  <Collection>\n{rows}  </Collection>\n</VTKFile>\n")


def write_beam_vtu(path: str, mesh, point_data: dict) -> None:
    """The beam cells alone (vertices renumbered; mm; 2D in the convention of
    :func:`write_fields_vtu`: model z as the VTU's y) with vertex fields ``point_data``
    ((n_vertices, dim) vectors in the model's axes, or scalars), for animations."""
    cells = np.asarray(mesh.cells)[np.asarray(mesh.region) == BEAM]
    used = np.unique(cells)
    new = np.full(mesh.n_vertices, -1, dtype=np.int64)
    new[used] = np.arange(len(used))
    beam = Mesh(mesh.vertices[used], new[cells], np.full(len(cells), BEAM), {})
    pd = {k: np.asarray(v, dtype=float)[used] for k, v in point_data.items()}
    with atomic_path(path) as tmp:
        meshio_io.write_vtu(tmp, beam, pd, scale=1e3, region=False)
