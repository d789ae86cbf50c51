// ONNX CNN features through OpenCV DNN: model loading and checks, output-name resolution,
// batched blobs, per-channel normalisation.
#include "features/cnn_extractor.h"

#include <algorithm>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "features/file_hash.h"
#include "features/model_path.h"

namespace cbr {

namespace {

// The shared machine has two cores, and another job may be running beside us.
constexpr int kMaxOpenCvThreads = 2;

std::string shapeText(const cv::Mat& m) {
    std::string s;
    for (int i = 0; i < m.dims; ++i) s += (i ? "x" : "") + std::to_string(m.size[i]);
    return s;
}

// OpenCV 4.6 names an ONNX layer `onnx_node!<node>` when the node has a name and
// `onnx_node_output_0!<tensor>` when not, and adds a layer named after each graph output;
// a tensor name from a model zoo may therefore be any of the three.
std::string resolveLayer(cv::dnn::Net& net, const std::string& name, const std::string& model) {
    const std::vector<std::string> candidates = {name, "onnx_node!" + name, "onnx_node_output_0!" + name};
    for (const std::string& c : candidates)
        if (net.getLayerId(c) >= 0) return c;
    std::string outputs;
    for (const std::string& o : net.getUnconnectedOutLayersNames()) outputs += (outputs.empty() ? "" : ", ") + o;
    throw Error("model has no output or layer named '" + name + "' (its outputs: " + outputs + ")", model);
}

void checkInputName(cv::dnn::Net& net, const std::string& name, const std::string& model) {
    if (name.empty()) return;
    if (net.getLayer(0)->outputNameToIndex(name) < 0) throw Error("model has no input named '" + name + "'", model);
}

// In place: value = (value - mean[c]) * scale[c] on an N x 3 x S x S blob.
void normalizeChannels(cv::Mat& blob, const ExtractorSpec& spec) {
    const int plane = blob.size[2] * blob.size[3];
    for (int n = 0; n < blob.size[0]; ++n)
        for (int c = 0; c < 3; ++c) {
            float* p = blob.ptr<float>(n, c);
            for (int i = 0; i < plane; ++i) p[i] = (p[i] - spec.mean[c]) * spec.scale[c];
        }
}

// Rows of an N x C or N x C x 1 x 1 output.
std::vector<std::vector<float>> outputRows(const cv::Mat& out, int n, const std::string& output,
                                           const std::string& model) {
    const bool vector = out.dims == 2 || (out.dims == 4 && out.size[2] == 1 && out.size[3] == 1);
    if (!vector || out.size[0] != n || out.type() != CV_32F)
        throw Error("output '" + output + "' has shape " + shapeText(out) + " for " + std::to_string(n) +
                        " image(s); features must be N x C or N x C x 1 x 1 float",
                    model);
    const int dim = out.size[1];
    std::vector<std::vector<float>> rows(n);
    for (int i = 0; i < n; ++i) {
        const float* p = out.ptr<float>(i);
        rows[i].assign(p, p + dim);
    }
    return rows;
}

std::string paramsJson(const ExtractorSpec& spec, const std::string& modelFile, const std::string& sha,
                       int dim) {
    const nlohmann::json j = {
        {"kind", "onnx"},
        {"model", modelFile},
        {"model_sha256", sha},
        {"input", spec.inputName},
        {"output", spec.outputName},
        {"dim", dim},
        {"input_size", spec.inputSize},
        {"mean", spec.mean},
        {"scale", spec.scale},
        {"swap_rb", spec.swapRB},
        {"window", {{"level", spec.window.level}, {"width", spec.window.width}}},
        {"fit", "isotropic pixels, aspect kept, centred, padded with windowed air"},
        {"grey_to_rgb", "replicate"},
        {"l2_normalize", spec.l2Normalize},
    };
    return j.dump();
}

void checkSpec(const ExtractorSpec& s) {
    if (s.window.width <= 0) throw Error("HU window width must be positive", s.model);
    if (s.inputSize < 16) throw Error("network input size must be at least 16 pixels", s.model);
    if (s.batchSize < 1) throw Error("batch size must be at least 1", s.model);
    if (s.outputName.empty()) throw Error("no output layer named for the model", s.model);
}

cv::dnn::Net readNet(const std::filesystem::path& path) {
    std::error_code ec;
    if (std::filesystem::file_size(path, ec) == 0 || ec) throw Error("model file is empty", path.string());
    cv::dnn::Net net;
    try {
        net = cv::dnn::readNetFromONNX(path.string());
    } catch (const cv::Exception& e) {
        throw Error("not a readable ONNX model: " + e.err, path.string());
    }
    if (net.empty()) throw Error("not a readable ONNX model: no layers", path.string());
    return net;
}

}  // namespace

struct CnnExtractor::Impl {
    ExtractorSpec spec;
    std::string modelPath;
    cv::dnn::Net net;
    std::string outputLayer;
    ExtractorInfo info;

