#!/usr/bin/env bash
# Wood-grain banding on real CT with 3 mm slices, without and with jittered ray starts: the
# TotalSegmentator example CT (../shared/data/realct/example_ct.nii.gz, 122 x 101 x 112 at 3 mm)
# rendered by the built `cbrtf render` at the default step (1.5 mm), shaded, from an oblique
# view, with a sharp TF (a thin skin layer and a steep bone ramp). Both images are compared with
# a reference at an 8 times finer step (no jitter), by the RMS of the difference blurred over
# 5 x 5 pixels: bands are coherent and survive the blur, jitter's per-pixel noise mostly
# averages away; and the same with the normal map's normals (--nearest-normals), each voxel's
# own (nearest_unblended.png) and blended across voxels coarse on screen (nearest.png, the
# default). Writes bench/results/render_jitter/{before,after,nearest,nearest_unblended}.png
# and README.md.
# Usage: bash bench/render_jitter.sh   (BUILD=folder of a build, CT=another volume)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
CT=${CT:-../shared/data/realct/example_ct.nii.gz}
out=bench/results/render_jitter
[ -x "$BUILD/cbrtf" ] || cmake --build "$BUILD" -j "$(nproc)" --target cbrtf
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$out"

# A ParaView colour map: a skin layer from -600 to -200 HU, and bone from 180 to 260 HU.
cat >"$work/tf.json" <<'TF'
[{"ColorSpace": "RGB", "Name": "skin and bone, sharp",
  "Points": [-1024, 0, 0.5, 0, -600, 0, 0.5, 0, -400, 0.3, 0.5, 0, -200, 0, 0.5, 0,
             180, 0, 0.5, 0, 260, 0.8, 0.5, 0, 3071, 0.8, 0.5, 0],
  "RGBPoints": [-1024, 0.85, 0.6, 0.5, 150, 0.85, 0.6, 0.5, 260, 1, 0.97, 0.9, 3071, 1, 0.97, 0.9]}]
TF
view=(--volume "$CT" --tf "$work/tf.json" --elevation 25 --azimuth 30 --size 512 --force)
"$BUILD/cbrtf" render "${view[@]}" --no-jitter --out "$out/before.png"
"$BUILD/cbrtf" render "${view[@]}" --out "$out/after.png"
"$BUILD/cbrtf" render "${view[@]}" --nearest-normals --out "$out/nearest.png"
"$BUILD/cbrtf" render "${view[@]}" --nearest-normals --coarse-voxel-pixels inf --out "$out/nearest_unblended.png"
step=$(/usr/bin/python3 - "$CT" <<'PY'
import gzip, struct, sys
h = gzip.open(sys.argv[1]).read(348)
pixdim = struct.unpack("<8f", h[76:108])
print(min(pixdim[1:4]) / 2 / 8)
PY
)
"$BUILD/cbrtf" render "${view[@]}" --no-jitter --step "$step" --out "$work/reference.png"

