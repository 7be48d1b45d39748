#!/usr/bin/env bash
# One set-up for everything (README, CI, tests): Debian's PETSc 3.18 + MUMPS and
# OpenMPI, a venv from /usr/bin/python3 with system site packages, and the project
# (editable) with its PyPI dependencies.  Idempotent: a second run only checks.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${MAEPETSC_VENV:-$ROOT/.venv}"
# libopenblas0-serial: MUMPS factorizations 2.3x faster than with the reference BLAS (measured);
# python3-slepc4py: SLEPc 3.18 for the modal analysis (python -m maepetsc modes)
DEB_PKGS=(python3-petsc4py python3-petsc4py-real python3-slepc4py python3-slepc4py-real python3-mpi4py python3-venv python3-dev openmpi-bin libopenblas0-serial)
STAMP="$VENV/.maepetsc-setup"
# the PyPI versions the suite passed with; MAEPETSC_UNPINNED=1 takes the latest allowed by pyproject.toml
CONSTRAINTS=(-c "$ROOT/scripts/constraints.txt")
[[ "${MAEPETSC_UNPINNED:-}" == 1 ]] && CONSTRAINTS=()
HASH="$(cat "$ROOT/pyproject.toml" "$ROOT/scripts/setup.sh" "$ROOT/scripts/constraints.txt" | sha256sum | cut -c1-16)${MAEPETSC_UNPINNED:+-unpinned}"

say() { echo "[setup] $*" >&2; }

# one dpkg-query for all of them (unknown packages only print to stderr)
installed=" $(dpkg-query -W -f='${Package} ${Status}\n' "${DEB_PKGS[@]}" 2>/dev/null | awk '$NF == "installed" && $(NF-1) == "ok" {printf "%s ", $1}' || true) "
missing=()
for p in "${DEB_PKGS[@]}"; do
    [[ "$installed" == *" $p "* ]] || missing+=("$p")
done
if ((${#missing[@]})); then
    say "installing Debian packages: ${missing[*]}"
    SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

if [[ -f "$STAMP" && "$(cat "$STAMP")" == "$HASH" && -x "$VENV/bin/python" ]]; then
    exit 0   # everything already there
fi

if [[ ! -x "$VENV/bin/python" ]]; then
    say "creating venv $VENV (from /usr/bin/python3, --system-site-packages)"
    /usr/bin/python3 -m venv --system-site-packages "$VENV"
fi
PY="$VENV/bin/python"
export PIP_DISABLE_PIP_VERSION_CHECK=1
say "installing maepetsc and its PyPI dependencies"
# Debian's petsc4py/mpi4py are not listed as dependencies, so pip never builds them.
"$PY" -m pip install -q ${CONSTRAINTS[@]+"${CONSTRAINTS[@]}"} -e "$ROOT[test]"
MAEPETSC_SETUP_DONE=1 "$ROOT/scripts/run" python -c "import maepetsc.solve.petsc as p; p.init([]); print('[setup] PETSc', p.version_string())" >&2
echo "$HASH" > "$STAMP"
