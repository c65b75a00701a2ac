// daemon/rpc/request_test.cc — the pure request parser: every method's params, and each
// kind of malformed input answered with the right JSON-RPC error (docs/protocol.md).
#include "daemon/rpc/request.h"

#include <gtest/gtest.h>

#include <string>

namespace hrc::rpc {
namespace {

using nlohmann::json;

ParseLimits Limits() {
  ParseLimits l;
  l.max_line_bytes = 4096;
  l.max_depth = 8;
  l.max_batch = 4;
  l.max_range_limit = 100;
  return l;
}

Item One(std::string_view line) {
  ParsedMessage m = ParseMessage(line, Limits());
  EXPECT_FALSE(m.batch);
  EXPECT_EQ(m.items.size(), 1u);
  return m.items.empty() ? Item{} : m.items[0];
}

int ErrorOf(std::string_view line) {
  Item i = One(line);
  EXPECT_FALSE(i.request.has_value()) << line;
  return i.error.code;
}

TEST(RequestTest, EveryMethodParses) {
  for (const MethodInfo& m : kMethods) {
    json req = {{"jsonrpc", "2.0"}, {"id", 7}, {"method", std::string(m.name)}};
    if (m.method == Method::kStateAt) req["params"] = {{"seq", 3}};
    if (m.method == Method::kEventsUnsubscribe) req["params"] = {{"subscription", 3}};
    if (m.method == Method::kHumanSignal) req["params"] = {{"name", "done"}};
    Item i = One(req.dump());
    ASSERT_TRUE(i.request.has_value()) << m.name << ": " << i.error.message;
    EXPECT_EQ(i.request->info->method, m.method);
    EXPECT_EQ(i.id, json(7));
    EXPECT_FALSE(i.notification);
  }
}

TEST(RequestTest, ParamsAreTypedAndDefaulted) {
  Item r = One(R"({"jsonrpc":"2.0","id":"a","method":"events.range","params":{"from":5,"to":9}})");
  ASSERT_TRUE(r.request);
  EXPECT_EQ(r.request->from, 5u);
  EXPECT_EQ(r.request->to, 9u);
  EXPECT_EQ(r.request->limit, 100u);  // max_range_limit
  Item s = One(R"({"jsonrpc":"2.0","id":1,"method":"events.subscribe","params":{"from":0}})");
  ASSERT_TRUE(s.request && s.request->subscribe_from);
  EXPECT_EQ(*s.request->subscribe_from, 0u);
  Item live = One(R"({"jsonrpc":"2.0","id":1,"method":"events.subscribe"})");
  ASSERT_TRUE(live.request);
  EXPECT_FALSE(live.request->subscribe_from);
  Item dot = One(R"({"jsonrpc":"2.0","id":1,"method":"model.get","params":{"format":"dot"}})");
  ASSERT_TRUE(dot.request);
  EXPECT_EQ(dot.request->format, Backend::ModelFormat::kDot);
  Item sig = One(
      R"({"jsonrpc":"2.0","id":1,"method":"human.signal","params":{"name":"done","args":{"leg":2},"request_id":"r1"}})");
  ASSERT_TRUE(sig.request);
  EXPECT_EQ(sig.request->control_params, (json{{"name", "done"}, {"args", {{"leg", 2}}}}));
  EXPECT_EQ(sig.request->request_id, "r1");
  Item pause = One(
      R"({"jsonrpc":"2.0","id":1,"method":"cell.pause","params":{"reason":"lunch","request_id":"p"}})");
  ASSERT_TRUE(pause.request);
  EXPECT_EQ(pause.request->control_params, (json{{"reason", "lunch"}}));
  Item big =
      One(R"({"jsonrpc":"2.0","id":1,"method":"state.at","params":{"seq":18446744073709551615}})");
  ASSERT_TRUE(big.request);
  EXPECT_EQ(big.request->seq, UINT64_MAX);
}

TEST(RequestTest, NotificationHasNoId) {
  Item i = One(R"({"jsonrpc":"2.0","method":"daemon.status"})");
  EXPECT_TRUE(i.notification);
  EXPECT_TRUE(i.request);
}

TEST(RequestTest, MalformedInputGetsTheRightCode) {
  EXPECT_EQ(ErrorOf("{"), kParseError);
  EXPECT_EQ(ErrorOf("not json"), kParseError);
  EXPECT_EQ(ErrorOf("{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"\xff\"}"), kParseError);
  EXPECT_EQ(ErrorOf("{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"\xed\xa0\x80\"}"), kParseError);
  EXPECT_EQ(ErrorOf(R"({"jsonrpc":"2.0","id":1,"method":"\ud800"})"), kParseError);
  EXPECT_EQ(ErrorOf(R"({"jsonrpc":"2.0","id":1e999,"method":"state.get"})"), kParseError);
  EXPECT_EQ(ErrorOf("[[[[[[[[[[1]]]]]]]]]]"), kParseError);    // depth 10 > 8
  EXPECT_EQ(ErrorOf(std::string(5000, ' ')), kLimitExceeded);  // longer than 4096
  EXPECT_EQ(ErrorOf("42"), kInvalidRequest);
  EXPECT_EQ(ErrorOf("[]"), kInvalidRequest);
  EXPECT_EQ(ErrorOf("[1,2,3,4,5]"), kInvalidRequest);  // batch > 4
  EXPECT_EQ(ErrorOf(R"({"id":1,"method":"state.get"})"), kInvalidRequest);
  EXPECT_EQ(ErrorOf(R"({"jsonrpc":"1.0","id":1,"method":"state.get"})"), kInvalidRequest);
  EXPECT_EQ(ErrorOf(R"({"jsonrpc":"2.0","id":{},"method":"state.get"})"), kInvalidRequest);
  EXPECT_EQ(ErrorOf(R"({"jsonrpc":"2.0","id":1,"method":5})"), kInvalidRequest);
  EXPECT_EQ(ErrorOf(R"({"jsonrpc":"2.0","id":1,"method":"state.get","params":3})"),
            kInvalidRequest);
  EXPECT_EQ(ErrorOf(R"({"jsonrpc":"2.0","id":1,"method":"nope"})"), kMethodNotFound);
  EXPECT_EQ(ErrorOf(R"({"jsonrpc":"2.0","id":1,"method":"allocation.gantt"})"), kMethodNotFound);
  EXPECT_EQ(ErrorOf(R"({"jsonrpc":"2.0","id":1,"method":"state.at"})"), kInvalidParams);
  EXPECT_EQ(ErrorOf(R"({"jsonrpc":"2.0","id":1,"method":"state.at","params":{"seq":"3"}})"),
            kInvalidParams);
  EXPECT_EQ(ErrorOf(R"({"jsonrpc":"2.0","id":1,"method":"state.at","params":{"seq":-1}})"),
            kInvalidParams);
  EXPECT_EQ(ErrorOf(R"({"jsonrpc":"2.0","id":1,"method":"state.at","params":{"seq":1.5}})"),
            kInvalidParams);
  EXPECT_EQ(
      ErrorOf(
          R"({"jsonrpc":"2.0","id":1,"method":"state.at","params":{"seq":123456789012345678901234567890}})"),
      kInvalidParams);
  EXPECT_EQ(ErrorOf(R"({"jsonrpc":"2.0","id":1,"method":"state.at","params":[3]})"),
            kInvalidParams);
  EXPECT_EQ(ErrorOf(R"({"jsonrpc":"2.0","id":1,"method":"state.get","params":{"x":1}})"),
            kInvalidParams);
  EXPECT_EQ(
      ErrorOf(R"({"jsonrpc":"2.0","id":1,"method":"events.range","params":{"from":9,"to":3}})"),
      kInvalidParams);
  EXPECT_EQ(ErrorOf(R"({"jsonrpc":"2.0","id":1,"method":"events.range","params":{"limit":0}})"),
            kInvalidParams);
  EXPECT_EQ(ErrorOf(R"({"jsonrpc":"2.0","id":1,"method":"events.range","params":{"limit":101}})"),
            kInvalidParams);
  EXPECT_EQ(ErrorOf(R"({"jsonrpc":"2.0","id":1,"method":"model.get","params":{"format":"svg"}})"),
            kInvalidParams);
  EXPECT_EQ(ErrorOf(R"({"jsonrpc":"2.0","id":1,"method":"human.signal","params":{}})"),
            kInvalidParams);
  EXPECT_EQ(
      ErrorOf(
          R"({"jsonrpc":"2.0","id":1,"method":"human.signal","params":{"name":"x","args":[1]}})"),
      kInvalidParams);
  EXPECT_EQ(
      ErrorOf(
          R"({"jsonrpc":"2.0","id":1,"method":"human.signal","params":{"name":"x","request_id":7}})"),
      kInvalidParams);
  EXPECT_EQ(ErrorOf(R"({"jsonrpc":"2.0","id":1,"method":"cell.pause","params":{"request_id":""}})"),
            kInvalidParams);
}

TEST(RequestTest, MessagesSayWhatWasWrong) {
  Item i = One(R"({"jsonrpc":"2.0","id":1,"method":"state.at","params":{"seq":"3"}})");
  EXPECT_NE(i.error.message.find("\"seq\""), std::string::npos) << i.error.message;
  EXPECT_NE(i.error.message.find("string"), std::string::npos) << i.error.message;
  Item r = One(R"({"jsonrpc":"2.0","id":1,"method":"allocation.gantt"})");
  EXPECT_NE(r.error.message.find("reserved"), std::string::npos) << r.error.message;
  Item d = One("[[[[[[[[[[1]]]]]]]]]]");
  EXPECT_NE(d.error.message.find("nesting"), std::string::npos) << d.error.message;
  EXPECT_EQ(i.id, json(1));  // the id is kept when it could be read
}

TEST(RequestTest, DepthCountsOnlyOutsideStrings) {
  Item i = One(R"({"jsonrpc":"2.0","id":"[[[[[[[[[[[[[[","method":"state.get"})");
  EXPECT_TRUE(i.request) << i.error.message;
}

TEST(RequestTest, BatchKeepsOrderAndMixesErrors) {
  ParsedMessage m = ParseMessage(
      R"([{"jsonrpc":"2.0","id":1,"method":"state.get"},{"jsonrpc":"2.0","id":2,"method":"x"},{"jsonrpc":"2.0","method":"daemon.status"}])",
      Limits());
  ASSERT_TRUE(m.batch);
  ASSERT_EQ(m.items.size(), 3u);
  EXPECT_TRUE(m.items[0].request);
  EXPECT_EQ(m.items[1].error.code, kMethodNotFound);
  EXPECT_EQ(m.items[1].id, json(2));
  EXPECT_TRUE(m.items[2].notification);
}

TEST(RequestTest, EncodersProduceValidJsonEvenFromBadBytes) {
  std::string e = EncodeError(json("id\xff"), RpcError{kParseError, "bad \xfe byte"});
  json j = json::parse(e);
  EXPECT_EQ(j["error"]["code"], kParseError);
  EXPECT_EQ(j["jsonrpc"], "2.0");
  json r = json::parse(EncodeResult(json(3), R"({"a":1})"));
  EXPECT_EQ(r["result"]["a"], 1);
  json n = json::parse(EncodeNotification("events.event", R"({"seq":4})"));
  EXPECT_EQ(n["method"], "events.event");
  EXPECT_FALSE(n.contains("id"));
}

// Issue 9, defect 4: nlohmann keeps the last of two equal keys, so this line once ran as
// human.signal. Every nesting level refuses a duplicate, naming the key and where it is.
TEST(RequestTest, DuplicateKeysAreRefusedAtEveryLevel) {
  struct Case {
    std::string line;
    const char* key;
    const char* where;
  } cases[] = {
      {R"({"jsonrpc":"2.0","id":1,"method":"daemon.status","method":"human.signal",)"
       R"("params":{"name":"task_done"}})",
       "\"method\"", "in the request object"},
      {R"({"jsonrpc":"2.0","id":1,"id":2,"method":"state.get"})", "\"id\"",
       "in the request object"},
      {R"({"jsonrpc":"2.0","id":1,"method":"human.signal","params":{"name":"a","name":"b"}})",
       "\"name\"", "in params"},
      {R"({"jsonrpc":"2.0","id":1,"method":"human.signal",)"
       R"("params":{"name":"a","args":{"leg":1,"x":[{"k":1,"k":2}]}}})",
       "\"k\"", "in params.args.x[0]"},
      {R"({"jsonrpc":"2.0","id":1,"method":"human.signal","params":{"name":"a","args":{"v":1,"v":1}}})",
       "\"v\"", "in params.args"},
  };
  for (const Case& c : cases) {
    Item i = One(c.line);
    EXPECT_FALSE(i.request.has_value()) << c.line;
    EXPECT_EQ(i.error.code, kInvalidRequest) << c.line;
    EXPECT_NE(i.error.message.find(std::string("duplicate key ") + c.key), std::string::npos)
        << i.error.message;
    EXPECT_NE(i.error.message.find(c.where), std::string::npos) << i.error.message;
  }
  // In a batch the path starts at the member.
  ParsedMessage b = ParseMessage(
      R"([{"jsonrpc":"2.0","id":1,"method":"state.get"},)"
      R"({"jsonrpc":"2.0","id":2,"method":"cell.pause","params":{"reason":"a","reason":"b"}}])",
      Limits());
  ASSERT_EQ(b.items.size(), 1u);
  EXPECT_EQ(b.items[0].error.code, kInvalidRequest);
  EXPECT_NE(b.items[0].error.message.find("in [1].params"), std::string::npos)
      << b.items[0].error.message;
  // Equal keys in different objects, and equal strings that are values, are fine.
  Item ok = One(R"({"jsonrpc":"2.0","id":"name","method":"human.signal",)"
                R"("params":{"name":"name","args":{"name":{"name":1},"a":[{"x":1},{"x":2}]}}})");
  EXPECT_TRUE(ok.request) << ok.error.message;
  // An object too big for the linear search: the hash set still finds the duplicate.
  std::string big = R"({"jsonrpc":"2.0","id":1,"method":"human.signal","params":{"name":"a",)"
                    R"("args":{)";
  for (int k = 0; k < 200; ++k) big += "\"k" + std::to_string(k) + "\":" + std::to_string(k) + ",";
  std::string unique = big.substr(0, big.size() - 1) + "}}}";
  EXPECT_TRUE(One(unique).request);
  Item dup = One(big + "\"k17\":0}}}");
  EXPECT_EQ(dup.error.code, kInvalidRequest);
  EXPECT_NE(dup.error.message.find("duplicate key \"k17\" in params.args"), std::string::npos)
      << dup.error.message;
}

}  // namespace
}  // namespace hrc::rpc
