#pragma once
// The reference databases of simulated trials: each object's references built
// from simulated frames of the work cell (as the paper's 50 RGB-D images) and
// cached under a content hash of everything they depend on.
#include <cstdint>
#include <string>

#include "vsgrasp/grasp/method_profile.h"
#include "vsgrasp/perception/reference_database.h"

namespace vsgrasp {

struct SimDatabaseOptions {
  std::string config_dir, cache_dir;  // cache_dir empty: defaultCacheDir()
  int frames = 50;                    // the paper: 50 RGB-D images per object
  std::uint64_t seed = 1000;          // placements of the database frames (not the trials')
  bool quiet = false;
  std::string profile = kDefaultProfile;  // method profile: its mount is the camera's (a moved one goes into the key)
};
// $VSGRASP_CACHE_DIR, else $XDG_CACHE_HOME/vsgrasp, else ~/.cache/vsgrasp.
std::string defaultCacheDir();
// Loads the cached database of `object` when the scene, assets, configs and
// parameters are unchanged (a content hash names the file), else builds and caches it.
ReferenceDatabase simulatedReferenceDatabase(const std::string& object, const SimDatabaseOptions& o,
                                             std::string* cache_file = nullptr, bool* was_cached = nullptr);
// The paper's database: the references of every object of configs/objects.yaml (each
// built and cached as above, object i of the catalogue from seed o.seed + i).
ReferenceDatabase simulatedDatabaseOfAllObjects(const SimDatabaseOptions& o, int* built = nullptr);

}  // namespace vsgrasp
