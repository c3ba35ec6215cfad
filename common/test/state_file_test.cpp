#include "apo/common/state_file.hpp"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "apo/common/publication_ledger.hpp"

namespace apo {
namespace {

namespace fs = std::filesystem;

class StateFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("apo-state-test-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void write_raw(const fs::path& p, const std::string& bytes) {
    fs::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << bytes;
  }
  fs::path dir_;
};

TEST_F(StateFileTest, RoundTripsJsonAndBlob) {
  const StateFile file(dir_ / "sub" / "x.state");
  EXPECT_FALSE(file.load().data);
  EXPECT_TRUE(file.load().error.empty());  // absent is not an error
  std::string blob(1000, '\0');
  blob[3] = '\xff';
  file.save({{"segment", 3}, {"name", "castle"}}, blob);
  const LoadedState loaded = file.load();
  ASSERT_TRUE(loaded.data) << loaded.error;
  EXPECT_EQ(loaded.data->state["segment"], 3);
  EXPECT_EQ(loaded.data->blob, blob);
  EXPECT_FALSE(fs::exists(file.path().string() + ".tmp"));
  file.save({{"segment", 4}}, "", /*durable=*/true);
  EXPECT_EQ(file.load().data->state["segment"], 4);
  EXPECT_TRUE(file.load().data->blob.empty());
}

TEST_F(StateFileTest, TruncatedCorruptAndForeignFilesAreReportedNotThrown) {
  const StateFile file(dir_ / "x.state");
  const std::string good = format_state({{"a", 1}}, "blob");
  write_raw(file.path(), good.substr(0, good.size() - 2));
  LoadedState l = file.load();
  EXPECT_FALSE(l.data);
  EXPECT_NE(l.error.find("truncated"), std::string::npos) << l.error;
  EXPECT_NE(l.error.find(file.path().string()), std::string::npos) << l.error;

  std::string flipped = good;
  flipped[flipped.size() - 1] ^= 1;
  write_raw(file.path(), flipped);
  l = file.load();
  EXPECT_FALSE(l.data);
  EXPECT_NE(l.error.find("checksum"), std::string::npos) << l.error;

  write_raw(file.path(), "{\"a\": 1}");
  l = file.load();
  EXPECT_FALSE(l.data);
  EXPECT_NE(l.error.find("not a state file"), std::string::npos) << l.error;

  write_raw(file.path(), "");
  EXPECT_FALSE(file.load().data);
  EXPECT_FALSE(file.load().error.empty());

  write_raw(file.path(), "APOSTATE 1 x y z\n");
  EXPECT_FALSE(file.load().data);
  EXPECT_NE(file.load().error.find("malformed"), std::string::npos);
}

TEST_F(StateFileTest, StateDirectoryIsTheFirstEntryOfTheVariable) {
  ::setenv("STATE_DIRECTORY", "/var/lib/apo:/var/lib/other", 1);
  EXPECT_EQ(state_directory(), fs::path("/var/lib/apo"));
  ::setenv("STATE_DIRECTORY", "", 1);
  EXPECT_FALSE(state_directory());
  ::unsetenv("STATE_DIRECTORY");
  EXPECT_FALSE(state_directory());
}

TEST_F(StateFileTest, LedgerAnswersDoneAndPublished) {
  PublicationLedger ledger(2);
  EXPECT_FALSE(ledger.done_from(1, 10));
  ledger.record(1, 10, 100);
  EXPECT_TRUE(ledger.done_from(1, 10));
  EXPECT_FALSE(ledger.done_from(1, 11));
  EXPECT_TRUE(ledger.published(1, 100));
  EXPECT_FALSE(ledger.published(1, 101));
  EXPECT_FALSE(ledger.published(2, 100));
  ledger.record(2, 20, 200);
  ledger.record(3, 30, 300);
  EXPECT_EQ(ledger.size(), 2U);  // the oldest forgotten
  EXPECT_FALSE(ledger.done_from(1, 10));
  const PublicationLedger back = PublicationLedger::from_json(ledger.to_json());
  EXPECT_TRUE(back.published(3, 300));
  EXPECT_TRUE(back.done_from(2, 20));
  EXPECT_THROW(PublicationLedger::from_json({{"format", "x"}}), std::runtime_error);
  EXPECT_THROW(
      PublicationLedger::from_json({{"format", "apo-ledger/1"}, {"segments", {{1, -2, 3}}}}),
      std::runtime_error);
}

TEST_F(StateFileTest, PersistentLedgerSurvivesAndIgnoresCorruptFiles) {
  {
    PersistentLedger ledger(dir_, "planner");
    EXPECT_TRUE(ledger.load_error().empty());
    ledger.record(1, 5, 6);
  }
  {
    PersistentLedger ledger(dir_, "planner");
    EXPECT_TRUE(ledger.load_error().empty());
    EXPECT_TRUE(ledger.done_from(1, 5));
  }
  write_raw(dir_ / "planner.state",
            format_state({{"format", "apo-ledger/1"}, {"segments", 3}}, ""));
  PersistentLedger ledger(dir_, "planner");
  EXPECT_NE(ledger.load_error().find("ignored"), std::string::npos) << ledger.load_error();
  EXPECT_EQ(ledger.ledger().size(), 0U);
  PersistentLedger memory(std::nullopt, "planner");
  memory.record(1, 2, 3);
  EXPECT_FALSE(memory.file());
}

}  // namespace
}  // namespace apo
