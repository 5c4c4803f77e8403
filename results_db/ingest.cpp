// `fineflow db ingest`: one run folder into the database, in one transaction.
#include <filesystem>
#include <functional>
#include <optional>
#include <regex>
#include <set>

#include "core/io/canonical.hpp"
#include "core/io/json_reader.hpp"
#include "core/io/provenance.hpp"
#include "results_db/results_db.hpp"
#include "results_db/sqlite.hpp"

namespace ff::results_db {

namespace {

using io::json;
namespace fs = std::filesystem;

const char* type_name(const json& v) {
  if (v.is_null()) return "null";
  if (v.is_boolean()) return "a boolean";
  if (v.is_number_integer() || v.is_number_unsigned()) return "an integer";
  if (v.is_number()) return "a number";
  if (v.is_string()) return "a string";
  if (v.is_array()) return "an array";
  return "an object";
}

// Typed reads of one JSON object; every error names the file and the JSON path.
class Fields {
 public:
  Fields(const json& object, std::string file, std::string path)
      : object_(object), file_(std::move(file)), path_(std::move(path)) {
    if (!object_.is_object()) fail(path_, std::string("must be an object, is ") + type_name(object_));
  }

  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw io::CaseError(file_ + ": " + path, what);
  }
  std::string path_of(const std::string& key) const { return path_ + "." + key; }
  const json* find(const std::string& key) const {
    const auto it = object_.find(key);
    return it == object_.end() || it->is_null() ? nullptr : &*it;
  }
  const json& required(const std::string& key) const {
    const json* v = find(key);
    if (!v) fail(path_of(key), "is required");
    return *v;
  }

  std::optional<std::string> optional_text(const std::string& key, const std::set<std::string>& allowed = {}) const {
    const json* v = find(key);
    if (!v) return std::nullopt;
    if (!v->is_string()) fail(path_of(key), std::string("must be a string, is ") + type_name(*v));
    const std::string s = v->get<std::string>();
    if (!allowed.empty() && !allowed.count(s)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "\"" : ", \"") + a + "\"";
      fail(path_of(key), "is \"" + s + "\", allowed: " + list);
    }
    return s;
  }
  std::string text(const std::string& key, const std::set<std::string>& allowed = {}) const {
    required(key);
    auto s = *optional_text(key, allowed);
    if (s.empty()) fail(path_of(key), "must not be empty");
    return s;
  }
  std::optional<double> optional_number(const std::string& key) const {
    const json* v = find(key);
    if (!v) return std::nullopt;
    if (!v->is_number()) fail(path_of(key), std::string("must be a number, is ") + type_name(*v));
    return v->get<double>();
  }
  std::optional<std::int64_t> optional_integer(const std::string& key) const {
    const json* v = find(key);
    if (!v) return std::nullopt;
    if (!v->is_number_integer() && !v->is_number_unsigned())
      fail(path_of(key), std::string("must be an integer, is ") + type_name(*v));
    return v->get<std::int64_t>();
  }
  bool boolean(const std::string& key) const {
    const json& v = required(key);
    if (!v.is_boolean()) fail(path_of(key), std::string("must be true or false, is ") + type_name(v));
    return v.get<bool>();
  }
  // UTC ISO 8601: 2026-12-13T07:32:45Z, fractional seconds and "+00:00" allowed.
  std::optional<std::string> optional_time(const std::string& key) const {
    auto s = optional_text(key);
    static const std::regex utc(R"(\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}(\.\d+)?(Z|\+00:00))");
    if (s && !std::regex_match(*s, utc))
      fail(path_of(key), "is \"" + *s + "\", must be a UTC ISO 8601 time such as 2026-12-13T07:32:45Z");
    return s;
  }
  const json* optional_array(const std::string& key) const {
    const json* v = find(key);
    if (v && !v->is_array()) fail(path_of(key), std::string("must be an array, is ") + type_name(*v));
    return v;
  }

 private:
  const json& object_;
  std::string file_;
  std::string path_;
};

// run.json, checked: the run row and its code version.
struct RunFile {
  json document;
  std::string solver, solver_version, code_version, commit, build_type, compiler, host, case_id, start, status;
  std::optional<std::string> case_type, end, error, stages;
  bool dirty = false;
  std::optional<std::int64_t> threads, steps, particles;
  std::optional<double> wall_seconds, compute_seconds, simulated_time, dt, particle_steps_per_second;
};

