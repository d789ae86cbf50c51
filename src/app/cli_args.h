// Argument parsing shared by the CLI commands; errors name the option.
#pragma once

#include <string>
#include <vector>

#include "core/vec3.h"
#include "kb/kb_store.h"

namespace cbr {

std::vector<std::string> splitList(const std::string& csv);  // "a,b,,c" -> a, b, c

// "x,y,z" in mm; throws Error naming `option` otherwise.
Vec3 parsePoint(const std::string& text, const std::string& option);

// The KB's image extractor with id `wanted`, or its first one; throws naming the KB.
ExtractorInfo kbExtractor(const KbStore& kb, const std::string& wanted);

}  // namespace cbr
