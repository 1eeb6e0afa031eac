#include "engine/log.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

namespace raven::engine {
namespace {

TEST(CsvLog, PartialUntilClosedThenComplete) {
  const std::string dir = testing::TempDir() + "/raven_log_test";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/ts.csv";
  std::filesystem::remove(path);
  {
    CsvLog log(path, {"t", "x"});
    log.row({0.0, 1.5});
    EXPECT_FALSE(std::filesystem::exists(path));
    EXPECT_TRUE(std::filesystem::exists(path + ".partial"));
    EXPECT_THROW(log.row({1.0}), std::logic_error);
    log.close();
  }
  EXPECT_TRUE(std::filesystem::exists(path));
  std::ifstream in(path);
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  EXPECT_EQ(header, "t,x");
  EXPECT_EQ(row, "0,1.5");
}

TEST(StateHasher, DependsOnEveryBit) {
  StateHasher a, b, c;
  a.add(1.0);
  b.add(1.0);
  c.add(std::nextafter(1.0, 2.0));
  EXPECT_EQ(a.value(), b.value());
  EXPECT_NE(a.value(), c.value());
  EXPECT_EQ(a.hex().size(), 16u);
}

}  // namespace
}  // namespace raven::engine
