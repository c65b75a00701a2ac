// store/scan.h — reading a log record by record, written once: a visitor over the durable
// records of an open Store from one seq, and a log directory opened read-only with its
// reader, for the tools that read a live daemon's log (hrcctl log dump, replay).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "hrc/status.hpp"
#include "store/store.h"

namespace hrc::store {

// Called once per record, in seq order: true to go on, false to stop there, or an error,
// which ForEachRecord returns as it is.
using RecordVisitor = std::function<Result<bool>(const Record&)>;

// Visits the durable records of `store` from seq `from` (1 = the first) until the visitor
// says stop or the durable end. Ok at either; else ReadFrom's error (kNotFound when `from` is
// past durable_seq() + 1), the reader's (kDataLoss on damage, naming the file and offset) or
// the visitor's.
Status ForEachRecord(Store& store, uint64_t from, const RecordVisitor& visit);

// A log directory opened read-only (Options::read_only: no lock taken, nothing on disk
// changed, so a running daemon's log can be read) with a reader positioned at a seq. The
// reader is destroyed before the store.
struct ReadOnlyLog {
  std::unique_ptr<Store> store;
  std::unique_ptr<Reader> reader;
  // The next durable record: true and *out filled, false at the end (Reader::Next).
  Result<bool> Next(Record* out) { return reader->Next(out); }
};

// Opens `options.dir` read-only (options.read_only is set here; the other options, such
// as max_payload_bytes or fs, are the caller's) and positions a reader at `from`. Errors:
// Store::Open's, prefixed with "opening <dir>", and ReadFrom's.
Result<ReadOnlyLog> OpenReadOnly(Options options, uint64_t from = 1);

}  // namespace hrc::store
