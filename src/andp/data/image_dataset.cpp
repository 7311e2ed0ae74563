#include "andp/data/image_dataset.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "andp/data/demo_csv.hpp"
#include "andp/methods/image_input.hpp"
#include "common/input_file.hpp"
#include "common/json_file.hpp"

namespace andp {
namespace fs = std::filesystem;

namespace {

std::string sample_context(const DemoSet& set, const Demonstration& demo, int j) {
  std::ostringstream ss;
  ss << (set.source.empty() ? std::string("<demo set>") : set.source) << ": demo " << demo.id << ", sample "
     << j << " (t = " << demo.t[j] << " s)";
  return ss.str();
}

std::string base_folder(const DemoSet& set, const ImageLoadConfig& config) {
  if (!config.base_dir.empty()) return config.base_dir;
  if (set.source.empty()) return ".";
  const fs::path parent = fs::path(set.source).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

std::uint32_t big_endian(const std::string& b, std::size_t at, int bytes) {
  std::uint32_t v = 0;
  for (int k = 0; k < bytes; ++k) v = (v << 8) | static_cast<unsigned char>(b[at + k]);
  return v;
}

std::uint32_t little_endian(const std::string& b, std::size_t at, int bytes) {
  std::uint32_t v = 0;
  for (int k = bytes - 1; k >= 0; --k) v = (v << 8) | static_cast<unsigned char>(b[at + k]);
  return v;
}

}  // namespace

ImageHeader read_image_header(const std::string& b) {
  ImageHeader h;
  auto clamp = [](std::int64_t v) { return static_cast<int>(std::min<std::int64_t>(v, 1 << 30)); };
  if (b.size() >= 24 && b.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0 && b.compare(12, 4, "IHDR") == 0) {
    h = {true, clamp(big_endian(b, 16, 4)), clamp(big_endian(b, 20, 4))};
  } else if (b.size() >= 26 && b[0] == 'B' && b[1] == 'M') {
    const auto w = static_cast<std::int32_t>(little_endian(b, 18, 4));
    const auto hh = static_cast<std::int32_t>(little_endian(b, 22, 4));  // negative: stored top-down
    h = {true, clamp(std::abs(static_cast<std::int64_t>(w))), clamp(std::abs(static_cast<std::int64_t>(hh)))};
  } else if (b.size() >= 3 && b[0] == '\xFF' && b[1] == '\xD8') {
    // JPEG: walk the segments to the first start-of-frame marker (C0-CF except C4, C8, CC).
    std::size_t at = 2;
    while (at + 9 <= b.size() && b[at] == '\xFF') {
      const unsigned marker = static_cast<unsigned char>(b[at + 1]);
      if (marker == 0xFF) {  // fill byte
        ++at;
        continue;
      }
      if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC) {
        h = {true, clamp(big_endian(b, at + 7, 2)), clamp(big_endian(b, at + 5, 2))};
        break;
      }
      at += 2 + big_endian(b, at + 2, 2);
    }
  } else if (b.size() >= 2 && b[0] == 'P' && b[1] >= '1' && b[1] <= '6') {
    // PNM stores every pixel (at least one bit each): the file size bounds the pixel count.
    std::istringstream in(b.substr(2, 256));
    std::int64_t w = 0, hh = 0;
    in >> w >> hh;  // comments between the fields are rare; a failed read leaves 0 and is refused
    h = {true, clamp(w), clamp(hh)};
  }
  return h;
}

namespace {}  // namespace

GreyPicture load_grey_image(const std::string& path, int expect_width, int expect_height, bool accept_colour,
                            const std::string& context) {
  const std::string where = (context.empty() ? std::string() : context + ": ") + path + ": ";
  std::string bytes;
  try {
    bytes = read_input_file(path, "", kMaxImageFileBytes);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error((context.empty() ? std::string() : context + ": ") + e.what());
  }
  // A small compressed file can hold a huge picture: the size in the header is checked before decoding.
  const ImageHeader header = read_image_header(bytes);
  if (!header.known_format)
    throw std::runtime_error(where + "cannot decode: not a PNG, JPEG, BMP or PNM image");
  if (header.width < 1 || header.height < 1 ||
      static_cast<std::int64_t>(header.width) * header.height > kMaxImagePixels)
    throw std::runtime_error(where + "size " + std::to_string(header.width) + "x" +
                             std::to_string(header.height) + " in the header; at most " +
                             std::to_string(kMaxImagePixels) + " pixels are accepted");
  const cv::Mat raw =
      cv::imdecode(cv::_InputArray(bytes.data(), static_cast<int>(bytes.size())), cv::IMREAD_UNCHANGED);
  if (raw.empty()) throw std::runtime_error(where + "cannot decode (not an image, or corrupt)");
  if (raw.depth() != CV_8U)
    throw std::runtime_error(where + "bit depth is not 8 (OpenCV depth " + std::to_string(raw.depth()) +
                             "); only 8-bit images are accepted");
  if (raw.dims != 2) throw std::runtime_error(where + "not a 2-D image");
  if ((expect_width > 0 && raw.cols != expect_width) || (expect_height > 0 && raw.rows != expect_height))
    throw std::runtime_error(where + "size " + std::to_string(raw.cols) + "x" + std::to_string(raw.rows) +
                             ", expected " + std::to_string(expect_width) + "x" +
                             std::to_string(expect_height));
  cv::Mat grey;
  switch (raw.channels()) {
    case 1:
      grey = raw;
      break;
    case 3:
    case 4: {
      if (!accept_colour)
        throw std::runtime_error(where + "has " + std::to_string(raw.channels()) +
                                 " channels; a grey (1-channel) image is required");
      if (raw.channels() == 4) {
        std::vector<cv::Mat> planes;
        cv::split(raw, planes);
        double alpha_min = 0;
        cv::minMaxLoc(planes[3], &alpha_min);
        if (alpha_min < 255)
          throw std::runtime_error(where + "has transparent pixels (alpha " + std::to_string(int(alpha_min)) +
                                   "); no grey value is defined for them");
        cv::cvtColor(raw, grey, cv::COLOR_BGRA2GRAY);
      } else {
        cv::cvtColor(raw, grey, cv::COLOR_BGR2GRAY);
      }
      break;
    }
    default:
      throw std::runtime_error(where + "has " + std::to_string(raw.channels()) +
                               " channels; expected 1 (grey), 3 (colour) or 4 (opaque colour)");
  }
  GreyPicture out;
  out.height = grey.rows;
  out.width = grey.cols;
  out.data.resize(static_cast<size_t>(out.height) * out.width);
  for (int r = 0; r < out.height; ++r) {
    const unsigned char* row = grey.ptr<unsigned char>(r);
    std::copy(row, row + out.width, out.data.begin() + static_cast<std::ptrdiff_t>(r) * out.width);
  }
  return out;
}

GreyImage ImageMatrix::image(int sample) const {
  if (sample < 0 || sample >= count)
    throw std::out_of_range("ImageMatrix: picture " + std::to_string(sample) + " of " +
                            std::to_string(count));
  const size_t size = static_cast<size_t>(height) * width;
  return {grey.data() + static_cast<size_t>(sample) * size, height, width, width};
}

Mat ImageMatrix::network_pixels(int net_height, int net_width) const {
  Mat out(static_cast<Eigen::Index>(net_height) * net_width, count);
  Vec scratch;
  for (int s = 0; s < count; ++s) andp::network_pixels(image(s), net_height, net_width, scratch, out.col(s));
  return out;
}

ImageMatrix load_images(const DemoSet& set, const ImageLoadConfig& config) {
  std::vector<int> all(set.demos.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  return load_images(set, all, config);
}

ImageMatrix load_images(const DemoSet& set, const std::vector<int>& demo_indices,
                        const ImageLoadConfig& config) {
  if (config.width < 0 || config.height < 0)
    throw std::invalid_argument("load_images: " + describe(config) + ": sizes must be >= 0");
  const std::string source = set.source.empty() ? std::string("<demo set>") : set.source;
  if (!set.has_image_column)
    throw std::runtime_error(source + ": no column named 'image' (the header needs demo,t,<states>,image)");
  long total = 0;
  for (int i : demo_indices) {
    if (i < 0 || i >= static_cast<int>(set.demos.size()))
      throw std::invalid_argument("load_images: demo index " + std::to_string(i) + " out of range [0, " +
                                  std::to_string(set.demos.size()) + ")");
    const Demonstration& demo = set.demos[static_cast<size_t>(i)];
    if (static_cast<int>(demo.images.size()) != demo.samples())
      throw std::runtime_error(source + ": demo " + std::to_string(demo.id) + " has " +
                               std::to_string(demo.images.size()) + " image entries for " +
                               std::to_string(demo.samples()) + " samples");
    total += demo.samples();
  }
  const std::string base = base_folder(set, config);
  ImageMatrix out;
  out.width = config.width;
  out.height = config.height;
  long col = 0;
  for (int i : demo_indices) {
    const Demonstration& demo = set.demos[static_cast<size_t>(i)];
    for (int j = 0; j < demo.samples(); ++j) {
      const std::string& rel = demo.images[static_cast<size_t>(j)];
      const std::string path = fs::path(rel).is_absolute() ? rel : (fs::path(base) / rel).string();
      const GreyPicture picture =
          load_grey_image(path, out.width, out.height, config.accept_colour, sample_context(set, demo, j));
      if (out.count == 0) {  // first image fixes the size when the config leaves it open
        out.width = picture.width;
        out.height = picture.height;
        out.grey.resize(picture.data.size() * static_cast<size_t>(total));
      }
      std::copy(picture.data.begin(), picture.data.end(),
                out.grey.begin() + static_cast<std::ptrdiff_t>(col++ * picture.data.size()));
      out.count = static_cast<int>(col);
    }
  }
  return out;
}

// ---- multi-task data set ----

namespace {

template <typename T>
T get_field(const nlohmann::json& j, const std::string& key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw std::runtime_error(where + ": missing field '" + key + "'");
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(where + ": field '" + key + "' has the wrong type: " + e.what());
  }
}

}  // namespace

MultitaskDataset load_multitask_dataset(const std::string& dir) {
  MultitaskDataset ds;
  ds.dir = dir;
  if (!fs::is_directory(dir)) throw std::runtime_error(dir + ": not a folder");
  const std::string json_path = (fs::path(dir) / "dataset.json").string();
  ds.info = read_json_file(json_path, " (not a multi-task data set folder?)");
  const auto format = get_field<std::string>(ds.info, "format", json_path);
  if (format != kMultitaskFormat)
    throw std::runtime_error(json_path + ": format '" + format + "', expected '" + kMultitaskFormat + "'");
  const int version = get_field<int>(ds.info, "version", json_path);
  if (version != kMultitaskFormatVersion)
    throw std::runtime_error(json_path + ": format version " + std::to_string(version) +
                             ", this reader reads " + std::to_string(kMultitaskFormatVersion));
  const auto image = get_field<nlohmann::json>(ds.info, "image", json_path);
  const int width = get_field<int>(image, "width", json_path + ": image");
  const int height = get_field<int>(image, "height", json_path + ": image");
  if (width <= 0 || height <= 0)
    throw std::runtime_error(json_path + ": image size " + std::to_string(width) + "x" +
                             std::to_string(height) + " is not positive");
  const auto demos_json = get_field<nlohmann::json>(ds.info, "demos", json_path);
  if (!demos_json.is_array() || demos_json.empty())
    throw std::runtime_error(json_path + ": 'demos' must be a non-empty array");

  ds.demos = load_demo_csv((fs::path(dir) / "demos.csv").string());
  const std::string& csv = ds.demos.source;
  if (ds.demos.state_names != std::vector<std::string>{"x", "y", "z"}) {
    std::string names;
    for (const auto& n : ds.demos.state_names) names += (names.empty() ? "" : ",") + n;
    throw std::runtime_error(csv + ": state columns are '" + names + "', expected 'x,y,z'");
  }
  if (ds.demos.demos.size() != demos_json.size())
    throw std::runtime_error(csv + ": " + std::to_string(ds.demos.demos.size()) + " demos, but " + json_path +
                             " lists " + std::to_string(demos_json.size()));
  for (size_t i = 0; i < demos_json.size(); ++i) {
    const std::string where = json_path + ": demos[" + std::to_string(i) + "]";
    const int id = get_field<int>(demos_json[i], "id", where);
    const int samples = get_field<int>(demos_json[i], "samples", where);
    const auto task = get_field<std::string>(demos_json[i], "task", where);
    if (task.empty()) throw std::runtime_error(where + ": empty task name");
    const Demonstration& demo = ds.demos.demos[i];
    if (demo.id != id || demo.samples() != samples)
      throw std::runtime_error(csv + ": demo " + std::to_string(i + 1) + " in the file is id " +
                               std::to_string(demo.id) + " with " + std::to_string(demo.samples()) +
                               " samples, but " + where + " says id " + std::to_string(id) + " with " +
                               std::to_string(samples));
    ds.task_names.push_back(task);
  }

  ds.joint_states = load_demo_csv((fs::path(dir) / "joint_states.csv").string());
  const std::string& jcsv = ds.joint_states.source;
  if (ds.joint_states.demos.size() != ds.demos.demos.size())
    throw std::runtime_error(jcsv + ": " + std::to_string(ds.joint_states.demos.size()) + " demos, " + csv +
                             " has " + std::to_string(ds.demos.demos.size()));
  for (size_t i = 0; i < ds.demos.demos.size(); ++i) {
    const Demonstration& a = ds.demos.demos[i];
    const Demonstration& b = ds.joint_states.demos[i];
    if (a.id != b.id || a.samples() != b.samples() || a.t != b.t)
      throw std::runtime_error(jcsv + ": demo " + std::to_string(b.id) + " (" + std::to_string(b.samples()) +
                               " samples) does not match demo " + std::to_string(a.id) + " of " + csv + " (" +
                               std::to_string(a.samples()) + " samples) in id, length or times");
  }

  ImageLoadConfig cfg;
  cfg.width = width;
  cfg.height = height;
  cfg.accept_colour = false;  // the writer stores grey PNGs: anything else is a corrupted data set
  ds.images = load_images(ds.demos, cfg);
  return ds;
}

}  // namespace andp
