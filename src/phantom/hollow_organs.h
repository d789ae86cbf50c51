// Hollow organs as tubes of the viscera set: stomach, duodenum and oesophagus, colon, and
// the small bowel laid through the fat that the other organs leave. Owns their centre lines,
// radii and contents; their voxels are tissue_classifier.cpp's. Internal to src/phantom/.
#pragma once

namespace cbr::phantom_detail {

struct Anatomy;

// Stomach, duodenum and oesophagus.
void buildUpperGi(Anatomy& a);
void buildColon(Anatomy& a);
// Needs every other organ in place: the loops fill the free fat.
void buildSmallBowel(Anatomy& a);

}  // namespace cbr::phantom_detail
