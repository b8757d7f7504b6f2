// The one way omninav includes moodycamel's ReaderWriterQueue (bounded SPSC queues between the
// server and control threads, see mailboxes.h), so that it also builds and is understood under
// ThreadSanitizer.
//
// The queue orders its slots with std::atomic_thread_fence, which TSan does not model. Its
// atomicops.h adds TSan happens-before annotations only where __has_feature(thread_sanitizer)
// exists (clang, GCC >= 14); GCC 12 only defines __SANITIZE_THREAD__, so without this header it
// rejects the fences (-Wtsan, an error with -Werror) and TSan would report false races on the
// slots. Here the same annotations atomicops.h would use are supplied (it keeps predefined
// AE_TSAN_ANNOTATE_*), and -Wtsan is silenced for the third-party header only.
//
// Thread-safety: as moodycamel::ReaderWriterQueue: one producer thread, one consumer thread.
#pragma once

#if defined(__SANITIZE_THREAD__) && !defined(AE_TSAN_ANNOTATE_RELEASE)
// Provided by the TSan runtime (tsan_interface_ann).
extern "C" void AnnotateHappensBefore(const char* file, int line, void* addr);
extern "C" void AnnotateHappensAfter(const char* file, int line, void* addr);
namespace omninav {
inline int spsc_queue_tsan_sync;  // one address for every fence, as atomicops.h does
}  // namespace omninav
#define AE_TSAN_ANNOTATE_RELEASE() \
  AnnotateHappensBefore(__FILE__, __LINE__, static_cast<void*>(&::omninav::spsc_queue_tsan_sync))
#define AE_TSAN_ANNOTATE_ACQUIRE() \
  AnnotateHappensAfter(__FILE__, __LINE__, static_cast<void*>(&::omninav::spsc_queue_tsan_sync))
#endif

#if defined(__SANITIZE_THREAD__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wtsan"
#endif
#include "readerwriterqueue.h"
#if defined(__SANITIZE_THREAD__)
#pragma GCC diagnostic pop
#endif
