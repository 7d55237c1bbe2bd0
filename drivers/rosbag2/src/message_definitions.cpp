// The ros2msg definitions of the types we decode, as rosbag2 stores them, and
// the check of a stored definition against the layout our decoder reads. Our
// own texts are the one source of that layout: checkDefinition compares a
// stored definition with the parse of messageDefinition(type).
#include <algorithm>
#include <cctype>
#include <map>
#include <optional>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/rosbag2/ros2_messages.h"

namespace vsgrasp::ros2 {
namespace {

// The .msg files of ROS 2 Jazzy (common_interfaces, rcl_interfaces), comments shortened.
const char* const kTimeMsg =
    "# ROS Time: https://design.ros2.org/articles/clock_and_time.html\n"
    "\n"
    "# The seconds component, valid over all int32 values.\n"
    "int32 sec\n"
    "\n"
    "# The nanoseconds component, valid in the range [0, 1e9), to be added to the seconds component.\n"
    "uint32 nanosec\n";

const char* const kHeaderMsg =
    "# Standard metadata for higher-level stamped data types.\n"
    "\n"
    "# Two-integer timestamp that is expressed as seconds and nanoseconds.\n"
    "builtin_interfaces/Time stamp\n"
    "\n"
    "# Transform frame with which this data is associated.\n"
    "string frame_id\n";

const char* const kPointFieldMsg =
    "# This message holds the description of one point entry in the\n"
    "# PointCloud2 message format.\n"
    "uint8 INT8    = 1\n"
    "uint8 UINT8   = 2\n"
    "uint8 INT16   = 3\n"
    "uint8 UINT16  = 4\n"
    "uint8 INT32   = 5\n"
    "uint8 UINT32  = 6\n"
    "uint8 FLOAT32 = 7\n"
    "uint8 FLOAT64 = 8\n"
    "\n"
    "# Common PointField names are x, y, z, intensity, rgb, rgba\n"
    "string name      # Name of field\n"
    "uint32 offset    # Offset from start of point struct\n"
    "uint8  datatype  # Datatype enumeration, see above\n"
    "uint32 count     # How many elements in the field\n";

const char* const kPointCloud2Msg =
    "# This message holds a collection of N-dimensional points, which may\n"
    "# contain additional information such as normals, intensity, etc. The\n"
    "# point data is stored as a binary blob, its layout described by the\n"
    "# contents of the \"fields\" array.\n"
    "\n"
    "# Time of sensor data acquisition, and the coordinate frame ID (for 3d points).\n"
    "std_msgs/Header header\n"
    "\n"
    "# 2D structure of the point cloud. If the cloud is unordered, height is\n"
    "# 1 and width is the length of the point cloud.\n"
    "uint32 height\n"
    "uint32 width\n"
    "\n"
    "# Describes the channels and their layout in the binary data blob.\n"
    "PointField[] fields\n"
    "\n"
    "bool    is_bigendian # Is this data bigendian?\n"
    "uint32  point_step   # Length of a point in bytes\n"
    "uint32  row_step     # Length of a row in bytes\n"
    "uint8[] data         # Actual point data, size is (row_step*height)\n"
    "\n"
    "bool is_dense        # True if there are no invalid points\n";

const char* const kImageMsg =
    "# This message contains an uncompressed image\n"
    "# (0, 0) is at top-left corner of image\n"
    "\n"
    "std_msgs/Header header # Header timestamp should be acquisition time of image\n"
    "\n"
    "uint32 height                # image height, that is, number of rows\n"
    "uint32 width                 # image width, that is, number of columns\n"
    "\n"
    "# The legal values for encoding are in file include/sensor_msgs/image_encodings.hpp\n"
    "string encoding       # Encoding of pixels -- channel meaning, ordering, size\n"
    "\n"
    "uint8 is_bigendian    # is this data bigendian?\n"
    "uint32 step           # Full row length in bytes\n"
    "uint8[] data          # actual matrix data, size is (step * rows)\n";

const char* const kRegionOfInterestMsg =
    "# This message is used to specify a region of interest within an image.\n"
    "\n"
    "uint32 x_offset  # Leftmost pixel of the ROI\n"
    "uint32 y_offset  # Topmost pixel of the ROI\n"
    "uint32 height    # Height of ROI\n"
    "uint32 width     # Width of ROI\n"
    "\n"
    "# True if a distinct rectified ROI should be calculated from the \"raw\"\n"
    "# ROI in this message.\n"
    "bool do_rectify\n";

const char* const kCameraInfoMsg =
    "# This message defines meta information for a camera. It should be in a\n"
    "# camera namespace on topic \"camera_info\" and accompanied by up to five\n"
    "# image topics. See http://www.ros.org/wiki/image_pipeline/CameraInfo.\n"
    "\n"
    "# Time of image acquisition, camera coordinate frame ID\n"
    "std_msgs/Header header # Header timestamp should be acquisition time of image\n"
    "\n"
    "# The image dimensions with which the camera was calibrated.\n"
    "uint32 height\n"
    "uint32 width\n"
    "\n"
    "# The distortion model used. Supported models are listed in\n"
    "# sensor_msgs/distortion_models.hpp.\n"
    "string distortion_model\n"
    "\n"
    "# The distortion parameters, size depending on the distortion model.\n"
    "float64[] d\n"
    "\n"
    "# Intrinsic camera matrix for the raw (distorted) images.\n"
    "float64[9]  k # 3x3 row-major matrix\n"
    "\n"
    "# Rectification matrix (stereo cameras only)\n"
    "float64[9]  r # 3x3 row-major matrix\n"
    "\n"
    "# Projection/camera matrix\n"
    "float64[12] p # 3x4 row-major matrix\n"
    "\n"
    "# Binning: (width / binning_x) x (height / binning_y); 0 means 1.\n"
    "uint32 binning_x\n"
    "uint32 binning_y\n"
    "\n"
    "# Region of interest (subwindow of full camera resolution), given in\n"
    "#  full resolution (unbinned) image coordinates.\n"
    "RegionOfInterest roi\n";

const char* const kCompressedImageMsg =
    "# This message contains a compressed image.\n"
    "\n"
    "std_msgs/Header header # Header timestamp should be acquisition time of image\n"
    "\n"
    "string format                # Specifies the format of the data\n"
    "                             # (compressed_image_transport: ORIG_PIXFMT; CODEC compressed [COMPRESSED_PIXFMT])\n"
    "\n"
    "uint8[] data                 # Compressed image buffer\n";

struct MsgFile {
  const char* name;  // as rosbag2 writes it after "MSG: "
  const char* text;
  std::vector<const char*> dependencies;  // sorted, as rosbag2 visits them
};

const std::map<std::string, MsgFile>& msgFiles() {
  static const std::map<std::string, MsgFile> files = {
      {"builtin_interfaces/Time", {"builtin_interfaces/Time", kTimeMsg, {}}},
      {"std_msgs/Header", {"std_msgs/Header", kHeaderMsg, {"builtin_interfaces/Time"}}},
      {"sensor_msgs/PointField", {"sensor_msgs/PointField", kPointFieldMsg, {}}},
      {"sensor_msgs/RegionOfInterest", {"sensor_msgs/RegionOfInterest", kRegionOfInterestMsg, {}}},
      {"sensor_msgs/PointCloud2",
       {"sensor_msgs/PointCloud2", kPointCloud2Msg, {"sensor_msgs/PointField", "std_msgs/Header"}}},
      {"sensor_msgs/Image", {"sensor_msgs/Image", kImageMsg, {"std_msgs/Header"}}},
      {"sensor_msgs/CameraInfo",
       {"sensor_msgs/CameraInfo", kCameraInfoMsg, {"sensor_msgs/RegionOfInterest", "std_msgs/Header"}}},
      {"sensor_msgs/CompressedImage", {"sensor_msgs/CompressedImage", kCompressedImageMsg, {"std_msgs/Header"}}},
  };
  return files;
}

// "pkg/msg/Name" and "pkg/Name" alike: "pkg/Name".
std::string normalizedTypeName(const std::string& type) {
  const std::size_t first = type.find('/');
  const std::size_t last = type.rfind('/');
  if (first == std::string::npos || first == last) return type;
  return type.substr(0, first) + type.substr(last);
}

// rosbag2's LocalMessageDefinitionSource: the text, then each dependency not yet written, depth first.
void appendDefinition(const std::string& name, std::vector<std::string>& written, std::string& out) {
  const MsgFile& file = msgFiles().at(name);
  out += file.text;
  for (const char* dep : file.dependencies) {
    if (std::find(written.begin(), written.end(), dep) != written.end()) continue;
    written.push_back(dep);
    out += "\n" + std::string(80, '=') + "\nMSG: " + dep + "\n";
    appendDefinition(dep, written, out);
  }
}

// ---- Parsing a stored definition ----

const char* const kPrimitives[] = {"bool",   "byte",  "char",   "float32", "float64", "int8",   "uint8",  "int16",
                                   "uint16", "int32", "uint32", "int64",   "uint64",  "string", "wstring"};

bool isPrimitive(const std::string& t) {
  for (const char* p : kPrimitives)
    if (t == p) return true;
  return false;
}

struct FieldSpec {
  enum Kind { kSingle, kSequence, kFixedArray };
  std::string type;  // a primitive, or "pkg/Name" once resolved
  Kind kind = kSingle;
  std::size_t array_size = 0;
  std::string name;

