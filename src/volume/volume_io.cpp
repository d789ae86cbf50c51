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

#include <atomic>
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
        silenceToolkitWarnings();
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

bool endsWith(const std::string& s, const std::string& tail) {
    return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// The detached-header formats name their data file in the header (MetaImage's
// ElementDataFile, NRRD's "data file"). Read: where the data is, whether it is compressed,
// and where it starts when it follows the header in the same file.
struct RawData {
    fs::path file;           // empty: no data file named (ITK's own checks apply)
    bool compressed = false;
    std::uint64_t offset = 0;
};

RawData rawDataOf(const fs::path& path) {
    const std::string name = path.filename().string();
    const bool meta = endsWith(name, ".mhd") || endsWith(name, ".mha");
    const bool nrrd = endsWith(name, ".nhdr") || endsWith(name, ".nrrd");
    if (!meta && !nrrd) return {};
    std::ifstream in(path, std::ios::binary);
    RawData r;
    std::string line, dataName;
    bool local = nrrd && endsWith(name, ".nrrd");
    for (std::size_t n = 0; n < 1000 && std::getline(in, line); ++n) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        const auto sep = line.find(meta ? '=' : ':');
        if (nrrd && line.empty()) break;  // the blank line that ends a NRRD header
        if (sep == std::string::npos) continue;
        std::string key = line.substr(0, sep), value = line.substr(sep + 1);
        if (nrrd && !value.empty() && value.front() == '=') value.erase(0, 1);  // key:=value
        auto trim = [](std::string& t) {
            t.erase(0, t.find_first_not_of(" \t"));
            t.erase(t.find_last_not_of(" \t") + 1);
        };
        trim(key);
        trim(value);
        if (meta && key == "CompressedData") r.compressed = value == "True" || value == "true";
        if (nrrd && key == "encoding") r.compressed = value != "raw";
        if ((meta && key == "ElementDataFile") || (nrrd && (key == "data file" || key == "datafile"))) {
            dataName = value;
            if (meta) break;  // MetaImage's last header line
        }
    }
    if (meta && dataName.empty()) throw Error("MetaImage header names no ElementDataFile", path.string());
    if (dataName == "LOCAL" || (nrrd && dataName.empty() && local)) {
        r.file = path;
        r.offset = std::uint64_t(std::max<std::streamoff>(0, std::streamoff(in.tellg())));
        return r;
    }
    if (dataName.empty()) return {};
    // A header may only name a data file beside it: no paths, no lists or patterns.
    if (dataName.find_first_of("/\\%* ") != std::string::npos || dataName == "." || dataName == "..")
        throw Error("the header's data file '" + dataName + "' is not a file beside it", path.string());
    r.file = path.parent_path() / dataName;
    return r;
}

void checkRawDataSize(const fs::path& path, const itk::ImageIOBase& io) {
    const RawData raw = rawDataOf(path);
    if (raw.file.empty() || raw.compressed) return;
    std::error_code ec;
    const std::uint64_t size = fs::file_size(raw.file, ec);
    if (ec) throw Error("the header's data file " + raw.file.filename().string() + " cannot be read", path.string());
    const std::uint64_t need = std::uint64_t(io.GetImageSizeInBytes());
    if (size < raw.offset + need)
        throw Error("the voxel data is cut short: the header needs " + std::to_string(need) + " bytes, the file holds " +
                        std::to_string(size - std::min(size, raw.offset)),
                    path.string());
}

void checkHeader(const fs::path& path) {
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
    std::uint64_t voxels = 1;
    for (unsigned d = 0; d < 3; ++d) voxels *= io->GetDimensions(d);
    checkVoxelCount(voxels, path);
    for (unsigned d = 0; d < 3; ++d)
        if (!std::isfinite(io->GetSpacing(d)) || !(io->GetSpacing(d) > 0))
            throw Error("voxel spacing along axis " + std::to_string(d) + " is not positive", path.string());
    checkRawDataSize(path, *io);
}

std::atomic<std::uint64_t> voxelLimit{kDefaultMaxVoxels};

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
    checkHeader(path);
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

void setMaxVoxels(std::uint64_t voxels) { voxelLimit = voxels; }
std::uint64_t maxVoxels() { return voxelLimit; }

void checkVoxelCount(std::uint64_t voxels, const fs::path& path) {
    if (voxels > maxVoxels())
        throw Error("the volume has " + std::to_string(voxels) + " voxels, more than the limit of " +
                        std::to_string(maxVoxels()) + " (--max-voxels raises it)",
                    path.string());
}

}  // namespace cbr
