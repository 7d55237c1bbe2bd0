#include "vsgrasp/clouds/pcd_io.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <system_error>

#include "vsgrasp/clouds/atomic_file.h"
#include "vsgrasp/clouds/error.h"

namespace fs = std::filesystem;

namespace vsgrasp {

namespace {

// Our own reader of PCL's format (pcl::PCDReader trusts the header: a WIDTH,
// SIZE or compressed size that disagrees with the data crashes it, allocates
// gigabytes or reads past the file). Every number of the header is checked
// against the others and against the bytes there are before anything is
// allocated from it.

struct PcdField {
  std::string name;
  char type = 'F';         // I, U or F
  std::uint32_t size = 4;  // bytes: 1, 2, 4 or 8
  std::uint32_t count = 1;
  std::uint32_t offset = 0;
  std::uint64_t bytes() const { return std::uint64_t(size) * count; }
};

enum class PcdData { Ascii, Binary, Compressed };

struct PcdHeader {
  std::vector<PcdField> fields;
  std::uint32_t width = 0, height = 0, points = 0;
  std::uint32_t point_step = 0;
  std::uint64_t data_bytes = 0;  // point_step * points
  Eigen::Vector4f origin = Eigen::Vector4f::Zero();
  Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
  PcdData data = PcdData::Ascii;
  std::size_t data_idx = 0;  // first byte after the DATA line
};

std::vector<std::string_view> splitWords(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t b = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > b) out.push_back(line.substr(b, i - b));
  }
  return out;
}

// The text of a token for an error message: at most 40 bytes, printable.
std::string quoted(std::string_view t) {
  std::string s = "'";
  for (char c : t.substr(0, 40)) s += (c >= 32 && c < 127) ? c : '?';
  return s + (t.size() > 40 ? "...'" : "'");
}

class HeaderParser {
 public:
  HeaderParser(std::string_view bytes, const std::string& name) : bytes_(bytes), name_(name) {}

  PcdHeader parse() {
    std::size_t pos = 0;
    for (line_ = 1; pos < bytes_.size(); ++line_) {
      const std::size_t end = std::min(bytes_.find('\n', pos), bytes_.size());
      const std::string_view text = bytes_.substr(pos, end - pos);
      pos = end + 1;
      const auto words = splitWords(text);
      if (words.empty() || words[0][0] == '#') continue;
      if (keyword(words)) {  // DATA: the header ends here
        h_.data_idx = std::min(pos, bytes_.size());
        finish();
        return h_;
      }
    }
    throw Error(name_ + ": not a PCD file (no DATA line ends the header)");
  }

 private:
  [[noreturn]] void fail(const std::string& field, const std::string& problem) const {
    throw Error(name_ + ": PCD header line " + std::to_string(line_) + ": " + field + ": " + problem);
  }

  [[noreturn]] void failHeader(const std::string& field, const std::string& problem) const {
    throw Error(name_ + ": PCD header: " + field + ": " + problem);
  }

