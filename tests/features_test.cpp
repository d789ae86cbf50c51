// Image feature extractors: slice preprocessing (window, square pixels, aspect-preserving
// padding), model discovery, every bad input as one clear Error, the shared models'
// published numbers (models/README.md) on its test photographs, and the properties the
// image stage relies on for CT-like slices, for the default CNN and for builtin-v1.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "features/builtin_extractor.h"
#include "features/cnn_extractor.h"
#include "features/extractor.h"
#include "features/file_hash.h"
#include "features/model_path.h"
#include "features/preprocess.h"
#include "test_support.h"

namespace fs = std::filesystem;
using namespace cbr;
using namespace cbr::test;

namespace {

fs::path modelsDir() {
    const fs::path p = fs::path(CBRTF_SHARED_DIR) / "models";
    std::error_code ec;
    return fs::is_directory(p, ec) ? p : fs::path();
}

// Skips visibly where ../shared/models is absent; CI (CI=true) must have it.
#define REQUIRE_MODELS()                                                                      \
    do {                                                                                      \
        if (modelsDir().empty()) {                                                            \
            if (::cbr::test::underCi()) FAIL() << CBRTF_SHARED_DIR "/models is missing under CI"; \
            GTEST_SKIP() << CBRTF_SHARED_DIR "/models is missing: skipping a test that needs it"; \
        }                                                                                     \
    } while (0)

// ---- CT-like slices: analytic cross-sections sampled at pixel centres -------------------

enum class Anatomy { Abdomen, Thorax };

bool inEllipse(double x, double y, double cx, double cy, double rx, double ry) {
    const double dx = (x - cx) / rx, dy = (y - cy) / ry;
    return dx * dx + dy * dy <= 1;
}

// HU at (x, y) mm from the image centre, y pointing down (anterior up).
float anatomyHu(Anatomy a, double x, double y) {
    const double bodyRx = a == Anatomy::Abdomen ? 160 : 170;
    if (!inEllipse(x, y, 0, 0, bodyRx, 120)) return kAirHu;
    if (!inEllipse(x, y, 0, 0, bodyRx - 15, 105)) return -100;  // subcutaneous fat
    if (inEllipse(x, y, 0, 75, 20, 20)) return inEllipse(x, y, 0, 75, 14, 14) ? 250 : 700;  // vertebra
    if (a == Anatomy::Abdomen) {
        if (inEllipse(x, y, 0, 35, 12, 12)) return 300;                                      // aorta
        if (inEllipse(x, y, -55, 45, 20, 30) || inEllipse(x, y, 55, 45, 20, 30)) return 160;  // kidneys
        if (inEllipse(x, y, -55, -15, 70, 60)) return 60;                                    // liver
        if (inEllipse(x, y, 85, -5, 30, 40)) return 50;                                      // spleen
        return 40;
    }
    if (inEllipse(x, y, -75, 0, 60, 80) || inEllipse(x, y, 75, 0, 60, 80)) return -850;  // lungs
    if (inEllipse(x, y, 10, -30, 50, 45)) return 40;                                      // heart
    if (inEllipse(x, y, 25, 40, 15, 15)) return 300;                                      // aorta
    return 45;
}

// A 360 x 280 mm field of view sampled at the given spacings, plus Gaussian noise.
SliceImage ctSlice(Anatomy a, double uSpacing, double vSpacing, double noiseSigma = 0, unsigned seed = 1) {
    SliceImage s;
    s.uSpacing = uSpacing;
    s.vSpacing = vSpacing;
    s.width = static_cast<int>(std::lround(360 / uSpacing));
    s.height = static_cast<int>(std::lround(280 / vSpacing));
    s.u = {1, 0, 0};
    s.v = {0, 1, 0};
    s.normalAxis = 2;
    std::mt19937 rng(seed);
    std::normal_distribution<float> noise(0.0f, static_cast<float>(noiseSigma));
    for (int r = 0; r < s.height; ++r)
        for (int c = 0; c < s.width; ++c) {
            const double x = (c + 0.5) * uSpacing - 180, y = (r + 0.5) * vSpacing - 140;
            const float hu = anatomyHu(a, x, y);
            s.pixels.push_back(hu <= kAirHu ? hu : hu + (noiseSigma > 0 ? noise(rng) : 0.0f));
        }
    return s;
}

SliceImage uniformSlice(int width, int height, double uSpacing, double vSpacing, float hu) {
    SliceImage s;
    s.width = width;
    s.height = height;
    s.uSpacing = uSpacing;
    s.vSpacing = vSpacing;
    s.pixels.assign(static_cast<std::size_t>(width) * height, hu);
    return s;
}

double distance(const std::vector<float>& a, const std::vector<float>& b) {
    double s = 0;
    for (std::size_t i = 0; i < a.size(); ++i) s += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
    return std::sqrt(s);
}

double length(const std::vector<float>& a) { return distance(a, std::vector<float>(a.size(), 0.0f)); }

double cosine(const std::vector<float>& a, const std::vector<float>& b) {
    double ab = 0;
    for (std::size_t i = 0; i < a.size(); ++i) ab += double(a[i]) * b[i];
    return ab / (length(a) * length(b));
}

// Columns (or, with `rows`, rows) of a fitted image that hold any non-air pixel.
int contentLines(const GreyImage& g, std::uint8_t air, bool rows) {
    const int lines = rows ? g.height : g.width, along = rows ? g.width : g.height;
    int n = 0;
    for (int a = 0; a < lines; ++a)
        for (int b = 0; b < along; ++b) {
            const int r = rows ? a : b, c = rows ? b : a;
            if (g.pixels[static_cast<std::size_t>(r) * g.width + c] != air) {
                ++n;
                break;
            }
        }
    return n;
}
int contentColumns(const GreyImage& g, std::uint8_t air) { return contentLines(g, air, false); }
int contentRows(const GreyImage& g, std::uint8_t air) { return contentLines(g, air, true); }

// The properties the image stage needs from any extractor, on CT-like slices.
void expectCtProperties(FeatureExtractor& ex) {
    const SliceImage abdomen = ctSlice(Anatomy::Abdomen, 0.75, 0.75);
    const SliceImage abdomenNoisy = ctSlice(Anatomy::Abdomen, 0.75, 0.75, 15, 7);
    const SliceImage abdomenThick = ctSlice(Anatomy::Abdomen, 1.5, 3.0);
    const SliceImage thorax = ctSlice(Anatomy::Thorax, 0.75, 0.75);
    const std::vector<const SliceImage*> batch = {&abdomen, &abdomenNoisy, &abdomenThick, &thorax};

    const auto f = ex.extract(batch);
    ASSERT_EQ(f.size(), batch.size());
    for (const auto& v : f) {
        ASSERT_EQ(static_cast<int>(v.size()), ex.info().dim);
        EXPECT_NEAR(length(v), 1.0, 1e-5);
    }
    EXPECT_EQ(ex.extract(batch), f) << "not deterministic";
    for (std::size_t k = 0; k < batch.size(); ++k) {
        const auto single = ex.extract({batch[k]});
        EXPECT_LT(distance(single.front(), f[k]), 1e-4) << "image " << k << ": batch differs from single";
    }
    const double noisy = distance(f[0], f[1]), thick = distance(f[0], f[2]), other = distance(f[0], f[3]);
    EXPECT_LT(noisy, other) << "a noisier copy must be closer than another anatomy";
    EXPECT_LT(thick, other) << "1.5 x 3 mm pixels of the same anatomy must be closer than another anatomy";
}

RgbPhoto readRgb(const fs::path& png) {
    const cv::Mat bgr = cv::imread(png.string(), cv::IMREAD_COLOR);
    if (bgr.empty()) throw std::runtime_error("cannot read " + png.string());
    RgbPhoto out{bgr.cols, bgr.rows, {}};
    out.pixels.reserve(static_cast<std::size_t>(bgr.cols) * bgr.rows * 3);
    for (int r = 0; r < bgr.rows; ++r)
        for (int c = 0; c < bgr.cols; ++c) {
            const cv::Vec3b p = bgr.at<cv::Vec3b>(r, c);
            out.pixels.insert(out.pixels.end(), {p[2], p[1], p[0]});
        }
    return out;
}

std::vector<std::string> imagenetLabels() {
    std::ifstream in(modelsDir() / "imagenet_labels.txt");
    std::vector<std::string> labels;
    for (std::string line; std::getline(in, line);) labels.push_back(line);
    return labels;
}

ExtractorSpec sharedModel(const std::string& file) { return presetSpec((modelsDir() / file).string()); }

std::string topLabel(const std::vector<float>& probabilities, float* p) {
    const auto best = std::max_element(probabilities.begin(), probabilities.end());
    *p = *best;
    return imagenetLabels().at(static_cast<std::size_t>(best - probabilities.begin()));
}

}  // namespace

