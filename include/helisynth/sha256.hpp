#pragma once
// SHA-256 (FIPS 180-4) of a byte string, for the certificate's problem digest; computed by
// OpenSSL's libcrypto.
#include <string>
#include <string_view>

namespace helisynth {

/// Lower-case hex digest of the bytes of `data`.
std::string sha256_hex(std::string_view data);

}  // namespace helisynth
