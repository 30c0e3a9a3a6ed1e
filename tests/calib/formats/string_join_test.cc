#include "rigcal/calib/formats/string_join.h"

#include <gtest/gtest.h>

#include <array>
#include <set>
#include <string>
#include <vector>

namespace rigcal {
namespace {

TEST(StringJoin, NamesWithTheDefaultSeparator) {
  EXPECT_EQ(join(std::vector<std::string>{"cam1", "cam3", "cam4"}), "cam1, cam3, cam4");
}

TEST(StringJoin, OneElementHasNoSeparator) { EXPECT_EQ(join(std::vector<std::string>{"cam2"}), "cam2"); }

TEST(StringJoin, EmptyRangeIsEmpty) {
  EXPECT_EQ(join(std::vector<std::string>{}), "");
  EXPECT_EQ(join(std::vector<int>{}, "; "), "");
}

TEST(StringJoin, NumbersAreWrittenInDecimal) {
  EXPECT_EQ(join(std::vector<int>{3, -12, 0, 100000}), "3, -12, 0, 100000");
  EXPECT_EQ(join(std::set<unsigned>{7u, 2u}), "2, 7");  // any range, in its own order
}

TEST(StringJoin, CustomSeparator) {
  EXPECT_EQ(join(std::vector<std::string>{"none", "huber", "cauchy"}, "|"), "none|huber|cauchy");
  EXPECT_EQ(join(std::array<const char*, 2>{"3 direct views", "singular"}, "; "), "3 direct views; singular");
  EXPECT_EQ(join(std::vector<std::string>{"a", "b"}, ""), "ab");
}

TEST(StringJoin, EmptyElementsKeepTheirSeparators) {
  EXPECT_EQ(join(std::vector<std::string>{"", "x", ""}, ","), ",x,");
}

}  // namespace
}  // namespace rigcal
