// store/record_fuzz.cc — issue 2, test 12: libFuzzer over the segment/record
// reader. The input is a segment file's bytes; the reader must never crash,
// never allocate in proportion to a hostile length, and end in a valid prefix
// (every record it accepted re-encodes to the same bytes) or a typed error.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string>

#include "store/record.h"
#include "store/segment.h"

namespace {
void Check(bool ok) {
  if (!ok) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hrc::store;
  std::span<const uint8_t> bytes(data, size);
  SegmentHeader h;
  if (!DecodeSegmentHeader(bytes, "fuzz.seg", &h).ok()) {
    // Not a segment: still run the record decoder over the raw bytes.
    RecordHeader rh;
    if (DecodeHeader(bytes, 1u << 20, &rh) == DecodeError::kOk) {
      Check(RecordSize(rh.payload_len) <= size);
      (void)CheckBody(bytes, rh, 0);
    }
    return 0;
  }
  for (bool last : {true, false}) {
    uint64_t prev_end = kSegmentHeaderSize;
    uint64_t expect = h.first_seq;
    uint32_t chain = h.prev_chain;
    SegmentScan s = ScanSegment(bytes, h, 4096, last,
                                [&](const RecordHeader& r, std::string_view payload, uint64_t off) {
                                  Check(off == prev_end);
                                  Check(r.seq == expect);
                                  Check(payload.size() == r.payload_len);
                                  // Accepted records re-encode to exactly their bytes.
                                  std::string again;
                                  Event e{r.type, r.schema, r.wall_time_ns, payload};
                                  chain = EncodeRecord(r.seq, r.synced_seq, e, chain, &again);
                                  Check(again.size() == RecordSize(r.payload_len));
                                  Check(std::equal(again.begin(), again.end(),
                                                   reinterpret_cast<const char*>(data) + off));
                                  prev_end = off + again.size();
                                  ++expect;
                                });
    Check(s.end == prev_end);
    if (s.damaged) Check(s.damage_offset == prev_end);
    Check(s.end <= size);
    Check(s.last_seq == expect - 1);
    if (s.damaged) Check(!s.damage.empty());
    if (s.corrupt) Check(!s.why_corrupt.empty());
    if (!last && s.damaged) Check(s.corrupt);
  }
  return 0;
}
