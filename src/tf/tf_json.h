// cbrtf's own TF file: the TransferFunction as plain JSON, read with full validation and
// written atomically. Also the small text-file helpers the exchange formats share.
//
// Schema (format "cbrtf-transfer-function", version 1):
//   {
//     "format": "cbrtf-transfer-function",   required, exactly this string
//     "version": 1,                          required integer; only 1 is understood
//     "name": "...",                         optional string
//     "components": [                        required, at least one
//       { "name": "bone",                    required string, unique
//         "colour": [r, g, b],               required, apex colour, each in [0,1]
//         "source": "query",                 optional string ("query", "kb", "import")
//         "apex": 1,                         optional index into points; default: the
//                                            first point of largest opacity
//         "points": [                        required, at least 2, HU strictly increasing
//           { "hu": 200, "opacity": 0,       required numbers; opacity in [0,1]
//             "colour": [r, g, b] }          optional; default: the component colour
//         ],                                 scaled by opacity / the largest opacity
//         "owned": [[lo, hi], ...],          optional regions the component is confined
//                                            to: [lo, hi] in HU at every gradient, or
//                                            [lo, hi, gradientLo, gradientHi] over
//                                            gradients gradientLo (HU/mm, included) to
//                                            gradientHi (excluded; null: no bound);
//                                            grouped by gradient band as
//                                            TfComponent::owned says
//         "gradientOpacity": [[g, o], ...] } ] }  optional factor on the opacity over
//                                            gradient magnitude g (HU/mm, >= 0, strictly
//                                            increasing), o in [0,1]; absent: 1 (1D)
// A region over every gradient is written as [lo, hi] and an empty gradient opacity not at
// all, so a 1D TF's file is what it was before the gradient dimension. Unknown keys are
// ignored, so later versions can add fields.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "tf/tents.h"
#include "tf/transfer_function.h"

namespace cbr {

inline constexpr const char* kTfFormat = "cbrtf-transfer-function";
inline constexpr int kTfFormatVersion = 1;

nlohmann::ordered_json transferFunctionToJson(const TransferFunction& tf);
// Throws Error(reason, where) on missing fields, wrong types or an invalid TF.
TransferFunction transferFunctionFromJson(const nlohmann::json& j, const std::string& where);

// Tents as reports show them: [{soi, low, mean, high, source, samples}].
nlohmann::json tentsToJson(const std::vector<Tent>& tents);

std::string formatTransferFunctionJson(const TransferFunction& tf);
TransferFunction parseTransferFunctionJson(const std::string& text, const std::string& where);

// Refuses an existing `path` unless `force`; writes a temporary sibling, then renames it.
void writeTransferFunctionJson(const TransferFunction& tf, const std::filesystem::path& path, bool force);
TransferFunction readTransferFunctionJson(const std::filesystem::path& path);

// JSON text with two-space indents where containers hold containers, and arrays or
// objects of plain values on one line (long numeric arrays four values a line).
std::string formatJson(const nlohmann::ordered_json& j);

}  // namespace cbr
