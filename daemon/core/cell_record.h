// daemon/core/cell_record.h — the cell description a run recorded (docs/cell.md,
// docs/events.md "run_start"): hrcd writes the description's canonical JSON into the run
// start (config.cell.description, with config.cell.description_sha256), so replay and the
// offline tools take the cell from the log, never from the files on disk today.
//
// Thread: pure functions of their arguments.
#pragma once

#include <string>

#include "cell/cell.h"
#include "daemon/core/events.h"
#include "hrc/status.hpp"

namespace hrc::core {

// The recorded description's canonical JSON bytes — exactly what hrc.cell/1 served to the
// plugins in that run: give it to a replay host as host::HostOptions::cell_json. The
// recorded SHA-256 is checked (kDataLoss naming the seq when it does not match). A run
// start from before the description was recorded gives "" (the run's plugins had no
// hrc.cell/1: a host given "" offers none, as that run's host did).
Result<std::string> RecordedCellJson(const RunStart& rs, uint64_t seq);
// The same, parsed (an empty Description for a run start without one).
Result<cell::Description> RecordedCell(const RunStart& rs, uint64_t seq);

}  // namespace hrc::core