RunFile read_run(const std::string& file) {
  RunFile r;
  r.document = io::load_json_file(file);
  const Fields f(r.document, file, "$");
  r.solver = f.text("solver", {"core", "yade"});
  r.solver_version = f.text("solver_version");
  r.code_version = f.text("code_version");
  r.commit = f.optional_text("commit").value_or("");
  r.dirty = f.boolean("dirty");
  r.build_type = f.optional_text("build_type").value_or("");
  r.compiler = f.optional_text("compiler").value_or("");
  r.host = f.optional_text("host").value_or("");
  r.threads = f.optional_integer("threads");
  r.case_id = f.text("case_id");
  r.case_type = f.optional_text("case_type");
  f.required("start");
  r.start = *f.optional_time("start");
  r.end = f.optional_time("end");
  r.status = f.text("status", {"running", "completed", "failed"});
  r.error = f.optional_text("error");
  r.wall_seconds = f.optional_number("wall_seconds");
  r.compute_seconds = f.optional_number("compute_seconds");
  r.simulated_time = f.optional_number("simulated_time");
  r.steps = f.optional_integer("steps");
  r.particles = f.optional_integer("particles");
  r.dt = f.optional_number("dt");
  r.particle_steps_per_second = f.optional_number("particle_steps_per_second");
  if (const json* stages = f.optional_array("stages")) {
    for (std::size_t i = 0; i < stages->size(); ++i)
      if (!(*stages)[i].is_string()) f.fail("$.stages[" + std::to_string(i) + "]", "must be a stage name (a string)");
    r.stages = stages->dump();
  }
  return r;
}

// case.json, checked: the case row and its parameters.
struct CaseFileRow {
  json document;
  std::string case_type;
  std::optional<std::string> name, scale;
  std::optional<std::int64_t> seed;
  std::optional<double> fine_fraction, z0;
};

// Every number found under `key` at any depth of the objects (not inside arrays).
void collect(const json& object, const std::string& key, std::set<double>& numbers, bool& non_number) {
  for (auto it = object.begin(); it != object.end(); ++it) {
    if (it.key() == key) {
      if (it->is_number()) numbers.insert(it->get<double>());
      else non_number = true;
    } else if (it->is_object()) {
      collect(*it, key, numbers, non_number);
    }
  }
}

// The single value of a parameter named `key` anywhere in the case, or none when absent or
// when the case holds several different values (then case_parameters has each).
std::optional<double> single_value(const json& c, const std::string& key) {
  std::set<double> numbers;
  bool non_number = false;
  collect(c, key, numbers, non_number);
  if (numbers.size() != 1 || non_number) return std::nullopt;
  return *numbers.begin();
}

CaseFileRow read_case(const std::string& file, const RunFile& run) {
  CaseFileRow c;
  c.document = io::load_json_file(file);
  const Fields f(c.document, file, "$");
  c.case_type = f.text("case_type");
  if (run.case_type && *run.case_type != c.case_type)
    f.fail("$.case_type", "is \"" + c.case_type + "\" but run.json says \"" + *run.case_type + "\"");
  c.name = f.optional_text("name");
  c.scale = f.optional_text("scale");
  c.seed = f.optional_integer("seed");
  c.fine_fraction = single_value(c.document, "fine_fraction");
  c.z0 = single_value(c.document, "z0");
  return c;
}

std::int64_t code_version_id(sqlite3* db, const RunFile& r) {
  Statement insert(db,
                   "INSERT OR IGNORE INTO code_versions (code_version, commit_sha, dirty, build_type, compiler) "
                   "VALUES (?1, ?2, ?3, ?4, ?5)");
  insert.bind(1, r.code_version).bind(2, r.commit).bind(3, r.dirty ? 1 : 0).bind(4, r.build_type).bind(5, r.compiler);
  insert.run();
  Statement select(db,
                   "SELECT id FROM code_versions WHERE code_version = ?1 AND commit_sha = ?2 AND dirty = ?3 "
                   "AND build_type = ?4 AND compiler = ?5");
  select.bind(1, r.code_version).bind(2, r.commit).bind(3, r.dirty ? 1 : 0).bind(4, r.build_type).bind(5, r.compiler);
  select.step();
  return select.integer(0);
}

