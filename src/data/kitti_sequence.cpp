// KittiSequence (see kitti_sequence.hpp): listing, validation and frame-by-frame reading.
#include "fusion/data/kitti_sequence.hpp"

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "fusion/data/data_error.hpp"
#include "fusion/data/pose_file.hpp"

namespace fusion {

namespace fs = std::filesystem;

namespace {

bool is_dir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}
bool path_exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}

std::string frame_name(std::size_t index, std::size_t digits, std::string_view ext) {
  std::string s = std::to_string(index);
  if (s.size() < digits) s.insert(0, digits - s.size(), '0');
  return s + std::string(ext);
}

// The frame files of one folder, in frame order: every file ending in `ext` must be named with
// `digits` digits, and the indices must run 0..N-1 without a gap.
std::vector<std::string> list_frames(const fs::path& folder, std::string_view ext, std::size_t digits,
                                     bool check_bin_size) {
  std::vector<std::pair<std::size_t, std::string>> found;
  std::error_code ec;
  fs::directory_iterator it(folder, ec), end;
  if (ec) throw DataError(folder.string(), "folder", "a readable folder", ec.message());
  for (; it != end; it.increment(ec)) {
    if (ec) throw DataError(folder.string(), "folder", "a readable folder", ec.message());
    const fs::path p = it->path();
    const std::string file = p.filename().string();
    if (file.size() < ext.size() || file.compare(file.size() - ext.size(), ext.size(), ext) != 0) continue;
    const std::string stem = file.substr(0, file.size() - ext.size());
    const bool digits_only = !stem.empty() && std::all_of(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; });
    if (!digits_only || stem.size() != digits)
      throw DataError(p.string(), "file name", "a frame file named with " + std::to_string(digits) + " digits, e.g. " +
                                                   frame_name(0, digits, ext), "\"" + file + "\"");
    std::error_code ec2;
    if (!fs::is_regular_file(p, ec2)) throw DataError(p.string(), "file", "a regular file", "not a regular file");
    if (check_bin_size) {
      const std::uintmax_t size = fs::file_size(p, ec2);
      if (ec2) throw DataError(p.string(), "file", "a readable file size", ec2.message());
      if (size % kVelodynePointBytes != 0)
        throw DataError(p.string(), "byte " + std::to_string(size / kVelodynePointBytes * kVelodynePointBytes),
                        "a size that is a multiple of 16 bytes (points of 4 float32: x, y, z, reflectance)",
                        std::to_string(size) + " bytes (" + std::to_string(size % kVelodynePointBytes) + " trailing bytes)");
    }
    found.emplace_back(std::stoull(stem), p.string());
  }
  std::sort(found.begin(), found.end());
  for (std::size_t i = 0; i < found.size(); ++i)
    if (found[i].first != i)
      throw DataError((folder / frame_name(i, digits, ext)).string(), "file",
                      "frame files numbered 0 to N-1 without a gap", "no such file (the folder has " +
                          std::to_string(found.size()) + " " + std::string(ext) + " files, the last " +
                          frame_name(found.back().first, digits, ext) + ")");
  std::vector<std::string> paths;
  paths.reserve(found.size());
  for (auto& f : found) paths.push_back(std::move(f.second));
  return paths;
}

void check_same_count(const std::string& file, std::size_t found, std::size_t expected, const std::string& unit,
                      const std::string& reference) {
  if (found != expected)
    throw DataError(file, "file", std::to_string(expected) + " " + unit + " (one per frame; " + reference + ")",
                    std::to_string(found));
}

std::string sequence_name(const fs::path& dir) {
  fs::path p = dir;
  if (!p.has_filename()) p = p.parent_path();
  return p.filename().string();
}

fs::path absolute_dir(const std::string& dir) {
  std::error_code ec;
  fs::path p = fs::absolute(fs::path(dir), ec);
  if (ec) p = fs::path(dir);
  p = p.lexically_normal();
  if (!p.has_filename()) p = p.parent_path();
  return p;
}

void check_dir(const std::string& dir) {
  if (!path_exists(dir)) throw DataError(dir, "folder", "a KITTI sequence folder", "no such file or folder");
  if (!is_dir(dir)) throw DataError(dir, "folder", "a KITTI sequence folder", "not a folder");
}

}  // namespace

std::string_view kitti_layout_name(KittiLayout layout) { return layout == KittiLayout::raw ? "raw" : "odometry"; }

KittiSequence KittiSequence::open(const std::string& dir, const SequenceOptions& options) {
  check_dir(dir);
  const fs::path p(dir);
  if (is_dir(p / "velodyne_points") || is_dir(p / "image_02")) return open_raw(dir, options);
  return open_odometry(dir, options);
}

