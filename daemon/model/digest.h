// daemon/model/digest.h — SHA-256 for the model library (internal; not installed): the
// source hash of a model (loader.cc) and the state hash (export.cc). OpenSSL's EVP
// one-shot digest; the header keeps <openssl/evp.h> out of model.h.
#pragma once

#include <openssl/evp.h>

#include <string>
#include <string_view>

namespace hrc::model::digest {

// The 32 raw bytes of SHA-256(data).
inline std::string Sha256Raw(std::string_view data) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_Digest(data.data(), data.size(), md, &len, EVP_sha256(), nullptr);
  return std::string(reinterpret_cast<const char*>(md), len);
}

// Lower-case hex of raw bytes.
inline std::string Hex(std::string_view raw) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string s;
  s.reserve(raw.size() * 2);
  for (unsigned char c : raw) {
    s += kHex[c >> 4];
    s += kHex[c & 15];
  }
  return s;
}

}  // namespace hrc::model::digest
