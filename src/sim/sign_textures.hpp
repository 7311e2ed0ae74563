#pragma once
// The task signs of the multi-task scenario: each is a picture of the motion the robot should draw (a sine, a
// straight line, a curve), a thick dark stroke ending in an arrowhead on a light background inside a dark
// frame. Square grey images; strokes scale with the size so they stay distinct at 64x64 through the hand
// camera. A new sign is one more kind in sign_kinds() and one more case in draw_sign().
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace andp::sim {

// The known kinds, in the order used for task labels: {"sine", "line", "curve"}.
const std::vector<std::string>& sign_kinds();

// Draws the sign `kind` as a size x size CV_8UC1 image (background 235, stroke and frame 25).
// Throws std::runtime_error for an unknown kind (the message lists the known ones) or size < 32.
cv::Mat draw_sign(const std::string& kind, int size);

// Writes draw_sign(kind, size) as a grey PNG at `path` (temporary file + rename, so a failed write never
// leaves a truncated texture). Throws std::runtime_error naming the path when it cannot be written.
void write_sign_texture(const std::string& kind, const std::string& path, int size);

}  // namespace andp::sim
