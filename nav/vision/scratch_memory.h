// Keeps the memory a vision step frees in the process's heap for the next step, instead of
// handing it back to the kernel.
//
// Why: OpenCV's SIFT builds its Gaussian and DoG pyramids in fresh cv::Mats on every call (about
// 30 MB for the 720 px panorama's band, the first octave being 2x upsampled) and frees them on
// return. With glibc's default policy those blocks are mmapped or trimmed off the heap top when
// freed, so every frame page-faults ~7000 zeroed pages back in. On the shared development VM a
// page fault is expensive: `perf` put the faults at a third of the features stage, and
// `omninav-bench pipeline` measured features 111 ms -> 31 ms CPU with this policy (README, "Vision
// and homing"). On bare metal the saving is smaller but the policy costs nothing there: the
// process keeps its peak heap (tens of MB) resident, which the daemon would reach every frame
// anyway.
//
// The policy is glibc's: blocks up to kMmapThresholdBytes come from the heap, and the heap top is
// trimmed only beyond kTrimThresholdBytes. It is process-wide (there is one allocator), so it is
// set once, by the first FeatureExtractor; other allocators (a non-glibc libc) are left alone.
//
// Thread-safety: any thread; concurrent first calls configure the allocator once.
#pragma once

#include <cstddef>

namespace omninav {

inline constexpr size_t kMmapThresholdBytes = size_t{32} << 20;  // glibc's maximum on 64 bit
inline constexpr size_t kTrimThresholdBytes = size_t{256} << 20;

// True if the policy is in effect (set now or by an earlier call).
bool KeepFreedMemoryForReuse();

}  // namespace omninav
