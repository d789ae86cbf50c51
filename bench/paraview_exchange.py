# Run by pvbatch from bench/paraview_exchange.sh (ParaView 5.11, Debian's `paraview`): imports
# the ParaView colour-map JSON that `cbrtf tf export --format paraview` wrote, applies it
# without rescaling (so its HU stay HU), checks that ParaView's colour and opacity functions
# hold exactly the file's points, and renders a CT with it from the patient's anterior side
# to a PNG. The CT is a MetaImage stored LPS (`cbrtf convert --order LPS`): ParaView's reader
# ignores direction cosines, and with identity ones its coordinates are LPS mm, so anterior is
# -y and superior +z. Prints one line per check; exits non-zero on any difference.
import argparse
import json
import os
import sys

from paraview.simple import (ColorBy, CreateView, GetColorTransferFunction, GetOpacityTransferFunction,
                             ImportPresets, OpenDataFile, Render, SaveScreenshot, Show)


def fail(message):
    print("paraview_exchange: " + message, file=sys.stderr)
    sys.exit(1)


def compare(what, held, exported):
    """Points ParaView holds against the file's: counts and the largest difference."""
    if len(held) != len(exported):
        fail("%s: ParaView holds %d values, the file %d" % (what, len(held), len(exported)))
    diff = max(abs(a - b) for a, b in zip(held, exported))
    print("%s: %d points in the file, %d in ParaView, max |difference| %g" % (what, len(exported) // 4, len(held) // 4, diff))
    if diff != 0:
        fail(what + ": ParaView's points differ from the exported ones")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--preset", required=True, help="ParaView colour-map JSON written by cbrtf")
    parser.add_argument("--volume", required=True, help="a CT in HU, MetaImage stored LPS")
    parser.add_argument("--png", required=True)
    parser.add_argument("--size", type=int, default=512)
    args = parser.parse_args()

    with open(args.preset) as f:
        preset = json.load(f)[0]
    if not ImportPresets(args.preset):
        fail("ImportPresets refused " + args.preset)

    reader = OpenDataFile(args.volume)
    if reader is None:
        fail("ParaView cannot read " + args.volume)
    reader.UpdatePipeline()
    array = reader.PointData.keys()[0]
    view = CreateView("RenderView")
    view.ViewSize = [args.size, args.size]
    view.OrientationAxesVisibility = 0
    view.UseColorPaletteForBackground = 0
    view.Background = [0, 0, 0]  # as cbrtf's PNGs
    display = Show(reader, view)
    display.SetRepresentationType("Volume")
    ColorBy(display, ("POINTS", array))
    colour = GetColorTransferFunction(array)
    opacity = GetOpacityTransferFunction(array)
    colour.AutomaticRescaleRangeMode = "Never"  # keep the preset's HU through every render (opacity follows it)
    if not colour.ApplyPreset(preset["Name"], False) or not opacity.ApplyPreset(preset["Name"], False):
        fail("ApplyPreset failed for '%s'" % preset["Name"])
    display.ScalarOpacityUnitDistance = 1.0  # cbrtf's (and Slicer's) opacities are per mm
    display.Shade = 0  # ParaView's default; the script compares with cbrtf's --no-shading

    bounds = reader.GetDataInformation().GetBounds()
    centre = [(bounds[2 * i] + bounds[2 * i + 1]) / 2 for i in range(3)]
    camera = view.GetActiveCamera()
    camera.SetFocalPoint(*centre)
    camera.SetPosition(centre[0], centre[1] - 1000, centre[2])  # in front of the patient
    camera.SetViewUp(0, 0, 1)
    camera.ParallelProjectionOn()  # cbrtf's default camera is orthographic
    view.ResetCamera(False)
    Render(view)

    # Checked after rendering: what ParaView drew with, not only what it was given.
    print("preset '%s' imported and applied without rescaling to '%s' of %s" % (preset["Name"], array, os.path.basename(args.volume)))
    compare("colour (RGBPoints)", list(colour.RGBPoints), preset["RGBPoints"])
    compare("opacity (Points)", list(opacity.Points), preset["Points"])
    SaveScreenshot(args.png, view, ImageResolution=[args.size, args.size])
    print("rendered to " + os.path.basename(args.png))


main()
