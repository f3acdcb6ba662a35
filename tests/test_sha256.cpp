// SHA-256 (libcrypto behind sha256_hex) against the FIPS 180-4 / NIST example vectors, across
// the padding boundaries, and against libcrypto's EVP interface (a second path to the digest:
// sha256_hex calls SHA256_Init/Update/Final directly, not EVP).
#include <gtest/gtest.h>
#include <openssl/evp.h>

#include <cstdint>
#include <memory>
#include <string>

#include "helisynth/sha256.hpp"

namespace helisynth {
namespace {

// NIST CSRC "Cryptographic Algorithm Validation: SHA-256 examples" and FIPS 180-2 appendix B.
TEST(Sha256, EmptyMessage) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

TEST(Sha256, OneBlockMessageAbc) {
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(Sha256, TwoBlockMessage448Bits) {
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

TEST(Sha256, Message896Bits) {
  EXPECT_EQ(sha256_hex("abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnop"
                       "jklmnopqklmnopqrlmnopqrsmnopqrstnopqrstu"),
            "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1");
}

TEST(Sha256, OneMillionTimesA) {
  EXPECT_EQ(sha256_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// Lengths around 56 and 64 bytes decide whether the length field needs an extra block. Expected
// values from Python's hashlib.sha256(b"a" * n).
TEST(Sha256, PaddingBoundaries) {
  const struct {
    std::size_t length;
    const char* digest;
  } cases[] = {
      {55, "9f4390f8d30c2dd92ec9f095b65e2b9ae9b0a925a5258e241c9f1e910f734318"},
      {56, "b35439a4ac6f0948b6d6f9e3c6af0f5f590ce20f1bde7090ef7970686ec6738a"},
      {63, "7d3e74a05d7db15bce4ad9ec0658ea98e3f06eeecf16b4c6fff2da457ddc2f34"},
      {64, "ffe054fe7ae0cb6dc65c3af9b61d5209f439851db43d0ba5997337df154668eb"},
      {65, "635361c48bb9eab14198e76ea8ab7f1a41685d6ad62aa9146d301d4f17eb0ae0"},
      {119, "31eba51c313a5c08226adf18d4a359cfdfd8d2e816b13f4af952f7ea6584dcfb"},
      {120, "2f3d335432c70b580af0e8e1b3674a7c020d683aa5f73aaaedfdc55af904c21c"},
  };
  for (const auto& c : cases) {
    EXPECT_EQ(sha256_hex(std::string(c.length, 'a')), c.digest) << "length " << c.length;
  }
}

TEST(Sha256, BytesAboveSevenBitsAreHashedUnsigned) {
  // std::string's char may be signed; the digest must depend on the byte values only.
  EXPECT_EQ(sha256_hex(std::string(1, '\xff')),
            "a8100ae6aa1940d0b663bb31cd466142ebbdbd5187131b92d93818987832eb89");
}

std::string evp_sha256_hex(const std::string& data) {
  const std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(), &EVP_MD_CTX_free);
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1 ||
      EVP_DigestUpdate(ctx.get(), data.data(), data.size()) != 1 ||
      EVP_DigestFinal_ex(ctx.get(), digest, &length) != 1) {
    return "EVP failed";
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  for (unsigned int i = 0; i < length; ++i) {
    hex += kHex[digest[i] >> 4];
    hex += kHex[digest[i] & 0x0f];
  }
  return hex;
}

// Every length from 0 to 300 bytes (all padding cases, several blocks) of pseudo-random bytes,
// and a 3 MB message, give EVP's digest.
TEST(Sha256, AgreesWithLibcryptoEvp) {
  std::uint64_t state = 0x9e3779b97f4a7c15u;
  std::string message;
  for (int length = 0; length <= 300; ++length) {
    EXPECT_EQ(sha256_hex(message), evp_sha256_hex(message)) << "length " << length;
    state = state * 6364136223846793005u + 1442695040888963407u;
    message += static_cast<char>(state >> 56);
  }
  std::string big(3u << 20, '\0');
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>((i * 2654435761u) >> 13);
  EXPECT_EQ(sha256_hex(big), evp_sha256_hex(big));
}

}  // namespace
}  // namespace helisynth
