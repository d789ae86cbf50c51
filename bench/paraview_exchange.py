# Run by pvbatch from bench/paraview_exchange.sh (ParaView 5.11, Debian's `paraview`). With
# --preset: imports the ParaView colour-map JSON that `cbrtf tf export --format paraview`
# wrote, applies it without rescaling (so its HU stay HU) and checks that ParaView's colour
# and opacity functions hold exactly the file's points. With --state: loads the state that
# `cbrtf tf export --format paraview-2d` wrote (one TransferFunction2D proxy), turns the 2D TF
# on, and checks that ParaView holds the file's boxes and ranges, that the image it draws
# them into keeps each box's colour and, box by box, the mean alpha the mapping meant
# (tf_exchange.h, "ParaView 2D"), and that the unit distance plays no part. Either way it
# renders a CT from the patient's anterior side to a PNG. The CT is a MetaImage stored LPS
# (`cbrtf convert --order LPS`): ParaView's reader ignores direction cosines, and with
# identity ones its coordinates are LPS mm, so anterior is -y and superior +z. Prints one
# line per check; exits non-zero on any failure.
import argparse
import json
import math
import os
import sys
import xml.etree.ElementTree as ET

from paraview.simple import (ColorBy, CreateView, GetColorTransferFunction, GetOpacityTransferFunction,
                             GetTransferFunction2D, ImportPresets, LoadState, OpenDataFile, Render, SaveScreenshot,
                             Show)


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


def state_properties(path):
    """The numbers of each property of the state's TransferFunction2D proxy, and its registered name."""
    root = ET.parse(path).getroot()
    proxy = root.find(".//Proxy[@group='transfer_2d_functions']")
    item = root.find(".//ProxyCollection[@name='transfer_2d_functions']/Item")
    values = {p.get("name"): [float(e.get("value")) for e in p.findall("Element")] for p in proxy.findall("Property")}
    return values, item.get("name")


def gaussian_mean(lo, hi, vlo, vhi):
    """The mapping's mean of a box's Gaussian (sigma 0.3 of the box) over its part [vlo, vhi]."""
    size, centre, k = hi - lo, (lo + hi) / 2, 1 / (0.3 * math.sqrt(2))
    u0, u1 = (vlo - centre) / size, (vhi - centre) / size
    return 0.3 * math.sqrt(math.pi / 2) * (math.erf(u1 * k) - math.erf(u0 * k)) / (u1 - u0)


def footprint(start, size, lo, hi, n):
    """The pixels of one axis that ParaView's vtkPVTransferFunction2D::Build gives a box."""
    step = (hi - lo) / n
    first = 0 if start <= lo else (n if start >= hi else int((start - lo) / step))
    end = 0 if start + size <= lo else (n if start + size >= hi else int((start + size - lo) / step))
    return range(first, end)


