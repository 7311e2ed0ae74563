#pragma once
// Images of a demonstration set, and the multi-task image data set (docs/multitask_dataset.md).
//
// Pictures are kept as read: 8-bit grey, one per sample, in the order of stack(set, d_c) (demos in set
// order, samples in time order; after estimate_velocities the images are trimmed together with the states,
// so call load_images after trimming to stay aligned). The network sees them through network_pixels
// (methods/image_input.hpp), the same conversion the control loop applies to camera frames.
//
// Grey conversion: an 8-bit grey PNG is used as is. A colour image (BGR, or BGRA with every alpha 255) is
// converted with grey = 0.299 R + 0.587 G + 0.114 B (cv::cvtColor, OpenCV's rounded fixed-point weights,
// the same the renderer uses) unless ImageLoadConfig::accept_colour is false, in which case it is rejected.
// Transparent pixels (alpha < 255) and bit depths other than 8 are always rejected: there is no honest
// grey value for them.
//
// Every defect throws std::runtime_error "<csv>: demo <id>, sample <j> (t = <t> s): <file>: <problem>".
//
// Defined in the target andp_images (installed andp::images), which links OpenCV; the learner andp does not.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/core/grey_image.hpp"
#include "andp/core/types.hpp"
#include "andp/data/demonstrations.hpp"
#include "common/config_json.hpp"

namespace andp {

struct ImageLoadConfig {
  int width = 64;  // expected image size (pixels); 0 = take it from the first image, all others must match
  int height = 64;
  bool accept_colour = true;  // false: a 3/4-channel image is an error instead of being converted
  std::string base_dir;       // folder the paths are relative to; empty = the folder of set.source
};
ANDP_CONFIG_JSON(ImageLoadConfig, width, height, accept_colour, base_dir)

struct ImageMatrix {
  std::vector<std::uint8_t> grey;  // picture s at grey.data() + s * height * width, rows contiguous
  int width = 0;
  int height = 0;
  int count = 0;                      // pictures (samples)
  GreyImage image(int sample) const;  // throws std::out_of_range
  // Every picture through network_pixels at the network's size: (height * width) x count, in [0, 1].
  Mat network_pixels(int height, int width) const;
};

// Loads the `image` column of all demos (or of those listed by index, as stack(set, d_c, indices)).
// Throws std::runtime_error when the set has no `image` column, a demo's image list does not match its
// sample count, or a file is missing, unreadable, of the wrong size, bit depth or transparency.
// Throws std::invalid_argument for a bad demo index or a negative configured size.
ImageMatrix load_images(const DemoSet& set, const ImageLoadConfig& config = {});
ImageMatrix load_images(const DemoSet& set, const std::vector<int>& demo_indices,
                        const ImageLoadConfig& config = {});

// The largest picture decoded (4096 x 4096) and the largest image file read: a 1.5 MB PNG can claim
// 20000 x 20000 pixels, 6.7 GB decoded.
inline constexpr std::int64_t kMaxImagePixels = 4096ll * 4096;
inline constexpr std::uintmax_t kMaxImageFileBytes = 64ull << 20;

// The format and size an image file's header claims (PNG, JPEG, BMP, PNM), read before decoding;
// known_format false for anything else.
struct ImageHeader {
  bool known_format = false;
  int width = 0, height = 0;
};
ImageHeader read_image_header(const std::string& file_bytes);

// One image file as an 8-bit grey picture, with the conversion rules above. `context` prefixes error
// messages. expect_width/height 0 accept any size.
GreyPicture load_grey_image(const std::string& path, int expect_width, int expect_height, bool accept_colour,
                            const std::string& context);

// ---- The multi-task data set folder (written by build/bin/make_multitask_dataset) ----
//   <dir>/dataset.json        format, image size, demos (id, task, samples), config, seed, provenance
//   <dir>/demos.csv           demo format: demo,t,x,y,z,image (TCP position, m; image path)
//   <dir>/joint_states.csv    demo format: demo,t,qpos0..qpos<nq-1> (full MuJoCo qpos at each sample)
//   <dir>/images/<demo>/<step>.png   64x64 8-bit grey hand-camera image at that sample's instant
constexpr const char* kMultitaskFormat = "andp-multitask-dataset";
constexpr int kMultitaskFormatVersion = 1;

struct MultitaskDataset {
  std::string dir;
  DemoSet demos;                        // demos.csv (states x, y, z)
  ImageMatrix images;                   // one column per sample of `demos`, stack() order
  std::vector<std::string> task_names;  // per demo of `demos.demos` (same index), e.g. "sine"
  DemoSet joint_states;                 // joint_states.csv, same ids and times as `demos`
  nlohmann::json info;                  // dataset.json as read
};

// Reads and cross-checks a data set folder: dataset.json parses and has this format and version; the CSVs
// load; demo ids, order, sample counts and times agree between dataset.json, demos.csv and
// joint_states.csv; states are exactly x, y, z; every image exists with the recorded size.
// Throws std::runtime_error naming the file and the problem.
MultitaskDataset load_multitask_dataset(const std::string& dir);

}  // namespace andp
