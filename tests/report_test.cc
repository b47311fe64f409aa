#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "loopbench/model/input_error.h"
#include "loopbench/report/build_info.h"
#include "loopbench/report/provenance.h"
#include "loopbench/report/sha256.h"

namespace loopbench {
namespace {

TEST(Sha256, MatchesFips180TestVectors) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, PaddingBoundariesGiveDistinctDigests) {
  // Lengths 55, 56 and 64 straddle the one-block / two-block padding boundary.
  EXPECT_EQ(Sha256Hex(std::string(55, 'x')).size(), 64u);
  EXPECT_NE(Sha256Hex(std::string(55, 'x')), Sha256Hex(std::string(56, 'x')));
  EXPECT_NE(Sha256Hex(std::string(63, 'x')), Sha256Hex(std::string(64, 'x')));
}

TEST(Sha256, OfFileReadInPiecesMatchesDigestOfItsBytes) {
  // Longer than the file reader's 64 KiB buffer, not a multiple of it, with every byte value.
  std::string bytes(200003, '\0');
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>((i * 131) % 256);
  const std::string path = ::testing::TempDir() + "/sha256_pieces.bin";
  std::ofstream(path, std::ios::binary) << bytes;
  EXPECT_EQ(Sha256OfFile(path), Sha256Hex(bytes));
  std::ofstream(path, std::ios::binary | std::ios::trunc) << std::string(1000000, 'a');
  EXPECT_EQ(Sha256OfFile(path), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, OfMissingFileIsAnInputError) { EXPECT_THROW(Sha256OfFile("/nonexistent/file.g2o"), InputError); }

TEST(Provenance, RecordsBuildMachineDateAndInputHash) {
  const std::string path = ::testing::TempDir() + "/provenance_input.txt";
  std::ofstream(path) << "abc";
  const nlohmann::json p = CollectProvenance({path, 42u, "loopbench solve"});
  EXPECT_EQ(p["input_sha256"], "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(p["seed"], 42u);
  EXPECT_EQ(p["git_sha"], GetBuildInfo().git_sha);
  EXPECT_FALSE(p["git_sha"].get<std::string>().empty());
  EXPECT_EQ(p["clean_tree"].get<bool>(), p["git_sha"].get<std::string>().find("-dirty") == std::string::npos);
  EXPECT_FALSE(p["build_type"].get<std::string>().empty());
  EXPECT_FALSE(p["compiler"].get<std::string>().empty());
  EXPECT_FALSE(p["cpu_model"].get<std::string>().empty());
  EXPECT_EQ(p["date_utc"].get<std::string>().size(), 20u);  // 2026-12-13T19:21:42Z
  EXPECT_TRUE(p["input"] == path);
}

}  // namespace
}  // namespace loopbench
