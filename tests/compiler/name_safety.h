// Names from reward text never reach generated C++ (issue 14): the check
// that fuzz/names_fuzzer.cc runs on fuzzed names and the compiler tests
// (name_safety_test.cc) on a few hundred generated ones.
//
// Consumes: a string for every kind of name the language has: three dict
// keys (component names), two local variables, a helper function, its
// parameter, and a parameter of the reward with a default (a constant).
// Produces: the findings, empty when everything below held.
//
// The strings fill the slots of a fixed reward for quadcopter/hovering:
//   - Keys (with the other slots canonical): the reward compiles exactly
//     when every key follows the component-name rule (ComponentNameProblem),
//     each key that breaks it is reported with E0111 and nothing else is,
//     and the program's components carry the keys' values intact.
//   - Identifiers (with canonical keys), and all slots together: a reward
//     that compiles (strings that are not identifiers, keywords, names of
//     builtins do not, or change what the reward means) must give the same
//     native C++ source as the reward with canonical names (k0.., n0..).
//   - Every compiled program: its native source is unchanged when every
//     text field of the Program (names, roles, spans) is cleared, so no byte
//     of a name can reach the source, whatever the checker lets through.
//   - With `build`, that source is built and loaded (cached: once per source).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "runtime/native.h"
#include "runtime/program.h"

namespace rewardc::compiler::testing {

struct NameSlots {
  std::string keys[3];         // component names: any text
  std::string variables[2];    // local variables
  std::string helper;          // a helper function's name
  std::string helper_param;    // its parameter
  std::string constant_param;  // the reward's parameter with a default
  int literal_style = 0;       // how keys are spelled as literals (PythonLiteral)
};

struct NameSafetyOptions {
  bool build = false;             // also build and load each distinct source
  runtime::NativeOptions native;  // where (cache_dir) and how to build
};

struct NameSafetyResult {
  std::vector<std::string> findings;  // empty when every property held
  bool keys_compiled = false;         // the reward with these keys compiled
  bool all_compiled = false;          // the reward with every slot filled compiled
  int builds = 0;                     // sources built or found in the cache
};

NameSafetyResult CheckNames(const NameSlots& slots, const NameSafetyOptions& options = {});

// The C++ source of a program, and of its copy with every text field
// cleared; equal when the emitter reads no text. A finding or "".
std::string CheckSourceIgnoresText(const runtime::Program& program);

// A Python string literal whose value is text (UTF-8; bytes that are not
// are read as Latin-1 code points, as the value then is). style 0 escapes
// everything but printable ASCII (\x, \u, \U); style 1 writes every
// character the lexer takes as it is, escaping only quotes, backslashes,
// line breaks and NUL; style 2 is a raw string r"..." when text allows one.
std::string PythonLiteral(std::string_view text, int style);
// What PythonLiteral's literal means: text as UTF-8 (Latin-1 read as above).
std::string LiteralValue(std::string_view text);

// Slots from fuzz bytes: a style byte, then for each slot a length byte and
// that many bytes; with the style byte's bit 7, identifiers are first mapped
// onto identifier characters (so most inputs give names that compile).
NameSlots SlotsFromBytes(const uint8_t* data, size_t size);

}  // namespace rewardc::compiler::testing