  std::uint32_t u32(std::string_view t, const std::string& field) const {
    std::uint64_t v = 0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size() || v > std::numeric_limits<std::uint32_t>::max())
      fail(field, quoted(t) + " is not a whole number in 0..4294967295");
    return std::uint32_t(v);
  }

  float real(std::string_view t, const std::string& field) const {
    float v = 0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size() || !std::isfinite(v))
      fail(field, quoted(t) + " is not a finite number");
    return v;
  }

  // One value per field (SIZE, TYPE, COUNT), after FIELDS.
  void perField(const std::vector<std::string_view>& w, const std::string& key) {
    if (!seen_fields_) fail(key, "comes before FIELDS");
    if (w.size() - 1 != h_.fields.size())
      fail(key, std::to_string(w.size() - 1) + " values for " + std::to_string(h_.fields.size()) + " FIELDS");
  }

  void once(const std::string& key) {
    if (!seen_.insert(key).second) fail(key, "given twice");
  }

  // Returns true on DATA.
  bool keyword(const std::vector<std::string_view>& w) {
    const std::string key(w[0]);
    if (key == "VERSION") {
      once(key);
      return false;
    }
    if (key == "FIELDS" || key == "COLUMNS") {
      once("FIELDS");
      if (w.size() < 2) fail(key, "no field names");
      for (std::size_t i = 1; i < w.size(); ++i) {
        PcdField f;
        f.name = std::string(w[i]);
        if (f.name != "_")  // "_": PCL's padding, any number of them
          for (const PcdField& g : h_.fields)
            if (g.name == f.name) fail(key, "field '" + f.name + "' named twice");
        h_.fields.push_back(f);
      }
      seen_fields_ = true;
      return false;
    }
    if (key == "SIZE") {
      once(key);
      perField(w, key);
      for (std::size_t i = 0; i < h_.fields.size(); ++i) {
        const std::uint32_t s = u32(w[i + 1], key);
        if (s != 1 && s != 2 && s != 4 && s != 8)
          fail(key, "field '" + h_.fields[i].name + "' has size " + std::to_string(s) + " (1, 2, 4 or 8 bytes)");
        h_.fields[i].size = s;
      }
      return false;
    }
    if (key == "TYPE") {
      once(key);
      perField(w, key);
      for (std::size_t i = 0; i < h_.fields.size(); ++i) {
        if (w[i + 1] != "I" && w[i + 1] != "U" && w[i + 1] != "F")
          fail(key, "field '" + h_.fields[i].name + "' has type " + quoted(w[i + 1]) + " (I, U or F)");
        h_.fields[i].type = w[i + 1][0];
      }
      return false;
    }
    if (key == "COUNT") {
      once(key);
      perField(w, key);
      for (std::size_t i = 0; i < h_.fields.size(); ++i) {
        h_.fields[i].count = u32(w[i + 1], key);
        if (h_.fields[i].count == 0) fail(key, "field '" + h_.fields[i].name + "' has count 0");
      }
      return false;
    }
    if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      once(key);
      if (w.size() != 2) fail(key, "expected one number");
      (key == "WIDTH" ? h_.width : key == "HEIGHT" ? h_.height : h_.points) = u32(w[1], key);
      return false;
    }
    if (key == "VIEWPOINT") {
      once(key);
      if (w.size() != 8) fail(key, "expected 7 numbers (tx ty tz qw qx qy qz)");
      float v[7];
      for (int i = 0; i < 7; ++i) v[i] = real(w[i + 1], key);
      h_.origin = Eigen::Vector4f(v[0], v[1], v[2], 0);
      h_.orientation = Eigen::Quaternionf(v[3], v[4], v[5], v[6]);
      return false;
    }
    if (key == "DATA") {
      if (w.size() != 2) fail(key, "expected ascii, binary or binary_compressed");
      if (w[1] == "ascii")
        h_.data = PcdData::Ascii;
      else if (w[1] == "binary")
        h_.data = PcdData::Binary;
      else if (w[1] == "binary_compressed")
        h_.data = PcdData::Compressed;
      else
        fail(key, quoted(w[1]) + " is not ascii, binary or binary_compressed");
      return true;
    }
    if (line_ == 1 || seen_.empty()) throw Error(name_ + ": not a PCD file (it starts with " + quoted(w[0]) + ")");
    fail(quoted(w[0]), "not a PCD header keyword");
  }

  // The header is complete and its numbers agree.
  void finish() {
    for (const char* key : {"FIELDS", "SIZE", "TYPE", "WIDTH", "HEIGHT", "POINTS"})
      if (!seen_.count(key)) failHeader(key, "missing (the header has no " + std::string(key) + " line)");
    std::uint64_t step = 0;
    for (PcdField& f : h_.fields) {
      if (f.type == 'F' && f.size != 4 && f.size != 8)
        failHeader("TYPE", "field '" + f.name + "' is F " + std::to_string(f.size) + " (floats are F 4 or F 8)");
      f.offset = std::uint32_t(std::min<std::uint64_t>(step, std::numeric_limits<std::uint32_t>::max()));
      step += f.bytes();  // < 2^35 per field, fields < 2^32: no overflow
      if (step > std::numeric_limits<std::uint32_t>::max())
        failHeader("SIZE x COUNT", "a point of " + std::to_string(step) + "+ bytes is too large");
    }
    h_.point_step = std::uint32_t(step);
    if (std::uint64_t(h_.width) * h_.height != h_.points)
      failHeader("POINTS", std::to_string(h_.points) + " is not WIDTH x HEIGHT = " + std::to_string(h_.width) + " x " +
                               std::to_string(h_.height));
    if (h_.points == 0) throw Error(name_ + ": PCD file holds no points (POINTS 0)");
    h_.data_bytes = std::uint64_t(h_.point_step) * h_.points;  // both < 2^32: fits
  }

  std::string_view bytes_;
  const std::string& name_;
  PcdHeader h_;
  std::size_t line_ = 0;
  bool seen_fields_ = false;
  std::set<std::string> seen_;
};

