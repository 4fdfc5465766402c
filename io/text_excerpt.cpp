#include "io/text_excerpt.h"

namespace eg::io {

std::string excerpt(std::string_view s) {
  constexpr std::size_t kMaxChars = 60, kCut = kMaxChars - 3;  // room for "..."
  static const char kHex[] = "0123456789abcdef";
  std::string r;
  std::size_t cut = std::string::npos;  // where the text is cut if it grows past kMaxChars
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '\\') {
      r += "\\\\";
    } else if (c >= 0x20 && c < 0x7f) {
      r += ch;
    } else {
      r += "\\x";
      r += kHex[c >> 4];
      r += kHex[c & 15];
    }
    if (cut == std::string::npos && r.size() > kCut) cut = r.size() - (c == '\\' ? 2 : c >= 0x20 && c < 0x7f ? 1 : 4);
    if (r.size() > kMaxChars) return r.substr(0, cut) + "...";
  }
  return r;
}

}  // namespace eg::io
