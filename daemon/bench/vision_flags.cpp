#include "daemon/bench/vision_flags.h"

#include <cstdio>

namespace omninav::bench {

std::set<std::string> VisionValueFlags() {
  return {"normalize",
          "clahe-clip",
          "clahe-tile",
          "root-sift",
          "lowe",
          "ibvs-robust",
          "ibvs-range",
          "detection-scale",
          "elevation-scale",
          "width",
          "height",
          "octave-layers",
          "contrast",
          "band",
          "max-features",
          "parallax",
          "scale-octaves"};
}

namespace {

Result<bool> OnOff(const Args& args, const std::string& flag, bool fallback) {
  if (!args.has(flag)) return fallback;
  const std::string v = args.str(flag);
  if (v == "on") return true;
  if (v == "off") return false;
  return Status::Invalid("--" + flag + " must be on or off");
}

}  // namespace

Status ApplyVisionFlags(const Args& args, VisualHomingOptions& o) {
  FeatureOptions& f = o.features;
  auto width = args.integer("width", o.panorama.width_px);
  if (!width.ok()) return width.status();
  auto height = args.integer("height", o.panorama.height_px);
  if (!height.ok()) return height.status();
  if (*width < 64 || *width > 8192 || *height < 16 || *height > 4096)
    return Status::Invalid("--width must be in [64, 8192] and --height in [16, 4096]");
  o.panorama.width_px = static_cast<int>(*width);
  o.panorama.height_px = static_cast<int>(*height);
  auto layers = args.integer("octave-layers", f.octave_layers);
  if (!layers.ok()) return layers.status();
  f.octave_layers = static_cast<int>(*layers);
  auto contrast = args.num("contrast", f.contrast_threshold);
  if (!contrast.ok()) return contrast.status();
  f.contrast_threshold = *contrast;
  auto cap = args.integer("max-features", f.max_features);
  if (!cap.ok()) return cap.status();
  if (*cap < 0 || *cap > 100000) return Status::Invalid("--max-features must be in [0, 100000]");
  f.max_features = static_cast<int>(*cap);
  auto band = args.list("band", 2, {f.band_min_elevation_rad, f.band_max_elevation_rad});
  if (!band.ok()) return band.status();
  f.band_min_elevation_rad = (*band)[0];
  f.band_max_elevation_rad = (*band)[1];
  if (args.has("normalize")) {
    const std::string v = args.str("normalize");
    if (v == "none")
      f.contrast = FeatureOptions::Contrast::kNone;
    else if (v == "stretch")
      f.contrast = FeatureOptions::Contrast::kStretch;
    else if (v == "clahe")
      f.contrast = FeatureOptions::Contrast::kClahe;
    else
      return Status::Invalid("--normalize must be none, stretch or clahe");
  }
  auto clip = args.num("clahe-clip", f.clahe_clip_limit);
  if (!clip.ok()) return clip.status();
  f.clahe_clip_limit = *clip;
  auto tile = args.integer("clahe-tile", f.clahe_tile_px);
  if (!tile.ok()) return tile.status();
  f.clahe_tile_px = static_cast<int>(*tile);
  auto root = OnOff(args, "root-sift", f.root_sift);
  if (!root.ok()) return root.status();
  f.root_sift = *root;
  auto lowe = args.num("lowe", o.matching.lowe_ratio);
  if (!lowe.ok()) return lowe.status();
  o.matching.lowe_ratio = *lowe;
  auto dscale = args.num("detection-scale", f.detection_scale);
  if (!dscale.ok()) return dscale.status();
  f.detection_scale = *dscale;
  auto elev = args.num("elevation-scale", o.ibvs.elevation_scale_min_rad);
  if (!elev.ok()) return elev.status();
  o.ibvs.elevation_scale_min_rad = *elev;
  o.scale.elevation_scale_min_rad = *elev;
  auto robust = args.integer("ibvs-robust", o.ibvs.robust_iterations);
  if (!robust.ok()) return robust.status();
  o.ibvs.robust_iterations = static_cast<int>(*robust);
  auto range = args.num("ibvs-range", o.ibvs.assumed_range_m);
  if (!range.ok()) return range.status();
  o.ibvs.assumed_range_m = *range;
  if (args.has("parallax")) {  // only when given: a degree round trip would perturb the default
    auto parallax = args.num("parallax", 0.0);
    if (!parallax.ok()) return parallax.status();
    if (!(*parallax > 0 && *parallax <= 180))
      return Status::Invalid("--parallax must be in (0, 180] deg");
    o.rejection.max_bearing_residual_rad = RadFromDeg(*parallax);
  }
  auto octaves = args.num("scale-octaves", o.rejection.max_abs_log2_scale_ratio);
  if (!octaves.ok()) return octaves.status();
  if (!(*octaves > 0 && *octaves <= 10))
    return Status::Invalid("--scale-octaves must be in (0, 10]");
  o.rejection.max_abs_log2_scale_ratio = *octaves;
  return f.Validate();
}

std::string DescribeVision(const VisualHomingOptions& o) {
  const FeatureOptions& f = o.features;
  const char* norm = f.contrast == FeatureOptions::Contrast::kNone      ? "none"
                     : f.contrast == FeatureOptions::Contrast::kStretch ? "stretch"
                                                                        : "clahe";
  char buf[512];
  std::snprintf(
      buf, sizeof buf,
      "panorama %dx%d, band [%.2f, %.2f] rad, octave layers %d, contrast %.3f, max "
      "features %d, detection scale %.2f, normalize %s (clip %.1f, tile %d px), root-sift %s, lowe "
      "%.2f, ibvs robust %d range %.1f m, elevation scale from %.2f rad, parallax %.0f deg, "
      "scale within %.1f octaves",
      o.panorama.width_px, o.panorama.height_px, f.band_min_elevation_rad, f.band_max_elevation_rad,
      f.octave_layers, f.contrast_threshold, f.max_features, f.detection_scale, norm,
      f.clahe_clip_limit, f.clahe_tile_px, f.root_sift ? "on" : "off", o.matching.lowe_ratio,
      o.ibvs.robust_iterations, o.ibvs.assumed_range_m, o.ibvs.elevation_scale_min_rad,
      DegFromRad(o.rejection.max_bearing_residual_rad), o.rejection.max_abs_log2_scale_ratio);
  return buf;
}

}  // namespace omninav::bench
