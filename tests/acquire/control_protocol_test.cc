// The control protocol's parser and reply builders (docs/protocol.md): every documented request
// parses to what it says, every malformed one gives an error reply that names the problem, and
// nothing throws whatever the bytes.

#include "rigcal/acquire/control_protocol.h"

#include <gtest/gtest.h>

#include <random>
#include <string>

#include "rigcal/acquire/base64.h"
#include "rigcal/acquire/protocol_messages.h"

namespace rigcal {
namespace {

using nlohmann::json;

const std::vector<std::string> kCams = {"cam1", "cam2", "cam3"};

Request parse_ok(const std::string& line) {
  ParsedRequest p = parse_request(line, kCams);
  EXPECT_TRUE(p.request.has_value()) << line << " -> " << p.error_reply.dump();
  return p.request.value_or(Request{});
}

std::string parse_error(const std::string& line) {
  ParsedRequest p = parse_request(line, kCams);
  EXPECT_FALSE(p.request.has_value()) << line;
  EXPECT_EQ(p.error_reply.value("ok", true), false);
  EXPECT_TRUE(p.error_reply.contains("id"));
  return p.error_reply.value("error", std::string());
}

TEST(ControlProtocol, DocumentedRequestsParse) {
  Request r = parse_ok(R"({"id":1,"cmd":"status"})");
  EXPECT_EQ(r.cmd, Command::kStatus);
  EXPECT_EQ(r.id, json(1));

  r = parse_ok(R"({"id":"abc","cmd":"set_feature","camera":"cam2","feature":"gain_db","value":3.5})");
  EXPECT_EQ(r.cmd, Command::kSetFeature);
  EXPECT_EQ(r.camera, "cam2");
  EXPECT_EQ(r.feature, Feature::kGainDb);
  EXPECT_DOUBLE_EQ(r.value, 3.5);
  EXPECT_EQ(r.id, json("abc"));

  r = parse_ok(R"({"cmd":"capture_global"})");
  EXPECT_EQ(r.cmd, Command::kCaptureGlobal);
  EXPECT_TRUE(r.check_board);
  EXPECT_TRUE(r.id.is_null());

  r = parse_ok(R"({"cmd":"capture_intrinsic","camera":"cam3","check_board":false})");
  EXPECT_EQ(r.camera, "cam3");
  EXPECT_FALSE(r.check_board);
  EXPECT_FALSE(r.force);
  EXPECT_EQ(r.wait_still_s, 0);

  r = parse_ok(R"({"cmd":"capture_global","force":true,"wait_still_s":2.5})");
  EXPECT_TRUE(r.force);
  EXPECT_DOUBLE_EQ(r.wait_still_s, 2.5);
  r = parse_ok(R"({"cmd":"capture_intrinsic","camera":"cam3","wait_still_s":1})");
  EXPECT_DOUBLE_EQ(r.wait_still_s, 1);
  EXPECT_NE(
      parse_error(R"({"cmd":"capture_global","wait_still_s":-1})").find("wait_still_s must be in [0, 600]"),
      std::string::npos);
  EXPECT_NE(
      parse_error(R"({"cmd":"capture_global","wait_still_s":"long"})").find("wait_still_s must be a number"),
      std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"capture_global","force":1})").find("true or false"), std::string::npos);

  r = parse_ok(R"({"id":[1,2],"cmd":"delete_set","set":5})");
  EXPECT_EQ(r.set_id, 5);
  EXPECT_EQ(r.id, json::array({1, 2}));
  EXPECT_EQ(parse_ok(R"({"cmd":"delete_set","set":7.0})").set_id, 7);

  r = parse_ok(R"({"cmd":"preview","cameras":["cam1","cam3","cam1"],"max_fps":2.5,"max_width":320})");
  EXPECT_EQ(r.cmd, Command::kPreview);
  EXPECT_EQ(r.cameras, (std::vector<std::string>{"cam1", "cam3"}));
  EXPECT_DOUBLE_EQ(r.max_fps, 2.5);
  EXPECT_EQ(r.max_width, 320);
  r = parse_ok(R"({"cmd":"preview"})");
  EXPECT_TRUE(r.cameras.empty());
  EXPECT_DOUBLE_EQ(r.max_fps, 5);
  EXPECT_EQ(r.max_width, 648);
  EXPECT_TRUE(parse_ok(R"({"cmd":"preview","stop":true})").stop);
  EXPECT_EQ(parse_ok(R"({"cmd":"watch"})").cmd, Command::kWatch);
  EXPECT_EQ(parse_ok(R"({"cmd":"reload"})").cmd, Command::kReload);
  EXPECT_EQ(parse_ok(R"({"cmd":"list_sets"})").cmd, Command::kListSets);
  EXPECT_EQ(parse_ok(R"({"cmd":"cameras"})").cmd, Command::kCameras);
}

TEST(ControlProtocol, MalformedLinesGetErrorsWithoutId) {
  EXPECT_NE(parse_error("not json").find("not valid JSON"), std::string::npos);
  EXPECT_NE(parse_error("[1,2,3]").find("must be a JSON object"), std::string::npos);
  EXPECT_NE(parse_error("\"status\"").find("must be a JSON object"), std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"status"} trailing)").find("not valid JSON"), std::string::npos);
  EXPECT_NE(parse_error(std::string(40, '[') + std::string(40, ']')).find("nested deeper"),
            std::string::npos);
  EXPECT_NE(parse_error(std::string(kMaxRequestLine + 1, ' ')).find("longer than"), std::string::npos);
  // Brackets inside strings are not nesting.
  EXPECT_NE(parse_error(R"({"cmd":"x","a":")" + std::string(100, '[') + R"("})").find("unknown command"),
            std::string::npos);
}

