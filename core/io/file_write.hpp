#pragma once
// The one way fineflow's writers put a file on disk and notice when that fails, and the fault
// that test builds inject there on request.
#include <cstdio>
#include <ostream>
#include <string>

namespace ff::io {

// Writes `text` to `file` atomically (FILE.partial, then renamed): a reader sees the old file or
// the new one, never half of one. Throws std::runtime_error naming the file when any part fails.
// `kind` names the file for write_fault (run.json, case.json, checkpoint, metrics.json).
void write_atomically(const std::string& file, const std::string& text, const char* kind);

// Throws if the stream or FILE* saw a failed write (a full disk, a lost mount), naming `file`.
void check_written(std::ostream& out, const std::string& file);
void check_written(std::FILE* out, const std::string& file);

// Test builds (CMake option FINEFLOW_FAULT_INJECTION, on with the verification suites) fail a
// write on request, so a test can check what a failed write leaves behind:
// FINEFLOW_FAIL_WRITE=KIND fails every write of that kind, KIND:N only the Nth (1-based) and
// KIND:N+ the Nth and every later one; several are separated by commas. The kinds: run.json,
// case.json, snapshot, vtk, pvd, series, checkpoint, metrics.json. Throws std::runtime_error
// ("cannot write FILE (...)"), as a real failure of that write would; other builds do nothing.
void write_fault(const char* kind, const std::string& file);

}  // namespace ff::io
