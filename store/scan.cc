// store/scan.cc — see scan.h.
#include "store/scan.h"

#include <utility>

namespace hrc::store {

Status ForEachRecord(Store& store, uint64_t from, const RecordVisitor& visit) {
  auto reader = store.ReadFrom(from);
  if (!reader.ok()) return reader.status();
  Record r;
  while (true) {
    auto more = (*reader)->Next(&r);
    if (!more.ok()) return more.status();
    if (!*more) return Status::Ok();
    auto go_on = visit(r);
    if (!go_on.ok()) return go_on.status();
    if (!*go_on) return Status::Ok();
  }
}

Result<ReadOnlyLog> OpenReadOnly(Options options, uint64_t from) {
  options.read_only = true;
  const std::string dir = options.dir;
  auto store = Store::Open(options);
  if (!store.ok()) return store.status().Prefixed("opening " + dir);
  auto reader = (*store)->ReadFrom(from);
  if (!reader.ok()) return reader.status();
  ReadOnlyLog log;
  log.store = std::move(*store);
  log.reader = std::move(*reader);
  return log;
}

}  // namespace hrc::store
