// Our own CDR (XCDR1, plain CDR) for the four sensor_msgs types vsgrasp reads:
// primitives aligned to their own size counted from the end of the 4-byte
// encapsulation header, strings as uint32 length (NUL included) + bytes,
// sequences as uint32 count + elements, fixed arrays without a count.
#include "vsgrasp/rosbag2/ros2_messages.h"

#include <cstring>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp::ros2 {
namespace {

constexpr std::size_t kEncapsulationSize = 4;

// Reads one message. Every read checks the bytes left first, so a short or
// lying message throws naming the field instead of reading past the end.
class CdrReader {
 public:
  CdrReader(const std::uint8_t* p, std::size_t n, const char* type, const std::string& what)
      : p_(p), n_(n), type_(type), what_(what) {
    if (n < kEncapsulationSize) fail("the encapsulation header", "needs 4 bytes");
    if (p[0] != 0 || p[1] > 1)
      throw Error(prefix() + "encapsulation " + std::to_string(p[0] * 256 + p[1]) +
                  " is not plain CDR (0 big-endian, 1 little-endian); not supported");
    big_endian_ = p[1] == 0;
    pos_ = kEncapsulationSize;
  }

  // Field names in errors are scope + field ("fields[2]." + "name").
  void setScope(std::string scope) { scope_ = std::move(scope); }

  std::uint8_t u8(const char* field) {
    need(1, 1, field);
    return p_[pos_++];
  }
  bool boolean(const char* field) { return u8(field) != 0; }
  std::uint32_t u32(const char* field) {
    need(4, 4, field);
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= std::uint32_t(p_[pos_ + (big_endian_ ? 3 - i : i)]) << (8 * i);
    pos_ += 4;
    return v;
  }
  std::int32_t i32(const char* field) { return std::int32_t(u32(field)); }
  double f64(const char* field) {
    need(8, 8, field);
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= std::uint64_t(p_[pos_ + (big_endian_ ? 7 - i : i)]) << (8 * i);
    pos_ += 8;
    double d;
    std::memcpy(&d, &v, sizeof d);
    return d;
  }
  std::string str(const char* field) {
    const std::uint32_t len = u32(field);
    need(1, len, field);
    const char* s = reinterpret_cast<const char*>(p_ + pos_);
    pos_ += len;
    // The length counts the terminating NUL; a writer that left it out still reads.
    return std::string(s, len > 0 && s[len - 1] == '\0' ? len - 1 : len);
  }
  // A sequence's element count, refused when even `min_element_size` bytes
  // per element would not fit in what is left (before anything is allocated).
  std::uint32_t count(const char* field, std::size_t min_element_size) {
    const std::uint32_t c = u32(field);
    if (std::uint64_t(c) * min_element_size > n_ - pos_)
      fail(field, std::to_string(c) + " elements of at least " + std::to_string(min_element_size) + " bytes claimed, " +
                      std::to_string(n_ - pos_) + " bytes left");
    return c;
  }
  // A uint8[] sequence: a pointer into the message, not a copy.
  const std::uint8_t* bytes(const char* field, std::size_t& size) {
    size = u32(field);
    need(1, size, field);
    const std::uint8_t* data = p_ + pos_;
    pos_ += size;
    return data;
  }

  [[noreturn]] void fail(const std::string& field, const std::string& detail) const {
    throw Error(prefix() + "it ends inside " + scope_ + field + " (" + detail + ")");
  }

 private:
  std::string prefix() const { return what_ + ": " + type_ + " message of " + std::to_string(n_) + " bytes: "; }
  // Skips the padding before a value of `align` bytes and checks `size` bytes remain.
  void need(std::size_t align, std::size_t size, const char* field) {
    const std::size_t pad = (align - (pos_ - kEncapsulationSize) % align) % align;
    if (pad > n_ - pos_ || size > n_ - pos_ - pad)
      fail(field, "needs " + std::to_string(size) + " bytes at byte " + std::to_string(pos_ + pad) + ", " +
                      std::to_string(n_ - pos_ > pad ? n_ - pos_ - pad : 0) + " left");
    pos_ += pad;
  }