  std::string describe() const {
    std::string t = type;
    if (kind == kSequence) t += "[]";
    if (kind == kFixedArray) t += "[" + std::to_string(array_size) + "]";
    return "`" + t + " " + name + "`";
  }
};

struct MsgSpec {
  std::string name;  // "pkg/Name"
  std::vector<FieldSpec> fields;
};

// Sections in order: the main type first, then each "MSG:" dependency.
using Definition = std::vector<MsgSpec>;

std::string trimmed(const std::string& s) {
  const std::size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") + 1 - b);
}

bool isNameChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

bool isSeparator(const std::string& line) {
  return line.size() >= 3 && line.find_first_not_of('=') == std::string::npos;
}

class DefinitionParser {
 public:
  DefinitionParser(const std::string& type, const std::string& error_prefix) : prefix_(error_prefix) {
    def_.push_back({normalizedTypeName(type), {}});
  }

  Definition parse(const std::string& text) {
    std::size_t start = 0;
    while (start <= text.size()) {
      std::size_t end = text.find('\n', start);
      if (end == std::string::npos) end = text.size();
      ++line_number_;
      parseLine(trimmed(text.substr(start, end - start)));
      start = end + 1;
    }
    if (expect_section_name_) fail("a line of '=' is not followed by \"MSG: pkg/Name\"");
    resolveTypes();
    return std::move(def_);
  }

