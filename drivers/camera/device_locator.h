// Finding a V4L2 device node from a stable name.
//
// /dev/videoN numbers change with plug order, so the config names a camera by one of:
//   "/dev/video0", "/dev/v4l/by-id/usb-...-video-index0"  a path (symlinks are followed)
//   "by-id:usb-046d_HD_Pro_Webcam_C920-video-index0"       a name under /dev/v4l/by-id (udev)
//   "by-path:pci-0000:00:14.0-usb-0:1:1.0-video-index0"    a name under /dev/v4l/by-path (udev)
//   "card:vivid"                 VIDIOC_QUERYCAP card name: exact, else a unique substring
//   "bus:platform:vivid-000"     VIDIOC_QUERYCAP bus_info, exact
// card:/bus: probe every /dev/video* and consider only nodes with the required capability, so a
// camera's metadata node or a loopback's other half is never picked by accident.
//
// Thread-safety: pure functions plus filesystem reads; any thread.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/base/status.h"

namespace omninav {

struct DeviceSelector {
  enum class Kind { kPath, kById, kByPath, kCard, kBusInfo };
  Kind kind = Kind::kPath;
  std::string value;

  // EINVAL with the accepted syntax on an empty value or an unknown prefix.
  static Result<DeviceSelector> Parse(std::string_view text);
  std::string ToString() const;
};

// What VIDIOC_QUERYCAP says about one node.
struct VideoDeviceInfo {
  std::string path;
  std::string driver;
  std::string card;
  std::string bus_info;
  uint32_t device_caps = 0;  // V4L2_CAP_* of this node
};

struct LocatorPaths {
  std::string dev_dir = "/dev";  // where video* nodes are probed for card:/bus:
  std::string by_id_dir = "/dev/v4l/by-id";
  std::string by_path_dir = "/dev/v4l/by-path";
};

// Chooses among probed nodes for a card:/bus: selector; only nodes having all of
// `required_caps` count. ENOENT when none matches, EINVAL when a substring is ambiguous.
Result<std::string> MatchDevice(const DeviceSelector& selector,
                                const std::vector<VideoDeviceInfo>& devices,
                                uint32_t required_caps);

// QUERYCAP on one node (opened O_RDONLY|O_NONBLOCK|O_CLOEXEC and closed again).
Result<VideoDeviceInfo> ProbeDevice(const std::string& path);
// Every /dev/video* under `dev_dir` that answers QUERYCAP, sorted by path.
std::vector<VideoDeviceInfo> ProbeAllDevices(const std::string& dev_dir);

// The device node path for a selector (paths and udev names resolved to /dev/videoN).
// ENOENT with the selector and what was looked at when nothing is there.
Result<std::string> ResolveDevice(const DeviceSelector& selector, uint32_t required_caps,
                                  const LocatorPaths& paths = {});

}  // namespace omninav
