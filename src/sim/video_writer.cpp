#include "sim/video_writer.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <unistd.h>
#include <opencv2/imgproc.hpp>

namespace andp::sim {

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// "<dir>/run.mp4" -> "<dir>/run"; the extension is whatever follows the last '.' of the file name.
std::string strip_extension(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return path;
  return path.substr(0, dot);
}

// The container follows the extension, so the temporary keeps it: "<stem>.tmp-<pid><ext>".
std::string temporary_name(const std::string& final_path, const std::string& ext) {
  return strip_extension(final_path) + ".tmp-" + std::to_string(::getpid()) + ext;
}

}  // namespace

VideoWriter::VideoWriter(const std::string& path, int width, int height, const VideoWriterConfig& config)
    : width_(width), height_(height) {
  if (width <= 0 || height <= 0) {
    throw std::runtime_error("VideoWriter '" + path + "': frame size " + std::to_string(width) + "x" +
                             std::to_string(height) + " is not positive");
  }
  if (!(config.fps > 0.0) || !std::isfinite(config.fps)) {
    throw std::runtime_error("VideoWriter '" + path + "': fps " + std::to_string(config.fps) +
                             " is not positive");
  }
  const cv::Size size(width, height);
  const bool want_mp4 = ends_with(path, ".mp4") || ends_with(path, ".MP4");
  if (want_mp4) {
    tmp_path_ = temporary_name(path, ".mp4");
    // H.264 ('avc1': browsers and slide software play it) where OpenCV's FFmpeg backend has an encoder
    // (libx264 in Debian's build; it needs even frame sizes), else MPEG-4 part 2 ('mp4v'), which players but
    // not browsers decode.
    const bool even = width % 2 == 0 && height % 2 == 0;
    for (const char* code : {"avc1", "mp4v"}) {
      if (code[0] == 'a' && !even) continue;
      if (writer_.open(tmp_path_, cv::CAP_FFMPEG, cv::VideoWriter::fourcc(code[0], code[1], code[2], code[3]),
                       config.fps, size, true)) {
        path_ = path;
        fourcc_ = code;
        return;
      }
      std::remove(tmp_path_.c_str());
    }
    if (!config.allow_avi_fallback) {
      throw std::runtime_error("VideoWriter '" + path +
                               "': this OpenCV build cannot write MP4 (avc1 or mp4v)");
    }
  }
  path_ = want_mp4 || !ends_with(path, ".avi") ? strip_extension(path) + ".avi" : path;
  tmp_path_ = temporary_name(path_, ".avi");
  if (!writer_.open(tmp_path_, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), config.fps, size, true)) {
    std::remove(tmp_path_.c_str());
    throw std::runtime_error("VideoWriter '" + path + "': cannot open a video for writing (tried " +
                             (want_mp4 ? std::string("MP4/mp4v and ") : std::string()) + "AVI/MJPG at '" +
                             tmp_path_ + "'; does the folder exist and is it writable?)");
  }
  fourcc_ = "MJPG";
}

VideoWriter::~VideoWriter() {
  if (!closed_) {
    writer_.release();
    std::remove(tmp_path_.c_str());
  }
}

void VideoWriter::write(const cv::Mat& frame) {
  if (closed_) throw std::runtime_error("VideoWriter '" + path_ + "': write after close");
  if (frame.cols != width_ || frame.rows != height_) {
    throw std::runtime_error("VideoWriter '" + path_ + "': frame " + std::to_string(frames_) + " is " +
                             std::to_string(frame.cols) + "x" + std::to_string(frame.rows) + ", expected " +
                             std::to_string(width_) + "x" + std::to_string(height_));
  }
  if (frame.type() == CV_8UC3) {
    writer_.write(frame);
  } else if (frame.type() == CV_8UC1) {
    cv::cvtColor(frame, bgr_, cv::COLOR_GRAY2BGR);
    writer_.write(bgr_);
  } else {
    throw std::runtime_error("VideoWriter '" + path_ + "': frame " + std::to_string(frames_) +
                             " is not 8-bit BGR or grey (OpenCV type " + std::to_string(frame.type()) + ")");
  }
  ++frames_;
}

void VideoWriter::close() {
  if (closed_) return;
  closed_ = true;
  writer_.release();
  if (frames_ == 0) {
    std::remove(tmp_path_.c_str());
    throw std::runtime_error("VideoWriter '" + path_ + "': no frames were written; nothing saved");
  }
  if (std::rename(tmp_path_.c_str(), path_.c_str()) != 0) {
    std::remove(tmp_path_.c_str());
    throw std::runtime_error("VideoWriter '" + path_ + "': cannot rename the temporary file '" + tmp_path_ +
                             "' onto it");
  }
}

}  // namespace andp::sim