TEST(ControlProtocol, BadCommandsKeepTheirId) {
  ParsedRequest p = parse_request(R"({"id":42,"cmd":"explode"})", kCams);
  ASSERT_FALSE(p.request);
  EXPECT_EQ(p.error_reply["id"], json(42));
  EXPECT_NE(p.error_reply["error"].get<std::string>().find("capture_global"), std::string::npos);
  EXPECT_NE(parse_error(R"({"id":1})").find("missing \"cmd\""), std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":7})").find("cmd must be a string"), std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"status","verbose":true})").find("unknown argument \"verbose\""),
            std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"capture_global","camra":"cam1"})").find("takes check_board"),
            std::string::npos);
}

TEST(ControlProtocol, ArgumentsAreValidated) {
  EXPECT_NE(parse_error(R"({"cmd":"capture_intrinsic"})").find("cam1, cam2, cam3"), std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"capture_intrinsic","camera":"cam9"})").find("unknown camera \"cam9\""),
            std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"capture_intrinsic","camera":3})").find("camera name string"),
            std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"capture_global","check_board":"no"})").find("true or false"),
            std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"set_feature","camera":"cam1","feature":"Gain","value":1})")
                .find("exposure_us or gain_db"),
            std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"set_feature","camera":"cam1","feature":"gain_db","value":"3"})")
                .find("value must be a number"),
            std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"set_feature","camera":"cam1","feature":"gain_db","value":true})")
                .find("value must be a number"),
            std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"set_feature","camera":"cam1","feature":"exposure_us","value":5})")
                .find("out of range [10, 10000000]"),
            std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"set_feature","camera":"cam1","feature":"gain_db","value":49})")
                .find("out of range"),
            std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"preview","max_fps":0})").find("max_fps"), std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"preview","max_fps":31})").find("max_fps"), std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"preview","max_width":8})").find("max_width"), std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"preview","max_width":100.5})").find("max_width"), std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"preview","cameras":"cam1"})").find("list of camera names"),
            std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"preview","cameras":["cam1","camX"]})").find("unknown camera \"camX\""),
            std::string::npos);
}

TEST(ControlProtocol, SetIdsMustBePositiveIntegers) {
  for (const char* bad : {R"("../../etc")", R"("5")", "-1", "0", "2.5", "1e300", "null", "[5]", R"({"id":5})",
                          "true", "18446744073709551615", "1000000"}) {
    const std::string err = parse_error(std::string(R"({"cmd":"delete_set","set":)") + bad + "}");
    EXPECT_NE(err.find("positive integer set id"), std::string::npos) << bad << ": " << err;
  }
  EXPECT_NE(parse_error(R"({"cmd":"delete_set"})").find("missing \"set\""), std::string::npos);
}

TEST(ControlProtocol, RandomBytesNeverThrow) {
  std::mt19937 rng(7);
  const std::string alphabet =
      "{}[]\",:0123456789.-eE truefalsnul\\\x01\xff\xc3"
      "cmdidstatus";
  for (int k = 0; k < 5000; ++k) {
    std::string line(rng() % 200, ' ');
    for (char& c : line) c = k % 2 ? static_cast<char>(rng()) : alphabet[rng() % alphabet.size()];
    ParsedRequest p;
    ASSERT_NO_THROW(p = parse_request(line, kCams)) << k;
    if (!p.request) {
      ASSERT_FALSE(p.error_reply.value("error", std::string()).empty());
      ASSERT_NO_THROW(to_line(p.error_reply));
    }
  }
}