// LZF (liblzf's format, as PCL writes it) into exactly out.size() bytes; false
// when the stream is corrupt or does not fill the output exactly.
bool lzfDecompress(std::string_view in, std::vector<std::uint8_t>& out) {
  std::size_t ip = 0, op = 0;
  const auto* src = reinterpret_cast<const std::uint8_t*>(in.data());
  while (ip < in.size()) {
    std::size_t ctrl = src[ip++];
    if (ctrl < 32) {  // a literal run of ctrl + 1 bytes
      ++ctrl;
      if (op + ctrl > out.size() || ip + ctrl > in.size()) return false;
      std::memcpy(out.data() + op, src + ip, ctrl);
      op += ctrl;
      ip += ctrl;
    } else {  // a back reference
      std::size_t len = ctrl >> 5;
      if (ip >= in.size()) return false;
      if (len == 7) {
        len += src[ip++];
        if (ip >= in.size()) return false;
      }
      const std::size_t back = ((ctrl & 0x1f) << 8) + src[ip++] + 1;
      len += 2;
      if (back > op || op + len > out.size()) return false;
      for (std::size_t k = 0; k < len; ++k, ++op) out[op] = out[op - back];  // may overlap
    }
  }
  return op == out.size();
}

std::uint8_t pclType(const PcdField& f) {
  using T = pcl::PCLPointField;
  switch (f.type) {
    case 'F':
      return f.size == 4 ? T::FLOAT32 : T::FLOAT64;
    case 'I':
      return f.size == 1 ? T::INT8 : f.size == 2 ? T::INT16 : f.size == 4 ? T::INT32 : T::INT64;
    default:
      return f.size == 1 ? T::UINT8 : f.size == 2 ? T::UINT16 : f.size == 4 ? T::UINT32 : T::UINT64;
  }
}

template <typename T>
bool parseNumber(std::string_view t, unsigned char* out) {
  if (!t.empty() && t[0] == '+') t.remove_prefix(1);
  T v{};
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  if (r.ptr != t.data() + t.size() || t.empty()) return false;
  if (r.ec != std::errc()) {
    if constexpr (!std::is_floating_point_v<T>) return false;
    // from_chars refuses tiny values too: keep them (as 0 or subnormal), refuse the huge.
    double d = 0;
    const auto r2 = std::from_chars(t.data(), t.data() + t.size(), d);
    if (r2.ec != std::errc() || std::abs(d) > double(std::numeric_limits<T>::max())) return false;
    v = T(d);
  }
  std::memcpy(out, &v, sizeof v);
  return true;
}

