#pragma once
// Checks a ROS bag's record structure before rosbag_storage reads it
// (BagFrameSource). rosbag::Bag::open trusts every length in the file: a
// corrupt header_len or chunk size makes it allocate gigabytes (fuzz finding
// tests/fuzz/regressions/bag/), a bad offset makes it read outside its
// buffers. This walk reads record headers only (data is skipped by seeking,
// except the small index entries and connection headers, and bz2 / lz4 chunks,
// each decompressed as rosbag will, one at a time, to walk the records inside)
// and refuses what rosbag would mis-read, with a vsgrasp::Error naming the
// file, the byte offset, the record and the field. Every index entry must
// point at a message data record of its chunk (uncompressed, or decompressed:
// then only its size field was checked before, fuzz finding
// crash-lz4-index-entry-offset-7 in tests/fuzz/regressions/bag/). Encrypted
// bags' chunks are not walked: entries are only bounded by the chunk's size.
//
// Format: http://wiki.ros.org/Bags/Format/2.0. "#ROSBAG V2.0\n", then records
// <header_len u32><header: fields <len u32><name>=<value>><data_len u32><data>:
// the bag header (op 0x03: index_pos, conn_count, chunk_count), chunks (0x05:
// compression, size) each followed by its index data records (0x04: ver,
// conn, count; data: count x (time u64, offset u32)), and from index_pos the
// connection records (0x07: conn, topic; data: the connection header) and the
// chunk info records (0x06: ver, chunk_pos, start_time, end_time, count;
// data: count x (conn u32, count u32)).
#include <string>

namespace vsgrasp {

// Throws vsgrasp::Error when `path` is not a structurally sound ROS bag 2.0.
void checkBagStructure(const std::string& path);

}  // namespace vsgrasp
