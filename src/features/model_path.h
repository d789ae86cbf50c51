// Finding an ONNX model file by name or path. Models are data beside the repository
// (../shared/models), never part of it; this file only looks, it reads nothing.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace cbr {

// The folders searched for a model given by name, in order:
//   1. each folder of $CBRTF_MODEL_PATH (colon-separated; empty entries are skipped);
//   2. <d>/../shared/models for each folder d from the executable's folder upwards
//      (/proc/self/exe), so a binary in <repo>/build finds <repo>/../shared/models;
//   3. ../shared/models below the current directory.
std::vector<std::filesystem::path> modelSearchPath();

// `nameOrPath` itself when it is an existing file; otherwise the first
// <folder>/<nameOrPath> over modelSearchPath() that is a file. Throws Error naming every
// place searched when there is none.
std::filesystem::path findModel(const std::string& nameOrPath);

}  // namespace cbr
