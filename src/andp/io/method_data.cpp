#include "andp/io/method_data.hpp"

namespace andp {

MethodData method_data_for(const PreparedData& data, const std::optional<ImageLoadConfig>& images,
                           const ImageLearnerConfig& image) {
  MethodData md = state_method_data(data);
  if (!images) return md;
  const ImageMatrix pictures = load_images(data.demos, *images);
  md.pixels = pictures.network_pixels(image.cnn.height, image.cnn.width);
  md.x = data.x.topRows(data.xdot.rows());
  return md;
}

}  // namespace andp
