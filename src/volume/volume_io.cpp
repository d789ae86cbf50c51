// ITK-backed readers and writers for single-file volumes; DICOM folders go to dicom_series.
#include "volume/volume_io.h"

#include <itkImage.h>
#include <itkImageFileReader.h>
#include <itkImageFileWriter.h>
#include <itkImageIOFactory.h>
#include <itkGDCMImageIOFactory.h>
#include <itkMetaImageIOFactory.h>
#include <itkNiftiImageIOFactory.h>
#include <itkNrrdImageIOFactory.h>

#include <cmath>
#include <fstream>
#include <mutex>
#include <unistd.h>

#include "core/error.h"
#include "core/paths.h"
#include "volume/dicom_series.h"
#include "volume/nifti_check.h"
#include "volume/patient_frame.h"

namespace fs = std::filesystem;

namespace cbr {
namespace {

template <class P>
using ItkImage = itk::Image<P, 3>;

// The formats cbrtf reads and writes, registered explicitly rather than through
// ITK's CMake-generated registration header.
void registerFormats() {
    static std::once_flag once;
    std::call_once(once, [] {
        itk::NiftiImageIOFactory::RegisterOneFactory();
        itk::NrrdImageIOFactory::RegisterOneFactory();
        itk::MetaImageIOFactory::RegisterOneFactory();
        itk::GDCMImageIOFactory::RegisterOneFactory();
    });
}

std::string firstLine(const std::string& s) {
    std::string line = s.substr(0, s.find('\n'));
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
    return line;
}

void requireReadableFile(const fs::path& path) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error("no such file", path.string());
    if (fs::is_regular_file(path, ec)) {
        std::ifstream probe(path, std::ios::binary);
        if (!probe) throw Error("file is not readable", path.string());
        if (fs::file_size(path, ec) == 0) throw Error("file is empty", path.string());
    }
}

void checkDimensionality(const fs::path& path) {
    registerFormats();
    auto io = itk::ImageIOFactory::CreateImageIO(path.c_str(), itk::CommonEnums::IOFileMode::ReadMode);
    if (!io) throw Error("not an image format ITK can read (unknown extension or corrupt header)", path.string());
    try {
        io->SetFileName(path.string());
        io->ReadImageInformation();
    } catch (const itk::ExceptionObject& e) {
        throw Error("cannot read image header: " + firstLine(e.GetDescription()), path.string());
    }
    const unsigned n = io->GetNumberOfDimensions();
    if (n < 3) throw Error("image is " + std::to_string(n) + "-D; a volume is needed", path.string());
    for (unsigned d = 3; d < n; ++d)
        if (io->GetDimensions(d) > 1)
            throw Error("image is " + std::to_string(n) + "-D with more than one volume", path.string());
    if (io->GetNumberOfComponents() != 1)
        throw Error("image has " + std::to_string(io->GetNumberOfComponents()) + " components per voxel; a scalar volume is needed",
                    path.string());
}

// ITK 5.2's image IO is not safe to use from two threads at once, even on different
// files: ThreadSanitizer reports a data race inside NiftiImageIO::ReadImageInformation
// when two volumes load together (kb build, the web server). Reads go through ITK one at
// a time (DICOM series too); cbrtf's own NIfTI check, which decompresses the whole
// file, stays parallel.
std::mutex itkReadMutex;

template <class P>
typename ItkImage<P>::Pointer readItk(const fs::path& path) {
    requireReadableFile(path);
    if (isNiftiPath(path)) checkNiftiFile(path);
    const std::lock_guard lock(itkReadMutex);
    checkDimensionality(path);
    auto reader = itk::ImageFileReader<ItkImage<P>>::New();
    reader->SetFileName(path.string());
    try {
        reader->Update();
    } catch (const itk::ExceptionObject& e) {
        throw Error("cannot read image data (truncated or corrupt?): " + firstLine(e.GetDescription()), path.string());
    }
    return reader->GetOutput();
}

template <class P>
Geometry geometryOf(const ItkImage<P>& img) {
    Geometry g;
    const auto size = img.GetLargestPossibleRegion().GetSize();
    for (int a = 0; a < 3; ++a) {
        g.dims[a] = int(size[a]);
        g.spacing[a] = img.GetSpacing()[a];
        g.origin[a] = img.GetOrigin()[a];
        for (int c = 0; c < 3; ++c) g.direction[a * 3 + c] = img.GetDirection()[a][c];
    }
    return g;
}

template <class P, class T>
typename ItkImage<P>::Pointer toItk(const Volume<T>& v) {
    auto img = ItkImage<P>::New();
    typename ItkImage<P>::SizeType size;
    typename ItkImage<P>::SpacingType spacing;
    typename ItkImage<P>::PointType origin;
    typename ItkImage<P>::DirectionType dir;
    for (int a = 0; a < 3; ++a) {
        size[a] = v.geom.dims[a];
        spacing[a] = v.geom.spacing[a];
        origin[a] = v.geom.origin[a];
        for (int c = 0; c < 3; ++c) dir[a][c] = v.geom.direction[a * 3 + c];
    }
    img->SetRegions(size);
    img->SetSpacing(spacing);
    img->SetOrigin(origin);
    img->SetDirection(dir);
    img->Allocate();
    P* out = img->GetBufferPointer();
    for (std::size_t i = 0; i < v.voxels.size(); ++i) {
        if constexpr (std::is_same_v<P, std::int16_t>)
            out[i] = P(std::clamp(std::lround(v.voxels[i]), -32768L, 32767L));
        else
            out[i] = P(v.voxels[i]);
    }
    return img;
}

template <class P, class T>
void writeItk(const Volume<T>& v, const fs::path& path) {
    registerFormats();
    auto img = toItk<P>(v);
    const fs::path tmp = temporarySibling(path);
    auto writer = itk::ImageFileWriter<ItkImage<P>>::New();
    writer->SetFileName(tmp.string());
    writer->SetInput(img);
    writer->UseCompressionOn();
    try {
        writer->Update();
    } catch (const itk::ExceptionObject& e) {
        std::error_code ec;
        fs::remove(tmp, ec);
        throw Error("cannot write image: " + firstLine(e.GetDescription()), path.string());
    }
    commitTemporary(tmp, path);
}

}  // namespace

