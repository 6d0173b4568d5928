#pragma once
// The case fixtures shared by the C++ tests (tests/common/cases/*.toml): a few small scenes that
// a test varies with "dotted.key=value" overrides (the case file's --set syntax) instead of
// carrying its own copy of case text. SPHDEM_SOURCE_DIR is defined by sphdem_add_gtest.
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace sphdem::test {

inline std::string fixture_path(const std::string& name) {
  return std::string(SPHDEM_SOURCE_DIR) + "/tests/common/cases/" + name;
}

// The text of a fixture, e.g. fixture_text("box_2d.toml"); throws naming the file if missing.
inline std::string fixture_text(const std::string& name) {
  std::ifstream in(fixture_path(name));
  if (!in) throw std::runtime_error("test fixture " + fixture_path(name) + " cannot be read");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The 1-based line of the first occurrence of `needle` in `text` (0: absent), so that a test of
// an error's line number does not hard-code the fixture's layout.
inline int line_of(const std::string& text, const std::string& needle) {
  const auto p = text.find(needle);
  if (p == std::string::npos) return 0;
  int line = 1;
  for (std::size_t i = 0; i < p; ++i) line += text[i] == '\n';
  return line;
}

}  // namespace sphdem::test
