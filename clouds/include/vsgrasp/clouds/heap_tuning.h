#pragma once
// Start-up tuning of glibc's heap for a process that works on VGA-sized
// images and clouds (1-10 MB buffers, allocated and freed every frame).
//
// By default each such buffer is a fresh mmap(), faulted in 4 KiB at a time
// on first touch and unmapped on free (until glibc's dynamic threshold has
// adapted), and page faults are expensive here (~13,000 of them made the
// first ROI frame 10x a warm one). This keeps buffers up to 32 MiB in the
// heap (glibc's own ceiling for its dynamic threshold), grows the heap in
// `reserve_bytes` steps, and asks for transparent huge pages over that
// reserve (THP mode `madvise`), so a 1.2 MB image costs at most one fault.
// What glibc.malloc.hugetlb=1 does, without needing the environment variable
// set before the program starts. Best effort: without THP support only the
// mallopt() part takes effect.
#include <cstddef>

// 1 when AddressSanitizer replaces malloc (gcc's __SANITIZE_ADDRESS__, clang's
// __has_feature): mallopt() and mallinfo2() then do not describe the heap.
#if defined(__SANITIZE_ADDRESS__)
#define VSGRASP_MALLOC_IS_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define VSGRASP_MALLOC_IS_ASAN 1
#endif
#endif
#ifndef VSGRASP_MALLOC_IS_ASAN
#define VSGRASP_MALLOC_IS_ASAN 0
#endif

namespace vsgrasp {

// Call once, early in main(), before the large buffers are allocated.
void tuneHeapForLargeBuffers(std::size_t reserve_bytes = std::size_t(64) << 20);

}  // namespace vsgrasp
