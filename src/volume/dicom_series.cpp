// DICOM series via ITK's GDCM image IO. Writing follows the usual ITK recipe: one metadata
// dictionary per slice carrying position, orientation, spacing and reproducible UIDs.
#include "volume/dicom_series.h"

#include <itkGDCMImageIO.h>
#include <itkGDCMSeriesFileNames.h>
#include <itkImage.h>
#include <itkImageSeriesReader.h>
#include <itkImageSeriesWriter.h>
#include <itkMetaDataObject.h>
#include <gdcmTrace.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string_view>
#include <vector>

#include "core/error.h"
#include "volume/volume_io.h"

namespace fs = std::filesystem;

namespace cbr {
namespace {

std::string firstLine(const std::string& s) { return s.substr(0, s.find('\n')); }

std::string num(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

// DICOM UIDs under the 2.25 (UUID-derived) root, from a 64-bit mix of seed and role.
std::string uid(std::uint64_t seed, std::uint64_t role) {
    std::uint64_t x = seed * 0x9E3779B97F4A7C15ULL + role * 0xBF58476D1CE4E5B9ULL + 1;
    x ^= x >> 31;
    x *= 0x94D049BB133111EBULL;
    x ^= x >> 29;
    return "2.25." + std::to_string(x) + std::to_string(role);
}

template <class P>
void writeSeries(const Volume<P>& v, const fs::path& dir, const DicomSeriesInfo& info, bool mask) {
    using Image3 = itk::Image<P, 3>;
    using Image2 = itk::Image<P, 2>;
    const Geometry& g = v.geom;
    auto img = Image3::New();
    typename Image3::SizeType size;
    typename Image3::SpacingType spacing;
    typename Image3::PointType origin;
    typename Image3::DirectionType direction;
    for (int a = 0; a < 3; ++a) {
        size[a] = g.dims[a];
        spacing[a] = g.spacing[a];
        origin[a] = g.origin[a];
        for (int c = 0; c < 3; ++c) direction[a][c] = g.direction[a * 3 + c];
    }
    img->SetRegions(size);
    img->SetSpacing(spacing);
    img->SetOrigin(origin);
    img->SetDirection(direction);
    img->Allocate();
    std::copy(v.voxels.begin(), v.voxels.end(), img->GetBufferPointer());

    auto io = itk::GDCMImageIO::New();
    io->KeepOriginalUIDOn();
    const std::uint64_t seriesRole = mask ? 2 + (info.uidSeed & 0xFFFF) : 1;
    const Vec3 row = g.axisDirection(0), col = g.axisDirection(1);
    const std::string orientation = num(row.x) + "\\" + num(row.y) + "\\" + num(row.z) + "\\" + num(col.x) + "\\" +
                                    num(col.y) + "\\" + num(col.z);
    std::vector<std::unique_ptr<itk::MetaDataDictionary>> dicts;
    typename itk::ImageSeriesWriter<Image3, Image2>::DictionaryArrayType dictPtrs;
    std::vector<std::string> names;
    for (int k = 0; k < g.dims[2]; ++k) {
        auto d = std::make_unique<itk::MetaDataDictionary>();
        const Vec3 p = g.indexToPhysical({0, 0, double(k)});
        auto put = [&](const char* tag, const std::string& value) { itk::EncapsulateMetaData<std::string>(*d, tag, value); };
        put("0008|0060", mask ? "OT" : "CT");
        put("0008|0016", "1.2.840.10008.5.1.4.1.1.2");
        put("0008|0018", uid(info.uidSeed, 1000000 + seriesRole * 100000 + k));
        put("0008|103e", info.seriesDescription);
        put("0010|0010", info.patientName);
        put("0010|0020", info.patientId);
        put("0020|000d", uid(info.uidSeed, 0));
        put("0020|000e", uid(info.uidSeed, seriesRole));
        put("0020|0052", uid(info.uidSeed, 99));
        put("0020|0013", std::to_string(k + 1));
        put("0020|0032", num(p.x) + "\\" + num(p.y) + "\\" + num(p.z));
        put("0020|0037", orientation);
        put("0020|1041", num(p.z));
        put("0028|0030", num(g.spacing.y) + "\\" + num(g.spacing.x));
        put("0018|0050", num(g.spacing.z));
        if (!mask) {
            put("0028|1052", "0");
            put("0028|1053", "1");
        }
        dictPtrs.push_back(d.get());
        dicts.push_back(std::move(d));
        names.push_back((dir / ("image_" + std::to_string(k))).string());
    }
    auto writer = itk::ImageSeriesWriter<Image3, Image2>::New();
    writer->SetInput(img);
    writer->SetImageIO(io);
    writer->SetFileNames(names);
    writer->SetMetaDataDictionaryArray(&dictPtrs);
    try {
        writer->Update();
    } catch (const itk::ExceptionObject& e) {
        throw Error("cannot write DICOM series: " + firstLine(e.GetDescription()), dir.string());
    }
}

// ITK spreads a series evenly between its first and last slice, so missing slices would
// silently stretch the rest: every step between neighbouring slice positions must be the
// series' median step within 10%.
void checkSliceSteps(const std::vector<itk::MetaDataDictionary*>& slices, const itk::Matrix<double, 3, 3>& direction,
                     const fs::path& dir) {
    std::vector<double> along;
    for (const itk::MetaDataDictionary* d : slices) {
        std::string position;
        if (!d || !itk::ExposeMetaData<std::string>(*d, "0020|0032", position)) return;  // no positions: nothing to check
        double p[3];
        if (std::sscanf(position.c_str(), "%lf\\%lf\\%lf", &p[0], &p[1], &p[2]) != 3) return;
        along.push_back(p[0] * direction[0][2] + p[1] * direction[1][2] + p[2] * direction[2][2]);
    }
    if (along.size() < 3) return;
    std::vector<double> steps;
    for (std::size_t i = 1; i < along.size(); ++i) steps.push_back(std::abs(along[i] - along[i - 1]));
    std::vector<double> sorted = steps;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double median = sorted[sorted.size() / 2];
    for (std::size_t i = 0; i < steps.size(); ++i)
        if (!(std::abs(steps[i] - median) <= 0.1 * median))
            throw Error("slices " + std::to_string(i + 1) + " and " + std::to_string(i + 2) + " lie " + num(steps[i]) +
                            " mm apart where the series steps " + num(median) + " mm: slices are missing or uneven",
                        dir.string());
}

}  // namespace

void silenceToolkitWarnings() {
    itk::Object::GlobalWarningDisplayOff();
    gdcm::Trace::WarningOff();
}

bool looksLikeDicomSeries(const fs::path& dir) {
    std::error_code ec;
    std::vector<fs::path> files;
    for (auto it = fs::directory_iterator(dir, ec); !ec && it != fs::directory_iterator(); it.increment(ec))
        if (it->is_regular_file(ec)) files.push_back(it->path());
    if (files.size() < 2) return false;
    std::ifstream in(*std::min_element(files.begin(), files.end()), std::ios::binary);
    char head[132] = {};
    return in.read(head, sizeof head) && std::string_view(head + 128, 4) == "DICM";
}

Volume<float> readDicomSeries(const fs::path& dir) {
    silenceToolkitWarnings();
    using Image3 = itk::Image<float, 3>;
    auto names = itk::GDCMSeriesFileNames::New();
    names->SetUseSeriesDetails(false);
    names->SetDirectory(dir.string());
    std::vector<std::string> files;
    try {
        const auto series = names->GetSeriesUIDs();
        if (series.size() > 1)
            throw Error("the folder holds " + std::to_string(series.size()) +
                            " DICOM series; point at a folder that holds only the one to read",
                        dir.string());
        if (!series.empty()) files = names->GetFileNames(series.front());
    } catch (const itk::ExceptionObject& e) {
        throw Error("cannot scan DICOM folder: " + firstLine(e.GetDescription()), dir.string());
    }
    if (files.empty()) throw Error("folder holds no DICOM series", dir.string());
    if (files.size() < 2) throw Error("DICOM series has a single slice; a volume is needed", dir.string());
    try {  // the size, from the first slice, before any voxel is allocated
        auto first = itk::GDCMImageIO::New();
        first->SetFileName(files.front());
        first->ReadImageInformation();
        checkVoxelCount(std::uint64_t(first->GetDimensions(0)) * first->GetDimensions(1) * files.size(), dir);
    } catch (const itk::ExceptionObject& e) {
        throw Error("cannot read DICOM header: " + firstLine(e.GetDescription()), files.front());
    }
    auto reader = itk::ImageSeriesReader<Image3>::New();
    reader->SetImageIO(itk::GDCMImageIO::New());
    reader->SetFileNames(files);
    try {
        reader->Update();
    } catch (const itk::ExceptionObject& e) {
        throw Error("cannot read DICOM series: " + firstLine(e.GetDescription()), dir.string());
    }
    checkSliceSteps(*reader->GetMetaDataDictionaryArray(), reader->GetOutput()->GetDirection(), dir);
    const auto* img = reader->GetOutput();
    Volume<float> v;
    const auto size = img->GetLargestPossibleRegion().GetSize();
    for (int a = 0; a < 3; ++a) {
        v.geom.dims[a] = int(size[a]);
        v.geom.spacing[a] = img->GetSpacing()[a];
        v.geom.origin[a] = img->GetOrigin()[a];
        for (int c = 0; c < 3; ++c) v.geom.direction[a * 3 + c] = img->GetDirection()[a][c];
    }
    v.voxels.assign(img->GetBufferPointer(), img->GetBufferPointer() + v.geom.voxelCount());
    return v;
}

void writeDicomSeries(const CtVolume& ct, const fs::path& dir, const DicomSeriesInfo& info) {
    Volume<std::int16_t> hu(ct.geom);
    for (std::size_t i = 0; i < ct.voxels.size(); ++i)
        hu.voxels[i] = std::int16_t(std::clamp(std::lround(ct.voxels[i]), -32768L, 32767L));
    writeSeries(hu, dir, info, false);
}

void writeDicomMask(const Volume<std::uint8_t>& mask, const fs::path& dir, const DicomSeriesInfo& info) {
    Volume<std::uint8_t> binary(mask.geom);
    for (std::size_t i = 0; i < mask.voxels.size(); ++i) binary.voxels[i] = mask.voxels[i] ? 255 : 0;
    writeSeries(binary, dir, info, true);
}

}  // namespace cbr