stats=$(/usr/bin/python3 - "$work/reference.png" "$out/before.png" "$out/after.png" "$out/nearest_unblended.png" "$out/nearest.png" <<'PY'
import struct, sys, zlib

def read_png(path):
    data = open(path, "rb").read()
    pos, idat = 8, b""
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, colour = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and colour == 2, "8-bit RGB expected"
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw, stride, rows, prev = zlib.decompress(idat), 3 * w, [], bytearray(3 * w)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for x in range(stride):
            a = line[x - 3] if x >= 3 else 0
            b, c = prev[x], prev[x - 3] if x >= 3 else 0
            if f == 1: line[x] = (line[x] + a) & 255
            elif f == 2: line[x] = (line[x] + b) & 255
            elif f == 3: line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    return w, h, rows

def grey(img):
    w, h, rows = img
    return w, h, [[sum(r[3 * x:3 * x + 3]) / 3 for x in range(w)] for r in rows]

def low_frequency_error(a, ref):
    w, h, pa = a
    _, _, pr = ref
    d = [[pa[y][x] - pr[y][x] for x in range(w)] for y in range(h)]
    # 5 x 5 box sums through running sums along rows, then columns.
    rowsum = []
    for r in d:
        s = [0.0]
        for v in r: s.append(s[-1] + v)
        rowsum.append([s[x + 5] - s[x] for x in range(w - 4)])
    total, n = 0.0, 0
    for x in range(w - 4):
        s = [0.0]
        for y in range(h): s.append(s[-1] + rowsum[y][x])
        for y in range(h - 4):
            v = (s[y + 5] - s[y]) / 25
            total += v * v
            n += 1
    return (total / n) ** 0.5

def mean_abs(a, ref):
    w, h, pa = a
    return sum(abs(pa[y][x] - ref[2][y][x]) for y in range(h) for x in range(w)) / (w * h)

ref, *images = (grey(read_png(p)) for p in sys.argv[1:6])
print(" ".join(f"{low_frequency_error(i, ref):.2f}" for i in images), " ".join(f"{mean_abs(i, ref):.2f}" for i in images))
PY
)
read -r lfBefore lfAfter lfUnblended lfNearest maBefore maAfter maUnblended maNearest <<<"$stats"

cat >"$out/README.md" <<MD
# Wood-grain banding on a 3 mm CT, without and with jitter

Written by \`bench/render_jitter.sh\` on $(date -u +%Y-%m-%d).

Volume: \`example_ct.nii.gz\` of \`../shared/data/realct\` (TotalSegmentator's example CT,
122 x 101 x 112 voxels of 3 mm). \`cbrtf render --elevation 25 --azimuth 30 --size 512\`,
shaded, default step (half the spacing: 1.5 mm), with a sharp TF (ParaView JSON in the
script: a skin layer from -600 to -200 HU, bone from 180 to 260 HU).
\`before.png\`: \`--no-jitter\`, every ray sampled at t = k x 1.5 mm from its start plane, so
the rays share sample planes; \`after.png\`: the default, each ray's start offset by a
per-pixel fraction of a step (a hash of the pixel), which turns bands that come from the
shared sample planes into fine noise.

Against a reference rendered at an 8 times finer step (${step} mm, no jitter), on the grey
level (0..255):

| image | RMS of the difference blurred over 5 x 5 pixels (bands) | mean absolute difference |
|---|---|---|
| before (no jitter) | ${lfBefore} | ${maBefore} |
| after (jitter) | ${lfAfter} | ${maAfter} |
| nearest_unblended.png (jitter, \`--nearest-normals --coarse-voxel-pixels inf\`: each voxel's own normal) | ${lfUnblended} | ${maUnblended} |
| nearest.png (jitter, \`--nearest-normals\`: the web app's shading, blended across coarse voxels) | ${lfNearest} | ${maNearest} |

The blurred difference keeps what is coherent over several pixels (bands) and averages away
most per-pixel noise; the mean absolute difference counts both. On this volume and TF jitter
changes little: most of the bands visible in both images (vertical stripes at the sides of
the body, contour lines on the table and on the bones) are terraces of the 3 mm voxel grid
itself, where the iso-surfaces of the trilinear interpolant step from one voxel layer to the
next. They are in the interpolated field, not in the sample placement, so no start offset
removes them (a smoother reconstruction filter would); the reference shows them too. The unit test
\`RenderJitter.RemovesWoodGrainBanding\` measures the same on a synthetic field with 3 mm
slices.

The last two rows shade from the normal map of interactive frames (the web app's, which
reuse one per volume), where the stills above interpolate the gradient at each sample.
\`nearest_unblended.png\` takes each sample's nearest voxel's normal, so on 3 mm voxels (4
pixels here) its shading changes in 3 mm steps. \`nearest.png\`, the default, blends the
shading of the voxels either side, weighted by trilinear weight times gradient magnitude,
along every axis whose voxels span more than 1.5 pixels (here all three).

| nearest_unblended.png | nearest.png | after.png (smooth normals) |
|---|---|---|
| ![](nearest_unblended.png) | ![](nearest.png) | ![](after.png) |
MD
cat "$out/README.md"