    explicit Impl(const ExtractorSpec& s) : spec(s) {
        checkSpec(spec);
        cv::setNumThreads(kMaxOpenCvThreads);
        const std::filesystem::path path = findModel(spec.model);
        modelPath = path.string();
        const std::string sha = sha256File(path);
        net = readNet(path);
        checkInputName(net, spec.inputName, modelPath);
        outputLayer = resolveLayer(net, spec.outputName, modelPath);
        const int dim = probeDim();
        const std::string stem = path.stem().string();
        info.params = paramsJson(spec, path.filename().string(), sha, dim);
        info.id = extractorId(stem, info.params);
        info.dim = dim;
        info.description = (spec.description.empty() ? stem : spec.description) + "; output '" +
                           spec.outputName + "', " + std::to_string(dim) + "-d" +
                           (spec.l2Normalize ? ", L2-normalised" : "") + "; HU window " +
                           std::to_string(static_cast<int>(spec.window.level)) + "/" +
                           std::to_string(static_cast<int>(spec.window.width)) + ", " +
                           std::to_string(spec.inputSize) + " px";
    }

    // One pass on a black image: checks that the output is a vector of the expected length.
    int probeDim() {
        const cv::Mat blank(spec.inputSize, spec.inputSize, CV_8UC3, cv::Scalar::all(0));
        const int dim = static_cast<int>(forward({blank}).front().size());
        if (spec.outputDim > 0 && dim != spec.outputDim)
            throw Error("output '" + spec.outputName + "' has " + std::to_string(dim) + " values per image, expected " +
                            std::to_string(spec.outputDim),
                        modelPath);
        return dim;
    }

    // 8-bit 3-channel images of any size -> raw output rows, batchSize images per pass.
    std::vector<std::vector<float>> forward(const std::vector<cv::Mat>& images) {
        std::vector<std::vector<float>> rows;
        const std::size_t step = static_cast<std::size_t>(spec.batchSize);
        for (std::size_t first = 0; first < images.size(); first += step) {
            const std::vector<cv::Mat> chunk(images.begin() + first,
                                             images.begin() + std::min(images.size(), first + step));
            cv::Mat blob = cv::dnn::blobFromImages(chunk, 1.0, cv::Size(spec.inputSize, spec.inputSize),
                                                   cv::Scalar(), spec.swapRB, false, CV_32F);
            normalizeChannels(blob, spec);
            cv::Mat out;
            try {
                net.setInput(blob, spec.inputName);
                out = net.forward(outputLayer);
            } catch (const cv::Exception& e) {
                throw Error("the model's forward pass failed: " + e.err, modelPath);
            }
            for (auto& r : outputRows(out, static_cast<int>(chunk.size()), spec.outputName, modelPath))
                rows.push_back(std::move(r));
        }
        return rows;
    }

    std::vector<std::vector<float>> features(const std::vector<cv::Mat>& images) {
        std::vector<std::vector<float>> rows = forward(images);
        if (spec.l2Normalize)
            for (auto& r : rows) l2Normalize(r);
        return rows;
    }
};

CnnExtractor::CnnExtractor(const ExtractorSpec& spec) : impl_(std::make_unique<Impl>(spec)) {}
CnnExtractor::~CnnExtractor() = default;

const ExtractorInfo& CnnExtractor::info() const { return impl_->info; }

std::vector<std::vector<float>> CnnExtractor::extract(const std::vector<const SliceImage*>& batch) {
    checkBatch(batch);
    std::vector<cv::Mat> images;
    images.reserve(batch.size());
    for (const SliceImage* s : batch) {
        GreyImage g = fitSlice(*s, impl_->spec.window, impl_->spec.inputSize);
        cv::Mat bgr;
        cv::cvtColor(cv::Mat(g.height, g.width, CV_8U, g.pixels.data()), bgr, cv::COLOR_GRAY2BGR);
        images.push_back(bgr);
    }
    return impl_->features(images);
}

std::vector<std::vector<float>> CnnExtractor::extractRgb(const std::vector<const RgbPhoto*>& batch) {
    if (batch.empty()) throw Error("empty batch: no images to extract features from");
    std::vector<cv::Mat> images;
    for (std::size_t k = 0; k < batch.size(); ++k) {
        const RgbPhoto* im = batch[k];
        const bool good = im && im->width > 0 && im->height > 0 &&
                          im->pixels.size() == static_cast<std::size_t>(im->width) * im->height * 3;
        if (!good) throw Error("empty or malformed RGB image", "image " + std::to_string(k) + " of the batch");
        cv::Mat bgr;
        cv::cvtColor(cv::Mat(im->height, im->width, CV_8UC3, const_cast<std::uint8_t*>(im->pixels.data())), bgr,
                     cv::COLOR_RGB2BGR);
        images.push_back(bgr);
    }
    return impl_->features(images);
}

}  // namespace cbr