void ensure_case(sqlite3* db, const std::string& case_file, const RunFile& run, const CaseFileRow& c) {
  Statement existing(db, "SELECT canonical FROM cases WHERE case_id = ?1");
  existing.bind(1, run.case_id);
  if (existing.step()) {
    // Compared as the case id compares cases: canonical form, numbers to 15 digits.
    if (io::document_digest(json::parse(existing.text(0))) != io::document_digest(c.document))
      throw io::CaseError(case_file, "differs from the case " + run.case_id +
                                         " already in the database: one case id must have one case");
    return;
  }
  Statement insert(db,
                   "INSERT INTO cases (case_id, case_type, name, seed, scale, fine_fraction, z0, canonical) "
                   "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)");
  insert.bind(1, run.case_id).bind(2, c.case_type).bind(3, c.name).bind(4, c.seed).bind(5, c.scale);
  insert.bind(6, c.fine_fraction).bind(7, c.z0).bind(8, c.document.dump());
  insert.run();
  Statement parameter(db, "INSERT INTO case_parameters (case_id, name, value, text) VALUES (?1, ?2, ?3, ?4)");
  // Every scalar by its dotted path; arrays are kept whole, as JSON text.
  std::function<void(const json&, const std::string&)> walk = [&](const json& object, const std::string& prefix) {
    for (auto it = object.begin(); it != object.end(); ++it) {
      const std::string name = prefix.empty() ? it.key() : prefix + "." + it.key();
      const json& v = *it;
      if (v.is_object()) {
        walk(v, name);
        continue;
      }
      parameter.bind(1, run.case_id).bind(2, name);
      if (v.is_number()) parameter.bind(3, v.get<double>());
      else if (v.is_boolean()) parameter.bind(3, v.get<bool>() ? 1.0 : 0.0);
      if (v.is_string()) parameter.bind(4, v.get<std::string>());
      else if (v.is_array()) parameter.bind(4, v.dump());
      parameter.run();
    }
  };
  walk(c.document, "");
}

bool join_study(sqlite3* db, const std::string& study, const std::string& case_id) {
  Statement insert(db, "INSERT OR IGNORE INTO studies (name, created) VALUES (?1, ?2)");
  insert.bind(1, study).bind(2, io::utc_now());
  insert.run();
  Statement member(db, "INSERT OR IGNORE INTO study_cases (study_id, case_id) SELECT id, ?2 FROM studies WHERE name = ?1");
  member.bind(1, study).bind(2, case_id);
  member.run();
  return sqlite3_changes(db) > 0;
}

// Binds the run row's fields (parameters 1..22 of the insert and the update below).
void bind_run(Statement& s, const RunFile& r, std::int64_t version_id, const std::string& run_dir) {
  s.bind(1, r.case_id).bind(2, r.solver).bind(3, r.solver_version).bind(4, version_id).bind(5, r.host);
  s.bind(6, r.threads).bind(7, r.start).bind(8, r.end).bind(9, r.wall_seconds).bind(10, r.compute_seconds);
  s.bind(11, r.steps).bind(12, r.simulated_time).bind(13, r.particles).bind(14, r.dt);
  s.bind(15, r.particle_steps_per_second).bind(16, r.status).bind(17, r.error).bind(18, r.stages);
  s.bind(19, run_dir).bind(20, r.document.dump()).bind(21, io::utc_now());
}

// metrics.json: header checked before the transaction, entries checked as they are inserted
// (an entry malformed half-way rolls the whole run back).
struct MetricsFile {
  std::string file;
  json document;
  std::string code_version, digest;
};

MetricsFile read_metrics_header(const std::string& file, const RunFile& run) {
  MetricsFile m;
  m.file = file;
  m.document = io::load_json_file(file);
  const Fields f(m.document, file, "$");
  f.text("format", {"fineflow-metrics"});
  const json& version = f.required("version");
  if (version != 1) f.fail("$.version", "is " + version.dump() + ", this fineflow reads version 1");
  const std::string case_id = f.text("case_id");
  if (case_id != run.case_id) f.fail("$.case_id", "is \"" + case_id + "\" but run.json says \"" + run.case_id + "\"");
  const std::string solver = f.text("solver", {"core", "yade"});
  if (solver != run.solver) f.fail("$.solver", "is \"" + solver + "\" but run.json says \"" + run.solver + "\"");
  if (const auto t = f.optional_text("case_type"); t && run.case_type && *t != *run.case_type)
    f.fail("$.case_type", "is \"" + *t + "\" but run.json says \"" + *run.case_type + "\"");
  m.code_version = f.text("code_version");
  if (!f.find("metrics")) f.fail("$.metrics", "is required (an array, possibly empty)");
  f.optional_array("metrics");
  f.optional_array("series");
  m.digest = io::document_digest(m.document);
  return m;
}

