// MCAP container (drivers/rosbag2 McapReader): the file opened from memory,
// every message read (through the chunk and message indexes when the summary
// has them, else through the scan), every record streamed, attachments and
// metadata read. A corrupt length, offset, CRC or compressed chunk must come
// out as vsgrasp::Error, never as a crash, a read outside the input or an
// allocation the input could not fill.
#include "fuzz_util.h"
#include "vsgrasp/rosbag2/mcap.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  vsgrasp::fuzz::expectOnlyVsgraspErrors([&] {
    // Chunks up to 64 MiB (not 2 GiB): a few bytes of valid zstd RLE blocks can
    // rightly expand that far, and libFuzzer counts a 2 GiB allocation as a crash.
    vsgrasp::mcap::McapReadOptions options;
    options.max_chunk_bytes = std::uint64_t(64) << 20;
    vsgrasp::mcap::McapReader reader(vsgrasp::mcap::Bytes(data, data + size), "fuzz.mcap", options);
    // The messages are bounded by the input's bytes; the cap only keeps one input under 1 s.
    std::size_t n = 0;
    for (const vsgrasp::mcap::MessageRef& ref : reader.messages()) {
      if (++n > 256) break;
      (void)reader.read(ref);
    }
    reader.forEachRecord([](const vsgrasp::mcap::Record&) {});
    (void)reader.attachments();
    (void)reader.metadata();
  });
  return 0;
}