 private:
  [[noreturn]] void fail(const std::string& why) const {
    throw Error(prefix_ + "line " + std::to_string(line_number_) + " of the definition: " + why);
  }

  void parseLine(const std::string& line) {
    if (expect_section_name_) {
      if (line.empty()) return;
      startSection(line);
      return;
    }
    if (isSeparator(line)) {
      expect_section_name_ = true;
      return;
    }
    // "---" splits a service's request from its response: both are fields of the section.
    if (line == "---") return;
    const std::string code = trimmed(line.substr(0, line.find('#')));
    if (!code.empty()) parseField(code);
  }

  void startSection(const std::string& line) {
    expect_section_name_ = false;
    const std::string kind = line.substr(0, 5);
    if (kind == "IDL: ") fail("an IDL section in a ros2msg definition");
    if (kind != "MSG: " && kind != "SRV: ")
      fail("expected \"MSG: pkg/Name\" after a line of '=', not \"" + line + "\"");
    const std::string name = normalizedTypeName(trimmed(line.substr(5)));
    if (name.find('/') == std::string::npos) fail("section type \"" + name + "\" has no package");
    // A service's text begins with its own section: it names the main type.
    if (def_.size() == 1 && !main_has_text_) {
      def_[0].name = name;
    } else {
      def_.push_back({name, {}});
    }
  }

