// Point3: a 3-D point in the robot frame (x nose, y left, z up from the floor), metres.
// Thread-safety: plain value.
#pragma once

namespace omninav::obstacle {

struct Point3 {
  float x = 0, y = 0, z = 0;
};

}  // namespace omninav::obstacle
