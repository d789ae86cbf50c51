#!/usr/bin/python3
# The VTK side of bench/render_vs_vtk.sh: renders DIR/volume.mhd with the LUT of DIR/tf.txt
# and the view of DIR/camera.txt through vtkFixedPointVolumeRayCastMapper (VTK's CPU ray
# caster): same image size, sample distance, opacity unit distance and TF, offscreen;
# unshaded, or with MODE "shaded" shading on with camera.txt's ambient, diffuse, specular and
# specular power (VTK's default headlight). Times RUNS renders after a warm-up inside this
# process (file loading is not timed), writes DIR/vtk.png (shaded: DIR/vtk_shaded.png),
# prints the median wall-clock and CPU milliseconds and, where DIR/cbrtf.png (cbrtf_shaded.png)
# exists, how far the two images differ (per RGB channel, 0..255). Bench tooling only.
# Usage: vtk_render.py DIR RUNS [shaded]
import statistics
import sys
import time

import vtk


def read_camera(path):
    cam = {}
    with open(path) as f:
        for line in f:
            key, *values = line.split()
            cam[key] = [float(v) for v in values]
    return cam


def read_tf(path):
    colour = vtk.vtkColorTransferFunction()
    opacity = vtk.vtkPiecewiseFunction()
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                continue
            hu, r, g, b, a = (float(v) for v in line.split())
            colour.AddRGBPoint(hu, r, g, b)
            opacity.AddPoint(hu, a)
    colour.ClampingOn()
    opacity.ClampingOn()
    return colour, opacity


def main():
    folder, runs = sys.argv[1], int(sys.argv[2])
    shaded = len(sys.argv) > 3 and sys.argv[3] == "shaded"
    suffix = "_shaded" if shaded else ""
    cam = read_camera(f"{folder}/camera.txt")
    reader = vtk.vtkMetaImageReader()
    reader.SetFileName(f"{folder}/volume.mhd")
    reader.Update()

    colour, opacity = read_tf(f"{folder}/tf.txt")
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(colour)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(1.0)  # the LUT's opacities are per 1 mm, as cbrtf's
    prop.SetInterpolationTypeToLinear()
    if shaded:
        prop.ShadeOn()
        prop.SetAmbient(cam["ambient"][0])
        prop.SetDiffuse(cam["diffuse"][0])
        prop.SetSpecular(cam["specular"][0])
        prop.SetSpecularPower(cam["specular_power"][0])
    else:
        prop.ShadeOff()

    mapper = vtk.vtkFixedPointVolumeRayCastMapper()
    mapper.SetInputConnection(reader.GetOutputPort())
    step = cam["step"][0]
    mapper.SetAutoAdjustSampleDistances(0)
    mapper.SetLockSampleDistanceToInputSpacing(0)
    mapper.SetSampleDistance(step)
    mapper.SetInteractiveSampleDistance(step)
    mapper.SetImageSampleDistance(1.0)  # one ray per pixel
    mapper.SetNumberOfThreads(2)

    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)

    renderer = vtk.vtkRenderer()
    renderer.SetBackground(0, 0, 0)
    renderer.AddVolume(volume)
    window = vtk.vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetSize(int(cam["width"][0]), int(cam["height"][0]))
    window.AddRenderer(renderer)

    camera = renderer.GetActiveCamera()
    camera.ParallelProjectionOn()
    camera.SetPosition(*cam["position"])
    camera.SetFocalPoint(*cam["focal"])
    camera.SetViewUp(*cam["viewup"])
    camera.SetParallelScale(cam["parallel_scale"][0])
    renderer.ResetCameraClippingRange()

    window.Render()  # warm-up: VTK builds its gradient/min-max tables on the first frame
    times, cpu = [], []
    for _ in range(runs):
        volume.Modified()  # make sure each Render() casts the rays again
        c0, t0 = time.process_time(), time.perf_counter()
        window.Render()
        times.append((time.perf_counter() - t0) * 1000)
        cpu.append((time.process_time() - c0) * 1000)  # all threads of the process

    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(window)
    grab.ReadFrontBufferOff()
    grab.Update()
    writer = vtk.vtkPNGWriter()
    writer.SetFileName(f"{folder}/vtk{suffix}.png")
    writer.SetInputConnection(grab.GetOutputPort())
    writer.Write()
    print(f"vtk_ms {statistics.median(times):.2f}")
    print(f"vtk_cpu_ms {statistics.median(cpu):.2f}")
    print(f"runs {runs}")
    compare(f"{folder}/cbrtf{suffix}.png", grab.GetOutput())


def compare(png, image):
    import os

    if not os.path.exists(png):
        return
    reader = vtk.vtkPNGReader()
    reader.SetFileName(png)
    as_float = []
    for source in (reader.GetOutputPort(), None):
        cast = vtk.vtkImageCast()
        if source is None:
            cast.SetInputData(image)
        else:
            cast.SetInputConnection(source)
        cast.SetOutputScalarTypeToFloat()
        as_float.append(cast)
    diff = vtk.vtkImageMathematics()
    diff.SetOperationToSubtract()
    diff.SetInputConnection(0, as_float[0].GetOutputPort())
    diff.SetInputConnection(1, as_float[1].GetOutputPort())
    absolute = vtk.vtkImageMathematics()
    absolute.SetOperationToAbsoluteValue()
    absolute.SetInputConnection(diff.GetOutputPort())
    absolute.Update()
    values = absolute.GetOutput().GetPointData().GetScalars()
    n = values.GetNumberOfTuples() * values.GetNumberOfComponents()
    total, largest, over8 = 0.0, 0.0, 0
    for i in range(n):
        v = values.GetValue(i)
        total += v
        largest = max(largest, v)
        over8 += v > 8
    print(f"mean_abs_diff {total / n:.3f}")
    print(f"max_abs_diff {largest:.0f}")
    print(f"over8_percent {100.0 * over8 / n:.3f}")


if __name__ == "__main__":
    main()
