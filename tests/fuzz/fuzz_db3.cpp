// rosbag2 SQLite bags (drivers/rosbag2 SqliteBag): one input is a .db3 file,
// opened from memory (sqlite3_deserialize), its topics and messages listed and
// every message read; messages of the types we decode go through their CDR
// decoder, and stored definitions through checkDefinition. SQLite itself is
// Debian's (not instrumented); what it returns from a hostile file is not
// trusted unchecked.
#include <string>

#include "fuzz_util.h"
#include "vsgrasp/rosbag2/ros2_messages.h"
#include "vsgrasp/rosbag2/rosbag2_storage.h"

namespace {

void decode(const std::string& type, const std::vector<std::uint8_t>& bytes) {
  namespace ros2 = vsgrasp::ros2;
  const std::uint8_t* p = bytes.data();
  const std::size_t n = bytes.size();
  if (type == ros2::kPointCloud2) (void)ros2::decodePointCloud2(p, n, "fuzz");
  if (type == ros2::kImage) (void)ros2::decodeImage(p, n, "fuzz");
  if (type == ros2::kCameraInfo) (void)ros2::decodeCameraInfo(p, n, "fuzz");
  if (type == ros2::kCompressedImage) (void)ros2::decodeCompressedImage(p, n, "fuzz");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::vector<std::uint8_t> bytes(data, data + size);
  vsgrasp::fuzz::expectOnlyVsgraspErrors([&] {
    vsgrasp::rosbag2::SqliteBag bag(bytes, "fuzz.db3");
    for (const auto& entry : bag.topics()) {
      const vsgrasp::rosbag2::TopicInfo& topic = entry.second;  // (lambdas cannot capture a structured binding)
      vsgrasp::fuzz::expectOnlyVsgraspErrors(
          [&] { vsgrasp::ros2::checkDefinition(topic.type, topic.definition_encoding, topic.definition, "fuzz.db3"); });
    }
    const std::vector<vsgrasp::rosbag2::SqliteMessageRef> messages = bag.messages();
    // A bag's messages are bounded by its bytes; the cap only keeps one input under 1 s.
    for (std::size_t i = 0; i < messages.size() && i < 256; ++i) {
      vsgrasp::fuzz::expectOnlyVsgraspErrors([&] {
        (void)bag.readPrefix(messages[i].id, 16);
        const std::vector<std::uint8_t>& message = bag.read(messages[i].id);
        const std::string& type = bag.topics().at(messages[i].topic_id).type;
        if (vsgrasp::ros2::isDecodedType(type)) decode(type, message);
      });
    }
  });
  return 0;
}
