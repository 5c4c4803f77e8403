#include "core/io/json_reader.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>

namespace ff::io {

std::string Range::describe() const {
  std::ostringstream s;
  if (min && max) s << (min_open ? "(" : "[") << *min << ", " << *max << (max_open ? ")" : "]");
  else if (min) s << (min_open ? "> " : ">= ") << *min;
  else if (max) s << (max_open ? "< " : "<= ") << *max;
  else s << "any value";
  return s.str();
}

bool Range::contains(double v) const {
  if (min && (min_open ? !(v > *min) : !(v >= *min))) return false;
  if (max && (max_open ? !(v < *max) : !(v <= *max))) return false;
  return true;
}

ObjectReader::ObjectReader(const json& object, std::string path, json& canonical, Units units)
    : object_(object), path_(std::move(path)), canonical_(canonical), units_(units) {
  if (!object_.is_object()) throw InputError(path_, "must be an object");
  if (!canonical_.is_object()) canonical_ = json::object();
}

const json& ObjectReader::get(const std::string& key) const { return object_.at(key); }

double ObjectReader::scalar(const json& value, const std::string& path, Dimension d) const {
  if (value.is_number()) return value.get<double>();
  if (units_ == Units::si_only) throw InputError(path, std::string("must be a number (SI, ") + dimension_name(d) + ")");
  if (value.is_string()) {
    try {
      return parse_quantity(value.get<std::string>(), d, true);
    } catch (const std::invalid_argument& e) {
      throw InputError(path, e.what());
    }
  }
  throw InputError(path, std::string("must be a number (SI) or a string with a unit of ") +
                            dimension_name(d) + " (" + allowed_units(d) + ")");
}

double ObjectReader::number(const std::string& key, Dimension d, std::optional<double> fallback,
                            Range range) {
  read_.insert(key);
  double v;
  if (!has(key)) {
    if (!fallback) throw InputError(path_of(key), std::string("is required (") + dimension_name(d) + ")");
    v = *fallback;
  } else {
    v = scalar(get(key), path_of(key), d);
  }
  if (!std::isfinite(v)) throw InputError(path_of(key), "must be finite");
  if (!range.contains(v)) {
    std::ostringstream s;
    s << "is " << v << ", allowed " << range.describe() << " (SI units)";
    throw InputError(path_of(key), s.str());
  }
  canonical_[key] = v;
  return v;
}

Vec3 ObjectReader::vector(const std::string& key, Dimension d, std::optional<Vec3> fallback) {
  read_.insert(key);
  Vec3 v;
  if (!has(key)) {
    if (!fallback)
      throw InputError(path_of(key), units_ == Units::si_only ? "is required (an array of 3 numbers)"
                                                              : "is required (an array of 3 values)");
    v = *fallback;
  } else if (units_ == Units::si_only) {
    v = read_vec3(get(key), path_of(key));
  } else {
    const ScalarReader with_units = [&](const json& value, const std::string& path) { return scalar(value, path, d); };
    v = read_vec3(get(key), path_of(key), &with_units);
  }
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(v[k])) throw InputError(path_of(key), "must be finite");
  canonical_[key] = vec3_json(v);
  return v;
}

std::int64_t ObjectReader::integer(const std::string& key, std::optional<std::int64_t> fallback,
                                   Range range) {
  read_.insert(key);
  std::int64_t v;
  if (!has(key)) {
    if (!fallback) throw InputError(path_of(key), "is required (an integer)");
    v = *fallback;
  } else {
    const json& value = get(key);
    if (!value.is_number_integer()) throw InputError(path_of(key), "must be an integer");
    v = value.get<std::int64_t>();
  }
  if (!range.contains(double(v)))
    throw InputError(path_of(key), "is " + std::to_string(v) + ", allowed " + range.describe());
  canonical_[key] = v;
  return v;
}