  const std::uint8_t* p_;
  std::size_t n_, pos_ = 0;
  const char* type_;
  const std::string& what_;
  bool big_endian_ = false;
  std::string scope_;
};

// Writes little-endian CDR into `out`, reusing its capacity.
class CdrWriter {
 public:
  CdrWriter(std::vector<std::uint8_t>& out, std::size_t size_hint) : out_(out) {
    out_.clear();
    out_.reserve(size_hint);
    out_.insert(out_.end(), {0x00, 0x01, 0x00, 0x00});
  }
  void u8(std::uint8_t v) { out_.push_back(v); }
  void u32(std::uint32_t v) {
    align(4);
    for (int i = 0; i < 4; ++i) out_.push_back(std::uint8_t(v >> (8 * i)));
  }
  void f64(double d) {
    align(8);
    std::uint64_t v;
    std::memcpy(&v, &d, sizeof v);
    for (int i = 0; i < 8; ++i) out_.push_back(std::uint8_t(v >> (8 * i)));
  }
  void str(const std::string& s) {
    u32(std::uint32_t(s.size() + 1));
    out_.insert(out_.end(), s.begin(), s.end());
    out_.push_back(0);
  }
  void bytes(const std::uint8_t* data, std::size_t size) {
    u32(std::uint32_t(size));
    if (size > 0) out_.insert(out_.end(), data, data + size);  // the one big copy
  }

 private:
  void align(std::size_t a) {
    const std::size_t pad = (a - (out_.size() - kEncapsulationSize) % a) % a;
    out_.insert(out_.end(), pad, 0);
  }
  std::vector<std::uint8_t>& out_;
};

Header readHeader(CdrReader& r) {
  Header h;
  h.stamp.sec = r.i32("header.stamp.sec");
  h.stamp.nanosec = r.u32("header.stamp.nanosec");
  h.frame_id = r.str("header.frame_id");
  return h;
}

void writeHeader(CdrWriter& w, const Header& h) {
  w.u32(std::uint32_t(h.stamp.sec));
  w.u32(h.stamp.nanosec);
  w.str(h.frame_id);
}

// Bytes of the fixed part of a message beyond its strings and data (a hint for reserve()).
constexpr std::size_t kFixedSizeHint = 256;

std::vector<PointField> readPointFields(CdrReader& r) {
  // The smallest PointField: name (4) + offset (4) + datatype (1) + count (4).
  const std::uint32_t n = r.count("fields", 13);
  std::vector<PointField> fields(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    r.setScope("fields[" + std::to_string(i) + "].");
    fields[i].name = r.str("name");
    fields[i].offset = r.u32("offset");
    fields[i].datatype = r.u8("datatype");
    fields[i].count = r.u32("count");
  }
  r.setScope("");
  return fields;
}

template <std::size_t N>
void readDoubles(CdrReader& r, std::array<double, N>& a, const char* field) {
  for (double& v : a) v = r.f64(field);
}

}  // namespace

Header decodeHeader(const std::uint8_t* p, std::size_t n, const std::string& what) {
  CdrReader r(p, n, "std_msgs/msg/Header", what);
  return readHeader(r);
}

PointCloud2 decodePointCloud2(const std::uint8_t* p, std::size_t n, const std::string& what) {
  CdrReader r(p, n, kPointCloud2, what);
  PointCloud2 m;
  m.header = readHeader(r);
  m.height = r.u32("height");
  m.width = r.u32("width");
  m.fields = readPointFields(r);
  m.is_bigendian = r.boolean("is_bigendian");
  m.point_step = r.u32("point_step");
  m.row_step = r.u32("row_step");
  m.data = r.bytes("data", m.data_size);
  m.is_dense = r.boolean("is_dense");
  return m;
}

