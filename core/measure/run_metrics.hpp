#pragma once
#include <string>

#include "core/cases/case_file.hpp"
#include "core/io/json_reader.hpp"

namespace ff::measure {

// metrics.json of a run folder (docs/formats.md, docs/metrics.md): reads RUN_DIR/case.json,
// RUN_DIR/run.json and the stage snapshots RUN_DIR/snapshots/<stage>.csv. Stages without a
// snapshot are skipped and listed under "missing_stages"; a failed run is measured on the
// stages it wrote. Bad input throws io::InputError naming the file and field.
io::json run_metrics(const std::string& run_dir);

// Computes and writes it atomically to `out_file` (empty: RUN_DIR/metrics.json); returns it.
io::json write_run_metrics(const std::string& run_dir, const std::string& out_file);

// The run's headline values as text, one line each, for `fineflow metrics` to print: from the
// table of the case's type (one overload per type, so a new type cannot go without one), the
// values the study compares with the paper (pipeline/quantities.py) and what explains them, each as
// metric@stage of `doc` (the run's metrics.json), its value (lengths in um), or why it has none
// (undefined: the metric's note; not measured: the stage has no snapshot).
std::string headline_text(const cases::CaseFile& c, const io::json& doc);

// The case a run folder holds (RUN_DIR/case.json), as run_metrics reads it.
cases::CaseFile folder_case(const std::string& run_dir);

}  // namespace ff::measure
