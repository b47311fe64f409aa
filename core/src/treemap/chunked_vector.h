#pragma once

// A vector that grows in fixed chunks, so that growing never moves its elements. The treemap's node array
// is one: as a std::vector, each doubling moved every node in one step (35 ms at 65,536 nodes on the million
// loop, the slowest step of the run). Indexing costs one more load than a vector's.

#include <cstddef>
#include <stdexcept>
#include <vector>

namespace loopbench {

template <typename T, int kChunkBits = 10>
class ChunkedVector {
 public:
  static constexpr std::size_t kChunk = std::size_t{1} << kChunkBits;

  T& operator[](std::size_t i) { return chunks_[i >> kChunkBits][i & (kChunk - 1)]; }
  const T& operator[](std::size_t i) const { return chunks_[i >> kChunkBits][i & (kChunk - 1)]; }
  T& at(std::size_t i) { return i < size_ ? (*this)[i] : throw std::out_of_range("ChunkedVector::at"); }
  const T& at(std::size_t i) const {
    return i < size_ ? (*this)[i] : throw std::out_of_range("ChunkedVector::at");
  }
  std::size_t size() const { return size_; }
  std::size_t capacity() const { return chunks_.size() * kChunk; }

  void emplace_back() {
    if (size_ == chunks_.size() * kChunk) chunks_.emplace_back();
    std::vector<T>& last = chunks_.back();
    // A copied chunk keeps only its size as capacity: reserve once, before the first element it adds.
    if (last.capacity() < kChunk) last.reserve(kChunk);
    last.emplace_back();
    ++size_;
  }

 private:
  std::vector<std::vector<T>> chunks_;  // each chunk reserved to kChunk, never grown past it
  std::size_t size_ = 0;
};

}  // namespace loopbench