  void parseField(const std::string& code) {
    main_has_text_ = true;
    const std::size_t type_end = code.find_first_of(" \t");
    if (type_end == std::string::npos) fail("\"" + code + "\" has a type and no name");
    const std::string rest = trimmed(code.substr(type_end));
    std::size_t name_end = 0;
    while (name_end < rest.size() && isNameChar(rest[name_end])) ++name_end;
    if (name_end == 0) fail("\"" + code + "\": the field name is missing");
    const std::size_t after = rest.find_first_not_of(" \t", name_end);
    if (after != std::string::npos && rest[after] == '=') return;  // a constant: no bytes on the wire
    if (name_end < rest.size() && rest[name_end] != ' ' && rest[name_end] != '\t')
      fail("\"" + code + "\": the field name is not a name");
    FieldSpec f = parseType(code.substr(0, type_end));
    f.name = rest.substr(0, name_end);
    def_.back().fields.push_back(std::move(f));  // any default value after the name is ignored
  }

  FieldSpec parseType(const std::string& token) {
    FieldSpec f;
    std::string base = token;
    const std::size_t bracket = token.find('[');
    if (bracket != std::string::npos) {
      base = token.substr(0, bracket);
      const std::string bound = token.substr(bracket);
      if (bound.size() < 2 || bound.back() != ']') fail("\"" + token + "\": bad array bound");
      std::string inside = bound.substr(1, bound.size() - 2);
      if (inside.empty() || inside.rfind("<=", 0) == 0) {
        f.kind = FieldSpec::kSequence;  // bounded sequences are laid out as unbounded ones
        if (!inside.empty()) inside = inside.substr(2);
        if (!inside.empty() && !allDigits(inside)) fail("\"" + token + "\": bad array bound");
      } else {
        if (!allDigits(inside) || inside.size() > 9) fail("\"" + token + "\": bad array size");
        f.kind = FieldSpec::kFixedArray;
        f.array_size = std::stoul(inside);
      }
    }
    const std::size_t bounded = base.find("<=");  // string<=N is laid out as string
    if (bounded != std::string::npos) {
      if (!allDigits(base.substr(bounded + 2))) fail("\"" + token + "\": bad string bound");
      base = base.substr(0, bounded);
      if (base != "string" && base != "wstring") fail("\"" + token + "\": only strings have a bound");
    }
    if (base.empty() || !std::all_of(base.begin(), base.end(), [](char c) { return isNameChar(c) || c == '/'; }))
      fail("\"" + token + "\": bad type name");
    f.type = base;
    return f;
  }

  static bool allDigits(const std::string& s) {
    return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
  }

  // Unqualified names mean the section's own package ("PointField" in a
  // sensor_msgs type), or std_msgs/Header for "Header" as in ROS 1 files.
  void resolveTypes() {
    for (MsgSpec& msg : def_) {
      const std::string package = msg.name.substr(0, msg.name.find('/'));
      for (FieldSpec& f : msg.fields) {
        if (isPrimitive(f.type)) continue;
        if (f.type.find('/') != std::string::npos) {
          f.type = normalizedTypeName(f.type);
        } else if (f.type == "Header" && !hasSection(package + "/Header")) {
          f.type = "std_msgs/Header";
        } else {
          f.type = package + "/" + f.type;
        }
      }
    }
  }

  bool hasSection(const std::string& name) const {
    return std::any_of(def_.begin(), def_.end(), [&](const MsgSpec& m) { return m.name == name; });
  }

  std::string prefix_;
  Definition def_;
  int line_number_ = 0;
  bool expect_section_name_ = false, main_has_text_ = false;
};

const MsgSpec* findSection(const Definition& def, const std::string& name) {
  for (const MsgSpec& m : def)
    if (m.name == name) return &m;
  return nullptr;
}

// Compares the stored `name` with ours, field by field, nested types included.
class LayoutComparer {
 public:
  LayoutComparer(const Definition& stored, const Definition& ours, std::string prefix)
      : stored_(stored), ours_(ours), prefix_(std::move(prefix)) {}

