#pragma once
// The plotting component (andp::plot, target andp_plot): the figures (figures.hpp) and the drawing library
// they are drawn with (canvas.hpp), for callers that draw figures of their own beside them.
#include "andp/plot/canvas.hpp"
#include "andp/plot/figures.hpp"