// One ascii value into out; rgb / rgba stored as F 4 may be written as the
// packed integer (PCL writes them so).
bool parseAsciiValue(const PcdField& f, std::string_view t, unsigned char* out) {
  switch (f.type) {
    case 'F':
      if (f.size == 4 && (f.name == "rgb" || f.name == "rgba") &&
          t.find_first_not_of("0123456789") == std::string_view::npos)
        return parseNumber<std::uint32_t>(t, out);
      return f.size == 4 ? parseNumber<float>(t, out) : parseNumber<double>(t, out);
    case 'I':
      return f.size == 1   ? parseNumber<std::int8_t>(t, out)
             : f.size == 2 ? parseNumber<std::int16_t>(t, out)
             : f.size == 4 ? parseNumber<std::int32_t>(t, out)
                           : parseNumber<std::int64_t>(t, out);
    default:
      return f.size == 1   ? parseNumber<std::uint8_t>(t, out)
             : f.size == 2 ? parseNumber<std::uint16_t>(t, out)
             : f.size == 4 ? parseNumber<std::uint32_t>(t, out)
                           : parseNumber<std::uint64_t>(t, out);
  }
}

void readAscii(std::string_view body, const PcdHeader& h, std::size_t header_lines, const std::string& name,
               std::vector<std::uint8_t>& data) {
  std::uint64_t values = 0;
  for (const PcdField& f : h.fields) values += f.count;
  // Each value takes a character and a separator: no more points than that fits.
  if (values > body.size() || std::uint64_t(h.points) > (body.size() + 1) / (2 * values))
    throw Error(name + ": PCD file is truncated (POINTS " + std::to_string(h.points) + " of " + std::to_string(values) +
                " values each cannot fit in " + std::to_string(body.size()) + " bytes of ascii data)");
  data.assign(h.data_bytes, 0);
  std::size_t pos = 0, line = header_lines, point = 0;
  while (pos < body.size()) {
    ++line;
    const std::size_t end = std::min(body.find('\n', pos), body.size());
    const auto words = splitWords(body.substr(pos, end - pos));
    pos = end + 1;
    if (words.empty()) continue;
    const std::string where = name + ": PCD data line " + std::to_string(line);
    if (point == h.points) throw Error(where + ": more points than POINTS " + std::to_string(h.points));
    if (words.size() != values)
      throw Error(where + ": " + std::to_string(words.size()) + " values, expected " + std::to_string(values) +
                  " (one per FIELDS x COUNT)");
    std::size_t w = 0;
    unsigned char* p = data.data() + std::size_t(point) * h.point_step;
    for (const PcdField& f : h.fields)
      for (std::uint32_t c = 0; c < f.count; ++c, ++w)
        if (f.name != "_" && !parseAsciiValue(f, words[w], p + f.offset + std::size_t(c) * f.size))
          throw Error(where + ": field '" + f.name + "': " + quoted(words[w]) + " is not a " + std::string(1, f.type) +
                      " " + std::to_string(f.size) + " value");
    ++point;
  }
  if (point != h.points)
    throw Error(name + ": PCD file is truncated (" + std::to_string(point) + " points of ascii data, POINTS " +
                std::to_string(h.points) + ")");
}