def check_image(tf2, boxes, held_range, dims):
    """Each box's pixels in the image ParaView draws: its colour (no box on another), and their
    mean alpha against the mapping's mean for the box (alpha x the Gaussian's means)."""
    image = tf2.GetClientSideObject().GetFunction()
    rgba = image.GetPointData().GetScalars()
    width, height = dims
    colour_diff, ratios, clamped = 0.0, [], 0
    for b in range(0, len(boxes), 8):
        x, y, w, h, r, g, bl, a = boxes[b:b + 8]
        xs = footprint(x, w, held_range[0], held_range[1], width)
        ys = footprint(y, h, held_range[2], held_range[3], height)
        if not xs or not ys:
            continue
        total = 0.0
        for j in ys:
            for i in xs:
                t = j * width + i
                colour_diff = max(colour_diff, *(abs(rgba.GetComponent(t, c) - v) for c, v in enumerate((r, g, bl))))
                total += rgba.GetComponent(t, 3)
        if a == 1:  # clamped: the mapping did not reach the piece's mean
            clamped += 1
            continue
        meant = a * gaussian_mean(x, x + w, max(x, held_range[0]), min(x + w, held_range[1])) * \
            gaussian_mean(y, y + h, max(y, held_range[2]), min(y + h, held_range[3]))
        ratios.append(total / (len(xs) * len(ys)) / meant)
    ratios.sort()
    print("image %dx%d: box colours kept to %.3g (1/255 = %.3g: ParaView stores a box in bytes); mean alpha over "
          "each box / the mapping's mean: median %.3f, %.3f .. %.3f over %d boxes (%d at alpha 1 left out)"
          % (width, height, colour_diff, 1 / 255, ratios[len(ratios) // 2], ratios[0], ratios[-1], len(ratios), clamped))
    if colour_diff > 1 / 255 + 1e-6:
        fail("a pixel of the 2D TF image does not hold its box's colour")


def screenshot_pixels(view, path, size):
    SaveScreenshot(path, view, ImageResolution=[size, size])
    from paraview.vtk.vtkIOImage import vtkPNGReader
    reader = vtkPNGReader()
    reader.SetFileName(path)
    reader.Update()
    pixels = reader.GetOutput().GetPointData().GetScalars()
    return [pixels.GetTuple(i) for i in range(pixels.GetNumberOfTuples())]


def slab_sample_distance(spacing, dims, alpha_wanted=0.021):
    """ParaView's ray step measured on a uniform slab seen face on through a flat white 2D TF:
    the slab's rendered brightness is 1 - (1 - alpha)^(thickness / step)."""
    from paraview.vtk.vtkCommonDataModel import vtkImageData
    from paraview.vtk.vtkCommonCore import vtkFloatArray
    from paraview.simple import Delete, TrivialProducer
    image = vtkImageData()
    image.SetDimensions(*dims)
    image.SetSpacing(*spacing)
    values = vtkFloatArray()
    values.SetName("slab")
    values.SetNumberOfTuples(dims[0] * dims[1] * dims[2])
    values.Fill(100.0)
    values.SetValue(0, 0.0)  # a range of values for the mapper
    image.GetPointData().SetScalars(values)
    source = TrivialProducer()
    source.GetClientSideObject().SetOutput(image)
    view = CreateView("RenderView")
    view.ViewSize = [200, 200]
    view.OrientationAxesVisibility = 0
    view.UseColorPaletteForBackground = 0
    view.Background = [0, 0, 0]
    display = Show(source, view)
    display.SetRepresentationType("Volume")
    ColorBy(display, ("POINTS", "slab"))
    display.Shade = 0
    display.UseTransfer2D = 1
    tf2 = GetTransferFunction2D("slab")
    tf2.AutomaticRescaleRangeMode = "Never"
    tf2.OutputDimensions = [16, 16]
    tf2.Boxes = [-1000, -1000, 2100, 2100, 1, 1, 1, alpha_wanted]  # so large it is flat over the image
    bounds = source.GetDataInformation().GetBounds()
    centre = [(bounds[2 * i] + bounds[2 * i + 1]) / 2 for i in range(3)]
    camera = view.GetActiveCamera()
    camera.SetFocalPoint(*centre)
    camera.SetPosition(centre[0], centre[1], centre[2] + 1000)
    camera.SetViewUp(0, 1, 0)
    camera.ParallelProjectionOn()
    view.ResetCamera(False)
    Render(view)
    alpha = tf2.GetClientSideObject().GetFunction().GetPointData().GetScalars().GetComponent(8 * 16 + 8, 3)
    pixels = screenshot_pixels(view, "/tmp/paraview_exchange_slab.png", 200)
    os.remove("/tmp/paraview_exchange_slab.png")
    middle = [pixels[j * 200 + i][0] / 255 for j in range(90, 110) for i in range(90, 110)]
    brightness = sum(middle) / len(middle)
    Delete(display)
    Delete(view)
    Delete(source)
    return (dims[2] - 1) * spacing[2] * math.log(1 - alpha) / math.log(1 - brightness)


def vtk_sample_distance(spacing, dims):
    """vtkVolumeMapper::SpacingAdjustedSampleDistance, as cbrtf's paraViewSampleDistance has it."""
    per_axis = ((dims[0] - 1) * (dims[1] - 1) * (dims[2] - 1)) ** 0.333
    half = sum(spacing) / 6
    return half * (0.01 + 0.99 * per_axis / 100) if per_axis < 100 else half


def main():
    parser = argparse.ArgumentParser()
    given = parser.add_mutually_exclusive_group(required=True)
    given.add_argument("--preset", help="ParaView colour-map JSON written by cbrtf")
    given.add_argument("--state", help="ParaView 2D TF state (.pvsm) written by cbrtf")
    parser.add_argument("--volume", required=True, help="a CT in HU, MetaImage stored LPS")
    parser.add_argument("--png", required=True)
    parser.add_argument("--size", type=int, default=512)
    args = parser.parse_args()

    if args.preset:
        with open(args.preset) as f:
            preset = json.load(f)[0]
        if not ImportPresets(args.preset):
            fail("ImportPresets refused " + args.preset)
    else:
        written, registered = state_properties(args.state)
        LoadState(args.state)  # before the data, as a user would load it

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
    if args.preset:
        colour = GetColorTransferFunction(array)
        opacity = GetOpacityTransferFunction(array)
        colour.AutomaticRescaleRangeMode = "Never"  # keep the preset's HU through every render (opacity follows it)
        if not colour.ApplyPreset(preset["Name"], False) or not opacity.ApplyPreset(preset["Name"], False):
            fail("ApplyPreset failed for '%s'" % preset["Name"])
        display.ScalarOpacityUnitDistance = 1.0  # cbrtf's (and Slicer's) opacities are per mm
    else:
        display.UseTransfer2D = 1
        display.UseGradientForTransfer2D = 1  # ParaView's default: the gradient magnitude as Y
        tf2 = GetTransferFunction2D(array)
        if registered != array + ".TransferFunction2D" or tf2.SMProxy is not display.TransferFunction2D.SMProxy:
            fail("the volume does not draw with the loaded 2D TF ('%s', array '%s')" % (registered, array))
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
    if args.preset:
        print("preset '%s' imported and applied without rescaling to '%s' of %s" % (preset["Name"], array, os.path.basename(args.volume)))
        compare("colour (RGBPoints)", list(colour.RGBPoints), preset["RGBPoints"])
        compare("opacity (Points)", list(opacity.Points), preset["Points"])
        SaveScreenshot(args.png, view, ImageResolution=[args.size, args.size])
    else:
        print("state %s loaded: '%s' (properties %s) drawn by '%s' of %s with UseTransfer2D on"
              % (os.path.basename(args.state), registered, ", ".join(tf2.ListProperties()), array,
                 os.path.basename(args.volume)))
        boxes, held_range = list(tf2.Boxes), list(tf2.Range)
        diff = max(abs(a - b) for a, b in zip(boxes, written["Boxes"])) if len(boxes) == len(written["Boxes"]) else None
        print("boxes: %d in the file, %d in ParaView, max |difference| %s"
              % (len(written["Boxes"]) // 8, len(boxes) // 8, diff))
        if diff != 0:
            fail("ParaView's boxes differ from the file's")
        data_range = reader.PointData[array].GetRange()
        print("range: gradient %s in the file, %s in ParaView; values %s in the file, %s in ParaView "
              "(ParaView sets them to the data's, %s)"
              % (written["Range"][2:], held_range[2:], written["Range"][:2], held_range[:2], list(data_range)))
        if held_range[2:] != written["Range"][2:] or held_range[:2] != list(data_range) or \
                written["Range"][:2] != list(data_range):
            fail("ParaView's 2D TF range is not the file's (the volume's)")
        dims = list(tf2.OutputDimensions)
        if dims != [int(v) for v in written["OutputDimensions"]]:
            fail("ParaView's OutputDimensions %s are not the file's" % dims)
        check_image(tf2, boxes, held_range, dims)
        first = screenshot_pixels(view, args.png, args.size)
        display.ScalarOpacityUnitDistance = 10.0
        Render(view)
        again = screenshot_pixels(view, args.png + ".unit10.png", args.size)
        os.remove(args.png + ".unit10.png")
        display.ScalarOpacityUnitDistance = 1.0
        same = first == again
        print("unit distance 1 and 10 mm render %s: the 2D TF's alpha is per ray sample"
              % ("the same image" if same else "differently"))
        if not same:
            fail("the unit distance changed the 2D rendering: the export's per-sample alphas do not hold")
        measured = []
        for spacing, dims in (((1, 1, 1), (64, 64, 20)), ((1, 1, 1), (64, 64, 40)), ((0.5, 0.5, 2), (64, 64, 20))):
            step, model = slab_sample_distance(spacing, dims), vtk_sample_distance(spacing, dims)
            measured.append("%s voxels of %s mm: %.3f mm (VTK's rule %.3f)" % ("x".join(map(str, dims)),
                            "x".join(map(str, spacing)), step, model))
            if abs(step / model - 1) > 0.03:
                fail("ParaView's ray step %.4f mm is not VTK's spacing-adjusted %.4f mm" % (step, model))
        print("ray step on uniform slabs: " + "; ".join(measured))
    print("rendered to " + os.path.basename(args.png))


main()
