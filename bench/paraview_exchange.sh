#!/usr/bin/env bash
# ParaView and 3D Slicer as real clients of cbrtf's TF exchange:
#  1. the demo's designed TF (tf_optimised.json) exported with `cbrtf tf export --format
#     paraview`, imported by ParaView's pvbatch (ImportPresets, ApplyPreset without rescaling),
#     its colour and opacity points checked against the file, and the demo's query phantom
#     rendered with it (bench/paraview_exchange.py), beside cbrtf's rendering of the same;
#  2. a 2D TF designed on the demo's query line (`cbrtf query --tf-2d`, the demo's KB)
#     exported with `cbrtf tf export --format paraview-2d --volume`, loaded by pvbatch as a
#     state, its boxes, ranges and image checked, and the phantom rendered with it beside cbrtf;
#  3. Slicer's shipped presets (../shared/data/slicer/presets.xml) CT-AAA and CT-Bone read by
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
# pvbatch logs to stderr; keep it apart, and keep only the script's own lines, per check.
check() {
  local name=$1
  shift
  pv bench/paraview_exchange.py "$@" 2>"$work/pvbatch.log" | tee "$work/check-$name.txt" ||
    { grep -v '^ *[0-9]* *0x' "$work/pvbatch.log" | tail -5 >&2; exit 1; }
}

phantom=$work/demo/query/phantom_000_ct.nii.gz
"$cbrtf" tf export --tf "$work/demo/tf_optimised.json" --format paraview --out "$work/designed-paraview.json" --force
"$cbrtf" convert --in "$phantom" --out "$work/phantom_lps.mha" --order LPS --force >/dev/null
check designed --preset "$work/designed-paraview.json" --volume "$work/phantom_lps.mha" --png "$out/paraview.png"
"$cbrtf" render --volume "$phantom" --tf "$work/demo/tf_optimised.json" --no-shading --out "$out/cbrtf.png" --force