bool ObjectReader::boolean(const std::string& key, std::optional<bool> fallback) {
  read_.insert(key);
  bool v;
  if (!has(key)) {
    if (!fallback) throw InputError(path_of(key), "is required (true or false)");
    v = *fallback;
  } else {
    if (!get(key).is_boolean()) throw InputError(path_of(key), "must be true or false");
    v = get(key).get<bool>();
  }
  canonical_[key] = v;
  return v;
}

std::string ObjectReader::text(const std::string& key, std::optional<std::string> fallback,
                               const std::vector<std::string>& allowed) {
  read_.insert(key);
  std::string v;
  if (!has(key)) {
    if (!fallback) throw InputError(path_of(key), "is required (a string)");
    v = *fallback;
  } else {
    if (!get(key).is_string()) throw InputError(path_of(key), "must be a string");
    v = get(key).get<std::string>();
  }
  if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + ("\"" + a + "\"");
    throw InputError(path_of(key), "is \"" + v + "\", allowed: " + list);
  }
  canonical_[key] = v;
  return v;
}

std::array<bool, 3> ObjectReader::flags3(const std::string& key, std::array<bool, 3> fallback) {
  read_.insert(key);
  std::array<bool, 3> v = fallback;
  if (has(key)) {
    const json& a = get(key);
    if (!a.is_array() || a.size() != 3) throw InputError(path_of(key), "must be an array of 3 booleans");
    for (int k = 0; k < 3; ++k) {
      if (!a[k].is_boolean()) throw InputError(path_of(key) + "[" + std::to_string(k) + "]", "must be true or false");
      v[k] = a[k].get<bool>();
    }
  }
  canonical_[key] = {v[0], v[1], v[2]};
  return v;
}

bool ObjectReader::null(const std::string& key) {
  read_.insert(key);
  return has(key) && get(key).is_null();
}

const json* ObjectReader::object(const std::string& key, bool required) {
  read_.insert(key);
  if (!has(key)) {
    if (required) throw InputError(path_of(key), "is required (an object)");
    return nullptr;
  }
  if (!get(key).is_object()) throw InputError(path_of(key), "must be an object");
  return &get(key);
}

const json* ObjectReader::array(const std::string& key, bool required) {
  read_.insert(key);
  if (!has(key)) {
    if (required) throw InputError(path_of(key), "is required (an array)");
    return nullptr;
  }
  if (!get(key).is_array()) throw InputError(path_of(key), "must be an array");
  return &get(key);
}

void ObjectReader::finish() const {
  for (auto it = object_.begin(); it != object_.end(); ++it)
    if (!read_.count(it.key())) {
      std::string known;
      for (const auto& k : read_) known += (known.empty() ? "" : ", ") + k;
      throw InputError(path_of(it.key()), "unknown key (allowed here: " + known + ")");
    }
}

std::string printable(const std::string& text) {
  // keeps well-formed UTF-8, writes any other byte as \xNN
  std::string out;
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
  for (std::size_t i = 0; i < text.size();) {
    const unsigned char c = byte(i);
    const std::size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xe ? 3 : (c >> 3) == 0x1e ? 4 : 0;
    bool ok = n > 0 && i + n <= text.size() && (n == 1 ? c >= 0x20 || c == '\t' : c >= 0xc2);
    for (std::size_t k = 1; ok && k < n; ++k) ok = (byte(i + k) & 0xc0) == 0x80;
    if (ok) {
      out.append(text, i, n);
      i += n;
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
      ++i;
    }
  }
  return out;
}

namespace {

// Where the parser is, for the callback: one frame per open object or array.
struct Frame {
  bool array = false;
  std::size_t index = 0;    // array: the element being read
  std::string key;          // object: the key being read
  std::set<std::string> keys;
};

std::string path_of(const std::vector<Frame>& frames) {
  std::string path = "$";
  for (std::size_t i = 0; i + 1 < frames.size(); ++i)
    path += frames[i].array ? "[" + std::to_string(frames[i].index) + "]" : "." + frames[i].key;
  return path;
}

}  // namespace

