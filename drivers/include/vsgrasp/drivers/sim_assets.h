#pragma once
// Generated assets of the simulated scene: a cylinder mesh with texture
// coordinates (seam vertices duplicated, so a label wraps around it) and a
// label texture per object. `vsgrasp sim make-assets` writes them into
// configs/sim/assets; the MJCF files refer to them.
#include <string>

#include "vsgrasp/clouds/catalog.h"

namespace vsgrasp {

// OBJ text of a unit-radius, unit-height cylinder (z from 0 to 1) with
// `segments` facets, texture coordinates u around, v along; caps included.
std::string cylinderObj(int segments = 64);

// Writes <dir>/cylinder.obj and <dir>/<object>_label.png for every object.
void writeSimAssets(const std::string& dir, const ObjectCatalog& objects);

}  // namespace vsgrasp
