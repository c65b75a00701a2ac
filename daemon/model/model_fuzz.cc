// daemon/model/model_fuzz.cc — libFuzzer target over the YAML model loader: arbitrary bytes
// must give a model or an error value, never a crash, hang or sanitizer report. A model
// that loads is also started and stepped a little, and its DOT/JSON exports are built.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "daemon/model/model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  auto m = hrc::model::LoadModelText(text, "fuzz.yaml", "/nonexistent");
  if (!m.ok()) return 0;
  const hrc::model::Model& model = **m;
  hrc::model::State s = hrc::model::InitialState(model);
  hrc::model::Input in;
  in.kind = hrc::model::InputKind::kStart;
  in.seq = 1;
  hrc::model::StepResult r;
  hrc::model::StepInPlace(model, &s, in, &r);
  for (uint64_t k = 2; k < 8 && !s.pending.empty(); ++k) {
    in.kind = hrc::model::InputKind::kActionResult;
    in.request_id = s.pending.front().id;
    in.outcome = k % 2 ? hrc::model::Outcome::kFailure : hrc::model::Outcome::kOk;
    in.seq = k;
    hrc::model::StepInPlace(model, &s, in, &r);
  }
  (void)hrc::model::ToDot(model, &s);
  (void)hrc::model::ModelToJson(model).dump();
  (void)hrc::model::StateHash(model, s);
  return 0;
}