# The demo's query line again, designed as a 2D TF; the state is made for the volume ParaView reads.
read -r from to < <(python3 -c 'import json, sys
q = json.load(open(sys.argv[1]))["query"]
print(*(",".join(repr(v) for v in q[k]) for k in ("entry_mm", "exit_mm")))' "$work/demo/design.json")
"$cbrtf" query --kb "$work/demo/kb.sqlite" --volume "$phantom" --from "$from" --to "$to" --tf-2d \
  --out "$work/tf-2d.json" --force >"$work/query-2d.log"
"$cbrtf" tf export --tf "$work/tf-2d.json" --volume "$work/phantom_lps.mha" --out "$work/tf-2d.pvsm" --force
check 2d --state "$work/tf-2d.pvsm" --volume "$work/phantom_lps.mha" --png "$out/paraview-2d.png"
"$cbrtf" render --volume "$phantom" --tf "$work/tf-2d.json" --no-shading --out "$out/cbrtf-2d.png" --force
bands=$(python3 -c 'import json, sys
tf = json.load(open(sys.argv[1]))
print(len({g for c in tf["components"] for o in c.get("owned", []) for g in o[2:]}) - 1)' "$work/tf-2d.json")
apexmax=$(python3 -c 'import json, sys
tf = json.load(open(sys.argv[1]))
print("%.2f" % max(c["points"][c["apex"]]["opacity"] for c in tf["components"]))' "$work/tf-2d.json")
sample=$(sed -n 's/.*sampled every \([0-9.]*\) mm.*/\1/p' "$work/tf-2d.pvsm" | xargs printf '%.2f')

for p in CT-AAA CT-Bone; do
  "$cbrtf" render --volume "$ct" --tf "$presets#$p" --out "$out/slicer-$p.png" --force
done
"$cbrtf" tf presets "$presets" >"$work/presets.txt"
"$cbrtf" tf export --tf "$presets#CT-AAA" --format paraview --out "$work/ct-aaa-paraview.json" --force
"$cbrtf" convert --in "$ct" --out "$work/example_ct_lps.mha" --order LPS --force >/dev/null
check ct-aaa --preset "$work/ct-aaa-paraview.json" --volume "$work/example_ct_lps.mha" --png "$out/paraview-CT-AAA.png"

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
$(cat "$work/check-designed.txt")
\`\`\`

ParaView (\`paraview.png\`, its default volume mapper on Mesa's software OpenGL, scalar
opacity unit distance 1 mm as cbrtf's opacities are per mm, shading off) and cbrtf (\`cbrtf.png\`,
\`cbrtf render --no-shading\`) from the patient's anterior side, orthographic. The volume
goes to ParaView as a MetaImage stored LPS (\`cbrtf convert --order LPS\`), as ParaView's
reader keeps no direction cosines; Debian's ParaView 5.11 has no NIfTI reader.

| ParaView | cbrtf |
|---|---|
| ![ParaView](paraview.png) | ![cbrtf](cbrtf.png) |

## A designed 2D TF into ParaView

ParaView 5.11 holds a 2D transfer function (intensity x gradient magnitude) as a
\`TransferFunction2D\` proxy of boxes, drawn when the volume representation's
\`UseTransfer2D\` is on (\`UseGradientForTransfer2D\`, on by default, makes the gradient
magnitude its Y axis); it has no preset form, and ParaView saves it only in a state file.
The demo's query line designed again as a 2D TF (\`cbrtf query --tf-2d\`, the demo's KB:
owned regions in $bands gradient bands), exported with
\`cbrtf tf export --volume phantom_lps.mha --out tf-2d.pvsm\` (format \`paraview-2d\`: a state
holding that one proxy, registered as \`MetaImage.TransferFunction2D\`, the name under which
ParaView finds the 2D TF of the array \`MetaImage\`), then in pvbatch: \`LoadState(file)\`
before opening the volume, \`UseTransfer2D = 1\`, and checks after rendering
(\`bench/paraview_exchange.py\`): the boxes ParaView holds against the file's, its ranges (the
value range is the one ParaView sets to the data's, the gradient range is the file's: 0 to
0.25 x the value range / the mean spacing, the range VTK's shader maps the image over), the
image it draws the boxes into (\`OutputDimensions\` 1024 x 256: every pixel of a box holds its
colour; the mean alpha over each box against the mean the mapping meant for it), and that
the unit distance plays no part in 2D (so the file's alphas are per ray sample), and ParaView's
ray step measured on uniform slabs against VTK's spacing-adjusted rule, which the export
takes for the phantom (\`paraViewSampleDistance\`):

\`\`\`
$(cat "$work/check-2d.txt")
\`\`\`

How the TF becomes boxes and what that approximates is in \`src/tf/tf_exchange.h\`
("ParaView 2D"): a box is a Gaussian bump (alpha 0.25 of its peak at the middle of a side),
so each linear piece of the TF in each gradient band is one box of the piece's mean opacity,
where that needs no alpha above 1. The mean ratio above is ParaView's discrete drawing of
the bumps against that continuous mean; boxes at alpha 1 could not reach their piece's mean
(the optimised TF's apex opacities reach $apexmax per mm, and ParaView steps $sample mm through
the phantom).
ParaView (\`paraview-2d.png\`, shading off) and cbrtf (\`cbrtf-2d.png\`,
\`cbrtf render --no-shading\` of the same TF JSON), as above:

| ParaView, 2D TF | cbrtf, 2D TF |
|---|---|
| ![ParaView 2D](paraview-2d.png) | ![cbrtf 2D](cbrtf-2d.png) |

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
$(cat "$work/check-ct-aaa.txt")
\`\`\`

![CT-AAA in ParaView](paraview-CT-AAA.png)
EOF
} >"$out/README.md"
echo "paraview_exchange: wrote $out"