void checkVolumeShape(const Geometry& g, const fs::path& path) {
    for (int a = 0; a < 3; ++a)
        if (g.dims[a] < 2)
            throw Error("volume is " + std::to_string(g.dims[0]) + "x" + std::to_string(g.dims[1]) + "x" +
                            std::to_string(g.dims[2]) + " voxels; at least 2 along each axis are needed",
                        path.string());
    for (int a = 0; a < 3; ++a)
        if (!(g.spacing[a] > 0) || !std::isfinite(g.spacing[a]))
            throw Error("voxel spacing must be positive and finite", path.string());
}

void checkFinite(const CtVolume& v, const fs::path& path) {
    std::size_t bad = 0, first = 0;
    for (std::size_t i = 0; i < v.voxels.size(); ++i)
        if (!std::isfinite(v.voxels[i]) && bad++ == 0) first = i;
    if (bad) {
        const auto& d = v.geom.dims;
        const std::size_t i = first % d[0], j = first / d[0] % d[1], k = first / (std::size_t(d[0]) * d[1]);
        throw Error(std::to_string(bad) + " voxels are NaN or Inf (first at voxel " + std::to_string(i) + "," +
                        std::to_string(j) + "," + std::to_string(k) + ")",
                    path.string());
    }
}

CtVolume readCtVolume(const fs::path& path) {
    std::error_code ec;
    CtVolume v;
    if (fs::is_directory(path, ec)) {
        const std::lock_guard lock(itkReadMutex);
        v = readDicomSeries(path);
    } else {
        auto img = readItk<float>(path);
        v.geom = geometryOf(*img);
        const float* p = img->GetBufferPointer();
        v.voxels.assign(p, p + v.geom.voxelCount());
    }
    checkVolumeShape(v.geom, path);
    checkFinite(v, path);
    return toPatientFrame(std::move(v), path.string());
}

LabelVolume readLabelVolume(const fs::path& path) {
    auto img = readItk<double>(path);
    LabelVolume v;
    v.geom = geometryOf(*img);
    checkVolumeShape(v.geom, path);
    const double* p = img->GetBufferPointer();
    v.voxels.resize(v.geom.voxelCount());
    for (std::size_t i = 0; i < v.voxels.size(); ++i) {
        const double x = p[i];
        if (!(x >= 0 && x <= 255 && x == std::floor(x)))
            throw Error("label value " + std::to_string(x) + " is not an integer in 0..255", path.string());
        v.voxels[i] = std::uint8_t(x);
    }
    return toPatientFrame(std::move(v), path.string());
}

void writeVolume(const CtVolume& v, const fs::path& path, CtPixel pixel) {
    if (pixel == CtPixel::Int16)
        writeItk<std::int16_t>(v, path);
    else
        writeItk<float>(v, path);
}

void writeVolume(const LabelVolume& v, const fs::path& path) { writeItk<std::uint8_t>(v, path); }

}  // namespace cbr
