#pragma once
// The demonstration CSV file: strict reading and exact writing of a DemoSet. Format reference:
// docs/demo_format.md.
//
// CSV format (UTF-8, comma separated, no quoting):
//   # comment lines ('#' as first non-blank character) and blank lines are ignored anywhere
//   demo,t,x,y,image          <- header: first non-comment line
//   1,0.0,-40.5,12.25,img/1_0000.png
//   1,0.01,-40.4,12.20,img/1_0001.png
//   ...
// - The first two header names are exactly `demo` and `t`; every other name is non-empty and unique.
// - Columns whose names start with `image` are string columns (a path relative to the CSV file, say); all
//   other columns after `t` are state columns, in header order: x = [x_c, x_nc], the first d_c of them are
//   the controlled part. The column named exactly `image` fills Demonstration::images; other `image*`
//   columns fill Demonstration::extra_images (names in DemoSet::extra_image_names).
// - Each row: integer demo id, time [s], then one field per column. Rows of a demo are contiguous, its
//   time strictly increasing; ids need not be consecutive but each appears in one block only; a demo has
//   at least 2 samples. Numbers must be finite. String fields must be non-empty.
// Every violation throws std::runtime_error "<file>:<line>: <problem>".
#include <string>

#include "andp/data/demonstrations.hpp"

namespace andp {

// Reads and validates a demonstration CSV. Throws std::runtime_error naming file and line on any defect.
DemoSet load_demo_csv(const std::string& path);
// The same for the content of a file: `source` names it in DemoSet::source and in every error message.
DemoSet parse_demo_csv(std::string text, const std::string& source);

// Writes `set` in the format above, atomically (write_file_atomic). Doubles are written in the shortest
// form that parses back to the same bits (at most 17 significant digits), so save -> load is exact.
// Velocities are not written (they are derived data). Throws std::runtime_error if `set` is inconsistent
// (the checks of validate_demo_set) or a string field holds a comma, quote, newline or is empty.
void save_demo_csv(const std::string& path, const DemoSet& set);

// Checks the invariants load_demo_csv guarantees (sizes, finite values, increasing time, >= 2 samples,
// unique ids, names). Throws std::runtime_error naming set.source, the demo id and the problem.
void validate_demo_set(const DemoSet& set);

}  // namespace andp
