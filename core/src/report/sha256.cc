#include "loopbench/report/sha256.h"

#include <dlfcn.h>
#include <openssl/evp.h>
#include <openssl/opensslv.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <type_traits>

#include "loopbench/model/input_error.h"

namespace loopbench {
namespace {

static_assert(OPENSSL_VERSION_MAJOR == 3, "the headers must be those of libcrypto.so.3");

// libcrypto's EVP entry points, dlopen()ed on the first digest: mapping and relocating libcrypto costs a
// few milliseconds, which programs that never write provenance (loopbench stats) need not pay.
struct Evp {
  decltype(&EVP_MD_CTX_new) ctx_new = nullptr;
  decltype(&EVP_MD_CTX_free) ctx_free = nullptr;
  decltype(&EVP_sha256) sha256 = nullptr;
  decltype(&EVP_DigestInit_ex) init = nullptr;
  decltype(&EVP_DigestUpdate) update = nullptr;
  decltype(&EVP_DigestFinal_ex) final = nullptr;
};

// Loaded once per process (thread-safe); throws std::runtime_error when libcrypto cannot be.
const Evp& LoadEvp() {
  static const Evp evp = [] {
    Evp e;
    void* lib = dlopen("libcrypto.so.3", RTLD_NOW | RTLD_LOCAL);
    if (lib == nullptr) return e;
    auto find = [lib](auto* fn, const char* name) {
      *fn = reinterpret_cast<std::decay_t<decltype(*fn)>>(dlsym(lib, name));
    };
    find(&e.ctx_new, "EVP_MD_CTX_new");
    find(&e.ctx_free, "EVP_MD_CTX_free");
    find(&e.sha256, "EVP_sha256");
    find(&e.init, "EVP_DigestInit_ex");
    find(&e.update, "EVP_DigestUpdate");
    find(&e.final, "EVP_DigestFinal_ex");
    return e;
  }();
  if (!evp.ctx_new || !evp.ctx_free || !evp.sha256 || !evp.init || !evp.update || !evp.final)
    throw std::runtime_error("sha256: cannot load libcrypto.so.3 (Debian: libssl3)");
  return evp;
}

// An EVP SHA-256 context (OpenSSL 3), fed piece by piece.
class Sha256Context {
 public:
  Sha256Context() : evp_(LoadEvp()), ctx_(evp_.ctx_new(), evp_.ctx_free) {
    if (!ctx_ || evp_.init(ctx_.get(), evp_.sha256(), nullptr) != 1) Fail("EVP_DigestInit_ex");
  }
  void Update(const void* data, std::size_t size) {
    if (evp_.update(ctx_.get(), data, size) != 1) Fail("EVP_DigestUpdate");
  }
  std::string HexDigest() {
    std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
    unsigned int size = 0;
    if (evp_.final(ctx_.get(), digest.data(), &size) != 1) Fail("EVP_DigestFinal_ex");
    static const char* kHex = "0123456789abcdef";
    std::string out;
    out.reserve(2 * size);
    for (unsigned int i = 0; i < size; ++i) {
      out.push_back(kHex[digest[i] >> 4]);
      out.push_back(kHex[digest[i] & 0xf]);
    }
    return out;
  }

 private:
  [[noreturn]] static void Fail(const char* call) {
    throw std::runtime_error(std::string("sha256: ") + call + " failed");
  }
  const Evp& evp_;
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx_;
};

}  // namespace

std::string Sha256Hex(std::string_view data) {
  Sha256Context sha;
  sha.Update(data.data(), data.size());
  return sha.HexDigest();
}

std::string Sha256OfFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, std::string("cannot open file: ") + std::strerror(errno));
  Sha256Context sha;
  std::array<char, 1 << 16> buffer;
  while (in) {
    in.read(buffer.data(), buffer.size());
    sha.Update(buffer.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw InputError(path, 0, std::string("cannot read file: ") + std::strerror(errno));
  return sha.HexDigest();
}

}  // namespace loopbench
