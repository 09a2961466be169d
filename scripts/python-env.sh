#!/usr/bin/env bash
# Create or update the Python venv for tests/python and examples/.
#
#   scripts/python-env.sh            # venv at $VENV, default <repo>/.venv
#   VENV=/tmp/venv scripts/python-env.sh
#
# Idempotent: pip runs only when the venv is new or tests/python/requirements.txt
# (or the Python interpreter) changed since the last successful install; the
# hash is stored in $VENV/.requirements.sha256.  Prints the venv path last.
# Then:  "$VENV/bin/python" -m pytest tests/python -q
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${VENV:-$repo/.venv}"
req="$repo/tests/python/requirements.txt"
python="${PYTHON:-python3}"
stamp="$venv/.requirements.sha256"

if [[ ! -x "$venv/bin/python" ]]; then
    echo "python-env: creating $venv" >&2
    "$python" -m venv "$venv"
fi

want="$( { sha256sum "$req" | cut -d' ' -f1; "$venv/bin/python" -c 'import sys; print(sys.version)'; } | sha256sum | cut -d' ' -f1)"
have="$(cat "$stamp" 2>/dev/null || true)"

if [[ "$want" != "$have" ]]; then
    echo "python-env: installing $req" >&2
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip >&2
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req" >&2
    echo "$want" > "$stamp"
else
    echo "python-env: $venv is up to date" >&2
fi

# ecospy's wheel: libecosc.so needs libtbb.so.12 (from the tbb wheel, in $venv/lib) and finds
# libraries only beside itself (RUNPATH $ORIGIN), and its bundled executables (ecos, proxyfmu)
# come without the run bit. Link tbb beside it (the same as preloading it, for every process)
# and set the bits; checked on every run, so a reinstalled ecospy is fixed too.
bash "$repo/scripts/ecospy-fixup.sh" "$venv"

echo "$venv"
