// daemon/ctl/ctl_socket.cc — hrcctl's commands that talk to a running hrcd over its socket:
// status, state, events, plugins, signal, pause, resume, abort, run new; and the daemon half of
// `hrcctl model` (QueryDaemonModel, called by ctl_model.cc when no FILE is given).
//
// Protocol: docs/protocol.md; the client is hrc::rpc::Client (daemon/rpc/client.h).
// Every command takes --socket PATH and --json (machine output: the JSON-RPC result as
// is, one JSON value per line for event streams). Exit codes (commands.h): 0 ok; 1 the
// daemon answered with an error, or a control request was ignored; 2 bad arguments;
// 3 the daemon is unreachable.
//
// The socket path, when --socket is not given: $HRCD_SOCKET; else socket.path (or
// <data_dir>/hrcd.sock) of the first config found like hrcd finds it ($HRCD_CONFIG,
// /etc/hrcd/hrcd.yaml, config/hrcd.yaml under the working directory), relative paths taken
// from the config file's directory; else /var/lib/hrcd/hrcd.sock.
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "daemon/ctl/commands.h"
#include "daemon/ctl/state_text.h"
#include "daemon/rpc/client.h"

namespace hrc::ctl {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

constexpr const char* kDefaultSocket = "/var/lib/hrcd/hrcd.sock";

std::string SocketFromConfig(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return "";
  try {
    YAML::Node root = YAML::LoadFile(file.string());
    fs::path base = file.parent_path();
    auto resolve = [&](const std::string& p) {
      fs::path q(p);
      return (q.is_absolute() ? q : base / q).lexically_normal().string();
    };
    if (root["socket"] && root["socket"]["path"]) {
      return resolve(root["socket"]["path"].as<std::string>());
    }
    std::string data_dir = root["data_dir"] ? root["data_dir"].as<std::string>() : "/var/lib/hrcd";
    return (fs::path(resolve(data_dir)) / "hrcd.sock").string();
  } catch (const std::exception&) {
    return "";  // an unreadable config: fall through to the next place
  }
}

std::string DefaultSocket() {
  if (const char* env = std::getenv("HRCD_SOCKET"); env && *env) return env;
  std::vector<fs::path> configs;
  if (const char* c = std::getenv("HRCD_CONFIG"); c && *c) configs.emplace_back(c);
  configs.emplace_back("/etc/hrcd/hrcd.yaml");
  configs.emplace_back("config/hrcd.yaml");
  for (const fs::path& c : configs) {
    std::string s = SocketFromConfig(c);
    if (!s.empty()) return s;
  }
  return kDefaultSocket;
}

struct Common {
  std::string socket;
  bool json = false;
  // --timeout: how long any one request may wait for hrcd (docs/protocol.md "hrcctl").
  double timeout_s = 30;
};

std::chrono::milliseconds TimeoutOf(const Common& c) {
  return std::chrono::milliseconds(static_cast<int64_t>(c.timeout_s * 1000));
}

void AddCommon(CLI::App* cmd, Common* c) {
  cmd->add_option("--socket", c->socket,
                  "hrcd's socket (default: $HRCD_SOCKET, else socket.path of hrcd.yaml, else " +
                      std::string(kDefaultSocket) + ")");
  cmd->add_flag("--json", c->json, "print the JSON-RPC result as JSON, for scripts");
  cmd->add_option("--timeout", c->timeout_s,
                  "seconds to wait for each answer of hrcd before giving up with exit 3 "
                  "(events --follow: between events, hrcd is then asked whether it is alive)")
      ->check(CLI::Range(0.001, 86400.0))
      ->capture_default_str();
}

int ExitFor(const Status& s) {
  switch (s.code()) {
    case Code::kInvalidArgument:
      return kExitUsage;
    case Code::kUnavailable:
      return kExitUnreachable;
    case Code::kDeadlineExceeded:
      // hrcctl's own --timeout (rpc::LineSocket) is "unreachable"; a -32006 answer is not.
      return s.message().rfind("no answer from hrcd", 0) == 0 ? kExitUnreachable
                                                               : kExitCheckFailed;
    default:
      return kExitCheckFailed;
  }
}

// Connects, or prints why not (naming the socket and how to start hrcd) and returns null.
std::unique_ptr<rpc::Client> ConnectOrSay(const Common& c, int* exit_code) {
  std::string path = c.socket.empty() ? DefaultSocket() : c.socket;
  auto client = rpc::Client::Connect(path, TimeoutOf(c));
  if (!client.ok()) {
    std::fprintf(stderr,
                 "hrcctl: hrcd is unreachable at %s (%s).\n"
                 "Start it with `hrcd --config config/hrcd.yaml`, or point hrcctl at its "
                 "socket with --socket PATH or $HRCD_SOCKET.\n",
                 path.c_str(), client.status().message().c_str());
    *exit_code = client.status().code() == Code::kInvalidArgument ? kExitUsage : kExitUnreachable;
    return nullptr;
  }
  return std::move(*client);
}

// One call; prints an error and sets *exit_code on failure.
std::optional<json> CallOrSay(rpc::Client& client, const char* method, const json& params,
                              int* exit_code) {
  auto r = client.Call(method, params);
  if (!r.ok()) {
    std::fprintf(stderr, "hrcctl: %s\n", r.status().message().c_str());
    *exit_code = ExitFor(r.status());
    if (r.status().code() == Code::kUnavailable &&
        r.status().message().find("closed") != std::string::npos) {
      *exit_code = kExitUnreachable;
    }
    return std::nullopt;
  }
  return std::move(*r);
}

void PrintJson(const json& j) { std::cout << rpc::DumpJson(j) << "\n"; }
void PrintPretty(const json& j) {
  std::cout << j.dump(2, ' ', false, json::error_handler_t::replace) << "\n";
}

std::string Str(const json& j, const char* key, const char* fallback = "-") {
  if (!j.is_object() || !j.contains(key) || j[key].is_null()) return fallback;
  return j[key].is_string() ? j[key].get<std::string>() : rpc::DumpJson(j[key]);
}

void PrintEvent(const json& e, bool as_json) {
  if (as_json) return PrintJson(e);
  json rest = e;
  std::string seq = Str(e, "seq");
  if (rest.is_object()) rest.erase("seq");
  std::cout << seq << "\t" << rpc::DumpJson(rest) << "\n";
}

// Parses `signal` ARGS: one JSON object, or key=value pairs whose value is JSON if it parses
// (numbers, true, {"a":1}) and a string otherwise.
std::optional<json> ParseSignalArgs(const std::vector<std::string>& args, std::string* error) {
  json out = json::object();
  if (args.size() == 1 && !args[0].empty() && args[0][0] == '{') {
    out = json::parse(args[0], nullptr, false);
    if (out.is_discarded() || !out.is_object()) {
      *error = "ARGS \"" + args[0] + "\" is not a JSON object";
      return std::nullopt;
    }
    return out;
  }
  for (const std::string& a : args) {
    size_t eq = a.find('=');
    if (eq == std::string::npos || eq == 0) {
      *error = "argument \"" + a + "\" is not key=value (or give one JSON object)";
      return std::nullopt;
    }
    std::string key = a.substr(0, eq), value = a.substr(eq + 1);
    json v = json::parse(value, nullptr, false);
    out[key] = v.is_discarded() ? json(value) : v;
  }
  return out;
}

// Prints a control answer; ignored → exit 1 so scripts notice.
void PrintControl(const json& r, const Common& c, int* exit_code) {
  if (c.json) {
    PrintJson(r);
  } else if (r.value("outcome", "") == "accepted") {
    std::cout << "accepted at seq " << Str(r, "seq") << "\n";
  } else {
    std::cout << "ignored at seq " << Str(r, "seq") << ": " << Str(r, "reason", "(no reason)")
              << "\n";
  }
  if (r.value("outcome", "") != "accepted") *exit_code = kExitCheckFailed;
}

struct Opts {
  Common common;
  std::optional<uint64_t> at, from, to;
  uint64_t limit = 1000;
  bool follow = false;
  std::string name, request_id, reason;
  std::vector<std::string> args;
};

void AddControl(CLI::App& app, const char* name, const char* method, const char* help,
                std::shared_ptr<Opts> o, int* exit_code) {
  CLI::App* cmd = app.add_subcommand(name, help);
  AddCommon(cmd, &o->common);
  cmd->add_option("--reason", o->reason, "why, recorded with the event");
  cmd->add_option("--request-id", o->request_id,
                  "idempotency key: a retry with the same id gets the first answer");
  cmd->callback([o, method, exit_code] {
    auto client = ConnectOrSay(o->common, exit_code);
    if (!client) return;
    json params = json::object();
    if (!o->reason.empty()) params["reason"] = o->reason;
    if (!o->request_id.empty()) params["request_id"] = o->request_id;
    if (auto r = CallOrSay(*client, method, params, exit_code))
      PrintControl(*r, o->common, exit_code);
  });
}

void AddSocketCommands(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<Opts>();

  CLI::App* status = app.add_subcommand("status",
                                        "daemon status: run, durable seq, queue, "
                                        "fsync latency, plugin health, degraded");
  AddCommon(status, &o->common);
  status->callback([o, exit_code] {
    auto client = ConnectOrSay(o->common, exit_code);
    if (!client) return;
    if (auto r = CallOrSay(*client, "daemon.status", json::object(), exit_code)) {
      o->common.json ? PrintJson(*r) : PrintStatusText(*r, std::cout);
    }
  });

  CLI::App* state = app.add_subcommand("state", "the current task state (or at --at SEQ)");
  AddCommon(state, &o->common);
  state->add_option("--at", o->at, "the state just after event SEQ");
  state->callback([o, exit_code] {
    auto client = ConnectOrSay(o->common, exit_code);
    if (!client) return;
    auto r = o->at ? CallOrSay(*client, "state.at", {{"seq", *o->at}}, exit_code)
                   : CallOrSay(*client, "state.get", json::object(), exit_code);
    if (!r) return;
    if (o->common.json) {
      PrintJson(*r);
    } else {
      PrintStateText(*r, std::cout);
      // The model's pending requests are above; what plugins hold unanswered (verbal
      // messages too) comes from plugins.list (docs/plugins.md, "The watchdog").
      if (!o->at) {
        if (auto pl = CallOrSay(*client, "plugins.list", json::object(), exit_code)) {
          PrintInFlightText(pl->value("plugins", json::array()), std::cout);
        }
      }
    }
  });

  CLI::App* events = app.add_subcommand("events",
                                        "durable events, one per line; --follow "
                                        "streams new ones");
  AddCommon(events, &o->common);
  events->add_option("--from", o->from, "first seq (default: the first; with --follow: now)");
  events->add_option("--to", o->to, "last seq (default: the durable end)");
  events->add_option("--limit", o->limit, "events per request (paging), 1..1000")
      ->check(CLI::Range(1, 1000));
  events->add_flag("--follow", o->follow, "after the range, keep printing new events");
  events->callback([o, exit_code] {
    auto client = ConnectOrSay(o->common, exit_code);
    if (!client) return;
    if (o->follow) {
      json params = json::object();
      if (o->from) params["from"] = *o->from;
      if (!CallOrSay(*client, "events.subscribe", params, exit_code)) return;
      for (;;) {
        // Events may be minutes apart: wait without limit, but every --timeout ask hrcd
        // whether it still answers, so a hung daemon is noticed (exit 3).
        auto n = client->NextNotification(TimeoutOf(o->common));
        if (!n.ok() && n.status().code() == Code::kDeadlineExceeded) {
          auto alive = client->Call("daemon.status");
          if (alive.ok()) continue;  // quiet, not dead
          n = alive.status();
        }
        if (!n.ok()) {
          std::fprintf(stderr, "hrcctl: %s\n", n.status().message().c_str());
          *exit_code = kExitUnreachable;
          return;
        }
        if ((*n)["method"] == rpc::kDroppedNotification) {
          std::fprintf(stderr, "hrcctl: %s\n", Str((*n)["params"], "reason").c_str());
          *exit_code = kExitCheckFailed;
          return;
        }
        const json& e = (*n)["params"]["event"];
        if (o->to && e.value("seq", uint64_t{0}) > *o->to) return;
        PrintEvent(e, o->common.json);
        std::cout.flush();
        if (o->to && e.value("seq", uint64_t{0}) == *o->to) return;
      }
    }
    uint64_t from = o->from.value_or(0);
    for (;;) {
      json params = {{"from", from}, {"limit", o->limit}};
      if (o->to) params["to"] = *o->to;
      auto r = CallOrSay(*client, "events.range", params, exit_code);
      if (!r) return;
      for (const json& e : (*r)["events"]) PrintEvent(e, o->common.json);
      if ((*r)["next"].is_null()) return;
      from = (*r)["next"].get<uint64_t>();
    }
  });

  // `hrcctl model` (without FILE) is registered by ctl_model.cc, which calls QueryDaemonModel
  // below.

  CLI::App* plugins = app.add_subcommand("plugins",
                                         "loaded plugins: id, version, kind, "
                                         "health, the actions each serves, in flight");
  AddCommon(plugins, &o->common);
  plugins->callback([o, exit_code] {
    auto client = ConnectOrSay(o->common, exit_code);
    if (!client) return;
    auto r = CallOrSay(*client, "plugins.list", json::object(), exit_code);
    if (!r) return;
    if (o->common.json) return PrintJson(*r);
    for (const json& p : r->value("plugins", json::array())) PrintPluginText(p, std::cout);
  });

  CLI::App* signal = app.add_subcommand("signal",
                                        "send a human signal the cell's model declares, "
                                        "e.g. `signal task_done` (crusher) or `signal done "
                                        "leg=2` (table); an undeclared name is refused with "
                                        "the declared ones");
  AddCommon(signal, &o->common);
  signal->add_option("name", o->name, "the signal the task model declares")->required();
  signal->add_option("args", o->args,
                     "key=value pairs (values parsed as JSON when they "
                     "parse), or one JSON object");
  signal->add_option("--request-id", o->request_id,
                     "idempotency key: a retry with the same id gets the first answer");
  signal->callback([o, exit_code] {
    std::string error;
    auto args = ParseSignalArgs(o->args, &error);
    if (!args) {
      std::fprintf(stderr, "hrcctl signal: %s\n", error.c_str());
      *exit_code = kExitUsage;
      return;
    }
    auto client = ConnectOrSay(o->common, exit_code);
    if (!client) return;
    json params = {{"name", o->name}, {"args", *args}};
    if (!o->request_id.empty()) params["request_id"] = o->request_id;
    if (auto r = CallOrSay(*client, "human.signal", params, exit_code)) {
      PrintControl(*r, o->common, exit_code);
    }
  });

  AddControl(app, "pause", "cell.pause", "pause the cell (no new actions dispatched)", o,
             exit_code);
  AddControl(app, "resume", "cell.resume", "resume a paused cell", o, exit_code);
  AddControl(app, "abort", "cell.abort", "the operator's stop: cancel in-flight actions", o,
             exit_code);
  CLI::App* run = app.add_subcommand("run", "runs of the cell");
  run->require_subcommand(1);
  AddControl(*run, "new", "run.new", "begin a new run (appends a run-start record)", o, exit_code);
}

}  // namespace

