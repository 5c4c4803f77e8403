#include "core/io/file_write.hpp"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace ff::io {

namespace {
std::string reason() { return errno ? std::string(": ") + std::strerror(errno) : std::string(); }
}  // namespace

void check_written(std::ostream& out, const std::string& file) {
  out.flush();
  if (!out) throw std::runtime_error("cannot write " + file + reason());
}

void check_written(std::FILE* out, const std::string& file) {
  if (std::fflush(out) != 0 || std::ferror(out)) throw std::runtime_error("cannot write " + file + reason());
}

void write_atomically(const std::string& file, const std::string& text, const char* kind) {
  const std::string partial = file + ".partial";
  write_fault(kind, file);
  {
    errno = 0;
    std::ofstream out(partial);
    if (!out) throw std::runtime_error("cannot write " + partial + reason());
    out << text;
    check_written(out, partial);
    out.close();
    if (!out) throw std::runtime_error("cannot write " + partial + reason());
  }
  if (std::rename(partial.c_str(), file.c_str()) != 0) {
    const std::string why = reason();
    std::remove(partial.c_str());
    throw std::runtime_error("cannot rename " + partial + " to " + file + why);
  }
}

#ifdef FINEFLOW_FAULT_INJECTION
void write_fault(const char* kind, const std::string& file) {
  const char* spec = std::getenv("FINEFLOW_FAIL_WRITE");
  if (!spec || !*spec) return;
  static std::map<std::string, long> writes;  // writes of each kind so far (one thread writes)
  const long n = ++writes[kind];
  std::stringstream list(spec);
  std::string item;
  while (std::getline(list, item, ',')) {
    const auto colon = item.find(':');
    if (item.substr(0, colon) != kind) continue;
    bool fails = colon == std::string::npos;
    if (!fails) {
      const std::string count = item.substr(colon + 1);
      const bool later = !count.empty() && count.back() == '+';
      const long at = std::atol(count.c_str());
      fails = later ? n >= at : n == at;
    }
    if (fails)
      throw std::runtime_error("cannot write " + file + " (FINEFLOW_FAIL_WRITE=" + item + ", " + kind + " write " +
                               std::to_string(n) + ")");
  }
}
#else
void write_fault(const char*, const std::string&) {}
#endif

}  // namespace ff::io
