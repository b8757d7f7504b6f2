#include "drivers/camera/device_locator.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "drivers/base/unique_fd.h"
#include "drivers/camera/camera_error.h"

namespace omninav {
namespace {

std::string CapString(const __u8* s, size_t n) {
  const auto* c = reinterpret_cast<const char*>(s);
  return std::string(c, strnlen(c, n));
}

std::string Realpath(const std::string& path, int& err) {
  char buf[PATH_MAX];
  if (::realpath(path.c_str(), buf) == nullptr) {
    err = errno;
    return {};
  }
  err = 0;
  return buf;
}

}  // namespace

Result<DeviceSelector> DeviceSelector::Parse(std::string_view text) {
  const auto with = [&](std::string_view prefix, Kind kind) -> Result<DeviceSelector> {
    std::string v(text.substr(prefix.size()));
    if (v.empty()) return Status::Invalid("camera: empty name after '" + std::string(prefix) + "'");
    return DeviceSelector{kind, std::move(v)};
  };
  if (text.empty())
    return Status::Invalid(
        "camera: empty device (want a path like /dev/video0, by-id:NAME, by-path:NAME, "
        "card:NAME or bus:BUS_INFO)");
  if (text.front() == '/') return DeviceSelector{Kind::kPath, std::string(text)};
  if (text.starts_with("by-id:")) return with("by-id:", Kind::kById);
  if (text.starts_with("by-path:")) return with("by-path:", Kind::kByPath);
  if (text.starts_with("card:")) return with("card:", Kind::kCard);
  if (text.starts_with("bus:")) return with("bus:", Kind::kBusInfo);
  return Status::Invalid("camera: bad device '" + std::string(text) +
                         "' (want an absolute path, by-id:NAME, by-path:NAME, card:NAME or "
                         "bus:BUS_INFO)");
}

std::string DeviceSelector::ToString() const {
  switch (kind) {
    case Kind::kPath:
      return value;
    case Kind::kById:
      return "by-id:" + value;
    case Kind::kByPath:
      return "by-path:" + value;
    case Kind::kCard:
      return "card:" + value;
    case Kind::kBusInfo:
      return "bus:" + value;
  }
  return value;
}

Result<std::string> MatchDevice(const DeviceSelector& selector,
                                const std::vector<VideoDeviceInfo>& devices,
                                uint32_t required_caps) {
  const bool by_card = selector.kind == DeviceSelector::Kind::kCard;
  if (!by_card && selector.kind != DeviceSelector::Kind::kBusInfo)
    return Status::Invalid("camera: MatchDevice needs a card: or bus: selector");
  std::vector<const VideoDeviceInfo*> exact, partial;
  for (const VideoDeviceInfo& d : devices) {
    if ((d.device_caps & required_caps) != required_caps) continue;
    const std::string& field = by_card ? d.card : d.bus_info;
    if (field == selector.value)
      exact.push_back(&d);
    else if (by_card && field.find(selector.value) != std::string::npos)
      partial.push_back(&d);
  }
  // Several nodes with the same card name (two identical webcams): the first by path, and the
  // config should use bus: or by-path: to tell them apart; say so once in the log (the caller).
  if (!exact.empty()) return exact.front()->path;
  if (partial.size() == 1) return partial.front()->path;
  if (partial.size() > 1) {
    std::string names;
    for (const auto* d : partial) names += " " + d->path + " ('" + d->card + "')";
    return Status(EINVAL, "camera " + selector.ToString() + ": ambiguous, matches" + names);
  }
  std::string seen;
  for (const VideoDeviceInfo& d : devices)
    seen += " " + d.path + " ('" + d.card + "', " + d.bus_info + ")";
  return Status(ENOENT, "camera " + selector.ToString() +
                            ": no matching device with the needed "
                            "capability among" +
                            (seen.empty() ? std::string(" none") : seen));
}

Result<VideoDeviceInfo> ProbeDevice(const std::string& path) {
  UniqueFd fd(::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC));
  if (!fd) return CameraError(errno, path, "open");
  v4l2_capability cap{};
  int r;
  do r = ::ioctl(fd.get(), VIDIOC_QUERYCAP, &cap);
  while (r < 0 && errno == EINTR);
  if (r < 0) {
    const int err = errno;
    // A regular file or another char device answers ENOTTY (or EINVAL on old drivers).
    if (err == ENOTTY || err == EINVAL)
      return Status(ENOTTY, "camera " + path + ": not a V4L2 device (VIDIOC_QUERYCAP failed)");
    return CameraError(err, path, "VIDIOC_QUERYCAP");
  }
  VideoDeviceInfo info;
  info.path = path;
  info.driver = CapString(cap.driver, sizeof(cap.driver));
  info.card = CapString(cap.card, sizeof(cap.card));
  info.bus_info = CapString(cap.bus_info, sizeof(cap.bus_info));
  info.device_caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  return info;
}

std::vector<VideoDeviceInfo> ProbeAllDevices(const std::string& dev_dir) {
  std::vector<VideoDeviceInfo> out;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dev_dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (!name.starts_with("video")) continue;
    auto info = ProbeDevice(entry.path().string());
    if (info) out.push_back(std::move(info.value()));
  }
  std::sort(out.begin(), out.end(),
            [](const VideoDeviceInfo& a, const VideoDeviceInfo& b) { return a.path < b.path; });
  return out;
}

Result<std::string> ResolveDevice(const DeviceSelector& selector, uint32_t required_caps,
                                  const LocatorPaths& paths) {
  std::string link;
  switch (selector.kind) {
    case DeviceSelector::Kind::kCard:
    case DeviceSelector::Kind::kBusInfo:
      return MatchDevice(selector, ProbeAllDevices(paths.dev_dir), required_caps);
    case DeviceSelector::Kind::kPath:
      link = selector.value;
      break;
    case DeviceSelector::Kind::kById:
      link = paths.by_id_dir + "/" + selector.value;
      break;
    case DeviceSelector::Kind::kByPath:
      link = paths.by_path_dir + "/" + selector.value;
      break;
  }
  int err = 0;
  std::string real = Realpath(link, err);
  if (err != 0) return CameraError(err, selector.ToString(), "resolving " + link);
  struct stat st {};
  if (::stat(real.c_str(), &st) != 0) return CameraError(errno, real, "stat");
  if (!S_ISCHR(st.st_mode))
    return Status(ENOTTY,
                  "camera " + selector.ToString() + ": " + real + " is not a character device");
  return real;
}

}  // namespace omninav
