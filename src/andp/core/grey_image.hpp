#pragma once
// A view of an 8-bit grey picture (a camera frame, a PNG read from disk): no ownership, no copy, no
// dependency on an image library. Row r starts at data + r * stride; pixel (r, c) is data[r * stride + c].
#include <cstdint>
#include <vector>

namespace andp {

struct GreyImage {
  const std::uint8_t* data = nullptr;
  int height = 0, width = 0;
  int stride = 0;  // bytes from one row to the next (>= width)
};

// An owned 8-bit grey picture, rows contiguous (stride == width).
struct GreyPicture {
  int height = 0, width = 0;
  std::vector<std::uint8_t> data;  // height * width, row-major
  GreyImage view() const { return {data.data(), height, width, width}; }
};

}  // namespace andp
