// A KITTI sequence opened and validated once, then read frame by frame on demand (docs/data.md).
//
//   odometry layout                                 raw layout (one synced drive)
//   <root>/sequences/NN/velodyne/000000.bin         <drive>/velodyne_points/data/0000000000.bin
//                      /image_2/000000.png          <drive>/image_02/data/0000000000.png
//                      /times.txt   (required)      <drive>/{velodyne_points,image_02}/timestamps.txt (optional)
//                      /calib.txt   (checked if present)
//   <root>/poses/NN.txt (optional; checked if present)
//
// `open` checks what it can without decoding frames: the folders, that frame files are named with
// 6 (odometry) or 10 (raw) digits and numbered 0..N-1 without gaps, that every .bin's size is a
// multiple of 16 bytes, that the times, calibration and poses parse, and that every count agrees.
// A frame's scan or image is read only when asked for. Every problem is a DataError.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fusion/data/kitti_files.hpp"
#include "fusion/odometer/pose.hpp"
#include "fusion/data/camera_image.hpp"

namespace fusion {

enum class KittiLayout { odometry, raw };
std::string_view kitti_layout_name(KittiLayout layout);  // "odometry", "raw"

struct SequenceOptions {
  bool require_scans = false;   // DataError when the sequence has no scan folder
  bool require_images = false;  // ... no image folder
  bool require_poses = false;   // ... no pose file (odometry only; the raw layout has none)
  std::string poses_path;       // empty: <dir>/../../poses/<NN>.txt, used when it exists
  // true: a scan whose size is not a multiple of 16 bytes refuses the whole sequence at open();
  // false: it is found when that frame is read (read_scan throws its DataError), so a reader that
  // goes on without the frame (fusion run) loses only that frame.
  bool check_scan_sizes = true;
};

struct Frame {
  std::size_t index = 0;
  double time = 0.0;             // s (0 when the sequence has no times)
  std::optional<Pose> pose;      // camera 0 in the frame of camera 0 at frame 0
  std::optional<PointCloud> scan;
  std::optional<RgbImage> image;  // decoded to 8-bit RGB at the source size
};

class KittiSequence {
 public:
  // The layout is the raw one when <dir>/velodyne_points or <dir>/image_02 exists.
  static KittiSequence open(const std::string& dir, const SequenceOptions& options = {});
  static KittiSequence open_odometry(const std::string& dir, const SequenceOptions& options = {});
  static KittiSequence open_raw(const std::string& dir, const SequenceOptions& options = {});

  KittiLayout layout() const { return layout_; }
  const std::string& dir() const { return dir_; }
  const std::string& name() const { return name_; }  // "00" (odometry) or the drive folder's name
  std::size_t size() const { return size_; }         // frames

  bool has_scans() const { return !scan_paths_.empty(); }
  bool has_images() const { return !image_paths_.empty(); }
  bool has_times() const { return !times_.empty(); }
  bool has_poses() const { return !poses_.empty(); }
  bool has_calib() const { return calib_.has_value(); }

  const std::vector<double>& times() const { return times_; }  // [size()] or empty
  const std::vector<Pose>& poses() const { return poses_; }    // [size()] or empty
  const std::optional<KittiCalib>& calib() const { return calib_; }
  const std::string& poses_path() const { return poses_path_; }  // the file read, or empty
  const std::string& times_path() const { return times_path_; }

  // Paths and readers of frame i; std::out_of_range for i >= size() or a sensor the sequence lacks.
  const std::string& scan_path(std::size_t i) const;
  const std::string& image_path(std::size_t i) const;
  PointCloud read_scan(std::size_t i) const;
  RgbImage read_image(std::size_t i, DecodedFormat* format = nullptr) const;
  Frame read_frame(std::size_t i) const;  // every sensor the sequence has

 private:
  KittiLayout layout_ = KittiLayout::odometry;
  std::string dir_, name_, poses_path_, times_path_;
  std::size_t size_ = 0;
  std::vector<std::string> scan_paths_, image_paths_;
  std::vector<double> times_;
  std::vector<Pose> poses_;
  std::optional<KittiCalib> calib_;
};

}  // namespace fusion