Image decodeImage(const std::uint8_t* p, std::size_t n, const std::string& what) {
  CdrReader r(p, n, kImage, what);
  Image m;
  m.header = readHeader(r);
  m.height = r.u32("height");
  m.width = r.u32("width");
  m.encoding = r.str("encoding");
  m.is_bigendian = r.u8("is_bigendian");
  m.step = r.u32("step");
  m.data = r.bytes("data", m.data_size);
  return m;
}

CameraInfo decodeCameraInfo(const std::uint8_t* p, std::size_t n, const std::string& what) {
  CdrReader r(p, n, kCameraInfo, what);
  CameraInfo m;
  m.header = readHeader(r);
  m.height = r.u32("height");
  m.width = r.u32("width");
  m.distortion_model = r.str("distortion_model");
  m.d.resize(r.count("d", 8));
  for (double& v : m.d) v = r.f64("d");
  readDoubles(r, m.k, "k");
  readDoubles(r, m.r, "r");
  readDoubles(r, m.p, "p");
  m.binning_x = r.u32("binning_x");
  m.binning_y = r.u32("binning_y");
  m.roi.x_offset = r.u32("roi.x_offset");
  m.roi.y_offset = r.u32("roi.y_offset");
  m.roi.height = r.u32("roi.height");
  m.roi.width = r.u32("roi.width");
  m.roi.do_rectify = r.boolean("roi.do_rectify");
  return m;
}

CompressedImage decodeCompressedImage(const std::uint8_t* p, std::size_t n, const std::string& what) {
  CdrReader r(p, n, kCompressedImage, what);
  CompressedImage m;
  m.header = readHeader(r);
  m.format = r.str("format");
  m.data = r.bytes("data", m.data_size);
  return m;
}

void encode(const PointCloud2& m, std::vector<std::uint8_t>& out) {
  std::size_t hint = kFixedSizeHint + m.header.frame_id.size() + m.data_size;
  for (const PointField& f : m.fields) hint += 16 + f.name.size();
  CdrWriter w(out, hint);
  writeHeader(w, m.header);
  w.u32(m.height);
  w.u32(m.width);
  w.u32(std::uint32_t(m.fields.size()));
  for (const PointField& f : m.fields) {
    w.str(f.name);
    w.u32(f.offset);
    w.u8(f.datatype);
    w.u32(f.count);
  }
  w.u8(m.is_bigendian ? 1 : 0);
  w.u32(m.point_step);
  w.u32(m.row_step);
  w.bytes(m.data, m.data_size);
  w.u8(m.is_dense ? 1 : 0);
}

void encode(const Image& m, std::vector<std::uint8_t>& out) {
  CdrWriter w(out, kFixedSizeHint + m.header.frame_id.size() + m.encoding.size() + m.data_size);
  writeHeader(w, m.header);
  w.u32(m.height);
  w.u32(m.width);
  w.str(m.encoding);
  w.u8(m.is_bigendian);
  w.u32(m.step);
  w.bytes(m.data, m.data_size);
}

void encode(const CameraInfo& m, std::vector<std::uint8_t>& out) {
  CdrWriter w(out, kFixedSizeHint * 2 + m.header.frame_id.size() + m.distortion_model.size() + 8 * m.d.size());
  writeHeader(w, m.header);
  w.u32(m.height);
  w.u32(m.width);
  w.str(m.distortion_model);
  w.u32(std::uint32_t(m.d.size()));
  for (double v : m.d) w.f64(v);
  for (double v : m.k) w.f64(v);
  for (double v : m.r) w.f64(v);
  for (double v : m.p) w.f64(v);
  w.u32(m.binning_x);
  w.u32(m.binning_y);
  w.u32(m.roi.x_offset);
  w.u32(m.roi.y_offset);
  w.u32(m.roi.height);
  w.u32(m.roi.width);
  w.u8(m.roi.do_rectify ? 1 : 0);
}

void encode(const CompressedImage& m, std::vector<std::uint8_t>& out) {
  CdrWriter w(out, kFixedSizeHint + m.header.frame_id.size() + m.format.size() + m.data_size);
  writeHeader(w, m.header);
  w.str(m.format);
  w.bytes(m.data, m.data_size);
}

}  // namespace vsgrasp::ros2