KittiSequence KittiSequence::open_odometry(const std::string& dir, const SequenceOptions& options) {
  check_dir(dir);
  KittiSequence s;
  s.layout_ = KittiLayout::odometry;
  s.dir_ = dir;
  const fs::path root = absolute_dir(dir);
  s.name_ = sequence_name(root);
  const fs::path p(dir);
  const fs::path velodyne = p / "velodyne", images = p / "image_2";
  const bool have_scans = is_dir(velodyne), have_images = is_dir(images);
  if (!have_scans && !have_images)
    throw DataError(dir, "folder", "a KITTI odometry sequence (velodyne/ and/or image_2/, times.txt)",
                    "neither velodyne/ nor image_2/");
  if (options.require_scans && !have_scans) throw DataError(velodyne.string(), "folder", "the scan folder", "no such folder");
  if (options.require_images && !have_images) throw DataError(images.string(), "folder", "the image folder", "no such folder");
  if (have_scans) s.scan_paths_ = list_frames(velodyne, ".bin", 6, options.check_scan_sizes);
  if (have_images) s.image_paths_ = list_frames(images, ".png", 6, false);
  if (have_scans && have_images && s.scan_paths_.size() != s.image_paths_.size())
    throw DataError(images.string(), "folder",
                    std::to_string(s.scan_paths_.size()) + " .png files (velodyne/ holds " +
                        std::to_string(s.scan_paths_.size()) + " .bin files)",
                    std::to_string(s.image_paths_.size()));
  s.size_ = have_scans ? s.scan_paths_.size() : s.image_paths_.size();
  if (s.size_ == 0) throw DataError(dir, "folder", "at least one frame", "none");
  const std::string reference = have_scans ? "velodyne/ holds " + std::to_string(s.size_) + " scans"
                                           : "image_2/ holds " + std::to_string(s.size_) + " images";

  s.times_path_ = (p / "times.txt").string();
  s.times_ = read_kitti_times(s.times_path_);
  check_same_count(s.times_path_, s.times_.size(), s.size_, "lines", reference);

  const fs::path calib = p / "calib.txt";
  if (path_exists(calib)) s.calib_ = read_kitti_calib(calib.string());

  const bool explicit_poses = !options.poses_path.empty();
  const std::string poses = explicit_poses ? options.poses_path
                                           : (root.parent_path().parent_path() / "poses" / (s.name_ + ".txt")).string();
  if (explicit_poses || path_exists(poses)) {
    s.poses_ = read_kitti_poses(poses);
    s.poses_path_ = poses;
    check_same_count(poses, s.poses_.size(), s.size_, "poses", reference);
  } else if (options.require_poses) {
    throw DataError(poses, "file", "the sequence's pose file", "no such file");
  }
  return s;
}

KittiSequence KittiSequence::open_raw(const std::string& dir, const SequenceOptions& options) {
  check_dir(dir);
  KittiSequence s;
  s.layout_ = KittiLayout::raw;
  s.dir_ = dir;
  s.name_ = sequence_name(absolute_dir(dir));
  const fs::path p(dir);
  const fs::path velodyne = p / "velodyne_points" / "data", images = p / "image_02" / "data";
  const bool have_scans = is_dir(velodyne), have_images = is_dir(images);
  if (!have_scans && !have_images)
    throw DataError(dir, "folder", "a KITTI raw drive (velodyne_points/data/ and/or image_02/data/)", "neither");
  if (options.require_scans && !have_scans) throw DataError(velodyne.string(), "folder", "the scan folder", "no such folder");
  if (options.require_images && !have_images) throw DataError(images.string(), "folder", "the image folder", "no such folder");
  if (have_scans) s.scan_paths_ = list_frames(velodyne, ".bin", 10, options.check_scan_sizes);
  if (have_images) s.image_paths_ = list_frames(images, ".png", 10, false);
  if (have_scans && have_images && s.scan_paths_.size() != s.image_paths_.size())
    throw DataError(images.string(), "folder",
                    std::to_string(s.scan_paths_.size()) + " .png files (velodyne_points/data/ holds " +
                        std::to_string(s.scan_paths_.size()) + " .bin files)",
                    std::to_string(s.image_paths_.size()));
  s.size_ = have_scans ? s.scan_paths_.size() : s.image_paths_.size();
  if (s.size_ == 0) throw DataError(dir, "folder", "at least one frame", "none");
  const std::string reference = have_scans ? "velodyne_points/data/ holds " + std::to_string(s.size_) + " scans"
                                           : "image_02/data/ holds " + std::to_string(s.size_) + " images";

  // Timestamps: both files are checked when present; the camera's become the frame times.
  for (const fs::path& t : {p / "velodyne_points" / "timestamps.txt", p / "image_02" / "timestamps.txt"}) {
    if (!path_exists(t)) continue;
    std::vector<double> times = read_kitti_raw_timestamps(t.string());
    check_same_count(t.string(), times.size(), s.size_, "lines", reference);
    s.times_ = std::move(times);
    s.times_path_ = t.string();
  }
  if (!options.poses_path.empty()) {
    s.poses_ = read_kitti_poses(options.poses_path);
    s.poses_path_ = options.poses_path;
    check_same_count(options.poses_path, s.poses_.size(), s.size_, "poses", reference);
  } else if (options.require_poses) {
    throw DataError(dir, "poses", "a pose file (the raw layout has none: give its path)", "none given");
  }
  return s;
}

const std::string& KittiSequence::scan_path(std::size_t i) const {
  if (i >= scan_paths_.size())
    throw std::out_of_range("KittiSequence: no scan " + std::to_string(i) + " (" + std::to_string(scan_paths_.size()) + " scans)");
  return scan_paths_[i];
}

const std::string& KittiSequence::image_path(std::size_t i) const {
  if (i >= image_paths_.size())
    throw std::out_of_range("KittiSequence: no image " + std::to_string(i) + " (" + std::to_string(image_paths_.size()) +
                            " images)");
  return image_paths_[i];
}

PointCloud KittiSequence::read_scan(std::size_t i) const { return read_velodyne_bin(scan_path(i)); }

RgbImage KittiSequence::read_image(std::size_t i, DecodedFormat* format) const { return read_png(image_path(i), format); }

Frame KittiSequence::read_frame(std::size_t i) const {
  if (i >= size_) throw std::out_of_range("KittiSequence: no frame " + std::to_string(i) + " (" + std::to_string(size_) + " frames)");
  Frame f;
  f.index = i;
  if (!times_.empty()) f.time = times_[i];
  if (!poses_.empty()) f.pose = poses_[i];
  if (has_scans()) f.scan = read_scan(i);
  if (has_images()) f.image = read_image(i);
  return f;
}

}  // namespace fusion
