#pragma once
#include <string>

#include "core/io/json_reader.hpp"

namespace ff::io {

// The digest of a JSON document: 16 hex digits of a 64-bit FNV-1a hash of its compact dump
// (keys sorted) with numbers at 15 significant digits. A case's id is the digest of its
// canonical form; the results database also digests metrics documents with it.
std::string document_digest(const json& document);

}  // namespace ff::io