// ---- preprocessing ----------------------------------------------------------------------

TEST(FeaturePreprocess, WindowMapsItsRangeOnto8Bits) {
    const HuWindow w{40, 400};
    EXPECT_EQ(windowHu(-160, w), 0);
    EXPECT_EQ(windowHu(-1000, w), 0);
    EXPECT_EQ(windowHu(240, w), 255);
    EXPECT_EQ(windowHu(3000, w), 255);
    EXPECT_EQ(windowHu(40, w), 128);
    EXPECT_EQ(windowHu(kOutsideHu, HuWindow{}), windowHu(kAirHu, HuWindow{}));
}

TEST(FeaturePreprocess, TallAndWideImagesArePaddedNotStretched) {
    const HuWindow w;
    const std::uint8_t air = windowHu(kAirHu, w), tissue = windowHu(40, w);
    const GreyImage tall = fitSlice(uniformSlice(100, 200, 1, 1, 40), w, 224);
    ASSERT_EQ(tall.width, 224);
    ASSERT_EQ(tall.height, 224);
    EXPECT_EQ(contentColumns(tall, air), 112);
    EXPECT_EQ(contentRows(tall, air), 224);
    EXPECT_EQ(tall.pixels[112 * 224 + 112], tissue);
    EXPECT_EQ(tall.pixels[112 * 224 + 55], air);   // left padding
    EXPECT_EQ(tall.pixels[112 * 224 + 56], tissue);
    EXPECT_EQ(tall.pixels[112 * 224 + 168], air);  // right padding

    const GreyImage wide = fitSlice(uniformSlice(200, 100, 1, 1, 40), w, 224);
    EXPECT_EQ(contentColumns(wide, air), 224);
    EXPECT_EQ(contentRows(wide, air), 112);
    EXPECT_EQ(wide.pixels[55 * 224 + 112], air);
    EXPECT_EQ(wide.pixels[56 * 224 + 112], tissue);
}

