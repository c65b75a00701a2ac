// daemon/core/cell_record.cc — the recorded cell description of a run start.
#include "daemon/core/cell_record.h"

namespace hrc::core {

Result<std::string> RecordedCellJson(const RunStart& rs, uint64_t seq) {
  const std::string where = "seq " + std::to_string(seq) + ": run_start: config.cell.";
  if (!rs.config.is_object() || !rs.config.contains("cell") || !rs.config["cell"].is_object()) {
    return std::string();
  }
  const nlohmann::json& c = rs.config["cell"];
  if (!c.contains("description")) return std::string();
  if (!c["description"].is_object()) {
    return InvalidArgument(where + "description: expected the description's JSON object");
  }
  const std::string text = c["description"].dump();
  if (!c.contains("description_sha256") || !c["description_sha256"].is_string()) {
    return InvalidArgument(where + "description_sha256: missing");
  }
  const std::string recorded = c["description_sha256"].get<std::string>();
  const std::string actual = cell::Sha256Hex(text);
  if (recorded != actual) {
    return DataLoss(where + "description_sha256 is " + recorded + " but the recorded " +
                    "description hashes to " + actual + ": the record was altered");
  }
  return text;
}

Result<cell::Description> RecordedCell(const RunStart& rs, uint64_t seq) {
  auto text = RecordedCellJson(rs, seq);
  if (!text.ok()) return text.status();
  if (text->empty()) return cell::Description{};
  auto d = cell::FromJsonText(*text);
  if (!d.ok()) return d.status().Prefixed("seq " + std::to_string(seq) + ": run_start");
  return d;
}

}  // namespace hrc::core
