#include "vsgrasp/perception/reference_database.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>

#include "vsgrasp/clouds/atomic_file.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/fnv1a.h"

namespace fs = std::filesystem;

namespace vsgrasp {

// ---- file format ----------------------------------------------------------
// "VSGRDB\0\1" magic, u32 version, then the payload, then u64 FNV-1a of the
// payload. Payload: strings as u32 length + bytes; object, detector name,
// feature parameters (version 3: with upsample); u32 count; per reference: source, (version 2: object,) stamp, roi
// size, metric size, region, keypoints (x y size angle response octave class_id), descriptor matrix (type, rows, cols,
// raw bytes).

namespace {

constexpr char kMagic[8] = {'V', 'S', 'G', 'R', 'D', 'B', '\0', '\1'};

class Writer {
 public:
  template <typename T>
  void pod(const T& v) {
    out_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void str(const std::string& s) {
    pod(std::uint32_t(s.size()));
    out_ += s;
  }
  void bytes(const void* p, std::size_t n) { out_.append(static_cast<const char*>(p), n); }
  const std::string& data() const { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(const std::string& data, std::string file) : d_(data), file_(std::move(file)) {}
  template <typename T>
  T pod() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, d_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  std::string str() {
    const auto n = pod<std::uint32_t>();
    need(n);
    std::string s = d_.substr(at_, n);
    at_ += n;
    return s;
  }
  void bytes(void* p, std::size_t n) {
    need(n);
    std::memcpy(p, d_.data() + at_, n);
    at_ += n;
  }
  bool done() const { return at_ == d_.size(); }
  std::size_t left() const { return d_.size() - at_; }

 private:
  void need(std::size_t n) const {
    if (at_ + n > d_.size()) throw Error(file_ + ": reference database is truncated or corrupt");
  }
  const std::string& d_;
  std::string file_;
  std::size_t at_ = 0;
};

// A bool written as one byte: 0 or 1, anything else is corruption.
bool readFlag(Reader& r, const std::string& path, const char* field) {
  const auto v = r.pod<std::uint8_t>();
  if (v > 1)
    throw Error(path + ": feature parameter '" + field + "' is " + std::to_string(v) + ", not 0 or 1 (corrupt)");
  return v == 1;
}

}  // namespace

std::vector<std::string> ReferenceDatabase::objects() const {
  std::vector<std::string> names;
  for (const Reference& r : references)
    if (std::find(names.begin(), names.end(), objectOf(r)) == names.end()) names.push_back(objectOf(r));
  return names;
}

std::size_t ReferenceDatabase::count(const std::string& name) const {
  return std::size_t(
      std::count_if(references.begin(), references.end(), [&](const Reference& r) { return objectOf(r) == name; }));
}

void ReferenceDatabase::add(const ReferenceDatabase& other) {
  if (references.empty() && object.empty()) feature_params = other.feature_params, object = other.object;
  const FeatureParams &a = feature_params, &b = other.feature_params;
  if (a.detector != b.detector || a.hessian_threshold != b.hessian_threshold || a.octaves != b.octaves ||
      a.octave_layers != b.octave_layers || a.extended != b.extended || a.upright != b.upright ||
      a.upsample != b.upsample || a.max_features != b.max_features)
    throw Error("reference database: the references of '" + other.object +
                "' were computed with other feature parameters than those of '" + object + "'");
  for (Reference r : other.references) {
    r.object = other.objectOf(r);
    references.push_back(std::move(r));
  }
}

void ReferenceDatabase::save(const std::string& path, std::uint32_t version) const {
  if (version < 1 || version > kVersion)
    throw Error(path + ": cannot write reference database version " + std::to_string(version));
  // Older readers take every database for one made without upsampling.
  if (version < 3 && feature_params.upsample)
    throw Error(path + ": version " + std::to_string(version) +
                " cannot hold feature parameter 'upsample: true' (version 3 and later do)");
  if (version == 1)
    for (const Reference& r : references)
      if (objectOf(r) != object)
        throw Error(path + ": version 1 holds one object's references; '" + objectOf(r) + "' is not '" + object + "'");
  Writer w;
  w.str(object);
  w.str(feature_params.detector);
  w.pod(feature_params.hessian_threshold);
  w.pod(std::int32_t(feature_params.octaves));
  w.pod(std::int32_t(feature_params.octave_layers));
  w.pod(std::uint8_t(feature_params.extended));
  w.pod(std::uint8_t(feature_params.upright));
  if (version >= 3) w.pod(std::uint8_t(feature_params.upsample));
  w.pod(std::int32_t(feature_params.max_features));
  w.pod(std::uint32_t(references.size()));
  for (const Reference& r : references) {
    w.str(r.source);
    if (version >= 2) w.str(objectOf(r));
    w.pod(r.stamp_s);
    w.pod(std::int32_t(r.roi_size_px.width));
    w.pod(std::int32_t(r.roi_size_px.height));
    w.pod(r.width_m);
    w.pod(r.height_m);
    for (int v : {r.features.region.x, r.features.region.y, r.features.region.width, r.features.region.height})
      w.pod(std::int32_t(v));
    w.pod(std::uint32_t(r.features.keypoints.size()));
    for (const cv::KeyPoint& k : r.features.keypoints) {
      for (float f : {k.pt.x, k.pt.y, k.size, k.angle, k.response}) w.pod(f);
      w.pod(std::int32_t(k.octave));
      w.pod(std::int32_t(k.class_id));
    }
    const cv::Mat d = r.features.descriptors.isContinuous() ? r.features.descriptors : r.features.descriptors.clone();
    w.pod(std::int32_t(d.type()));
    w.pod(std::int32_t(d.rows));
    w.pod(std::int32_t(d.cols));
    if (!d.empty()) w.bytes(d.data, d.total() * d.elemSize());
  }
  const std::uint64_t sum = fnv1a(w.data());
  std::string file(kMagic, sizeof kMagic);
  file.append(reinterpret_cast<const char*>(&version), sizeof version);
  file += w.data();
  file.append(reinterpret_cast<const char*>(&sum), sizeof sum);
  writeFileAtomically(path, file);
}

ReferenceDatabase ReferenceDatabase::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open reference database");
  const std::string all((std::istreambuf_iterator<char>(in)), {});
  if (all.size() < sizeof kMagic + 4 + 8 || std::memcmp(all.data(), kMagic, sizeof kMagic) != 0)
    throw Error(path + ": not a vsgrasp reference database (bad magic)");
  std::uint32_t version;
  std::memcpy(&version, all.data() + sizeof kMagic, 4);
  if (version < 1 || version > kVersion)
    throw Error(path + ": reference database version " + std::to_string(version) + ", this build reads versions 1 to " +
                std::to_string(kVersion) + " (rebuild it with vsgrasp db build)");
  const std::string payload = all.substr(sizeof kMagic + 4, all.size() - sizeof kMagic - 4 - 8);
  std::uint64_t sum;
  std::memcpy(&sum, all.data() + all.size() - 8, 8);
  if (fnv1a(payload) != sum) throw Error(path + ": reference database checksum mismatch (corrupt or truncated)");
  Reader r(payload, path);
  ReferenceDatabase db;
  db.object = r.str();
  db.feature_params.detector = r.str();
  db.feature_params.hessian_threshold = r.pod<double>();
  db.feature_params.octaves = r.pod<std::int32_t>();
  db.feature_params.octave_layers = r.pod<std::int32_t>();
  db.feature_params.extended = r.pod<std::uint8_t>();
  db.feature_params.upright = r.pod<std::uint8_t>();
  db.feature_params.upsample = version >= 3 ? readFlag(r, path, "upsample") : false;  // before: never upsampled
  db.feature_params.max_features = r.pod<std::int32_t>();
  try {  // a detector made from them would assert inside OpenCV
    db.feature_params.validate();
  } catch (const Error& e) {
    throw Error(path + ": feature parameters: " + e.what());
  }
  const auto n = r.pod<std::uint32_t>();
  for (std::uint32_t i = 0; i < n; ++i) {
    Reference ref;
    ref.source = r.str();
    ref.object = version >= 2 ? r.str() : db.object;
    ref.stamp_s = r.pod<double>();
    ref.roi_size_px.width = r.pod<std::int32_t>();
    ref.roi_size_px.height = r.pod<std::int32_t>();
    ref.width_m = r.pod<float>();
    ref.height_m = r.pod<float>();
    int box[4];
    for (int& v : box) v = r.pod<std::int32_t>();
    ref.features.region = cv::Rect(box[0], box[1], box[2], box[3]);
    const auto nk = r.pod<std::uint32_t>();
    for (std::uint32_t k = 0; k < nk; ++k) {
      cv::KeyPoint kp;
      kp.pt.x = r.pod<float>();
      kp.pt.y = r.pod<float>();
      kp.size = r.pod<float>();
      kp.angle = r.pod<float>();
      kp.response = r.pod<float>();
      kp.octave = r.pod<std::int32_t>();
      kp.class_id = r.pod<std::int32_t>();
      ref.features.keypoints.push_back(kp);
    }
    const int type = r.pod<std::int32_t>(), rows = r.pod<std::int32_t>(), cols = r.pod<std::int32_t>();
    if (rows < 0 || cols < 0 || rows != int(nk) || (type != CV_32F && type != CV_8U && rows > 0))
      throw Error(path + ": reference " + std::to_string(i) + " has inconsistent descriptors");
    // rows x cols from the file size the matrix: check the file holds it before allocating.
    if (rows > 0 && (cols < 1 || std::uint64_t(rows) * std::uint64_t(cols) * (type == CV_32F ? 4u : 1u) > r.left()))
      throw Error(path + ": reference " + std::to_string(i) + " has " + std::to_string(rows) + " x " +
                  std::to_string(cols) + " descriptors that the file does not hold (truncated or corrupt)");
    if (rows > 0) {
      ref.features.descriptors.create(rows, cols, type);
      r.bytes(ref.features.descriptors.data, ref.features.descriptors.total() * ref.features.descriptors.elemSize());
    }
    db.references.push_back(std::move(ref));
  }
  if (!r.done()) throw Error(path + ": trailing bytes after the references (corrupt)");
  return db;
}

// ---- weights (§IV) ----------------------------------------------------------

void DatabaseParams::validate() const {
  if (subset_size < 1) throw Error("database: subset_size must be >= 1, got " + std::to_string(subset_size));
  if (!(min_weight_factor >= 0 && min_weight_factor < 1))
    throw Error("database: min_weight_factor must be in [0, 1), got " + std::to_string(min_weight_factor));
  if (!(max_weight_factor > 1))
    throw Error("database: max_weight_factor must be > 1, got " + std::to_string(max_weight_factor));
  if (!(gain_success > 0 && gain_success < 1)) throw Error("database: gain_success must be in (0, 1)");
  if (!(gain_failure > 0 && gain_failure < 1)) throw Error("database: gain_failure must be in (0, 1)");
}

DatabaseParams parseDatabaseParams(const ConfigNode& d) {
  DatabaseParams p;
  p.mode = d.choice("mode", {"probabilistic", "all"}) == "all" ? DatabaseParams::Mode::All
                                                               : DatabaseParams::Mode::Probabilistic;
  p.subset_size = d.integer("subset_size", 1, 100000);
  p.min_weight_factor = d.number("min_weight_factor", 0.0, 0.999);
  p.max_weight_factor = d.number("max_weight_factor", 1.001, 1e6);
  p.gain_success = d.number("gain_success", 1e-6, 0.999999);
  p.gain_failure = d.number("gain_failure", 1e-6, 0.999999);
  p.compete_other_objects = d.flag("compete_other_objects");
  p.detections_per_roi = d.choice("detections_per_roi", {"every_reference", "best_reference"}) == "best_reference"
                             ? DatabaseParams::PerRoi::BestReference
                             : DatabaseParams::PerRoi::EveryReference;
  d.rejectUnknownKeys();
  return p;
}

ReferenceWeights::ReferenceWeights(std::size_t n, const DatabaseParams& p) : gs_(p.gain_success), gf_(p.gain_failure) {
  p.validate();
  if (n == 0) throw Error("database: no references (empty database)");
  m_ = p.min_weight_factor / double(n);
  M_ = std::min(1.0, p.max_weight_factor / double(n));
  w_.assign(n, 1.0 / double(n));
}

void ReferenceWeights::reset() { std::fill(w_.begin(), w_.end(), 1.0 / double(w_.size())); }

std::vector<int> ReferenceWeights::pick(int K, std::mt19937_64& rng) const {
  std::vector<double> cumulative(w_.size());
  std::partial_sum(w_.begin(), w_.end(), cumulative.begin());
  std::uniform_real_distribution<double> u(0.0, cumulative.back());
  std::vector<int> out;
  for (int k = 0; k < K; ++k) {
    const double x = u(rng);
    out.push_back(int(std::min<std::size_t>(
        std::upper_bound(cumulative.begin(), cumulative.end(), x) - cumulative.begin(), w_.size() - 1)));
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

void ReferenceWeights::update(const std::vector<int>& picked, const std::vector<bool>& matched) {
  if (picked.size() != matched.size()) throw Error("database: update needs one match flag per picked reference");
  const std::size_t n = w_.size();
  std::vector<double> z = w_;
  for (std::size_t i = 0; i < picked.size(); ++i) {
    const int r = picked[i];
    z[r] = matched[i] ? w_[r] + gs_ * (M_ - w_[r]) : w_[r] - gf_ * (w_[r] - m_);
  }
  const double delta = 1.0 - std::accumulate(z.begin(), z.end(), 0.0);
  double U = 0, V = 0;
  for (double w : w_) U += M_ - w, V += w - m_;
  for (std::size_t r = 0; r < n; ++r) {
    if (delta > 0)
      z[r] += U > 0 ? (M_ - w_[r]) / U * delta : 0.0;
    else
      z[r] += V > 0 ? (w_[r] - m_) / V * delta : 0.0;
  }
  // Clip to [m, M] and spread what the clip changed over the free references
  // (a few passes at most; only needed when delta is large next to U or V).
  for (int pass = 0; pass < 64; ++pass) {
    double excess = 0;
    for (double& x : z) {
      if (x > M_) excess += x - M_, x = M_;
      if (x < m_) excess -= m_ - x, x = m_;
    }
    const double residual = 1.0 - std::accumulate(z.begin(), z.end(), 0.0);
    if (std::abs(residual) < 1e-15 && excess == 0) break;
    double room = 0;
    for (double x : z) room += residual > 0 ? M_ - x : x - m_;
    if (room <= 0) break;
    for (double& x : z) x += (residual > 0 ? M_ - x : x - m_) / room * residual;
  }
  w_ = std::move(z);
}

}  // namespace vsgrasp