TEST(FeaturePreprocess, AnisotropicPixelsAreResampledToPhysicalProportions) {
    const HuWindow w;
    const std::uint8_t air = windowHu(kAirHu, w);
    // 100 x 100 pixels of 1.5 x 3 mm: 150 mm wide, 300 mm tall.
    const GreyImage g = fitSlice(uniformSlice(100, 100, 1.5, 3.0, 40), w, 224);
    EXPECT_EQ(contentColumns(g, air), 112);
    EXPECT_EQ(contentRows(g, air), 224);

    // The same anatomy sampled at 0.75 mm and at 1.5 x 3 mm looks the same once fitted.
    const GreyImage fine = fitSlice(ctSlice(Anatomy::Abdomen, 0.75, 0.75), w, 224);
    const GreyImage thick = fitSlice(ctSlice(Anatomy::Abdomen, 1.5, 3.0), w, 224);
    const GreyImage other = fitSlice(ctSlice(Anatomy::Thorax, 0.75, 0.75), w, 224);
    auto meanAbsDiff = [](const GreyImage& a, const GreyImage& b) {
        double s = 0;
        for (std::size_t i = 0; i < a.pixels.size(); ++i) s += std::abs(int(a.pixels[i]) - int(b.pixels[i]));
        return s / a.pixels.size();
    };
    EXPECT_LT(meanAbsDiff(fine, thick), 4.0);
    EXPECT_GT(meanAbsDiff(fine, other), 3 * meanAbsDiff(fine, thick));
}

