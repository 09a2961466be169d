#!/usr/bin/env bash
# Makes the ecospy wheel in the venv $1 usable (called by scripts/python-env.sh; idempotent,
# quiet when nothing is to do):
#  * its bundled executables (ecos, proxyfmu; proxyfmu runs FMUs out of process) come without
#    the run bit: set it;
#  * its libecosc.so needs libtbb.so.12 and has no RUNPATH, while the tbb wheel puts that
#    library in $1/lib, which the loader does not search: a process must load tbb before it
#    imports ecospy (tests/python/conftest.py does, see docs/compatibility.md). Checked here.
set -euo pipefail
venv="$1"
bin="$("$venv/bin/python" -c 'import importlib.util, pathlib; s = importlib.util.find_spec("ecospy"); print(pathlib.Path(s.origin).parent / "binaries" if s else "")')"
[[ -n "$bin" && -d "$bin" ]] || exit 0   # ecospy not installed: nothing to do
for exe in "$bin/ecos" "$bin/proxyfmu"; do
    if [[ -f "$exe" && ! -x "$exe" ]]; then
        chmod +x "$exe"
        echo "ecospy-fixup: made $exe executable" >&2
    fi
done
"$venv/bin/python" -c 'import ctypes, sys; ctypes.CDLL(sys.prefix + "/lib/libtbb.so.12", ctypes.RTLD_GLOBAL); import ecospy' \
    || { echo "ecospy-fixup: ecospy does not load with $venv/lib/libtbb.so.12 preloaded (pip package tbb)" >&2; exit 1; }
