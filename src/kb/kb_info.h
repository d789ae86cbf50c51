// Human and machine views of a KB summary: the paper's "artery 1058, bone 1824, ..." line,
// a text report and JSON.
#pragma once

#include <string>

#include <nlohmann/json_fwd.hpp>

#include "kb/kb_store.h"

namespace cbr {

std::string soiOccurrenceLine(const KbSummary& s);  // "artery 1058, bone 1824, ..."
std::string formatKbInfo(const KbSummary& s);
std::string formatVolumeList(const std::vector<KbVolumeRecord>& volumes);  // one line per volume
nlohmann::json kbInfoJson(const KbSummary& s);

}  // namespace cbr