HRC_CTL_COMMANDS(40, AddSocketCommands);

// Declared in ctl_model.cc, the owner of the `model` subcommand.
int QueryDaemonModel(const std::string& socket, bool dot, bool as_json) {
  int exit_code = kExitOk;
  Common c{socket, as_json};
  auto client = ConnectOrSay(c, &exit_code);
  if (!client) return exit_code;
  auto r = CallOrSay(*client, "model.get", {{"format", dot ? "dot" : "json"}}, &exit_code);
  if (!r) return exit_code;
  if (as_json) {
    PrintJson(*r);
  } else if (dot) {
    std::cout << Str(*r, "text", "") << "\n";
  } else {
    PrintPretty(*r);
  }
  return exit_code;
}

}  // namespace hrc::ctl

namespace hrc::ctl {

// Declared in ctl_alloc.cc: the data directory of the daemon on `socket` ("" = the default
// socket), from daemon.status. A Unix socket is always local, so the commands that read a
// run's log (why, gantt, workload, allocation summary) then read it there, read-only,
// beside the live daemon. On failure prints why and returns "" with *exit_code set.
std::string DaemonDataDir(const std::string& socket, int* exit_code) {
  Common c;
  c.socket = socket;
  auto client = ConnectOrSay(c, exit_code);
  if (!client) return "";
  auto r = CallOrSay(*client, "daemon.status", json::object(), exit_code);
  if (!r) return "";
  std::string dir = r->value("data_dir", std::string());
  if (dir.empty()) {
    std::fprintf(stderr, "hrcctl: the daemon's status names no data_dir (an older hrcd?); "
                         "give --data-dir DIR\n");
    *exit_code = kExitCheckFailed;
  }
  return dir;
}

}  // namespace hrc::ctl
