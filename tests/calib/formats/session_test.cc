#include "rigcal/calib/formats/session.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>

#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/formats/format_error.h"
#include "support/scratch_dir.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

RigConfig small_rig() {
  RigConfig rig;
  rig.name = "pair";
  rig.master = "a";
  CameraConfig a;
  a.name = "a";
  a.device = "replay";
  a.backend = Backend::kFake;
  a.width = 640;
  a.height = 480;
  a.fake.drop_probability = 0.1;
  CameraConfig b = a;
  b.name = "b";
  b.side = Side::kBack;
  rig.cameras = {a, b};
  rig.board.cols = 9;
  rig.board.rows = 6;
  rig.board.square_mm = 25.4;
  rig.board.glass.thickness_mm = 3.2;
  rig.trigger.max_spread_ms = 0.25;
  return rig;
}

FrameRecord frame(const std::string& camera, int k) {
  FrameRecord f;
  f.camera = camera;
  f.file = camera + ".png";
  f.serial = "0042";  // leading zero: must survive as a string
  f.frame_id = 18446744073709551000ull + static_cast<std::uint64_t>(k);
  f.device_timestamp_ns = -9223372036854775807LL + k;
  f.system_timestamp_ns = 1765682648123456789LL + k;
  f.exposure_us = 9999.999999999998;
  f.gain = 0.1 + 0.2;
  f.status = "success";
  f.pixel_format = "BayerRG12";
  f.bayer_pattern = "RGGB";
  return f;
}

SetRecord global_set() {
  SetRecord s;
  s.id = 42;
  s.kind = SetKind::kGlobal;
  s.created = "2026-12-14T03:24:08Z";
  s.spread_ms = 1.0 / 7.0;
  s.frames = {frame("a", 0), frame("b", 1)};
  s.frames[0].motion_px = 0.1 + 0.2;  // b's not known
  return s;
}

void expect_equal(const SetRecord& x, const SetRecord& y) {
  EXPECT_EQ(x.id, y.id);
  EXPECT_EQ(x.kind, y.kind);
  EXPECT_EQ(x.camera, y.camera);
  EXPECT_EQ(x.created, y.created);
  EXPECT_EQ(x.spread_ms, y.spread_ms);
  ASSERT_EQ(x.frames.size(), y.frames.size());
  for (std::size_t i = 0; i < x.frames.size(); ++i) {
    SCOPED_TRACE("frame " + std::to_string(i));
    const FrameRecord& a = x.frames[i];
    const FrameRecord& b = y.frames[i];
    EXPECT_EQ(a.camera, b.camera);
    EXPECT_EQ(a.file, b.file);
    EXPECT_EQ(a.serial, b.serial);
    EXPECT_EQ(a.frame_id, b.frame_id);
    EXPECT_EQ(a.device_timestamp_ns, b.device_timestamp_ns);
    EXPECT_EQ(a.system_timestamp_ns, b.system_timestamp_ns);
    EXPECT_EQ(a.exposure_us, b.exposure_us);
    EXPECT_EQ(a.gain, b.gain);
    EXPECT_EQ(a.status, b.status);
    EXPECT_EQ(a.pixel_format, b.pixel_format);
    EXPECT_EQ(a.bayer_pattern, b.bayer_pattern);
    EXPECT_EQ(a.motion_px, b.motion_px);
  }
}

int line_containing(const std::string& text, const std::string& needle) {
  const std::size_t pos = text.find(needle);
  EXPECT_NE(pos, std::string::npos) << needle;
  if (pos == std::string::npos) return -1;
  return 1 +
         static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(pos), '\n'));
}

std::string replace_once(std::string text, const std::string& from, const std::string& to) {
  const std::size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

template <typename Parse>
void expect_error(Parse parse, const std::string& text, int line, const std::string& key,
                  const std::string& says) {
  try {
    parse(text);
    ADD_FAILURE() << "no FormatError for key " << key << " in:\n" << text;
  } catch (const FormatError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.key(), key) << e.what();
    const std::string prefix =
        "s.yaml" + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + key + " ";
    EXPECT_EQ(std::string(e.what()).substr(0, prefix.size()), prefix) << e.what();
    EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
  }
}

void expect_set_error(const std::string& from, const std::string& to, const std::string& key,
                      const std::string& says) {
  // The error is on the last line the replacement wrote.
  const std::string original = set_record_to_yaml(global_set());
  const std::size_t pos = original.find(from);
  ASSERT_NE(pos, std::string::npos) << from;
  const std::string text = replace_once(original, from, to);
  const int line =
      1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(pos), '\n') +
                           std::count(to.begin(), to.end(), '\n'));
  expect_error([](const std::string& t) { parse_set_record(t, "s.yaml"); }, text, line, key, says);
}

