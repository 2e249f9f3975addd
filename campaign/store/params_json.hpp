#pragma once
// jobs.params (schemas/results.sql): a job's parameters as JSON, nested as
// its canonical string is (campaign/spec/canonical.cpp), so SQL reads them
// with json_extract(params, '$.protocol.dt'). The canonical string stays what
// the job id hashes (jobs.canonical); this is a second view of it, made from
// it, never parsed back.
//
// The mapping, field for field:
//   tag{key=value;...}   an object; a tag "gp-..." (a format tag: gp-scene-v1,
//                        gp-compaction-v1, gp-measure-v1) is kept as "format",
//                        the others (model, protocol, seg, ...) only repeat
//                        the key they stand under and are dropped
//   [a,b]                an array
//   none                 null
//   true, false          booleans
//   inf, -inf            1e999, -1e999 (JSON has no infinity; SQLite and
//                        Python's json read these as infinities)
//   a number (%.17g)     that number, as written (every double reads back exactly)
//   anything else        a string; content_fnv1a64 is a string always (hex digits)
//   "<id>|<object>"      a measurement's string: the object with "parent": "<id>"
#include <string>
#include <string_view>

namespace gp::store {

// The JSON object of a canonical string (compact: no spaces). Throws
// std::invalid_argument naming the position if the string is not of the
// grammar above or repeats a key in one object.
std::string canonical_json(std::string_view canonical);

// `object` (a JSON object's text) with `"key":value` added at its end;
// `value` is JSON text.
std::string json_with(std::string object, std::string_view key, std::string_view value);

}  // namespace gp::store
