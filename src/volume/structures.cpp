// The default structure table: 3D-IRCADb-01 mask names, TotalSegmentator class names
// (as in ../shared/data/realct/labels.json) and the phantom's own structure names.
#include "volume/structures.h"

#include <algorithm>
#include <fnmatch.h>

namespace cbr {

StructureTable StructureTable::defaults() {
    return {{
        // 3D-IRCADb-01 masks
        {"skin", kBodyOutline},
        {"artery", "artery"}, {"arteries", "artery"},
        {"bone", "bone"}, {"bones", "bone"},
        {"leftkidney", "kidney"}, {"rightkidney", "kidney"}, {"kidney*", "kidney"},
        {"liver", "liver"}, {"livertumor*", "liver"}, {"livercyst*", "liver"}, {"liverkyst*", "liver"},
        {"leftlung", "lung"}, {"rightlung", "lung"}, {"lung", "lung"}, {"lungs", "lung"},
        {"spleen", "spleen"},
        {"portalvein", "other"}, {"venoussystem", "other"}, {"venacava", "other"}, {"biliarysystem", "other"},
        {"gallbladder", "other"}, {"stomach", "other"}, {"pancreas", "other"}, {"heart", "other"},
        {"surrenalgland*", "other"}, {"leftsurrenalgland", "other"}, {"rightsurrenalgland", "other"},
        {"duodenum", "other"}, {"colon", "other"}, {"smallintestin", "other"}, {"bladder", "other"},
        {"uterus", "other"}, {"stones", "other"}, {"metastasectomie", "other"}, {"hyperplasie", "other"},
        {"tumor*", "other"}, {"cyst*", "other"},
        // TotalSegmentator classes
        {"aorta", "artery"}, {"brachiocephalic_trunk", "artery"}, {"celiac_trunk", "artery"},
        {"common_carotid_artery_*", "artery"}, {"iliac_artery_*", "artery"}, {"pulmonary_artery", "artery"},
        {"renal_arteries", "artery"}, {"subclavian_artery_*", "artery"}, {"superior_mesenteric_artery", "artery"},
        {"sacrum", "bone"}, {"skull", "bone"}, {"sternum", "bone"}, {"vertebrae", "bone"}, {"vertebrae_*", "bone"},
        {"rib_*", "bone"}, {"humerus_*", "bone"}, {"scapula_*", "bone"}, {"clavicula_*", "bone"},
        {"femur_*", "bone"}, {"hip_*", "bone"},
        {"kidney_left", "kidney"}, {"kidney_right", "kidney"}, {"kidney_cyst_*", "kidney"},
        {"lung_*", "lung"},
        {"costal_cartilages", "other"}, {"spinal_cord", "other"}, {"trachea", "other"}, {"esophagus", "other"},
        {"small_bowel", "other"}, {"urinary_bladder", "other"}, {"prostate", "other"}, {"adrenal_gland_*", "other"},
        {"inferior_vena_cava", "other"}, {"portal_vein_and_splenic_vein", "other"}, {"pulmonary_vein", "other"},
        {"iliac_vena_*", "other"}, {"brachiocephalic_vein_*", "other"}, {"superior_vena_cava", "other"},
        {"atrial_appendage_left", "other"}, {"thyroid_gland", "other"}, {"gluteus_*", "other"},
        {"autochthon_*", "other"}, {"iliopsoas_*", "other"},
        // the phantom's soft tissues
        {"bowel", "other"}, {"fat", "other"}, {"muscle", "other"}, {"disc", "other"}, {"spinalcanal", "other"},
        {"psoas", "other"}, {"softtissue", "other"}, {"other", "other"},
    }};
}

std::optional<std::string> StructureTable::lookup(const std::string& structure) const {
    std::string lower = structure;
    std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
    for (const auto& [pattern, target] : rules)
        if (fnmatch(pattern.c_str(), lower.c_str(), 0) == 0) return target;
    return std::nullopt;
}

}  // namespace cbr