void readCompressed(std::string_view body, const PcdHeader& h, const std::string& name,
                    std::vector<std::uint8_t>& data) {
  if (body.size() < 8) throw Error(name + ": PCD file is truncated (no compressed data)");
  std::uint32_t sizes[2];
  std::memcpy(sizes, body.data(), 8);
  const std::uint32_t compressed = sizes[0], uncompressed = sizes[1];
  if (compressed > body.size() - 8)
    throw Error(name + ": PCD file is truncated (binary_compressed: compressed size " + std::to_string(compressed) +
                " but " + std::to_string(body.size() - 8) + " bytes follow)");
  if (uncompressed != h.data_bytes)
    throw Error(name + ": PCD binary_compressed uncompressed size " + std::to_string(uncompressed) +
                " does not match the header (POINTS x point size = " + std::to_string(h.data_bytes) + ")");
  // LZF expands at most 88 times (3 bytes for 264): refuse before allocating.
  if (compressed == 0 || h.data_bytes / 88 > compressed)
    throw Error(name + ": PCD binary_compressed data is corrupt (" + std::to_string(compressed) +
                " compressed bytes cannot hold " + std::to_string(h.data_bytes) + ")");
  std::vector<std::uint8_t> soa(h.data_bytes);
  if (!lzfDecompress(body.substr(8, compressed), soa))
    throw Error(name + ": PCD binary_compressed data is corrupt (LZF stream does not decode to " +
                std::to_string(h.data_bytes) + " bytes)");
  // Stored field by field (all x, then all y, ...): interleave into points.
  data.resize(h.data_bytes);
  std::size_t from = 0;
  for (const PcdField& f : h.fields) {
    const std::size_t b = std::size_t(f.bytes());
    for (std::size_t i = 0; i < h.points; ++i, from += b)
      std::memcpy(data.data() + i * h.point_step + f.offset, soa.data() + from, b);
  }
}

// PCL prints its own diagnostics (fields a point type has and the file has
// not); we report one clear error instead.
class QuietPcl {
 public:
  QuietPcl() : saved_(pcl::console::getVerbosityLevel()) { pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS); }
  ~QuietPcl() { pcl::console::setVerbosityLevel(saved_); }

 private:
  pcl::console::VERBOSITY_LEVEL saved_;
};

const pcl::PCLPointField* findField(const pcl::PCLPointCloud2& blob, const std::string& name) {
  for (const auto& f : blob.fields)
    if (f.name == name) return &f;
  return nullptr;
}

// PCL copies only the fields a point type has, of the exact type, and leaves
// the rest at the type's defaults; name what is missing or unusable so nobody
// mistakes black or NaN for data.
void requireFields(const pcl::PCLPointCloud2& blob, const std::string& path) {
  using T = pcl::PCLPointField;
  for (const char* name : {"x", "y", "z"}) {
    const T* f = findField(blob, name);
    if (!f) throw Error(path + ": PCD file has no '" + std::string(name) + "' field");
    if (f->datatype != T::FLOAT32 || f->count != 1)
      throw Error(path + ": PCD field '" + name + "' must be F 4 with COUNT 1 (float32)");
  }
  for (const char* name : {"rgb", "rgba"})
    if (const T* f = findField(blob, name))
      if (!(f->datatype == T::UINT32 || (f->datatype == T::FLOAT32 && std::string(name) == "rgb")) || f->count != 1)
        throw Error(path + ": PCD field '" + name + "' must be U 4 " + (std::string(name) == "rgb" ? "or F 4 " : "") +
                    "with COUNT 1 (packed colour)");
  if (const T* f = findField(blob, "label"))
    if (f->datatype != T::UINT32 || f->count != 1) throw Error(path + ": PCD field 'label' must be U 4 with COUNT 1");
}

}  // namespace

