#!/usr/bin/env bash
# ParaView and 3D Slicer as real clients of cbrtf's TF exchange:
#  1. the demo's designed TF (tf_optimised.json) exported with `cbrtf tf export --format
#     paraview`, imported by ParaView's pvbatch (ImportPresets, ApplyPreset without rescaling),
#     its colour and opacity points checked against the file, and the demo's query phantom
#     rendered with it (bench/paraview_exchange.py), beside cbrtf's rendering of the same;
#  2. Slicer's shipped presets (../shared/data/slicer/presets.xml) CT-AAA and CT-Bone read by
#     cbrtf and rendered on the shared real CT, and CT-AAA carried on to ParaView the same way.
# Writes bench/results/paraview_exchange/{README.md,*.png}. ParaView (Debian's paraview, 5.11)
# and xvfb are bench-only dependencies, installed here if missing (as root); not part of CI.
# Usage: bash bench/paraview_exchange.sh [work-folder]   (default: a temporary one; a demo
# already in <work-folder>/demo is reused)
set -euo pipefail
cd "$(dirname "$0")/.."
out=bench/results/paraview_exchange
shared=../shared/data
cbrtf=build/cbrtf
ct=$shared/realct/example_ct.nii.gz
presets=$shared/slicer/presets.xml

# pvbatch needs python3-paraview, which conflicts with python3-vtk9 (bench/render_vs_vtk.sh's
# baseline) and is removed when that is installed: check the package, not only the command.
if ! command -v pvbatch >/dev/null || ! dpkg -s python3-paraview >/dev/null 2>&1 ||
  { [ -z "${DISPLAY:-}" ] && ! command -v Xvfb >/dev/null; }; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq paraview python3-paraview xvfb
fi
[ -x "$cbrtf" ] || { cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null && cmake --build build -j "$(nproc)"; }
for f in "$ct" "$presets"; do [ -f "$f" ] || { echo "paraview_exchange: $f is missing" >&2; exit 1; }; done

