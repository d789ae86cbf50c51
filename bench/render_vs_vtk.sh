#!/usr/bin/env bash
# cbrtf's CPU ray caster against VTK's (vtkFixedPointVolumeRayCastMapper) on one frame: a
# 512 x 512 anterior view of the 512 x 512 x 200 bench volume (phantom patient 0 of seed 1,
# resampled; bench/render_fixture.h) with the abdominal tent TF, unshaded and shaded (the same
# Phong material on both sides), at the renderer's default sample step and at 1 mm. Both
# sides time RUNS renders inside their own process after a warm-up (file loading excluded)
# and report medians. Writes bench/results/render_vs_vtk/{README.md,cbrtf.png,vtk.png,
# cbrtf_shaded.png,vtk_shaded.png} (images at the default step).
# VTK is a bench-only dependency (Debian's python3-vtk9, installed here if missing, as root).
# Usage: bash bench/render_vs_vtk.sh   (BUILD=folder of a -DCBRTF_BENCH=ON build, RUNS=n)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
RUNS=${RUNS:-9}
out=bench/results/render_vs_vtk

# The baseline is Debian's VTK (python3-vtk9, VTK 9.1). Debian's python3-paraview conflicts
# with it and puts ParaView's own VTK build (9.2, about 3x slower in this mapper, measured)
# under the same "import vtk" (bench/paraview_exchange.sh installs it): swap it back here.
if ! dpkg -s python3-vtk9 >/dev/null 2>&1 || { [ -z "${DISPLAY:-}" ] && ! command -v xvfb-run >/dev/null; }; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-vtk9 xvfb xauth
fi
vtkVersion=$(/usr/bin/python3 -c "import vtk; print(vtk.vtkVersion.GetVTKVersion())")
vtkPackage="python3-vtk9 $(dpkg-query -W -f='${Version}' python3-vtk9)"
if [ ! -x "$BUILD/bench/render_frame" ] || [ ! -x "$BUILD/bench/render_bench" ]; then
  cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DCBRTF_BENCH=ON >/dev/null
  cmake --build "$BUILD" -j "$(nproc)" --target render_frame render_bench
fi
# VTK draws its ray-cast image through OpenGL, so it needs a display; xvfb-run gives one.
vtk_python() { if [ -n "${DISPLAY:-}" ]; then /usr/bin/python3 "$@"; else xvfb-run -a /usr/bin/python3 "$@"; fi; }

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
value() { awk -v k="$1" '$1 == k { print $2 }' "$2"; }

ratio() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", a / b }'; }
rows="" shadedRows=""
for step in default 1; do
  if [ "$step" = default ]; then "$BUILD/bench/render_frame" write "$work"; else "$BUILD/bench/render_frame" write "$work" "$step"; fi
  "$BUILD/bench/render_frame" render "$work" "$RUNS" >"$work/cbrtf.txt"
  vtk_python bench/vtk_render.py "$work" "$RUNS" >"$work/vtk.txt"
  vtk_python bench/vtk_render.py "$work" "$RUNS" shaded >"$work/vtk_shaded.txt"
  c=$work/cbrtf.txt
  mm=$(value step_mm "$c"); full=$(value full_ms "$c")
  cached=$(value cached_ms "$c"); cpu=$(value cached_cpu_ms "$c")
  lit=$(value shaded_ms "$c"); litCpu=$(value shaded_cpu_ms "$c")
  smooth=$(value smooth_ms "$c"); smoothCpu=$(value smooth_cpu_ms "$c")
  own=$(value own_ms "$c"); ownCpu=$(value own_cpu_ms "$c")
  for mode in unshaded shaded "shaded, smooth normals"; do
    case $mode in
      unshaded) v=$work/vtk.txt; ms=$cached; msCpu=$cpu; fullCell="$full | $(ratio "$(value vtk_ms "$v")" "$full")" ;;
      shaded) v=$work/vtk_shaded.txt; ms=$lit; msCpu=$litCpu; fullCell="- | -" ;;
      *) v=$work/vtk_shaded.txt; ms=$smooth; msCpu=$smoothCpu; fullCell="- | -" ;;
    esac
    vtkms=$(value vtk_ms "$v"); vtkcpu=$(value vtk_cpu_ms "$v")
    diffs="$(value mean_abs_diff "$v") | $(value max_abs_diff "$v")"
    [ "$mode" = unshaded ] || [ "$mode" = shaded ] || diffs="- | -"
    rows+="| $mm | $mode | $fullCell | $ms | $vtkms | $(ratio "$vtkms" "$ms") | $msCpu | $vtkcpu | $(ratio "$vtkcpu" "$msCpu") | $diffs |"$'\n'
  done
  shadedRows+="| $mm | $cached | $lit | $(ratio "$lit" "$cached") | $own | $(ratio "$own" "$cached") | $smooth | $(ratio "$smooth" "$cached") | $cpu | $litCpu | $(ratio "$litCpu" "$cpu") | $smoothCpu | $(ratio "$smoothCpu" "$cpu") | $(value cache_build_ms "$c") |"$'\n'
  if [ "$step" = default ]; then
    mkdir -p "$out"
    cp "$work/cbrtf.png" "$work/vtk.png" "$work/cbrtf_shaded.png" "$work/cbrtf_shaded_smooth.png" "$work/vtk_shaded.png" "$out/"
  fi