// The n-th (0-based) ```yaml block after heading in docs/formats.md: the documented examples
// must be files the code reads.
std::string docs_example(const std::string& heading, int n = 0) {
  const std::string doc = read_file(std::string(RIGCAL_SOURCE_DIR) + "/docs/formats.md");
  std::size_t at = doc.find("\n" + heading + "\n");
  EXPECT_NE(at, std::string::npos) << heading;
  if (at == std::string::npos) return "";
  for (int k = 0; k <= n; ++k) at = doc.find("```yaml\n", at + 1);
  const std::size_t end = doc.find("```", at + 8);
  return doc.substr(at + 8, end - at - 8);
}

TEST(SessionDocs, ExamplesInDocsFormatsAreValid) {
  const SessionInfo info = parse_session_info(docs_example("### session.yaml"), "docs/formats.md");
  EXPECT_EQ(info.rig.cameras.size(), 2u);
  EXPECT_EQ(info.host, "lab-pc");
  const SetRecord global = parse_set_record(docs_example("### set.yaml"), "docs/formats.md");
  EXPECT_EQ(global.kind, SetKind::kGlobal);
  EXPECT_EQ(global.frames.size(), 2u);
  const SetRecord intrinsic = parse_set_record(docs_example("### set.yaml", 1), "docs/formats.md");
  EXPECT_EQ(intrinsic.kind, SetKind::kIntrinsic);
  EXPECT_EQ(intrinsic.frames.at(0).bayer_pattern, "RGGB");
}

TEST(SetRecord, RoundTripKeepsEveryField) {
  const SetRecord s = global_set();
  expect_equal(parse_set_record(set_record_to_yaml(s), "set.yaml"), s);

  SetRecord intrinsic;
  intrinsic.id = 999999;
  intrinsic.kind = SetKind::kIntrinsic;
  intrinsic.camera = "b";
  intrinsic.created = "2026-12-14T03:24:08.125+01:00";
  intrinsic.frames = {frame("b", 3)};
  intrinsic.frames[0].bayer_pattern = "";
  intrinsic.frames[0].status = "timeout";
  expect_equal(parse_set_record(set_record_to_yaml(intrinsic), "set.yaml"), intrinsic);
}

TEST(SetRecord, GlobalSetsWriteNoCameraKey) {
  EXPECT_EQ(set_record_to_yaml(global_set()).find("\ncamera:"), std::string::npos);
}

TEST(SetRecord, OptionalFrameKeysTakeDefaults) {
  const SetRecord s = parse_set_record(
      "id: 3\nkind: global\ncreated: 2026-12-14T03:24:08Z\nspread_ms: 0\nframes:\n  - {camera: a, file: "
      "a.png}\n",
      "s.yaml");
  ASSERT_EQ(s.frames.size(), 1u);
  const FrameRecord defaults;
  EXPECT_EQ(s.frames[0].status, defaults.status);
  EXPECT_EQ(s.frames[0].pixel_format, defaults.pixel_format);
  EXPECT_EQ(s.frames[0].serial, "");
  EXPECT_EQ(s.frames[0].frame_id, 0u);
  EXPECT_FALSE(s.frames[0].motion_px) << "a set of an older daemon has no motion";
}

