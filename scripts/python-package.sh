#!/usr/bin/env bash
# Builds the Python package of the co-simulation master (python/, PyO3 + maturin) and
# pip-installs the wheel into $VENV (default <repo>/.venv; made or updated by
# scripts/python-env.sh, which installs maturin; the FMUs are built by `cargo fmus` if
# out/fmus has none).
#
#   bash scripts/python-package.sh
#
# The wheel bundles the FMUs of out/fmus and the repository's scenarios packaged as .ssp
# (python/microrobot/data/, generated here, not in git), so `microrobot.run("fig10_closed_loop")`
# works wherever the wheel is installed, e.g. on the workers of a Dask cluster.
# The wheel is left in out/wheels/. Prints the installed wheel's path last.
#
# The wheel has the master's Model Exchange method (`run(method="model-exchange")`, the Rust
# feature `model-exchange`, SUNDIALS' CVODE built in from source with cmake and linked
# statically). MICROROBOT_MODEL_EXCHANGE=0 leaves it out; the package then refuses that method
# with a ConfigError saying so.
set -euo pipefail
cd "$(dirname "$0")/.."
repo="$PWD"
venv="${VENV:-$repo/.venv}"
fmus="$repo/out/fmus"
data="$repo/python/microrobot/data"

VENV="$venv" bash scripts/python-env.sh >/dev/null
ls "$fmus"/*.fmu >/dev/null 2>&1 || cargo fmus >/dev/null

rm -rf "$data"
mkdir -p "$data/fmus" "$data/scenarios"
cp "$fmus"/*.fmu "$data/fmus/"
for s in scenarios/*/; do
    [[ -f "$s/SystemStructure.ssd" ]] || continue
    name="$(basename "$s")"
    cargo microrobot ssp "$s" --fmus "$fmus" --out "$data/scenarios/$name.ssp" >/dev/null
done

features=()
case "${MICROROBOT_MODEL_EXCHANGE:-1}" in
    1) ;;
    0) features=(--no-default-features) ;;
    *) echo "python-package: MICROROBOT_MODEL_EXCHANGE must be 1 or 0" >&2; exit 2 ;;
esac

rm -rf "$repo/out/wheels"
# maturin sets PYO3_BUILD_EXTENSION_MODULE (no libpython link); --release is the workspace's
# release profile, sharing target/ with the rest of the build.
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
if ! "$venv/bin/maturin" build --release --manifest-path python/Cargo.toml "${features[@]}" \
        --interpreter "$venv/bin/python" --out "$repo/out/wheels" >"$log" 2>&1; then
    cat "$log" >&2
    echo "python-package: maturin build failed" >&2
    exit 1
fi
wheel="$(ls "$repo"/out/wheels/microrobot-*.whl)"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-deps --force-reinstall "$wheel" >&2
echo "$wheel"