PcdContents parsePcd(std::string_view bytes, const std::string& path) {
  if (bytes.empty()) throw Error(path + ": PCD file is empty");
  const PcdHeader h = HeaderParser(bytes, path).parse();
  const std::string_view body = bytes.substr(h.data_idx);

  pcl::PCLPointCloud2 blob;
  blob.width = h.width;
  blob.height = h.height;
  blob.point_step = h.point_step;
  for (const PcdField& f : h.fields) {
    pcl::PCLPointField p;
    p.name = f.name;
    p.offset = f.offset;
    p.datatype = pclType(f);
    p.count = f.count;
    blob.fields.push_back(p);
  }
  requireFields(blob, path);  // before reading data: the cheap refusals first
  switch (h.data) {
    case PcdData::Ascii:
      readAscii(body, h, std::size_t(std::count(bytes.begin(), bytes.begin() + h.data_idx, '\n')), path, blob.data);
      break;
    case PcdData::Binary:
      if (body.size() < h.data_bytes)
        throw Error(path + ": PCD file is truncated (" + std::to_string(bytes.size()) + " bytes, expected at least " +
                    std::to_string(h.data_idx + h.data_bytes) + " for POINTS " + std::to_string(h.points) + " of " +
                    std::to_string(h.point_step) + " bytes)");
      blob.data.assign(body.begin(), body.begin() + h.data_bytes);
      break;
    case PcdData::Compressed:
      readCompressed(body, h, path, blob.data);
      break;
  }
  blob.row_step = h.point_step * h.width;  // data_bytes fits in the file, so this in 32 bits
  blob.is_dense = true;
  {
    const std::uint32_t ox = findField(blob, "x")->offset, oy = findField(blob, "y")->offset,
                        oz = findField(blob, "z")->offset;
    for (std::size_t i = 0; i < h.points && blob.is_dense; ++i) {
      float v[3];
      std::memcpy(&v[0], &blob.data[i * h.point_step + ox], 4);
      std::memcpy(&v[1], &blob.data[i * h.point_step + oy], 4);
      std::memcpy(&v[2], &blob.data[i * h.point_step + oz], 4);
      blob.is_dense = std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
    }
  }

  const QuietPcl quiet;
  PcdContents out;
  for (const auto& f : blob.fields) out.fields.push_back(f.name);
  out.cloud = std::make_shared<Cloud>();
  pcl::fromPCLPointCloud2(blob, *out.cloud);
  out.cloud->sensor_origin_ = h.origin;
  out.cloud->sensor_orientation_ = h.orientation;
  if (!findField(blob, "rgb") && !findField(blob, "rgba"))
    for (auto& p : *out.cloud) p.r = p.g = p.b = 0, p.a = 255;
  if (findField(blob, "label")) {
    pcl::PointCloud<pcl::Label> labels;
    pcl::fromPCLPointCloud2(blob, labels);
    out.labels.reserve(labels.size());
    for (const auto& l : labels) out.labels.push_back(l.label);
  }
  return out;
}

PcdContents readPcd(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw Error(path + ": no such PCD file");
  const auto size = fs::file_size(path, ec);
  if (ec || size == 0) throw Error(path + ": PCD file is empty");
  std::ifstream in(path, std::ios::binary);
  std::string bytes(size, '\0');
  if (!in || !in.read(bytes.data(), std::streamsize(size))) throw Error(path + ": cannot read the PCD file");
  return parsePcd(bytes, path);
}

PcdContents readOrganizedPcd(const std::string& path, const std::optional<PinholeIntrinsics>& organise) {
  PcdContents c = readPcd(path);
  if (!c.cloud->isOrganized() && organise) {
    OrganisedCloud o = organiseCloud(*c.cloud, *organise, path);
    if (!c.labels.empty()) {
      std::vector<std::uint32_t> labels(o.source_index.size(), 0);
      for (std::size_t j = 0; j < labels.size(); ++j)
        if (o.source_index[j] >= 0) labels[j] = c.labels[std::size_t(o.source_index[j])];
      c.labels = std::move(labels);
    }
    c.cloud = o.cloud;
    c.organised = o.stats;
  }
  if (!c.cloud->isOrganized())
    throw Error(path + ": the cloud is unorganised (" + std::to_string(c.cloud->width) + "x" +
                std::to_string(c.cloud->height) + ", " + std::to_string(c.cloud->size()) +
                " points) and has no pixel grid; if it lists the points of a pinhole camera frame, re-project it "
                "with --organise kinect (Kinect v1: 525,525,319.5,239.5,640,480) or --organise fx,fy,cx,cy,W,H");
  requireOrganized(*c.cloud, path);
  return c;
}

void writePcd(const std::string& path, const Cloud& cloud) {
  writeViaTemporary(path, [&](const std::string& tmp) {
    pcl::PCDWriter writer;
    return writer.writeBinaryCompressed(tmp, cloud) >= 0;
  });
}

}  // namespace vsgrasp