xvfb= scratch=
cleanup() {
  if [ -n "$xvfb" ]; then kill "$xvfb" 2>/dev/null || true; fi
  if [ -n "$scratch" ]; then rm -rf "$scratch"; fi
}
trap cleanup EXIT
if [ $# -ge 1 ]; then work=$1; mkdir -p "$work"; else work=$(mktemp -d); scratch=$work; fi
mkdir -p "$out"
[ -f "$work/demo/tf_optimised.json" ] || "$cbrtf" demo --out "$work/demo" --force >"$work/demo.log"

# Debian's ParaView draws through GLX, so it needs a display: one private Xvfb for the run
# (xvfb-run per call raced here: a second pvbatch found no server), which picks a free display
# number and writes it to fd 3. ParaView keeps imported presets in its user settings: a private
# HOME leaves the user's alone.
if [ -z "${DISPLAY:-}" ]; then
  Xvfb -displayfd 3 -screen 0 1280x1024x24 -nolisten tcp 3>"$work/display" 2>"$work/xvfb.log" &
  xvfb=$!
  for _ in $(seq 100); do [ -s "$work/display" ] && break; sleep 0.1; done
  [ -s "$work/display" ] || { echo "paraview_exchange: Xvfb did not start (see $work/xvfb.log)" >&2; exit 1; }
  export DISPLAY=:$(head -1 "$work/display")
fi
pv() { HOME=$work/pvhome pvbatch "$@"; }
# pvbatch logs to stderr; keep it apart, and keep only the script's own lines.
check() {
  pv bench/paraview_exchange.py "$@" 2>"$work/pvbatch.log" | tee -a "$work/check.txt" ||
    { grep -v '^ *[0-9]* *0x' "$work/pvbatch.log" | tail -5 >&2; exit 1; }
}
: >"$work/check.txt"

phantom=$work/demo/query/phantom_000_ct.nii.gz
"$cbrtf" tf export --tf "$work/demo/tf_optimised.json" --format paraview --out "$work/designed-paraview.json" --force
"$cbrtf" convert --in "$phantom" --out "$work/phantom_lps.mha" --order LPS --force >/dev/null
check --preset "$work/designed-paraview.json" --volume "$work/phantom_lps.mha" --png "$out/paraview.png"
"$cbrtf" render --volume "$phantom" --tf "$work/demo/tf_optimised.json" --no-shading --out "$out/cbrtf.png" --force

for p in CT-AAA CT-Bone; do
  "$cbrtf" render --volume "$ct" --tf "$presets#$p" --out "$out/slicer-$p.png" --force
done
"$cbrtf" tf presets "$presets" >"$work/presets.txt"
"$cbrtf" tf export --tf "$presets#CT-AAA" --format paraview --out "$work/ct-aaa-paraview.json" --force
"$cbrtf" convert --in "$ct" --out "$work/example_ct_lps.mha" --order LPS --force >/dev/null
check --preset "$work/ct-aaa-paraview.json" --volume "$work/example_ct_lps.mha" --png "$out/paraview-CT-AAA.png"

pvversion=$(pv --version 2>/dev/null | head -1 || true)
{
  cat <<EOF
# ParaView and 3D Slicer as clients of cbrtf's TF exchange

Written by \`bash bench/paraview_exchange.sh\` ($(date -u +%Y-%m-%d), ${pvversion:-pvbatch}, offscreen under Xvfb).

## A designed TF into ParaView

The demo's visibility-optimised TF (\`cbrtf demo\`: 20 phantoms of seed 1, the query line
across the unseen phantom; \`demo/tf_optimised.json\`) exported with
\`cbrtf tf export --format paraview\`, then in pvbatch: \`ImportPresets(file)\`, and
\`ApplyPreset(name, False)\` on the colour and on the opacity transfer function (ParaView
applies a preset's \`Points\` only through the opacity function), with automatic rescaling
off so the HU stay HU. Checked after rendering, against the file's numbers
(\`bench/paraview_exchange.py\`):

\`\`\`
$(sed -n 1,4p "$work/check.txt")
\`\`\`

ParaView (\`paraview.png\`, its default volume mapper on Mesa's software OpenGL, scalar
opacity unit distance 1 mm as cbrtf's opacities are per mm, shading off) and cbrtf (\`cbrtf.png\`,
\`cbrtf render --no-shading\`) from the patient's anterior side, orthographic. The volume
goes to ParaView as a MetaImage stored LPS (\`cbrtf convert --order LPS\`), as ParaView's
reader keeps no direction cosines; Debian's ParaView 5.11 has no NIfTI reader.

| ParaView | cbrtf |
|---|---|
| ![ParaView](paraview.png) | ![cbrtf](cbrtf.png) |

## Slicer's presets through cbrtf

\`../shared/data/slicer/presets.xml\` (the file Slicer ships) read by cbrtf: a preset is
chosen as \`presets.xml#NAME\` wherever a TF is read, and \`cbrtf tf presets FILE\` lists
them. The first lines of that listing:

\`\`\`
$(head -4 "$work/presets.txt")
\`\`\`

\`cbrtf render --volume ../shared/data/realct/example_ct.nii.gz --tf presets.xml#CT-AAA\`
(and \`#CT-Bone\`), the default view framed on the body. Each preset renders with its own
lighting (shade, ambient, diffuse, specular, specular power, read by
\`importSlicerVolumeProperty\`); gradient opacity is read and not rendered.
The CT is native (no contrast), so CT-AAA, made for a contrast-filled aorta, shows mostly bone.

| CT-AAA | CT-Bone |
|---|---|
| ![CT-AAA](slicer-CT-AAA.png) | ![CT-Bone](slicer-CT-Bone.png) |

CT-AAA carried on to ParaView (\`cbrtf tf export --tf presets.xml#CT-AAA --format paraview\`,
the same pvbatch script, shading off):

\`\`\`
$(sed -n 5,8p "$work/check.txt")
\`\`\`

![CT-AAA in ParaView](paraview-CT-AAA.png)
EOF
} >"$out/README.md"
echo "paraview_exchange: wrote $out"
