// Structure names and their SOI labels (structure_table.h).
#include "phantom/structure_table.h"

#include <array>
#include <string>

#include "core/error.h"
#include "volume/soi.h"

namespace cbr::phantom_detail {
namespace {

struct StructureName {
    const char* name;
    const char* soi;
};

// The skin layer is written as "softtissue": in 3D-IRCADb, "skin" is the body outline mask.
constexpr std::array<StructureName, kStructureCount> kStructureNames{{
    {"air", "background"},     {"softtissue", "other"},          {"fat", "other"},
    {"muscle", "other"},       {"psoas", "other"},         {"diaphragm", "other"},
    {"bone", "bone"},          {"disc", "other"},          {"spinalcanal", "other"},
    {"costalcartilage", "other"}, {"artery", "artery"},    {"venoussystem", "other"},
    {"portalvein", "other"},   {"liver", "liver"},         {"spleen", "spleen"},
    {"leftkidney", "kidney"},  {"rightkidney", "kidney"},  {"leftlung", "lung"},
    {"rightlung", "lung"},     {"heart", "other"},         {"esophagus", "other"},
    {"stomach", "other"},      {"duodenum", "other"},      {"bowel", "other"},
    {"colon", "other"},        {"pancreas", "other"},      {"gallbladder", "other"},
    {"bladder", "other"},
}};

}  // namespace

std::vector<PhantomStructure> structureTable() {
    const SoiVocabulary voc = SoiVocabulary::defaults();
    std::vector<PhantomStructure> table;
    for (const StructureName& s : kStructureNames) {
        const auto label = voc.find(s.soi);
        if (!label) throw Error(std::string("phantom structure maps to unknown SOI '") + s.soi + "'");
        table.push_back({s.name, *label});
    }
    return table;
}

}  // namespace cbr::phantom_detail
