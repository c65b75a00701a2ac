// daemon/core/cell_record_test.cc — the cell description in the config and the run start:
// hrcd loads the cell file's description: once, records its canonical JSON with its hash,
// and replay takes it back from the record alone (docs/cell.md).
#include "daemon/core/cell_record.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "daemon/core/config.h"

namespace hrc::core {
namespace {
namespace fs = std::filesystem;

std::string Src() {
  const char* s = std::getenv("HRC_SOURCE_DIR");
  return s ? s : ".";
}

class CellRecord : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("hrc_cell_record_test_" + std::to_string(getpid()));
    fs::create_directories(dir_);
    std::ofstream(dir_ / "model.yaml") << "name: m\n";
  }
  void TearDown() override { fs::remove_all(dir_); }
  Result<CellConfig> Parse(const std::string& text) {
    std::ofstream(dir_ / "c.yaml") << text;
    return ParseCellConfig(text, (dir_ / "c.yaml").string());
  }
  fs::path dir_;
};

TEST(CellRecordRepo, TheCrusherCellFileCarriesItsDescriptionIntoTheRunStart) {
  Overrides o;
  o.config_file = Src() + "/config/hrcd.yaml";
  o.cell_file = Src() + "/config/cells/crusher.yaml";
  auto c = LoadConfig(o);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->cell.description.tasks.size(), 28u);
  EXPECT_EQ(c->cell.description.agents.size(), 2u);
  EXPECT_EQ(c->cell.description_json, cell::CanonicalJson(c->cell.description));
  RunStart rs;
  rs.config = c->ToJson();
  // Through the record's bytes, as the log holds them.
  auto back = RunStartFromJson(nlohmann::json::parse(Encode(ToJson(rs))), 1);
  ASSERT_TRUE(back.ok());
  auto text = RecordedCellJson(*back, 1);
  ASSERT_TRUE(text.ok()) << text.status().ToString();
  EXPECT_EQ(*text, c->cell.description_json);
  auto d = RecordedCell(*back, 1);
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  EXPECT_EQ(d->FindTask("T7")->instruction, c->cell.description.FindTask("T7")->instruction);
  // An altered record is refused, naming the field.
  back->config["cell"]["description"]["tasks"][0]["duration_s"]["human"] = 99.0;
  auto altered = RecordedCellJson(*back, 1);
  ASSERT_FALSE(altered.ok());
  EXPECT_EQ(altered.status().code(), Code::kDataLoss);
  EXPECT_NE(altered.status().message().find("seq 1: run_start: config.cell.description_sha256"),
            std::string::npos)
      << altered.status().message();
  back->config["cell"].erase("description_sha256");
  auto nohash = RecordedCellJson(*back, 1);
  ASSERT_FALSE(nohash.ok());
  EXPECT_NE(nohash.status().message().find("description_sha256: missing"), std::string::npos);
  back->config["cell"]["description"] = "x";
  EXPECT_FALSE(RecordedCellJson(*back, 1).ok());
}

TEST(CellRecordRepo, ARunStartFromBeforeTheDescriptionGivesNone) {
  RunStart rs;
  rs.config = {{"cell", {{"name", "crusher"}}}};
  auto t = RecordedCellJson(rs, 1);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(*t, "");
  auto d = RecordedCell(rs, 1);
  ASSERT_TRUE(d.ok());
  EXPECT_TRUE(d->empty());
}

TEST_F(CellRecord, ACellFileWithoutDescriptionRecordsAnEmptyOne) {
  auto c = Parse("model: model.yaml\n");
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_TRUE(c->description.empty());
  DaemonConfig d;
  d.cell = *c;
  EXPECT_EQ(d.ToJson()["cell"]["description"]["tasks"], nlohmann::json::array());
  EXPECT_EQ(d.ToJson()["cell"]["description_sha256"], cell::Sha256Hex(c->description_json));
}

TEST_F(CellRecord, ABadDescriptionNamesTheCellFileLineAndField) {
  auto c = Parse("model: model.yaml\ndescription:\n  scene: [{id: t, shape: cone}]\n");
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("c.yaml:3: description.scene[0].shape: unknown shape"),
            std::string::npos)
      << c.status().message();
}

TEST_F(CellRecord, ADescriptionTooLargeForTheRunStartIsRefusedNamingTheURDF) {
  {
    std::ofstream u(dir_ / "big.urdf");
    u << "<robot name=\"big\">\n";
    for (int i = 0; i < 20000; ++i) u << "  <link name=\"link_" << i << "_padding_padding\"/>\n";
    u << "</robot>\n";
  }
  auto c = Parse("model: model.yaml\ndescription:\n  robots: [{id: big, urdf: big.urdf}]\n");
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("c.yaml:3: description: its JSON form is"), std::string::npos)
      << c.status().message();
  EXPECT_NE(c.status().message().find("robot big's URDF"), std::string::npos);
}

}  // namespace
}  // namespace hrc::core
