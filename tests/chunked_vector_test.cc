// The treemap's node store: growing must never move an element, copies must be independent and growable.

#include "treemap/chunked_vector.h"

#include <gtest/gtest.h>

#include <vector>

namespace loopbench {
namespace {

struct Item {
  int value = -1;
  std::vector<int> payload;
};

TEST(ChunkedVector, GrowingNeverMovesAnElement) {
  ChunkedVector<Item, 3> v;  // chunks of 8
  std::vector<const Item*> addresses;
  for (int i = 0; i < 100; ++i) {
    v.emplace_back();
    v[i].value = i;
    addresses.push_back(&v[i]);
  }
  ASSERT_EQ(v.size(), 100u);
  EXPECT_EQ(v.capacity(), 104u);
  for (int i = 0; i < 100; ++i) {
    EXPECT_EQ(&v[i], addresses[i]) << i;
    EXPECT_EQ(v[i].value, i);
  }
}

TEST(ChunkedVector, CopiesAreIndependentAndKeepGrowing) {
  ChunkedVector<Item, 2> a;  // chunks of 4
  for (int i = 0; i < 6; ++i) {
    a.emplace_back();
    a[i].value = i;
    a[i].payload.assign(3, i);
  }
  ChunkedVector<Item, 2> b = a;
  for (int i = 6; i < 11; ++i) {
    b.emplace_back();
    b[i].value = 10 * i;
  }
  b[0].payload[0] = 99;
  ASSERT_EQ(a.size(), 6u);
  ASSERT_EQ(b.size(), 11u);
  EXPECT_EQ(a[0].payload[0], 0);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(b[i].value, i);
  for (int i = 6; i < 11; ++i) EXPECT_EQ(b[i].value, 10 * i);
  EXPECT_EQ(b[5].payload, std::vector<int>(3, 5));
}

TEST(ChunkedVector, AtRejectsAnIndexPastTheEnd) {
  ChunkedVector<Item, 2> v;
  v.emplace_back();
  EXPECT_EQ(v.at(0).value, -1);
  EXPECT_THROW(v.at(1), std::out_of_range);
  EXPECT_THROW(v.at(4), std::out_of_range);
}

}  // namespace
}  // namespace loopbench
