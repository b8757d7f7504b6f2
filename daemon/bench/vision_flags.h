// Command-line flags shared by `omninav-bench homing` and `pipeline` that set the vision options,
// so both benchmarks measure the same variants:
//   --width PX --height PX           panorama size
//   --octave-layers N --contrast T   SIFT's layers per octave and contrast threshold
//   --band MIN,MAX                   elevation band searched for keypoints (rad)
//   --max-features N                 keep the N strongest keypoints (before descriptors)
//   --detection-scale K              SIFT on the band scaled by K (0.5: no 2x upsampling)
//   --normalize none|stretch|clahe   contrast normalisation of the band before SIFT
//   --clahe-clip X  --clahe-tile PX  CLAHE's clip limit and tile size
//   --root-sift on|off               RootSIFT descriptors
//   --lowe R                         Lowe's ratio
//   --ibvs-robust N --ibvs-range M   IBVS reweighting iterations, assumed landmark range
//   --elevation-scale RAD            scale change from elevations beyond RAD (both methods)
//   --parallax DEG --scale-octaves N outlier rejection: bearing window round the rotation, and
//                                    the largest SIFT size change (octaves) a match may show
// Unset flags keep the library defaults.
//
// Thread-safety: pure functions.
#pragma once

#include <set>
#include <string>

#include "daemon/bench/args.h"
#include "drivers/base/status.h"
#include "nav/homing/visual_homing.h"

namespace omninav::bench {

// The value flags above, to merge into a subcommand's own.
std::set<std::string> VisionValueFlags();

// EINVAL with the flag's name on a malformed value.
Status ApplyVisionFlags(const Args& args, VisualHomingOptions& options);

// One line naming the settings, for the benchmarks' headers and JSON.
std::string DescribeVision(const VisualHomingOptions& options);

}  // namespace omninav::bench
