#!/usr/bin/env bash
# Renders every FMU's documentation page as a browser shows it: unpacks documentation/ of each
# out/fmus/<Id>.fmu into OUT/<Id>/ and, at window widths 1280 and 800 px, measures the page (a
# copy of it with a small script that writes the window width, the body's and the document's
# scroll widths and the document's height into the DOM, read back with --dump-dom) and takes a
# headless-Chromium screenshot of the whole page (OUT/<Id>-1280.png, OUT/<Id>-800.png). The widths
# at 800 px go to OUT/widths.tsv, one line per page (id, window, body, document).
#
#   bash scripts/render-docs.sh [OUT]        (default out/docs; FMUs from MICROROBOT_FMU_DIR or out/fmus)
#
# tests/python/test_docs.py runs it and checks the widths; look at the screenshots yourself.
set -euo pipefail
cd "$(dirname "$0")/.."

OUT="${1:-out/docs}"
FMUS="${MICROROBOT_FMU_DIR:-out/fmus}"
CHROMIUM="${CHROMIUM:-$(command -v chromium || command -v chromium-browser || true)}"
if [ -z "$CHROMIUM" ]; then
    echo "render-docs.sh: no chromium (apt-get install chromium; bash scripts/setup.sh --all installs it)" >&2
    exit 1
fi
shopt -s nullglob
fmus=("$FMUS"/*.fmu)
if [ ${#fmus[@]} -eq 0 ]; then
    echo "render-docs.sh: no .fmu files in $FMUS: run cargo fmus first" >&2
    exit 1
fi

mkdir -p "$OUT"
OUT="$(cd "$OUT" && pwd)"
PROFILE="$(mktemp -d)"
trap 'rm -rf "$PROFILE"' EXIT

chromium() {
    # A fresh profile and nothing in the background: the run is the same on every machine.
    "$CHROMIUM" --headless --no-sandbox --disable-gpu --disable-background-networking \
        --disable-component-update --disable-sync --no-first-run --hide-scrollbars \
        --user-data-dir="$PROFILE" "$@" 2>/dev/null
}

MEASURE='<script>window.addEventListener("load", function () {
  var p = document.createElement("pre"); p.id = "measured-widths";
  p.textContent = [window.innerWidth, document.body.scrollWidth, document.documentElement.scrollWidth,
    document.documentElement.scrollHeight].join(" ");
  document.body.appendChild(p); });</script>'

: > "$OUT/widths.tsv"
for fmu in "${fmus[@]}"; do
    id="$(basename "$fmu" .fmu)"
    rm -rf "${OUT:?}/$id"
    mkdir -p "$OUT/$id"
    python3 -c 'import sys, zipfile
z = zipfile.ZipFile(sys.argv[1])
for n in z.namelist():
    if n.startswith("documentation/") and not n.endswith("/"):
        z.extract(n, sys.argv[2])' "$fmu" "$OUT/$id"
    page="$OUT/$id/documentation/index.html"
    [ -f "$page" ] || { echo "render-docs.sh: $fmu has no documentation/index.html" >&2; exit 1; }
    measure="$OUT/$id/documentation/measure.html"
    sed "s|</body>|$(printf '%s' "$MEASURE" | tr '\n' ' ')</body>|" "$page" > "$measure"
    for width in 1280 800; do
        # window, body and document width, document height (px) at this window width
        sizes="$(chromium --dump-dom --window-size="$width,1000" --run-all-compositor-stages-before-draw \
            "file://$measure" | sed -n 's|.*<pre id="measured-widths">\([0-9 ]*\)</pre>.*|\1|p')"
        [ -n "$sizes" ] || { echo "render-docs.sh: could not measure $page" >&2; exit 1; }
        height="$(echo "$sizes" | awk '{ h = $4 + 0; print (h > 16000 ? 16000 : h) }')"
        chromium --screenshot="$OUT/$id-$width.png" --window-size="$width,$height" "file://$page" >/dev/null
        if [ "$width" = 800 ]; then
            printf '%s\t%s\n' "$id" "$(echo "$sizes" | awk '{ print $1 "\t" $2 "\t" $3 }')" >> "$OUT/widths.tsv"
        fi
        echo "$id at $width px: $OUT/$id-$width.png (window, body, document width, height: $sizes)"
    done
    rm -f "$measure"
done