TEST(FeatureHash, Sha256KnownAnswers) {
    EXPECT_EQ(sha256(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    EXPECT_EQ(sha256("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    EXPECT_EQ(sha256(std::string(1000000, 'a')), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// ---- model discovery ----------------------------------------------------------------------

TEST(FeatureModels, FindModelTakesPathsThenSearchesTheModelPath) {
    ScratchDir tmp;
    fs::create_directories(tmp / "a");
    std::ofstream(tmp / "a" / "net.onnx") << "x";
    EXPECT_EQ(findModel((tmp / "a" / "net.onnx").string()), tmp / "a" / "net.onnx");

    const char* old = std::getenv("CBRTF_MODEL_PATH");
    const bool had = old != nullptr;
    const std::string saved = had ? old : "";
    ::setenv("CBRTF_MODEL_PATH", ((tmp / "empty").string() + "::" + (tmp / "a").string()).c_str(), 1);
    EXPECT_EQ(findModel("net.onnx"), tmp / "a" / "net.onnx");
    const std::string missing = errorOf([] { findModel("no_such_model.onnx"); });
    if (had)
        ::setenv("CBRTF_MODEL_PATH", saved.c_str(), 1);
    else
        ::unsetenv("CBRTF_MODEL_PATH");

    EXPECT_NE(missing.find("model file not found"), std::string::npos) << missing;
    EXPECT_NE(missing.find("no_such_model.onnx"), std::string::npos) << missing;
    EXPECT_NE(missing.find((tmp / "a").string()), std::string::npos) << "names the folders searched: " << missing;
    EXPECT_NE(missing.find("shared/models"), std::string::npos) << missing;
}

TEST(FeatureModels, PresetsCoverTheSharedModelsAndTheZooBackbones) {
    EXPECT_EQ(defaultExtractorSpec().model, "mobilenet_v1_1.0_224_embedding.onnx");
    EXPECT_EQ(defaultExtractorSpec().outputName, "embedding");
    const ExtractorSpec alex = presetSpec("/somewhere/bvlcalexnet-12.onnx");
    EXPECT_EQ(alex.model, "/somewhere/bvlcalexnet-12.onnx");
    EXPECT_EQ(alex.inputName, "data_0");
    EXPECT_EQ(alex.outputName, "fc7_1");
    EXPECT_EQ(alex.outputDim, 4096);
    EXPECT_FALSE(alex.swapRB);
    EXPECT_EQ(presetSpec("googlenet-12.onnx").outputName, "pool5/7x7_s1_2");
    EXPECT_EQ(presetSpec("resnet50-v1-12.onnx").outputDim, 2048);
    EXPECT_EQ(presetSpec("mobilenet_v1_0.25_128.onnx").inputSize, 128);
    const std::string unknown = errorOf([] { presetSpec("vgg19-7.onnx"); });
    EXPECT_NE(unknown.find("no preset"), std::string::npos) << unknown;
    EXPECT_NE(unknown.find("bvlcalexnet-12.onnx"), std::string::npos) << "lists the presets: " << unknown;
}

// ---- bad input ------------------------------------------------------------------------------

TEST(FeatureErrors, MissingModelFileNamesWhatWasSearched) {
    ExtractorSpec spec = defaultExtractorSpec();
    spec.model = "definitely_missing_model.onnx";
    const std::string e = errorOf([&] { makeExtractor(spec); });
    EXPECT_NE(e.find("model file not found"), std::string::npos) << e;
    EXPECT_NE(e.find("definitely_missing_model.onnx"), std::string::npos) << e;
}

TEST(FeatureErrors, CorruptModelFileIsRefused) {
    ScratchDir tmp;
    std::mt19937 rng(3);
    {
        std::ofstream out(tmp / "corrupt.onnx", std::ios::binary);
        for (int i = 0; i < 4096; ++i) out.put(static_cast<char>(rng() & 0xff));
    }
    ExtractorSpec spec = defaultExtractorSpec();
    spec.model = (tmp / "corrupt.onnx").string();
    const std::string e = errorOf([&] { makeExtractor(spec); });
    EXPECT_NE(e.find("not a readable ONNX model"), std::string::npos) << e;
    EXPECT_NE(e.find("corrupt.onnx"), std::string::npos) << e;

    std::ofstream(tmp / "empty.onnx").close();
    spec.model = (tmp / "empty.onnx").string();
    EXPECT_NE(errorOf([&] { makeExtractor(spec); }).find("model file is empty"), std::string::npos);
}

TEST(FeatureErrors, EmptyBatchAndEmptyImagesAreRefused) {
    auto ex = makeExtractor(builtinExtractorSpec());
    const SliceImage empty;
    SliceImage short_ = uniformSlice(10, 10, 1, 1, 0);
    short_.pixels.pop_back();
    SliceImage flat = uniformSlice(10, 10, 1, 0, 0);
    EXPECT_NE(errorOf([&] { ex->extract({}); }).find("empty batch"), std::string::npos);
    EXPECT_NE(errorOf([&] { ex->extract({nullptr}); }).find("null slice image"), std::string::npos);
    const std::string e = errorOf([&] { ex->extract({&short_, &empty}); });
    EXPECT_NE(e.find("holds 99 pixels, expected 10 x 10"), std::string::npos) << e;
    EXPECT_NE(e.find("image 0 of the batch"), std::string::npos) << e;
    EXPECT_NE(errorOf([&] { ex->extract({&empty}); }).find("empty slice image (0 x 0 pixels)"), std::string::npos);
    EXPECT_NE(errorOf([&] { ex->extract({&flat}); }).find("spacing must be positive"), std::string::npos);
}

TEST(FeatureErrors, InvalidSpecsAreRefusedBeforeLoading) {
    ExtractorSpec builtin = builtinExtractorSpec();
    builtin.window.width = 0;
    EXPECT_NE(errorOf([&] { makeExtractor(builtin); }).find("window width must be positive"), std::string::npos);
    ExtractorSpec cnn = defaultExtractorSpec();
    cnn.batchSize = 0;
    EXPECT_NE(errorOf([&] { makeExtractor(cnn); }).find("batch size must be at least 1"), std::string::npos);
    cnn = defaultExtractorSpec();
    cnn.outputName.clear();
    EXPECT_NE(errorOf([&] { makeExtractor(cnn); }).find("no output layer named"), std::string::npos);
}

TEST(FeatureErrors, CnnRefusesEmptyBatchesAndImages) {
    REQUIRE_MODELS();
    CnnExtractor ex(sharedModel("mobilenet_v1_0.25_128.onnx"));
    const SliceImage empty;
    EXPECT_NE(errorOf([&] { ex.extract({}); }).find("empty batch"), std::string::npos);
    EXPECT_NE(errorOf([&] { ex.extract({&empty}); }).find("empty slice image"), std::string::npos);
    EXPECT_NE(errorOf([&] { ex.extractRgb({}); }).find("empty batch"), std::string::npos);
    const RgbPhoto noPixels{4, 4, {}};
    EXPECT_NE(errorOf([&] { ex.extractRgb({&noPixels}); }).find("malformed RGB image"), std::string::npos);
}

TEST(FeatureErrors, MissingOutputWrongShapeOrWrongInputIsRefusedOnLoad) {
    REQUIRE_MODELS();
    ExtractorSpec spec = sharedModel("mobilenet_v1_1.0_224_embedding.onnx");
    spec.outputName = "logits";
    std::string e = errorOf([&] { makeExtractor(spec); });
    EXPECT_NE(e.find("no output or layer named 'logits' (its outputs: embedding)"), std::string::npos) << e;
    EXPECT_NE(e.find("mobilenet_v1_1.0_224_embedding.onnx"), std::string::npos) << e;

    spec.outputName = "MobilenetV1/MobilenetV1/Conv2d_13_pointwise/Relu6";  // the 1024 x 7 x 7 map
    e = errorOf([&] { makeExtractor(spec); });
    EXPECT_NE(e.find("has shape 1x1024x7x7"), std::string::npos) << e;

    spec = sharedModel("mobilenet_v2_1.0_224.onnx");
    spec.outputDim = 1024;
    e = errorOf([&] { makeExtractor(spec); });
    EXPECT_NE(e.find("'features' has 1280 values per image, expected 1024"), std::string::npos) << e;

    spec = sharedModel("mobilenet_v2_1.0_224.onnx");
    spec.inputName = "data_0";
    e = errorOf([&] { makeExtractor(spec); });
    EXPECT_NE(e.find("no input named 'data_0'"), std::string::npos) << e;
}

// ---- the shared models' published checks ------------------------------------------------------

TEST(FeatureModels, EmbeddingModelReproducesTheReadmeCosines) {
    REQUIRE_MODELS();
    CnnExtractor ex(sharedModel("mobilenet_v1_1.0_224_embedding.onnx"));
    EXPECT_EQ(ex.info().dim, 1024);
    const RgbPhoto cat = readRgb(modelsDir() / "cat.png"), cat2 = readRgb(modelsDir() / "cat_2.png"),
                   hopper = readRgb(modelsDir() / "grace_hopper.png");
    const auto f = ex.extractRgb({&cat, &cat2, &hopper});
    EXPECT_NEAR(cosine(f[0], f[1]), 0.658, 0.01);
    EXPECT_NEAR(cosine(f[0], f[2]), 0.496, 0.01);
    EXPECT_NEAR(cosine(f[1], f[2]), 0.459, 0.01);
    EXPECT_NEAR(length(f[0]), 1.0, 1e-5);
}

TEST(FeatureModels, MobileNetV2ClassifiesTheReadmeImages) {
    REQUIRE_MODELS();
    ExtractorSpec spec = sharedModel("mobilenet_v2_1.0_224.onnx");
    spec.outputName = "probabilities";
    spec.outputDim = 1001;
    spec.l2Normalize = false;
    CnnExtractor ex(spec);
    const RgbPhoto cat = readRgb(modelsDir() / "cat.png"), hopper = readRgb(modelsDir() / "grace_hopper.png");
    const auto p = ex.extractRgb({&cat, &hopper});
    float top = 0;
    EXPECT_EQ(topLabel(p[0], &top), "Egyptian cat");
    EXPECT_NEAR(top, 0.818, 0.01);
    EXPECT_EQ(topLabel(p[1], &top), "military uniform");
    EXPECT_NEAR(top, 0.908, 0.01);

    CnnExtractor features(sharedModel("mobilenet_v2_1.0_224.onnx"));
    const RgbPhoto cat2 = readRgb(modelsDir() / "cat_2.png");
    const auto f = features.extractRgb({&cat, &cat2, &hopper});
    EXPECT_NEAR(cosine(f[0], f[1]), 0.652, 0.01);
    EXPECT_NEAR(cosine(f[0], f[2]), 0.314, 0.01);
}

TEST(FeatureModels, SmallClassifiersMatchTheReadme) {
    REQUIRE_MODELS();
    // P(Egyptian cat | cat.png), models/README.md.
    const std::vector<std::pair<std::string, double>> expected = {{"mobilenet_v1_0.5_160.onnx", 0.613},
                                                                   {"mobilenet_v1_0.25_128.onnx", 0.236}};
    for (const auto& [file, prob] : expected) {
        ExtractorSpec spec = sharedModel(file);
        spec.outputName = "probabilities";
        spec.outputDim = 1001;
        spec.l2Normalize = false;
        CnnExtractor ex(spec);
        const RgbPhoto cat = readRgb(modelsDir() / "cat.png");
        const auto p = ex.extractRgb({&cat});
        const auto labels = imagenetLabels();
        const auto egyptian = std::find(labels.begin(), labels.end(), "Egyptian cat") - labels.begin();
        EXPECT_NEAR(p[0][static_cast<std::size_t>(egyptian)], prob, 0.01) << file;
    }
}

TEST(FeatureModels, IdNamesModelWeightsAndPreprocessing) {
    REQUIRE_MODELS();
    const ExtractorSpec spec = sharedModel("mobilenet_v1_1.0_224_embedding.onnx");
    auto a = makeExtractor(spec);
    auto b = makeExtractor(spec);
    EXPECT_EQ(a->info().id, b->info().id);
    EXPECT_EQ(a->info().id.rfind("mobilenet_v1_1.0_224_embedding-", 0), 0u) << a->info().id;
    EXPECT_NE(a->info().params.find("7e5534b9ecf1e3785466743fc6cf41fa294376237b97adc398d9211e2f12616b"),
              std::string::npos)
        << "params carry the model's sha256 (models/README.md): " << a->info().params;
    EXPECT_EQ(a->info().params.find(modelsDir().string()), std::string::npos) << "no machine-specific path";
    ExtractorSpec narrow = spec;
    narrow.window = {40, 400};
    EXPECT_NE(makeExtractor(narrow)->info().id, a->info().id);
    ExtractorSpec batched = spec;
    batched.batchSize = 3;
    EXPECT_EQ(makeExtractor(batched)->info().id, a->info().id) << "batch size does not change features";
    auto other = makeExtractor(sharedModel("mobilenet_v1_0.5_160.onnx"));
    EXPECT_NE(other->info().id, a->info().id);
    EXPECT_NE(a->info().description.find("MobileNet v1"), std::string::npos) << a->info().description;
}

TEST(FeatureModels, EverySharedPresetLoadsWithItsDimension) {
    REQUIRE_MODELS();
    int loaded = 0;
    for (const ExtractorSpec& p : extractorPresets()) {
        if (!fs::exists(modelsDir() / p.model)) continue;
        auto ex = makeExtractor(sharedModel(p.model));
        EXPECT_EQ(ex->info().dim, p.outputDim) << p.model;
        ++loaded;
    }
    EXPECT_EQ(loaded, 4);
}

// ---- CT-like slices -------------------------------------------------------------------------

TEST(FeatureCt, DefaultCnnOnSlices) {
    REQUIRE_MODELS();
    ExtractorSpec spec = defaultExtractorSpec();
    spec.model = (modelsDir() / spec.model).string();
    spec.batchSize = 3;  // the batch of four runs as 3 + 1
    auto ex = makeExtractor(spec);
    EXPECT_EQ(ex->info().dim, 1024);
    expectCtProperties(*ex);
}

TEST(FeatureCt, BuiltinOnSlices) {
    auto ex = makeExtractor(builtinExtractorSpec());
    EXPECT_EQ(ex->info().dim, BuiltinExtractor::kDim);
    EXPECT_EQ(ex->info().id.rfind("builtin-v1-", 0), 0u) << ex->info().id;
    EXPECT_NE(ex->info().description.find("NOT a CNN"), std::string::npos) << ex->info().description;
    expectCtProperties(*ex);
}

TEST(FeatureCt, BuiltinSeesPaddingAndTissueMakeUp) {
    auto ex = makeExtractor(builtinExtractorSpec());
    const SliceImage tall = uniformSlice(100, 200, 1, 1, 40), wide = uniformSlice(200, 100, 1, 1, 40);
    const SliceImage lung = uniformSlice(100, 200, 1, 1, -850);
    const auto f = ex->extract({&tall, &wide, &lung});
    EXPECT_GT(distance(f[0], f[1]), 0.1) << "tall and wide fields differ in layout";
    // As tall as `tall` but windowed to black like the padding: only the histogram half
    // tells lung from soft tissue, and it differs completely.
    EXPECT_GT(distance(f[0], f[2]), 0.9);
    EXPECT_EQ(ex->extract({&tall}).front(), f[0]);
}
