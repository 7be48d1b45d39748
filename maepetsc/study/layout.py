"""Layout of a study's output directory: one folder per case, one per field, branch records."""
from __future__ import annotations

import glob
import json
import os
import re

from maepetsc.post import output


def case_dir(out: str, case) -> str:
    """``OUT/cases/NAME`` of a study case (anything with a ``name``)."""
    return os.path.join(out, "cases", case.name)


def field_dir(out: str, case, H0: float) -> str:
    """Folder of one field of a case: ``H0_-40000`` for H0 = -40 kA/m."""
    return os.path.join(case_dir(out, case), f"H0_{H0:+.0f}".replace("+", ""))


def branch_file(out: str, case, kind: str) -> str:
    """JSON record of one load branch (``neg``/``pos``/...) of a case."""
    return os.path.join(case_dir(out, case), f"branch_{kind}.json")


def read_branch(out: str, case, kind: str) -> dict | None:
    """The branch record, or None if missing or unreadable."""
    try:
        with open(branch_file(out, case, kind)) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def write_field_collections(out: str, cases) -> list:
    """``OUT/cases/NAME/fields.pvd`` of each case with field files: its ``H0_*/fields.vtu`` as a
    ParaView collection whose time is H0 in A/m, ascending (the time slider walks the load
    path). Returns the collections written."""
    written = []
    for case in cases:
        d = case_dir(out, case)
        entries = []
        for f in glob.glob(os.path.join(d, "H0_*", "fields.vtu")):
            m = re.fullmatch(r"H0_(-?\d+)", os.path.basename(os.path.dirname(f)))
            if m:
                entries.append((int(m.group(1)), os.path.relpath(f, d)))
        if entries:
            output.write_pvd(os.path.join(d, "fields.pvd"), sorted(entries))
            written.append(os.path.join(d, "fields.pvd"))
    return written
