// Image feature extractors for the image stage of retrieval (METHOD.md, "Two-stage
// retrieval"): the interface, the spec that selects and configures one, the presets for
// the shared MobileNets and the paper's backbones, and the factory. Knows nothing of the KB
// store and keeps OpenCV out of every header.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "features/preprocess.h"
#include "features/extractor_info.h"
#include "rays/ray_types.h"

namespace cbr {

class FeatureExtractor {
public:
    virtual ~FeatureExtractor();
    virtual const ExtractorInfo& info() const = 0;
    // One vector of info().dim values per image, in batch order. Throws Error for an empty
    // batch, a null entry or an empty image.
    virtual std::vector<std::vector<float>> extract(const std::vector<const SliceImage*>& batch) = 0;
};

enum class ExtractorKind { Onnx, Builtin };

struct ExtractorSpec {
    ExtractorKind kind = ExtractorKind::Onnx;
    std::string model;       // ONNX file name or path, resolved by findModel()
    std::string inputName;   // the network input; empty: its first input
    std::string outputName;  // tensor or layer whose values are the features
    int outputDim = 0;       // expected length; 0: whatever the network gives (checked on load)
    int inputSize = 224;     // S: the network takes 3 x S x S
    // Per network-input channel, in the network's channel order: value = (pixel - mean) * scale.
    std::array<float, 3> mean{127.5f, 127.5f, 127.5f};
    std::array<float, 3> scale{1 / 127.5f, 1 / 127.5f, 1 / 127.5f};
    bool swapRB = true;      // the network wants RGB (OpenCV's swapRB; irrelevant for grey slices)
    HuWindow window;
    bool l2Normalize = true; // the MobileNet embedding is not normalised (models/README.md)
    int batchSize = 16;      // images per forward pass; does not change the result
    std::string description; // one line for people; the factory appends the preprocessing
};

// The shared models (../shared/models) and the paper's backbones from the ONNX model zoo
// (vision/classification there; users download those themselves):
//   mobilenet_v1_1.0_224_embedding.onnx  input, output `embedding`, 1024-d   (the default)
//   mobilenet_v2_1.0_224.onnx            input, output `features`, 1280-d
//   mobilenet_v1_0.25_128.onnx           input, output `features`, 256-d, S = 128
//   mobilenet_v1_0.5_160.onnx            input, output `features`, 512-d, S = 160
//   bvlcalexnet-12.onnx   data_0, FC7 = `fc7_1` (4096-d), BGR, mean 103.939/116.779/123.68, scale 1
//   googlenet-12.onnx     data_0, `pool5/7x7_s1_2` (1024 x 1 x 1), BGR, same mean, scale 1
//   resnet50-v1-12.onnx   data, `resnetv17_pool1_fwd` (2048 x 1 x 1), RGB, ImageNet mean/std
// The zoo's tensor names are the "features" extra ports of its ONNX_HUB_MANIFEST.json
// (for resnet50-v1-12, whose entry lists none, that of resnet50-v1-7, the same MXNet graph).
// `fc7_1` is the first fc7 blob of the Caffe2 conversion, the FC output before relu7, which
// is the paper's "output of the last fully connected layer" and the 4096-d vector the zoo
// lists for AlexNet (`fc7_2`, after relu7, is the other usual choice). The Caffe-derived
// nets take BGR with the ILSVRC channel means subtracted and no scaling (the zoo's
// GoogLeNet README); the MXNet ResNet takes RGB / 255 with mean (0.485, 0.456, 0.406) and
// std (0.229, 0.224, 0.225) (its ResNet README); the MobileNets RGB, (p - 127.5) / 127.5
// (models/README.md). The zoo models are not on this machine: their presets are untested.
const std::vector<ExtractorSpec>& extractorPresets();
// The preset whose model file name is the file name of `nameOrPath`, with `model` set to
// `nameOrPath` itself; throws Error listing the presets when there is none.
ExtractorSpec presetSpec(const std::string& nameOrPath);
ExtractorSpec defaultExtractorSpec();  // mobilenet_v1_1.0_224_embedding.onnx
ExtractorSpec builtinExtractorSpec();  // the model-free builtin-v1

// `<stem>-<first 8 hex digits of sha256(params)>`: different models, or one model with
// other preprocessing, get different ids and so coexist in one KB.
std::string extractorId(const std::string& stem, const std::string& params);

// The spec that recreates the extractor a KB's features came from (ExtractorInfo::params),
// so queries are embedded exactly as the KB was. The model is looked up by file name.
ExtractorSpec specFromParams(const std::string& paramsJson);
// makeExtractor(specFromParams(info.params)), checked to give the same id: throws Error when
// the model file found now is not the one the KB's features were computed with.
std::unique_ptr<FeatureExtractor> extractorForKb(const ExtractorInfo& info);

// Loads and checks the model (readable ONNX, input and output names, output a vector of the
// expected length); throws Error naming the model file otherwise.
std::unique_ptr<FeatureExtractor> makeExtractor(const ExtractorSpec& spec);

}  // namespace cbr
