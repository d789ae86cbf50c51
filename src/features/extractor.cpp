// Presets, ids and the factory. The zoo backbones' names and preprocessing are documented
// in extractor.h; nothing here downloads anything.
#include "features/extractor.h"

#include <filesystem>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "features/builtin_extractor.h"
#include "features/cnn_extractor.h"
#include "features/file_hash.h"

namespace cbr {

namespace {

ExtractorSpec mobileNet(const char* file, const char* output, int dim, int size, const char* description) {
    ExtractorSpec s;
    s.model = file;
    s.inputName = "input";
    s.outputName = output;
    s.outputDim = dim;
    s.inputSize = size;
    s.description = description;
    return s;
}

// Caffe-trained BVLC nets (converted via Caffe2): BGR, ILSVRC channel means, no scaling.
ExtractorSpec caffeNet(const char* file, const char* output, int dim, const char* description) {
    ExtractorSpec s;
    s.model = file;
    s.inputName = "data_0";
    s.outputName = output;
    s.outputDim = dim;
    s.mean = {103.939f, 116.779f, 123.68f};
    s.scale = {1.0f, 1.0f, 1.0f};
    s.swapRB = false;
    s.description = description;
    return s;
}

ExtractorSpec resnet50() {
    ExtractorSpec s;
    s.model = "resnet50-v1-12.onnx";
    s.inputName = "data";
    s.outputName = "resnetv17_pool1_fwd";
    s.outputDim = 2048;
    s.mean = {123.675f, 116.28f, 103.53f};
    s.scale = {1 / 58.395f, 1 / 57.12f, 1 / 57.375f};
    s.description = "ResNet-50 v1 (ImageNet, ONNX model zoo), global pool";
    return s;
}

std::vector<ExtractorSpec> makePresets() {
    return {
        mobileNet("mobilenet_v1_1.0_224_embedding.onnx", "embedding", 1024, 224,
                  "MobileNet v1 1.0 (ImageNet), embedding"),
        mobileNet("mobilenet_v2_1.0_224.onnx", "features", 1280, 224, "MobileNet v2 1.0 (ImageNet), pooled features"),
        mobileNet("mobilenet_v1_0.25_128.onnx", "features", 256, 128, "MobileNet v1 0.25 (ImageNet), pooled features"),
        mobileNet("mobilenet_v1_0.5_160.onnx", "features", 512, 160, "MobileNet v1 0.5 (ImageNet), pooled features"),
        caffeNet("bvlcalexnet-12.onnx", "fc7_1", 4096, "AlexNet (BVLC, ImageNet, ONNX model zoo), FC7"),
        caffeNet("googlenet-12.onnx", "pool5/7x7_s1_2", 1024, "GoogLeNet (BVLC, ImageNet, ONNX model zoo), pool5"),
        resnet50(),
    };
}

}  // namespace

FeatureExtractor::~FeatureExtractor() = default;

const std::vector<ExtractorSpec>& extractorPresets() {
    static const std::vector<ExtractorSpec> presets = makePresets();
    return presets;
}

ExtractorSpec presetSpec(const std::string& nameOrPath) {
    const std::string file = std::filesystem::path(nameOrPath).filename().string();
    std::string known;
    for (const ExtractorSpec& p : extractorPresets()) {
        if (p.model == file) {
            ExtractorSpec s = p;
            s.model = nameOrPath;
            return s;
        }
        known += (known.empty() ? "" : ", ") + p.model;
    }
    throw Error("no preset for this model; known: " + known + " (or give its output layer and preprocessing)",
                nameOrPath);
}

ExtractorSpec defaultExtractorSpec() { return extractorPresets().front(); }

ExtractorSpec builtinExtractorSpec() {
    ExtractorSpec s;
    s.kind = ExtractorKind::Builtin;
    return s;
}

std::string extractorId(const std::string& stem, const std::string& params) {
    return stem + "-" + sha256(params).substr(0, 8);
}

ExtractorSpec specFromParams(const std::string& paramsJson) {
    try {
        const nlohmann::json j = nlohmann::json::parse(paramsJson);
        ExtractorSpec s = j.at("kind") == "builtin" ? builtinExtractorSpec() : ExtractorSpec{};
        s.window = {j.at("window").at("level").get<float>(), j.at("window").at("width").get<float>()};
        if (s.kind == ExtractorKind::Builtin) return s;
        s.model = j.at("model").get<std::string>();
        s.inputName = j.at("input").get<std::string>();
        s.outputName = j.at("output").get<std::string>();
        s.outputDim = j.at("dim").get<int>();
        s.inputSize = j.at("input_size").get<int>();
        s.mean = j.at("mean").get<std::array<float, 3>>();
        s.scale = j.at("scale").get<std::array<float, 3>>();
        s.swapRB = j.at("swap_rb").get<bool>();
        s.l2Normalize = j.at("l2_normalize").get<bool>();
        return s;
    } catch (const nlohmann::json::exception& e) {
        throw Error(std::string("the KB's extractor parameters are unreadable: ") + e.what());
    }
}

std::unique_ptr<FeatureExtractor> extractorForKb(const ExtractorInfo& info) {
    auto extractor = makeExtractor(specFromParams(info.params));
    if (extractor->info().id != info.id)
        throw Error("the model found now (" + extractor->info().id + ") is not the one the KB's features were computed with (" +
                    info.id + ")");
    return extractor;
}

std::unique_ptr<FeatureExtractor> makeExtractor(const ExtractorSpec& spec) {
    if (spec.kind == ExtractorKind::Builtin) return std::make_unique<BuiltinExtractor>(spec.window);
    return std::make_unique<CnnExtractor>(spec);
}

}  // namespace cbr
