#pragma once
// Private to mcap_reader.cpp and mcap_writer.cpp: the MCAP magic, little-endian
// fields, record framing sizes and CRC-32.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>

#ifdef __x86_64__
#include <immintrin.h>
#define VSGRASP_MCAP_CRC_CLMUL 1  // GCC and Clang: target attributes and __builtin_cpu_supports
#endif

namespace vsgrasp::mcap::format {

inline constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};
inline constexpr std::size_t kMagicSize = sizeof(kMagic);
inline constexpr std::uint64_t kRecordPrefix = 1 + 8;  // opcode, uint64 content length
inline constexpr std::uint64_t kFooterContent = 8 + 8 + 4;
inline constexpr std::uint64_t kFooterRecord = kRecordPrefix + kFooterContent;
inline constexpr std::uint64_t kMessageFixed = 2 + 4 + 8 + 8;  // channel_id .. publish_time

inline std::uint16_t getU16(const std::uint8_t* p) { return std::uint16_t(p[0] | (p[1] << 8)); }
inline std::uint32_t getU32(const std::uint8_t* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);  // the targets are little-endian (x86-64, aarch64)
  return v;
}
inline std::uint64_t getU64(const std::uint8_t* p) {
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}
inline void putU16(std::uint8_t* p, std::uint16_t v) { std::memcpy(p, &v, 2); }
inline void putU32(std::uint8_t* p, std::uint32_t v) { std::memcpy(p, &v, 4); }
inline void putU64(std::uint8_t* p, std::uint64_t v) { std::memcpy(p, &v, 8); }

// CRC-32 as zlib computes it (reflected polynomial 0xEDB88320). Slice-by-8
// (eight bytes per step through eight tables) everywhere, carry-less multiply
// folding on x86-64 CPUs that have it: multi-megabyte chunks are checked on
// every first read.
using CrcTables = std::array<std::array<std::uint32_t, 256>, 8>;

constexpr CrcTables makeCrcTables() {
  CrcTables t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0xEDB88320u : c >> 1;
    t[0][i] = c;
  }
  for (std::uint32_t i = 0; i < 256; ++i)
    for (int s = 1; s < 8; ++s) t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xFF];
  return t;
}
inline constexpr CrcTables kCrcTables = makeCrcTables();

inline std::uint32_t crc32TableState(std::uint32_t c, const std::uint8_t* p, std::size_t n) {
  const CrcTables& t = kCrcTables;
  for (; n >= 8; n -= 8, p += 8) {
    const std::uint32_t lo = getU32(p) ^ c, hi = getU32(p + 4);
    c = t[7][lo & 0xFF] ^ t[6][(lo >> 8) & 0xFF] ^ t[5][(lo >> 16) & 0xFF] ^ t[4][lo >> 24] ^ t[3][hi & 0xFF] ^
        t[2][(hi >> 8) & 0xFF] ^ t[1][(hi >> 16) & 0xFF] ^ t[0][hi >> 24];
  }
  for (; n > 0; --n, ++p) c = (c >> 8) ^ t[0][(c ^ *p) & 0xFF];
  return c;
}

#ifdef VSGRASP_MCAP_CRC_CLMUL
// Folding with carry-less multiplication (Intel's "Fast CRC Computation for
// Generic Polynomials Using PCLMULQDQ", bit-reflected form): 64 bytes per
// step, about ten times slice-by-8. The constants are x^k mod P for the fold
// distances (512 +- 32, 128 +- 32 and 64 bits) and the Barrett pair (mu, P).
__attribute__((target("pclmul,sse4.1"))) inline __m128i crc32Load(const std::uint8_t* q) {
  return _mm_loadu_si128(reinterpret_cast<const __m128i*>(q));
}
// x's two halves multiplied by the pair k, added to the next 16 bytes.
__attribute__((target("pclmul,sse4.1"))) inline __m128i crc32Fold(__m128i x, __m128i k, __m128i next) {
  return _mm_xor_si128(_mm_xor_si128(_mm_clmulepi64_si128(x, k, 0x00), _mm_clmulepi64_si128(x, k, 0x11)), next);
}

// Takes and returns the inverted state; n >= 64 and a multiple of 16.
__attribute__((target("pclmul,sse4.1"))) inline std::uint32_t crc32ClmulState(std::uint32_t c, const std::uint8_t* p,
                                                                              std::size_t n) {
  const __m128i k1k2 = _mm_set_epi64x(0x1c6e41596, 0x154442bd4);
  const __m128i k3k4 = _mm_set_epi64x(0x0ccaa009e, 0x1751997d0);
  const __m128i k5 = _mm_set_epi64x(0, 0x163cd6124);
  const __m128i poly_mu = _mm_set_epi64x(0x1f7011641, 0x1db710641);
  const __m128i mask32 = _mm_set_epi32(0, 0, 0, -1);
  __m128i x0 = _mm_xor_si128(crc32Load(p), _mm_cvtsi32_si128(int(c)));
  __m128i x1 = crc32Load(p + 16), x2 = crc32Load(p + 32), x3 = crc32Load(p + 48);
  for (p += 64, n -= 64; n >= 64; p += 64, n -= 64) {
    x0 = crc32Fold(x0, k1k2, crc32Load(p));
    x1 = crc32Fold(x1, k1k2, crc32Load(p + 16));
    x2 = crc32Fold(x2, k1k2, crc32Load(p + 32));
    x3 = crc32Fold(x3, k1k2, crc32Load(p + 48));
  }
  __m128i x = crc32Fold(crc32Fold(crc32Fold(x0, k3k4, x1), k3k4, x2), k3k4, x3);
  for (; n >= 16; p += 16, n -= 16) x = crc32Fold(x, k3k4, crc32Load(p));
  // 128 -> 64 -> 32 bits, then Barrett reduction.
  x = _mm_xor_si128(_mm_clmulepi64_si128(x, k3k4, 0x10), _mm_srli_si128(x, 8));
  x = _mm_xor_si128(_mm_clmulepi64_si128(_mm_and_si128(x, mask32), k5, 0x00), _mm_srli_si128(x, 4));
  __m128i t = _mm_clmulepi64_si128(_mm_and_si128(x, mask32), poly_mu, 0x10);
  t = _mm_clmulepi64_si128(_mm_and_si128(t, mask32), poly_mu, 0x00);
  return std::uint32_t(_mm_extract_epi32(_mm_xor_si128(t, x), 1));
}

inline bool crc32HasClmul() {
  static const bool has = __builtin_cpu_supports("pclmul") && __builtin_cpu_supports("sse4.1");
  return has;
}
#endif

// Continues a CRC: crc32Update(0, a+b) == crc32Update(crc32Update(0, a), b).
inline std::uint32_t crc32Update(std::uint32_t crc, const std::uint8_t* p, std::size_t n) {
  std::uint32_t c = ~crc;
#ifdef VSGRASP_MCAP_CRC_CLMUL
  if (n >= 64 && crc32HasClmul()) {
    const std::size_t bulk = n & ~std::size_t(15);
    c = crc32ClmulState(c, p, bulk);
    p += bulk;
    n -= bulk;
  }
#endif
  return ~crc32TableState(c, p, n);
}
inline std::uint32_t crc32(const std::uint8_t* p, std::size_t n) { return crc32Update(0, p, n); }

}  // namespace vsgrasp::mcap::format