json parse_json_text(const std::string& text, const std::string& file) {
  // nlohmann::json keeps the last of two equal keys; a case file that says a thing twice is
  // refused instead, naming where
  std::vector<Frame> frames;
  const auto element_done = [&] {
    if (!frames.empty() && frames.back().array) ++frames.back().index;
  };
  const json::parser_callback_t check = [&](int, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start: frames.emplace_back(); break;
      case json::parse_event_t::array_start: frames.emplace_back().array = true; break;
      case json::parse_event_t::key: {
        Frame& f = frames.back();
        f.key = parsed.get<std::string>();
        if (!f.keys.insert(f.key).second)
          throw InputError(file + ": " + path_of(frames) + "." + printable(f.key),
                           "duplicate key (a JSON object holds each key once; the file gives it twice)");
        break;
      }
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        frames.pop_back();
        element_done();
        break;
      case json::parse_event_t::value: element_done(); break;
    }
    return true;
  };
  try {
    return json::parse(text, check);
  } catch (const json::parse_error& e) {
    // line and column of the byte the parser stopped at (e.byte counts from 1)
    const std::size_t stop = std::min<std::size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    const std::size_t line = 1 + std::size_t(std::count(text.begin(), text.begin() + stop, '\n'));
    const std::size_t line_start = text.rfind('\n', stop == 0 ? 0 : stop - 1);
    const std::size_t column = stop - (line_start == std::string::npos || stop == 0 ? 0 : line_start + 1) + 1;
    std::string detail = e.what();
    // nlohmann's own prefix ("[json.exception.parse_error.101] parse error at line 1, column 2: ")
    if (const auto at = detail.find(": "); detail.rfind("[json.exception", 0) == 0 && at != std::string::npos)
      detail = detail.substr(at + 2);
    const std::string where = "line " + std::to_string(line) + ", column " + std::to_string(column);
    if (detail.find("ill-formed UTF-8") != std::string::npos)
      throw InputError(file, "is not valid UTF-8 at " + where + " (a JSON file is UTF-8 text)");
    throw InputError(file, "is not valid JSON at " + where + ": " + printable(detail));
  }
}

json load_json_file(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file, "cannot open the file");
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (in.bad()) throw InputError(file, "cannot read the file");
  return parse_json_text(text, file);
}

// ---- 3-vector: [x, y, z]

json vec3_json(const Vec3& v) { return {v[0], v[1], v[2]}; }

Vec3 read_vec3(const json& j, const std::string& path, const ScalarReader* scalar) {
  // "values" where a unit string may stand for a number
  const char* shape = scalar ? "must be an array of 3 values" : "must be an array of 3 numbers";
  if (!j.is_array() || j.size() != 3) throw InputError(path, shape);
  Vec3 v;
  for (int k = 0; k < 3; ++k) {
    if (scalar) {
      v[k] = (*scalar)(j[k], path + "[" + std::to_string(k) + "]");
    } else {
      if (!j[k].is_number()) throw InputError(path, shape);
      v[k] = j[k].get<double>();
    }
  }
  return v;
}

std::vector<Vec3> read_vec3_list(const json& list, const std::string& path) {
  if (!list.is_array()) throw InputError(path, "must be an array of 3-vectors");
  std::vector<Vec3> out;
  out.reserve(list.size());
  // the element's path is built only for an error: a checkpoint holds millions of these
  for (std::size_t i = 0; i < list.size(); ++i) {
    const json& e = list[i];
    if (e.is_array() && e.size() == 3 && e[0].is_number() && e[1].is_number() && e[2].is_number())
      out.emplace_back(e[0].get<double>(), e[1].get<double>(), e[2].get<double>());
    else
      out.push_back(read_vec3(e, path + "[" + std::to_string(i) + "]"));
  }
  return out;
}

}  // namespace ff::io