done

# The Google Benchmark figures of the same build (bench/render_bench.cpp), medians of 5.
bench=$("$BUILD/bench/render_bench" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true 2>/dev/null |
  awk '/_median/ { name = $1; sub("/real_time_median", "", name); label = "";
                   for (i = 7; i <= NF; ++i) label = label " " $i;
                   printf "| %s | %s %s | %s %s |%s |\n", name, $2, $3, $4, $5, label }')

cat >"$out/README.md" <<EOF
# cbrtf vs VTK: one DVR frame on the CPU

Written by \`bench/render_vs_vtk.sh\` on $(date -u +%Y-%m-%d), $(nproc) cores
($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)), load average at the end
$(cut -d' ' -f1-3 /proc/loadavg).

Frame: 512 x 512 pixels, orthographic anterior view of a 512 x 512 x 200 float CT volume
(phantom patient 0 of population seed 1 resampled to 0.79 x 0.79 x 1.98 mm), the abdominal
tent TF of \`bench/render_fixture.cpp\` (lung, liver, contrast, bone; opacity per 1 mm),
trilinear interpolation, black background; unshaded, and shaded with the same Phong material
on both sides (ambient 0.25, diffuse 0.75, specular 0.35, specular power 20: cbrtf's
defaults) and a headlight. VTK $vtkVersion (Debian's $vtkPackage): \`vtkFixedPointVolumeRayCastMapper\` with the same sample
distance, \`ScalarOpacityUnitDistance\` 1, automatic sample-distance adjustment off, 2
threads, offscreen (Xvfb), its default light (a headlight); shaded, it takes normals from
a gradient volume it precomputes on the warm-up frame (directions encoded in 2 bytes per voxel). cbrtf:
\`renderDvr\`, default options otherwise (early termination at 0.99, empty-space skipping,
jittered ray starts, all cores); shaded, samples take their shading from a normal map built
once per volume (central differences, 2 bytes per voxel) through a per-frame table of every
code: a sample takes its nearest voxel's, except along the axes whose voxels span more than
1.5 pixels (here z: 1.98 mm slices at 0.8 mm per pixel), where it blends the two voxels'
either side, weighted by trilinear weight times gradient magnitude; "shaded, smooth normals" (\`smoothNormals\`, what cbrtf's
stills use) blends the voxels' central differences with each non-clear sample's trilinear
weights instead. Medians of $RUNS renders measured inside each process after one warm-up
render; file loading is not timed. "cached" reuses the volume's brick and normal maps (built
once per volume, as VTK keeps its min/max and gradient volumes between frames); "full" builds
the brick map in every call (unshaded only). cbrtf's four kinds of frame alternate in one process.

Wall-clock medians, then the CPU time of all threads per frame (cbrtf cached vs VTK), which
other jobs on the machine disturb less than the wall clock:

| step (mm) | shading | cbrtf full (ms) | VTK / cbrtf full | cbrtf cached (ms) | VTK (ms) | VTK / cbrtf cached | cbrtf CPU (ms) | VTK CPU (ms) | CPU ratio | mean abs diff (0..255) | max abs diff |
|---|---|---|---|---|---|---|---|---|---|---|---|
${rows}
What shading costs cbrtf (cached brick and normal maps, the same process, frames alternating;
"own normal" takes each sample's nearest voxel's normal without blending (\`coarseVoxelPixels\`
infinity, as before blending); "smooth" interpolates the gradient at each sample instead; the
last column builds both maps once, for a new volume):

| step (mm) | unshaded (ms) | shaded (ms) | shaded / unshaded | own normal (ms) | own normal / unshaded | smooth (ms) | smooth / unshaded | unshaded CPU (ms) | shaded CPU (ms) | CPU ratio | smooth CPU (ms) | smooth CPU ratio | cache build (ms) |
|---|---|---|---|---|---|---|---|---|---|---|---|---|---|
${shadedRows}
The default step is half the smallest voxel spacing. Differences between the images
(\`cbrtf.png\`, \`vtk.png\`, \`cbrtf_shaded.png\`, \`vtk_shaded.png\`, default step;
\`cbrtf_shaded_smooth.png\` for the smooth normals) come from VTK's 15-bit fixed-point
arithmetic and its own sample placement (no jitter), and shaded also from its normals (both
take precomputed normals, VTK's the nearest voxel's encoded in its own 2-byte scheme, cbrtf's
on a 255 x 255 octahedral map and blended along z) and its lighting model; they are largest at the body outline.
The machine is shared: other jobs ran at the same time, so absolute times vary between runs;
both renderers ran back to back under the same conditions.

## bench/render_bench (same build, same run)
DVR: the frame above (512 x 512, 512 x 512 x 200, default step), unshaded and shaded, with
the brick and normal maps (RenderCache) built in the call or beforehand, and shaded with
smooth normals; BM_BrickMap and BM_NormalMap build the two maps. Visibility: the same phantom resampled to
256^3, anterior view at 256 x 256, one compileView, one evaluate, and one compileView plus
200 evaluations with changing apex opacities (the optimiser's pattern). Wall-clock time,
and the CPU time of the benchmark's own thread (one of the workers).

| benchmark | wall (median) | main-thread CPU (median) | note |
|---|---|---|---|
${bench}
EOF
cat "$out/README.md"
