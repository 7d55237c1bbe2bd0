#pragma once
// Generated assets of the simulated scene: a cylinder mesh with texture
// coordinates (seam vertices duplicated, so a label wraps around it) and a
// label texture per object. `vsgrasp sim make-assets` writes them into
// configs/sim/assets; the MJCF files refer to them.
#include <opencv2/core.hpp>
#include <string>

#include "vsgrasp/clouds/catalog.h"

namespace vsgrasp {

// OBJ text of a unit-radius, unit-height cylinder (z from 0 to 1) with
// `segments` facets, texture coordinates u around, v along; caps included.
std::string cylinderObj(int segments = 64);

// A wood-grain table-top texture (CV_8UC3, grain along the image's x): warped
// growth rings and fine fibres, so a stereo matcher finds texture on the table;
// tiles left to right and top to bottom. Same seed, same image.
cv::Mat makeWoodTexture(unsigned seed, int width_px = 512, int height_px = 512);

// Writes <dir>/cylinder.obj, <dir>/<object>_label.png for every object and
// <dir>/wood_grain.png.
void writeSimAssets(const std::string& dir, const ObjectCatalog& objects);

}  // namespace vsgrasp
