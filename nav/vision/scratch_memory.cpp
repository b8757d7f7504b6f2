#include "nav/vision/scratch_memory.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace omninav {

bool KeepFreedMemoryForReuse() {
#if defined(__GLIBC__)
  // A function-local static: initialised exactly once even with concurrent callers.
  static const bool applied = mallopt(M_MMAP_THRESHOLD, static_cast<int>(kMmapThresholdBytes)) &&
                              mallopt(M_TRIM_THRESHOLD, static_cast<int>(kTrimThresholdBytes));
  return applied;
#else
  return false;
#endif
}

}  // namespace omninav
