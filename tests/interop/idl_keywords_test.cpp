// Every name idl/cdlab.idl declares is a legal IDL 4.2 identifier: none collides with a
// keyword (IDL 4.2 §7.2.3/§7.2.4: the comparison ignores case). Cyclone's idlc accepted a field
// named `component`; fastddsgen refused it, so another vendor could not build the types.

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

// IDL 4.2, Table 7-6 (all building blocks), and the integer types of §7.4.13.
const std::set<std::string> kKeywords = {
    "abstract",  "any",         "alias",     "attribute",  "bitfield",   "bitmask",    "bitset",
    "boolean",   "case",        "char",      "component",  "connector",  "const",      "consumes",
    "context",   "custom",      "default",   "double",     "exception",  "emits",      "enum",
    "eventtype", "factory",     "false",     "finder",     "fixed",      "float",      "getraises",
    "getter",    "home",        "import",    "in",         "inout",      "interface",  "local",
    "long",      "manages",     "map",       "mirrorport", "module",     "multiple",   "native",
    "object",    "octet",       "oneway",    "out",        "primarykey", "private",    "port",
    "porttype",  "provides",    "public",    "publishes",  "raises",     "readonly",   "setraises",
    "setter",    "sequence",    "short",     "string",     "struct",     "supports",   "switch",
    "true",      "truncatable", "typedef",   "typeid",     "typename",   "typeprefix", "unsigned",
    "union",     "uses",        "valuebase", "valuetype",  "void",       "wchar",      "wstring",
    "int8",      "uint8",       "int16",     "int32",      "int64",      "uint16",     "uint32",
    "uint64"};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

/// Tokens of IDL text without comments and annotations (identifiers, numbers, punctuation).
std::vector<std::string> tokens(const std::string& text) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < text.size();) {
    const char c = text[i];
    if (text.compare(i, 2, "//") == 0) {
      i = text.find('\n', i);
      if (i == std::string::npos) break;
    } else if (text.compare(i, 2, "/*") == 0) {
      i = text.find("*/", i);
      if (i == std::string::npos) break;
      i += 2;
    } else if (c == '@') {  // an annotation: @key, @final (its name is not a declaration)
      ++i;
      while (i < text.size() &&
             (std::isalnum(static_cast<unsigned char>(text[i])) || text[i] == '_'))
        ++i;
    } else if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      std::size_t j = i;
      while (j < text.size() &&
             (std::isalnum(static_cast<unsigned char>(text[j])) || text[j] == '_'))
        ++j;
      out.push_back(text.substr(i, j - i));
      i = j;
    } else if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
    } else {
      out.emplace_back(1, c);
      ++i;
    }
  }
  return out;
}

bool identifier(const std::string& t) {
  return !t.empty() && (std::isalpha(static_cast<unsigned char>(t[0])) || t[0] == '_');
}

/// The names a text declares: an identifier outside <...> right before `;` `,` `}` `=` `{`
/// `[` (members, enumerators, constants, structs and modules). Keywords in their own places
/// (`sequence<double, 8>`, `unsigned long k`) are not in these positions.
std::vector<std::string> declared_names(const std::string& text) {
  const auto t = tokens(text);
  std::vector<std::string> out;
  int angle = 0;  // inside sequence<...> / string<...>: type arguments, not declarations
  for (std::size_t i = 0; i + 1 < t.size(); ++i) {
    if (t[i] == "<") ++angle;
    if (t[i] == ">" && angle > 0) --angle;
    const std::string& next = t[i + 1];
    if (angle == 0 && identifier(t[i]) &&
        (next == ";" || next == "," || next == "}" || next == "=" || next == "{" || next == "["))
      out.push_back(t[i]);
  }
  return out;
}

std::vector<std::string> keyword_collisions(const std::string& text) {
  std::vector<std::string> bad;
  for (const auto& name : declared_names(text))
    if (kKeywords.count(lower(name)) > 0) bad.push_back(name);
  return bad;
}

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(IdlKeywords, CheckerFindsACollisionInAnyCase) {
  EXPECT_EQ(keyword_collisions("struct S { @key string component; double t; };"),
            std::vector<std::string>{"component"});
  EXPECT_EQ(keyword_collisions("enum E { A, Object };\nconst long Port = 1;"),
            (std::vector<std::string>{"Object", "Port"}));
  EXPECT_TRUE(keyword_collisions("struct S { sequence<double, 8> y; // component\n};").empty());
}

TEST(IdlKeywords, ShippedIdlDeclaresNoKeyword) {
  const std::string text = read(CDLAB_IDL);
  ASSERT_FALSE(text.empty()) << CDLAB_IDL;
  const auto names = declared_names(text);
  // The parse saw the declarations (a checker that sees nothing would pass anything).
  for (const char* expected : {"Profile", "run_id", "component_id", "published", "CONTROL_SWAP",
                               "APPLIED_OPEN_LOOP", "msg"})
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  EXPECT_EQ(keyword_collisions(text), std::vector<std::string>{});
}

}  // namespace
