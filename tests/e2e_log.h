// tests/e2e_log.h — reading a daemon's log in the end-to-end scenarios (needs hrc_store
// and hrc_core): every record of DIR in seq order, read-only beside a live daemon, with
// its payload parsed and the canonical line the transcripts compare.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "daemon/core/events.h"
#include "store/store.h"

namespace hrc::e2e {

// Calls f(record, payload) for each record (payload discarded when not JSON). False when
// the log cannot be opened.
template <class F>
bool ForEachRecord(const std::filesystem::path& dir, F&& f) {
  store::Options o;
  o.dir = dir.string();
  o.read_only = true;
  auto st = store::Store::Open(o);
  if (!st.ok()) return false;
  auto rd = (*st)->ReadFrom(1);
  if (!rd.ok()) return false;
  store::Record r;
  while (true) {
    auto more = (*rd)->Next(&r);
    if (!more.ok() || !*more) break;
    f(r, nlohmann::json::parse(r.payload, nullptr, false));
  }
  return true;
}

// "seq type canonical-payload": what two runs of one seed must agree on, record by record.
inline std::string TranscriptLine(const store::Record& r, const nlohmann::json& payload) {
  return std::to_string(r.seq) + " " + std::string(core::TypeName(r.type)) + " " +
         core::CanonicalForDump(r.type, payload).dump();
}

}  // namespace hrc::e2e