TEST(ControlProtocol, RepliesAndLines) {
  const json ok = ok_reply(json("x"), {{"set", 3}, {"ok", false}, {"id", 9}});
  EXPECT_EQ(ok["id"], json("x"));
  EXPECT_EQ(ok["ok"], json(true));  // results cannot override the envelope
  EXPECT_EQ(ok["set"], json(3));
  const json err = error_reply(nullptr, "refused: camera cam3 is disconnected");
  EXPECT_EQ(err["ok"], json(false));
  EXPECT_TRUE(err["id"].is_null());

  // Invalid UTF-8 in a value (e.g. echoed from a client) is replaced, never thrown.
  const std::string line = to_line(error_reply(nullptr, std::string("bad \xff\xfe byte")));
  EXPECT_EQ(line.back(), '\n');
  EXPECT_EQ(line.find('\n'), line.size() - 1);
  EXPECT_FALSE(json::parse(line).is_discarded());
}

TEST(ControlProtocol, Base64MatchesRfc4648) {
  // RFC 4648 section 10 test vectors.
  const std::vector<std::pair<std::string, std::string>> vectors = {{"", ""},
                                                                    {"f", "Zg=="},
                                                                    {"fo", "Zm8="},
                                                                    {"foo", "Zm9v"},
                                                                    {"foob", "Zm9vYg=="},
                                                                    {"fooba", "Zm9vYmE="},
                                                                    {"foobar", "Zm9vYmFy"}};
  for (const auto& [plain, encoded] : vectors) {
    EXPECT_EQ(base64_encode(reinterpret_cast<const std::uint8_t*>(plain.data()), plain.size()), encoded);
    const auto back = base64_decode(encoded);
    EXPECT_EQ(std::string(back.begin(), back.end()), plain);
  }
  std::vector<std::uint8_t> all(256);
  for (int i = 0; i < 256; ++i) all[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(i);
  EXPECT_EQ(base64_decode(base64_encode(all.data(), all.size())), all);
  EXPECT_THROW(base64_decode("abc"), std::invalid_argument);
  EXPECT_THROW(base64_decode("ab!="), std::invalid_argument);
  EXPECT_THROW(base64_decode("Zm9v!"), std::invalid_argument);
  EXPECT_THROW(base64_decode("Zg=a"), std::invalid_argument);
  EXPECT_THROW(base64_decode("Z"), std::invalid_argument);
}

TEST(ControlProtocol, Base64DecodesIntoABufferAndReportsTheLength) {
  std::uint8_t out[4] = {9, 9, 9, 9};
  EXPECT_EQ(base64_decode_into("Zm9vYg==", out, 4), 4u);
  EXPECT_EQ(std::string(out, out + 4), "foob");
  // A longer text reports its whole length and writes only what fits.
  std::uint8_t small[2] = {0, 0};
  EXPECT_EQ(base64_decode_into("Zm9vYmFy", small, 2), 6u);
  EXPECT_EQ(std::string(small, small + 2), "fo");
  EXPECT_THROW(base64_decode_into("Zm9v!", out, 4), std::invalid_argument);
}

TEST(ControlProtocol, CtlArgumentsBecomeRequests) {
  json r = request_from_args({"capture_global"});
  EXPECT_EQ(r["cmd"], "capture_global");
  EXPECT_FALSE(r.contains("check_board"));
  r = request_from_args({"capture_intrinsic", "cam2", "--no-board-check"});
  EXPECT_EQ(r["camera"], "cam2");
  EXPECT_EQ(r["check_board"], false);
  EXPECT_FALSE(r.contains("force"));
  r = request_from_args({"capture_global", "--force", "--wait-still", "2.5"});
  EXPECT_EQ(r["force"], true);
  EXPECT_DOUBLE_EQ(r["wait_still_s"].get<double>(), 2.5);
  r = request_from_args({"capture_intrinsic", "--wait-still", "3", "cam2"});
  EXPECT_EQ(r["camera"], "cam2");
  EXPECT_DOUBLE_EQ(r["wait_still_s"].get<double>(), 3);
  EXPECT_FALSE(r.contains("force"));
  EXPECT_THROW(request_from_args({"capture_global", "--wait-still"}), std::invalid_argument);
  EXPECT_THROW(request_from_args({"capture_global", "--wait-still", "soon"}), std::invalid_argument);
  EXPECT_THROW(request_from_args({"capture_global", "--wait-still", "-1"}), std::invalid_argument);
  r = request_from_args({"set_feature", "cam1", "exposure_us", "8000"});
  EXPECT_EQ(r["feature"], "exposure_us");
  EXPECT_DOUBLE_EQ(r["value"].get<double>(), 8000);
  EXPECT_EQ(request_from_args({"delete_set", "5"})["set"], json(5));
  // What rigcal-ctl builds, the daemon's parser accepts.
  for (const auto& args :
       std::vector<std::vector<std::string>>{{"status"},
                                             {"cameras"},
                                             {"list_sets"},
                                             {"reload"},
                                             {"capture_global"},
                                             {"capture_global", "--force", "--wait-still", "5"},
                                             {"capture_intrinsic", "cam1"},
                                             {"set_feature", "cam3", "gain_db", "2"},
                                             {"delete_set", "12"}}) {
    EXPECT_TRUE(parse_request(to_line(request_from_args(args)), kCams).request.has_value()) << args[0];
  }
  EXPECT_THROW(request_from_args({}), std::invalid_argument);
  EXPECT_THROW(request_from_args({"capture_intrinsic"}), std::invalid_argument);
  EXPECT_THROW(request_from_args({"delete_set", "../../etc"}), std::invalid_argument);
  EXPECT_THROW(request_from_args({"set_feature", "cam1", "gain_db", "loud"}), std::invalid_argument);
  EXPECT_THROW(request_from_args({"frobnicate"}), std::invalid_argument);
}

TEST(ControlProtocol, RepliesPrintAsReadableLines) {
  EXPECT_EQ(reply_to_text(json{{"id", 1}, {"ok", false}, {"error", "refused: camera cam3 is disconnected"}}),
            "error: refused: camera cam3 is disconnected\n");
  EXPECT_EQ(reply_to_text(json{{"id", 1}, {"ok", true}}), "ok\n");
  const std::string text = reply_to_text(
      json{{"id", 1}, {"ok", true}, {"set", {{"id", 7}, {"frames", json::array({{{"camera", "cam1"}}})}}}});
  EXPECT_NE(text.find("set.id: 7\n"), std::string::npos) << text;
  EXPECT_NE(text.find("set.frames[0].camera: cam1\n"), std::string::npos) << text;
}

TEST(ControlProtocol, DoctorTakesNoArguments) {
  EXPECT_EQ(parse_ok(R"({"id":3,"cmd":"doctor"})").cmd, Command::kDoctor);
  EXPECT_NE(parse_error(R"({"cmd":"doctor","camera":"cam1"})").find("doctor (it takes none)"),
            std::string::npos);
  EXPECT_EQ(request_from_args({"doctor"})["cmd"], "doctor");
  EXPECT_THROW(request_from_args({"doctor", "cam1"}), std::invalid_argument);
}

}  // namespace
}  // namespace rigcal