std::string checked_name(const Fields& f, const std::string& key) {
  const std::string name = f.text(key);
  static const std::regex snake("[a-z][a-z0-9_]*");
  if (!std::regex_match(name, snake)) f.fail(f.path_of(key), "is \"" + name + "\", names are snake_case ([a-z][a-z0-9_]*)");
  return name;
}

// Inserts the metrics and series of one run; returns their counts.
std::pair<std::size_t, std::size_t> insert_metrics(sqlite3* db, std::int64_t run_id, const MetricsFile& m) {
  Statement metric(db, "INSERT INTO metrics (run_id, name, stage, value, unit, note) VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
  const json& metrics = m.document["metrics"];
  for (std::size_t i = 0; i < metrics.size(); ++i) {
    const std::string path = "$.metrics[" + std::to_string(i) + "]";
    const Fields f(metrics[i], m.file, path);
    const std::string name = checked_name(f, "name"), stage = f.text("stage");
    if (!f.find("value") && !metrics[i].contains("value"))
      f.fail(f.path_of("value"), "is required (a number, or null when undefined)");
    metric.bind(1, run_id).bind(2, name).bind(3, stage).bind(4, f.optional_number("value"));
    metric.bind(5, f.text("unit")).bind(6, f.optional_text("note"));
    try {
      metric.run();
    } catch (const SqlError& e) {
      if (e.code() != SQLITE_CONSTRAINT) throw;
      metric.reset();
      f.fail(path, "repeats (name, stage) = (" + name + ", " + stage + "); each must be unique");
    }
  }
  std::size_t n_series = 0;
  if (m.document.contains("series") && !m.document["series"].is_null()) {
    Statement series(db, "INSERT INTO series (run_id, name, stage, x_unit, unit, note) VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
    Statement point(db, "INSERT INTO series_points (series_id, idx, x, value) VALUES (?1, ?2, ?3, ?4)");
    const json& all = m.document["series"];
    for (std::size_t i = 0; i < all.size(); ++i) {
      const std::string path = "$.series[" + std::to_string(i) + "]";
      const Fields f(all[i], m.file, path);
      const std::string name = checked_name(f, "name"), stage = f.text("stage");
      series.bind(1, run_id).bind(2, name).bind(3, stage).bind(4, f.text("x_unit")).bind(5, f.text("unit"));
      series.bind(6, f.optional_text("note"));
      try {
        series.run();
      } catch (const SqlError& e) {
        if (e.code() != SQLITE_CONSTRAINT) throw;
        series.reset();
        f.fail(path, "repeats (name, stage) = (" + name + ", " + stage + "); each must be unique");
      }
      const std::int64_t series_id = sqlite3_last_insert_rowid(db);
      const json* x = f.optional_array("x");
      const json* value = f.optional_array("value");
      if (!x) f.fail(f.path_of("x"), "is required (an array of numbers)");
      if (!value) f.fail(f.path_of("value"), "is required (an array of numbers or nulls)");
      if (x->size() != value->size())
        f.fail(path, "x has " + std::to_string(x->size()) + " entries but value has " + std::to_string(value->size()));
      for (std::size_t k = 0; k < x->size(); ++k) {
        const json& xk = (*x)[k];
        const json& vk = (*value)[k];
        if (!xk.is_number()) f.fail(f.path_of("x") + "[" + std::to_string(k) + "]", std::string("must be a number, is ") + type_name(xk));
        if (!vk.is_number() && !vk.is_null())
          f.fail(f.path_of("value") + "[" + std::to_string(k) + "]", std::string("must be a number or null, is ") + type_name(vk));
        point.bind(1, series_id).bind(2, static_cast<std::int64_t>(k)).bind(3, xk.get<double>());
        if (vk.is_number()) point.bind(4, vk.get<double>());
        point.run();
      }
      ++n_series;
    }
  }
  return {metrics.size(), n_series};
}

}  // namespace

IngestResult Database::ingest(const std::string& run_dir, const std::string& study) {
  const fs::path dir(run_dir);
  if (!fs::is_directory(dir)) throw io::CaseError(run_dir, "is not a run folder (no such directory)");
  const std::string run_dir_absolute = fs::absolute(dir).lexically_normal().string();
  const std::string case_file = (dir / "case.json").string();
  const std::string metrics_file = (dir / "metrics.json").string();

  // Everything that can be checked without the database is checked before the transaction.
  const RunFile run = read_run((dir / "run.json").string());
  const CaseFileRow c = read_case(case_file, run);
  std::optional<MetricsFile> metrics;
  if (fs::exists(metrics_file)) metrics = read_metrics_header(metrics_file, run);

  IngestResult result;
  result.case_id = run.case_id;
  result.solver = run.solver;
  result.status = run.status;
  result.has_metrics = metrics.has_value();

  exec(db_, "BEGIN IMMEDIATE");  // take the write lock now: no deadlock on upgrade
  try {
    const std::int64_t version_id = code_version_id(db_, run);
    ensure_case(db_, case_file, run, c);
    if (!study.empty()) result.joined_study = join_study(db_, study, run.case_id);

    Statement find(db_,
                   "SELECT id, run_json, run_dir, metrics_digest FROM runs WHERE case_id = ?1 AND solver = ?2 "
                   "AND code_version_id = ?3 AND host = ?4 AND started = ?5");
    find.bind(1, run.case_id).bind(2, run.solver).bind(3, version_id).bind(4, run.host).bind(5, run.start);
    const std::optional<std::string> digest = metrics ? std::optional(metrics->digest) : std::nullopt;
    bool replace_metrics = true;
    if (!find.step()) {
      Statement insert(db_,
                       "INSERT INTO runs (case_id, solver, solver_version, code_version_id, host, threads, started, "
                       "ended, wall_seconds, compute_seconds, steps, simulated_time, particles, dt, "
                       "particle_steps_per_second, status, error, stages, run_dir, run_json, ingested) "
                       "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, "
                       "?19, ?20, ?21)");
      bind_run(insert, run, version_id, run_dir_absolute);
      insert.run();
      result.run_id = sqlite3_last_insert_rowid(db_);
      result.outcome = IngestResult::Outcome::added;
    } else {
      result.run_id = find.integer(0);
      const bool run_changed = find.text(1) != run.document.dump() || find.text(2) != run_dir_absolute;
      replace_metrics = find.optional_text(3) != digest;
      find.reset();
      if (run_changed || replace_metrics) {
        Statement update(db_,
                         "UPDATE runs SET case_id = ?1, solver = ?2, solver_version = ?3, code_version_id = ?4, "
                         "host = ?5, threads = ?6, started = ?7, ended = ?8, wall_seconds = ?9, "
                         "compute_seconds = ?10, steps = ?11, simulated_time = ?12, particles = ?13, dt = ?14, "
                         "particle_steps_per_second = ?15, status = ?16, error = ?17, stages = ?18, "
                         "run_dir = ?19, run_json = ?20, ingested = ?21 WHERE id = ?22");
        bind_run(update, run, version_id, run_dir_absolute);
        update.bind(22, result.run_id);
        update.run();
        result.outcome = IngestResult::Outcome::updated;
      }
      if (replace_metrics) {
        Statement drop_metrics(db_, "DELETE FROM metrics WHERE run_id = ?1");
        drop_metrics.bind(1, result.run_id).run();
        Statement drop_series(db_, "DELETE FROM series WHERE run_id = ?1");  // points go by cascade
        drop_series.bind(1, result.run_id).run();
        result.metrics_replaced = true;
      }
    }
    if (replace_metrics) {
      Statement set(db_, "UPDATE runs SET metrics_code_version = ?1, metrics_digest = ?2 WHERE id = ?3");
      set.bind(1, metrics ? std::optional(metrics->code_version) : std::nullopt).bind(2, digest).bind(3, result.run_id);
      set.run();
      if (metrics) std::tie(result.metrics, result.series) = insert_metrics(db_, result.run_id, *metrics);
    } else {
      result.metrics = static_cast<std::size_t>(query_integer(db_, "SELECT count(*) FROM metrics WHERE run_id = " + std::to_string(result.run_id)));
      result.series = static_cast<std::size_t>(query_integer(db_, "SELECT count(*) FROM series WHERE run_id = " + std::to_string(result.run_id)));
    }
    exec(db_, "COMMIT");
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
  return result;
}

}  // namespace ff::results_db