TEST(SetRecordErrors, EachClassNamesLineAndKey) {
  expect_set_error("kind: global", "kind: both", "kind", "must be one of global|intrinsic, got both");
  expect_set_error("id: 42", "id: forty", "id", "must be an integer, got forty");
  expect_set_error("id: 42", "id: 1000000", "id", "must be in [0, 999999], got 1000000");
  expect_set_error("spread_ms:", "spreadms:", "spreadms", "is not a known key");
  expect_set_error("motion_px: 0.3", "motion_px: -1", "frames[0].motion_px", "must be >= 0, got -1");
  expect_set_error("spread_ms: 0.", "spread_ms: fast0.", "spread_ms", "must be a number, got fast0.1");
  expect_set_error("spread_ms: 0.", "spread_ms: -0.", "spread_ms", "must be >= 0, got -0.1");
  expect_set_error("created: 2026-12-14T03:24:08Z", "created: yesterday", "created",
                   "must be an ISO 8601 time");
  expect_set_error("kind: global", "kind: global\ncamera: a", "camera", "is only allowed in intrinsic sets");
  expect_set_error("    file: b.png", "    file: ../b.png", "frames[1].file",
                   "must be a path inside the set directory");
  expect_set_error("    file: b.png", "    file: /tmp/b.png", "frames[1].file", "must be a path inside");
  expect_set_error("    bayer_pattern: RGGB", "    bayer_pattern: RGBG", "frames[0].bayer_pattern",
                   "must be one of RGGB|BGGR|GRBG|GBRG or empty, got RGBG");
  expect_set_error("  - camera: b", "  - camera: a", "frames[1].camera", "must be unique in the set");
  expect_set_error("  - camera: b", "  - camera: B", "frames[1].camera", "must match [a-z0-9_-]+, got B");
  expect_set_error("    frame_id: 18446744073709551001", "    frame_id: -1", "frames[1].frame_id",
                   "must be an integer >= 0, got -1");
  expect_set_error("    frame_id: 18446744073709551001", "    speed: 3", "frames[1].speed",
                   "is not a known key");
  {  // missing key inside a list item: the item's line
    const std::string text = replace_once(set_record_to_yaml(global_set()), "    file: b.png\n", "");
    expect_error([](const std::string& t) { parse_set_record(t, "s.yaml"); }, text,
                 line_containing(text, "  - camera: b"), "frames[1].file", "is required");
  }
  {  // an intrinsic set needs its camera, and its frames must be of that camera
    SetRecord s = global_set();
    s.kind = SetKind::kIntrinsic;
    const std::string text = set_record_to_yaml(s);
    expect_error([](const std::string& t) { parse_set_record(t, "s.yaml"); }, text,
                 line_containing(text, "camera: \"\""), "camera", "must match [a-z0-9_-]+, got \"\"");
    const std::string without = replace_once(text, "camera: \"\"\n", "");
    expect_error([](const std::string& t) { parse_set_record(t, "s.yaml"); }, without, 0, "camera",
                 "is required");
    s.camera = "a";
    const std::string wrong = set_record_to_yaml(s);
    expect_error([](const std::string& t) { parse_set_record(t, "s.yaml"); }, wrong,
                 line_containing(wrong, "  - camera: b"), "frames[1].camera", "must be the set's camera a");
  }
}

TEST(SessionInfo, RoundTripEmbedsTheWholeRig) {
  SessionInfo info;
  info.rig = small_rig();
  info.created = now_iso8601();
  info.rigcal_version = rigcal_version();
  info.host = "lab-pc";
  const SessionInfo back = parse_session_info(session_info_to_yaml(info), "session.yaml");
  EXPECT_EQ(back.created, info.created);
  EXPECT_EQ(back.rigcal_version, info.rigcal_version);
  EXPECT_EQ(back.host, info.host);
  // The embedded rig reads back to the same rig file text.
  EXPECT_EQ(rig_config_to_yaml(back.rig), rig_config_to_yaml(info.rig));
  ASSERT_EQ(back.rig.cameras.size(), 2u);
  EXPECT_EQ(back.rig.cameras[1].side, Side::kBack);
  EXPECT_EQ(back.rig.board.square_mm, 25.4);
  EXPECT_EQ(back.rig.cameras[0].fake.drop_probability, 0.1);
}

TEST(SessionInfo, AwkwardStringsRoundTrip) {
  SessionInfo info;
  info.rig = small_rig();
  info.created = "2026-12-14T03:24:08Z";
  for (const std::string host : {"a: b",
                                 "# not a comment",
                                 " leading space",
                                 "trailing ",
                                 "null",
                                 "~",
                                 "0x1F",
                                 "-",
                                 "[1, 2]",
                                 "{a: 1}",
                                 "line\nbreak",
                                 "quote \" and ' both",
                                 "\xc3\xa9t\xc3\xa9",
                                 "*alias",
                                 "&anchor",
                                 "!tag",
                                 "%directive",
                                 "@at",
                                 "`tick",
                                 "1e5",
                                 "+12",
                                 ".inf",
                                 "No"}) {
    info.rigcal_version = host;
    info.host = host;
    const SessionInfo back = parse_session_info(session_info_to_yaml(info), "s.yaml");
    EXPECT_EQ(back.host, host);
    EXPECT_EQ(back.rigcal_version, host);
  }
}

TEST(SessionInfo, ErrorsInTheEmbeddedRigNameTheNestedKey) {
  SessionInfo info;
  info.rig = small_rig();
  info.created = "2026-12-14T03:24:08Z";
  info.rigcal_version = "0.1.0";
  const std::string text = replace_once(session_info_to_yaml(info), "square_mm: 25.4", "square_mm: -1");
  expect_error([](const std::string& t) { parse_session_info(t, "s.yaml"); }, text,
               line_containing(text, "square_mm"), "rig.board.square_mm", "must be > 0, got -1");
  const std::string no_version = replace_once(session_info_to_yaml(info), "rigcal_version: 0.1.0\n", "");
  expect_error([](const std::string& t) { parse_session_info(t, "s.yaml"); }, no_version, 0, "rigcal_version",
               "is required");
}