namespace rigcal {
namespace {

TEST(ControlProtocol, AutoCaptureTakesAKindAndForIntrinsicACamera) {
  Request r = parse_ok(R"({"id":4,"cmd":"auto_capture","enabled":true,"kind":"global"})");
  EXPECT_EQ(r.cmd, Command::kAutoCapture);
  EXPECT_TRUE(r.enabled);
  EXPECT_FALSE(r.intrinsic);
  r = parse_ok(R"({"cmd":"auto_capture","enabled":true,"kind":"intrinsic","camera":"cam2"})");
  EXPECT_TRUE(r.intrinsic);
  EXPECT_EQ(r.camera, "cam2");
  r = parse_ok(R"({"cmd":"auto_capture","enabled":false})");
  EXPECT_FALSE(r.enabled);
  EXPECT_FALSE(r.intrinsic);
  EXPECT_NE(parse_error(R"({"cmd":"auto_capture"})").find("needs \"enabled\""), std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"auto_capture","enabled":1})").find("got 1"), std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"auto_capture","enabled":true,"kind":"both"})").find("global or intrinsic"),
            std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"auto_capture","enabled":true,"kind":"intrinsic"})")
                .find("cameras are cam1, cam2, cam3"),
            std::string::npos);
  EXPECT_NE(
      parse_error(R"({"cmd":"auto_capture","enabled":true,"kind":"intrinsic","camera":"cam9"})").find("cam9"),
      std::string::npos);
  EXPECT_NE(parse_error(R"({"cmd":"auto_capture","enabled":true,"camera":"cam1"})").find("takes no camera"),
            std::string::npos);

  json c = request_from_args({"auto-capture", "on"});
  EXPECT_EQ(c["cmd"], "auto_capture");
  EXPECT_EQ(c["enabled"], true);
  EXPECT_EQ(c["kind"], "global");
  c = request_from_args({"auto-capture", "off", "--intrinsic", "cam3"});
  EXPECT_EQ(c["enabled"], false);
  EXPECT_EQ(c["kind"], "intrinsic");
  EXPECT_EQ(c["camera"], "cam3");
  EXPECT_TRUE(parse_request(to_line(c), kCams).request.has_value());
  EXPECT_THROW(request_from_args({"auto-capture"}), std::invalid_argument);
  EXPECT_THROW(request_from_args({"auto-capture", "maybe"}), std::invalid_argument);
  EXPECT_THROW(request_from_args({"auto-capture", "on", "--intrinsic"}), std::invalid_argument);
}

}  // namespace
}  // namespace rigcal
