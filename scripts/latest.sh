#!/usr/bin/env bash
# Try the latest PyPI releases that pyproject.toml allows, apart from the pinned venv:
#   bash scripts/latest.sh [VENV]     (default /tmp/maepetsc-latest)
# sets up VENV without scripts/constraints.txt, prints the versions that differ from the pins,
# then runs the quick test tier in it. To adopt them: rewrite constraints.txt from
# `VENV/bin/pip freeze --local` and run the full suite.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export MAEPETSC_VENV="${1:-/tmp/maepetsc-latest}" MAEPETSC_UNPINNED=1
bash "$ROOT/scripts/setup.sh"
"$MAEPETSC_VENV/bin/python" - "$ROOT/scripts/constraints.txt" <<'PY'
import sys
from importlib.metadata import version, PackageNotFoundError
pins = dict(l.strip().split("==") for l in open(sys.argv[1]) if "==" in l and not l.startswith("#"))
diff = []
for name, pinned in sorted(pins.items(), key=lambda kv: kv[0].lower()):
    try:
        now = version(name)
    except PackageNotFoundError:
        now = "absent"
    if now != pinned:
        diff.append(f"  {name}: pinned {pinned}, latest {now}")
print("[latest] versions that differ from scripts/constraints.txt:" if diff else "[latest] all pins are the latest")
print("\n".join(diff))
PY
MAEPETSC_SETUP_DONE=1 bash "$ROOT/scripts/quick"