  void compare(const std::string& name, const std::string& path) {
    const MsgSpec* ours = findSection(ours_, name);
    const MsgSpec* stored = findSection(stored_, name);
    if (!stored)
      throw Error(prefix_ + "the definition has no section \"MSG: " + name + "\"" +
                  (path.empty() ? "" : " (the type of " + path + ")"));
    const std::size_t n = std::max(ours->fields.size(), stored->fields.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (i >= stored->fields.size())
        throw Error(prefix_ + "field " + path + ours->fields[i].name + " (" + ours->fields[i].describe() + " of " +
                    name + ") is missing from the stored definition");
      if (i >= ours->fields.size())
        throw Error(prefix_ + "the stored definition has an extra field " + stored->fields[i].describe() + " in " +
                    name + ", which the decoder does not read");
      compareField(stored->fields[i], ours->fields[i], name, path);
    }
  }

 private:
  void compareField(const FieldSpec& stored, const FieldSpec& ours, const std::string& msg, const std::string& path) {
    const bool same = stored.name == ours.name && stored.type == ours.type && stored.kind == ours.kind &&
                      stored.array_size == ours.array_size;
    if (!same)
      throw Error(prefix_ + "field " + path + ours.name + " of " + msg + " is " + stored.describe() +
                  " in the stored definition; the decoder reads " + ours.describe());
    if (!isPrimitive(ours.type)) compare(ours.type, path + ours.name + ".");
  }

  const Definition& stored_;
  const Definition& ours_;
  std::string prefix_;
};

// The parse of our own definition of each decoded type, made once.
const Definition& ourLayout(const std::string& type) {
  static const std::map<std::string, Definition> layouts = [] {
    std::map<std::string, Definition> m;
    for (const char* t : {kPointCloud2, kImage, kCameraInfo, kCompressedImage})
      m[t] = DefinitionParser(t, std::string(t) + ": ").parse(messageDefinition(t));
    return m;
  }();
  return layouts.at(type);
}

// The decoded type `type` names ("sensor_msgs/PointCloud2" too), if any.
std::optional<std::string> decodedTypeName(const std::string& type) {
  const std::string name = normalizedTypeName(type);
  for (const char* t : {kPointCloud2, kImage, kCameraInfo, kCompressedImage})
    if (name == normalizedTypeName(t)) return std::string(t);
  return std::nullopt;
}

}  // namespace

std::string messageDefinition(const std::string& type) {
  const std::optional<std::string> decoded = decodedTypeName(type);
  if (!decoded) throw Error(type + ": no message definition (vsgrasp writes only the types it decodes)");
  std::vector<std::string> written;
  std::string out;
  appendDefinition(normalizedTypeName(*decoded), written, out);
  return out;
}

bool isDecodedType(const std::string& type) { return decodedTypeName(type).has_value(); }

bool checkDefinition(const std::string& type, const std::string& encoding, const std::string& definition,
                     const std::string& what) {
  if (definition.empty()) return false;
  const std::string prefix = what + ": " + type + ": ";
  if (encoding != "ros2msg")
    throw Error(prefix + "message definition encoding \"" + encoding + "\" is not supported (only ros2msg)");
  const Definition stored = DefinitionParser(type, prefix).parse(definition);
  const std::optional<std::string> decoded = decodedTypeName(type);
  if (!decoded)
    throw Error(prefix + "not a type vsgrasp decodes (it decodes " + kPointCloud2 + ", " + kImage + ", " + kCameraInfo +
                " and " + kCompressedImage + ")");
  if (stored[0].name != normalizedTypeName(type))
    throw Error(prefix + "the definition is of " + stored[0].name + ", not of " + normalizedTypeName(type));
  LayoutComparer(stored, ourLayout(*decoded), prefix).compare(stored[0].name, "");
  return true;
}

}  // namespace vsgrasp::ros2
