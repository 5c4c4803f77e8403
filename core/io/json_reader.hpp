#pragma once
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/io/units.hpp"
#include "core/model/vec.hpp"

namespace ff::io {

using nlohmann::json;

// Bad input (a case file, snapshot, checkpoint, run.json, the results database): names where,
// the file and/or the JSON path ("case.json: $.blade.gap"), and what is allowed.
class InputError : public std::runtime_error {
 public:
  InputError(const std::string& path, const std::string& what)
      : std::runtime_error(path + ": " + what), path_(path), reason_(what) {}
  const std::string& path() const { return path_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string path_, reason_;
};

struct Range {
  std::optional<double> min, max;  // bounds
  bool min_open = false, max_open = false;
  std::string describe() const;
  bool contains(double v) const;
};
inline Range positive() { return {0.0, std::nullopt, true, false}; }
inline Range non_negative() { return {0.0, std::nullopt, false, false}; }

// Case files take a number or a string with a unit; the files fineflow writes (snapshots, the
// exported world, checkpoints) hold plain SI numbers only.
enum class Units { allowed, si_only };

// Reads one JSON object: every key read is checked for type, unit and range, and written in
// SI (defaults filled in) to `canonical`; finish() refuses keys nobody read.
class ObjectReader {
 public:
  ObjectReader(const json& object, std::string path, json& canonical, Units units = Units::allowed);
  ObjectReader(const ObjectReader&) = delete;

  bool has(const std::string& key) const { return object_.contains(key); }
  bool has_object(const std::string& key) const { return has(key) && object_.at(key).is_object(); }
  const std::string& path() const { return path_; }
  Units units() const { return units_; }
  std::string path_of(const std::string& key) const { return path_ + "." + key; }

  double number(const std::string& key, Dimension d, std::optional<double> fallback = {},
                Range range = {});
  Vec3 vector(const std::string& key, Dimension d, std::optional<Vec3> fallback = {});
  std::int64_t integer(const std::string& key, std::optional<std::int64_t> fallback = {},
                       Range range = {});
  bool boolean(const std::string& key, std::optional<bool> fallback = {});
  std::string text(const std::string& key, std::optional<std::string> fallback = {},
                   const std::vector<std::string>& allowed = {});
  std::array<bool, 3> flags3(const std::string& key, std::array<bool, 3> fallback);
  // Whether `key` is there and null (the stored forms' "never", e.g. a motion's end).
  bool null(const std::string& key);

  // Sub-object and array access: the caller reads them with their own readers.
  const json* object(const std::string& key, bool required);
  const json* array(const std::string& key, bool required);
  json& canonical_slot(const std::string& key) { return canonical_[key]; }

  void finish() const;

 private:
  const json& get(const std::string& key) const;
  double scalar(const json& value, const std::string& path, Dimension d) const;

  const json& object_;
  std::string path_;
  json& canonical_;
  Units units_;
  std::set<std::string> read_;
};

// Parses a file as JSON; a missing or malformed file is an InputError naming it, a syntax error
// with its line and column, a key given twice in one object with its JSON path.
json load_json_file(const std::string& file);
// The same for text read from `file` (the name the errors give).
json parse_json_text(const std::string& text, const std::string& file);
// `text` with every byte that is not part of well-formed UTF-8 (or is a control character)
// written as \xNN: for messages that quote a file's bytes.
std::string printable(const std::string& text);

// ---- 3-vector: [x, y, z]

json vec3_json(const Vec3& v);
// An array of 3 numbers (the SI numbers fineflow writes); else an InputError at `path`.
// With `scalar`, each element is read by it at `path[k]` instead: the case files' reader
// (ObjectReader::vector) passes its own, which also takes a string with a unit.
using ScalarReader = std::function<double(const json& value, const std::string& path)>;
Vec3 read_vec3(const json& j, const std::string& path, const ScalarReader* scalar = nullptr);
// An array of 3-vectors; an error names the element (`path[i]`).
std::vector<Vec3> read_vec3_list(const json& list, const std::string& path);

}  // namespace ff::io