TEST(Session, NowIsUtcIso8601AndVersionIsTheProjects) {
  const std::string now = now_iso8601();
  ASSERT_EQ(now.size(), 20u) << now;
  for (std::size_t i = 0; i < now.size(); ++i) {
    const char expected = std::string("0000-00-00T00:00:00Z")[i];
    if (expected == '0') {
      EXPECT_TRUE(now[i] >= '0' && now[i] <= '9') << now;
    } else {
      EXPECT_EQ(now[i], expected) << now;
    }
  }
  // It is now: the year is the one std::time and gmtime give independently.
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  EXPECT_EQ(std::stoi(now.substr(0, 4)), tm.tm_year + 1900);
  // The version CMake's project() declares, read from the top-level CMakeLists.txt.
  const std::string cmake = read_file(std::string(RIGCAL_SOURCE_DIR) + "/CMakeLists.txt");
  const std::string marker = "project(rigcal VERSION ";
  const std::size_t at = cmake.find(marker);
  ASSERT_NE(at, std::string::npos);
  const std::size_t from = at + marker.size();
  EXPECT_EQ(rigcal_version(), cmake.substr(from, cmake.find_first_of(" )", from) - from));
  EXPECT_EQ(set_dir_name(42), "000042");
  EXPECT_EQ(set_dir_name(999999), "999999");
}

class SessionDir : public ::testing::Test {
 protected:
  test::ScratchDir scratch_{"session-test"};
  void make_set(const std::string& name, bool with_yaml, int id = 1) {
    fs::create_directories(dir_ / "sets" / name);
    if (with_yaml) {
      SetRecord s = global_set();
      s.id = id;
      write_file_atomically((dir_ / "sets" / name / "set.yaml").string(), set_record_to_yaml(s));
    }
  }
  const fs::path dir_ = scratch_.path();
};

TEST_F(SessionDir, ListSetIdsSeesOnlyCompleteSixDigitSets) {
  EXPECT_TRUE(list_set_ids(dir_.string()).empty());  // no sets/ yet
  make_set("000010", true, 10);
  make_set("000002", true, 2);
  make_set("000003", false);      // no set.yaml: not complete
  make_set(".tmp-000004", true);  // a commit in progress
  make_set("0000005", true);      // 7 digits
  make_set("00006", true);        // 5 digits
  std::ofstream((dir_ / "sets" / "000007").string()) << "a file, not a set";
  fs::create_directories(dir_ / "trash" / "000001");
  EXPECT_EQ(list_set_ids(dir_.string()), (std::vector<int>{2, 10}));
}

TEST_F(SessionDir, LoadSetRecordChecksTheIdAgainstTheDirectory) {
  make_set("000010", true, 10);
  EXPECT_EQ(load_set_record((dir_ / "sets" / "000010").string()).id, 10);
  EXPECT_EQ(load_set_record((dir_ / "sets" / "000010/").string()).id, 10);
  fs::create_directories(dir_ / "sets" / "000011");
  fs::copy_file(dir_ / "sets" / "000010" / "set.yaml", dir_ / "sets" / "000011" / "set.yaml");
  const std::string path = (dir_ / "sets" / "000011" / "set.yaml").string();
  try {
    load_set_record((dir_ / "sets" / "000011").string());
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.key(), "id");
    EXPECT_EQ(e.line(), 1);
    EXPECT_NE(std::string(e.what()).find("must match the set directory name 000011, got 10"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(SessionDir, LoadOfMissingFilesNamesThem) {
  try {
    load_session_info(dir_.string());
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.file(), (dir_ / "session.yaml").string());
    EXPECT_EQ(e.line(), 0);
    EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
  }
  try {
    load_set_record((dir_ / "sets" / "000001").string());
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.file(), (dir_ / "sets" / "000001" / "set.yaml").string());
  }
}

TEST_F(SessionDir, LoadSessionInfoReadsWhatWasWritten) {
  SessionInfo info;
  info.rig = small_rig();
  info.created = now_iso8601();
  info.rigcal_version = rigcal_version();
  info.host = "h";
  write_file_atomically((dir_ / "session.yaml").string(), session_info_to_yaml(info));
  const SessionInfo back = load_session_info(dir_.string());
  // Paths inside session.yaml are kept as written (the writer records them resolved).
  EXPECT_EQ(back.rig.cameras[0].device, "replay");
  EXPECT_EQ(back.created, info.created);
}

}  // namespace
}  // namespace rigcal
