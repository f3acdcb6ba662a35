// SHA-256 from OpenSSL's libcrypto: the certificate digest comes from a vetted implementation.
// This is the only file that includes OpenSSL.
//
// The digest is computed by libcrypto's SHA-256 routines themselves (SHA256_Init/Update/Final),
// not through the EVP interface. EVP_DigestInit_ex fetches the algorithm from a provider, and
// the first fetch of a process initialises the default provider and its tables of every
// algorithm: ~5% of a paper synth process (perf), for one 2 KB digest; and linking EVP pulled
// the providers' code and tables into the static binary (41.6 -> 37.2 MB, 16,600 fewer
// relocations for the loader, 100 fewer page faults of every start-up; docs/PERFORMANCE.md).
// The routines are the same code the default provider calls (OpenSSL 3 marks them deprecated
// in favour of EVP, and keeps them); tests/test_sha256.cpp checks them against FIPS 180-4's
// vectors and against EVP's answer. No configuration file or provider takes part: the digest
// verify compares cannot be changed by an openssl.cnf outside the tool.
#define OPENSSL_SUPPRESS_DEPRECATED
#include "helisynth/sha256.hpp"

#include <stdexcept>

#include <openssl/sha.h>

namespace helisynth {

std::string sha256_hex(std::string_view data) {
  SHA256_CTX ctx;
  unsigned char digest[SHA256_DIGEST_LENGTH];
  // These return 0 only for a null argument.
  if (SHA256_Init(&ctx) != 1 || SHA256_Update(&ctx, data.data(), data.size()) != 1 ||
      SHA256_Final(digest, &ctx) != 1) {
    throw std::runtime_error("libcrypto SHA-256 failed");
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex(2 * SHA256_DIGEST_LENGTH, '0');
  for (int i = 0; i < SHA256_DIGEST_LENGTH; ++i) {
    hex[2 * i] = kHex[digest[i] >> 4];
    hex[2 * i + 1] = kHex[digest[i] & 0x0f];
  }
  return hex;
}

}  // namespace helisynth
