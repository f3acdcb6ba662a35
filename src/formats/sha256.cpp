// SHA-256 from OpenSSL's libcrypto (EVP digest API): the certificate digest comes from a vetted
// implementation. This is the only file that includes OpenSSL.
#include "helisynth/sha256.hpp"

#include <memory>
#include <stdexcept>

#include <openssl/crypto.h>
#include <openssl/evp.h>

namespace helisynth {

std::string sha256_hex(std::string_view data) {
  // libcrypto's default initialisation reads openssl.cnf (OPENSSL_CONF or the system file),
  // which may load other providers: a file outside the tool would take part in the digest
  // verify compares, and reading it is most of the digest's cost (~1 ms a process). The
  // built-in default provider's SHA-256 is all that is needed.
  static const bool initialised = OPENSSL_init_crypto(OPENSSL_INIT_NO_LOAD_CONFIG, nullptr) == 1;
  if (!initialised) throw std::runtime_error("libcrypto failed to initialise");
  const std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(),
                                                                    &EVP_MD_CTX_free);
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  // These fail only when libcrypto cannot allocate, which is not bad input.
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1 ||
      EVP_DigestUpdate(ctx.get(), data.data(), data.size()) != 1 ||
      EVP_DigestFinal_ex(ctx.get(), digest, &length) != 1) {
    throw std::runtime_error("libcrypto SHA-256 failed");
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex(2 * length, '0');
  for (unsigned int i = 0; i < length; ++i) {
    hex[2 * i] = kHex[digest[i] >> 4];
    hex[2 * i + 1] = kHex[digest[i] & 0x0f];
  }
  return hex;
}

}  // namespace helisynth
