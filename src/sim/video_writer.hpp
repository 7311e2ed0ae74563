#pragma once
// Writes BGR frames of a fixed size to a video: when the path ends in .mp4, H.264 MP4 (fourcc 'avc1', what
// browsers play) where OpenCV's FFmpeg backend can encode it and the frame size is even, else MPEG-4 MP4
// ('mp4v'), else Motion-JPEG AVI. Frames go to a temporary file next to the target that is
// renamed onto it by close(), so a crash or an exception never leaves a half-written video in place of a good
// one. Destroying the writer without close() discards the temporary file.
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "common/config_json.hpp"

namespace andp::sim {

struct VideoWriterConfig {
  double fps = 30.0;
  bool allow_avi_fallback = true;  // MP4 not available -> write <stem>.avi (path() tells which)
};
ANDP_CONFIG_JSON(VideoWriterConfig, fps, allow_avi_fallback)

class VideoWriter {
 public:
  // Throws std::runtime_error naming the path when no format can be opened or the size/fps is invalid.
  VideoWriter(const std::string& path, int width, int height, const VideoWriterConfig& config = {});
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // frame: CV_8UC3 BGR (or CV_8UC1 grey, converted) of exactly width x height; otherwise throws.
  void write(const cv::Mat& frame);
  // Finalises the file and renames it onto path(). Throws (and removes the temporary) when no frame was
  // written or the rename fails. Idempotent.
  void close();

  const std::string& path() const { return path_; }  // final path: the requested one, or its .avi fallback
  const std::string& fourcc() const { return fourcc_; }
  int frames_written() const { return frames_; }

 private:
  cv::VideoWriter writer_;
  std::string path_, tmp_path_, fourcc_;
  int width_, height_;
  int frames_ = 0;
  bool closed_ = false;
  cv::Mat bgr_;  // conversion buffer for grey frames
};

}  // namespace andp::sim
