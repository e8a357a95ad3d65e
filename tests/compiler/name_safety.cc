#include "tests/compiler/name_safety.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <set>

#include <fmt/format.h>

#include "compiler/components.h"
#include "compiler/compile.h"
#include "compiler/render.h"
#include "compiler/source.h"
#include "tasks/task_spec.h"

namespace rewardc::compiler::testing {
namespace {

const tasks::TaskSpec& Hovering() {
  static const tasks::TaskSpec* task = [] {
    tasks::LoadResult r = tasks::LoadTask("quadcopter/hovering");
    if (!r.spec) {
      std::fprintf(stderr,
                   "name_safety: cannot load quadcopter/hovering (set REWARDC_TASKS_DIR)\n");
      std::abort();
    }
    return new tasks::TaskSpec(std::move(*r.spec));
  }();
  return *task;
}

// text as code points: UTF-8, a byte that is not read as Latin-1.
std::vector<int32_t> CodePoints(std::string_view text) {
  std::vector<int32_t> out;
  for (size_t i = 0; i < text.size();) {
    const size_t at = i;
    const int32_t cp = NextCodePoint(text, &i);
    out.push_back(cp >= 0 ? cp : static_cast<unsigned char>(text[at]));
  }
  return out;
}

// The reward with the slots as given: identifiers as they are, keys as literals.
std::string Reward(const NameSlots& s) {
  const auto key = [&](int i) { return PythonLiteral(s.keys[i], s.literal_style); };
  return fmt::format(
      "import numpy as np\n"
      "\n"
      "\n"
      "def {helper}({hp}, scale=2.0):\n"
      "    return np.abs({hp}) * scale\n"
      "\n"
      "\n"
      "def reward_function(copter_pos, target_pos, {cp}=0.5):\n"
      "    {v0} = np.linalg.norm(copter_pos - target_pos)\n"
      "    {v1} = {helper}(copter_pos[2] - target_pos[2]) + {cp}\n"
      "    return -{v0} + 0.1 * {v1}, {{{k0}: -{v0}, {k1}: {v1}, {k2}: 0.1 * {v1}}}\n",
      fmt::arg("helper", s.helper), fmt::arg("hp", s.helper_param),
      fmt::arg("cp", s.constant_param), fmt::arg("v0", s.variables[0]),
      fmt::arg("v1", s.variables[1]), fmt::arg("k0", key(0)), fmt::arg("k1", key(1)),
      fmt::arg("k2", key(2)));
}

// The slots with canonical keys (k0, k1, k2) and/or canonical identifiers
// (n0..n4), keeping which slots are equal to which.
NameSlots Canonical(const NameSlots& s, bool keys, bool identifiers) {
  NameSlots c = s;
  if (keys) {
    for (int i = 0; i < 3; ++i) {
      int first = i;
      for (int j = 0; j < i; ++j) {
        if (LiteralValue(s.keys[j]) == LiteralValue(s.keys[i])) {
          first = j;
          break;
        }
      }
      c.keys[i] = fmt::format("k{}", first);
    }
  }
  if (identifiers) {
    const std::string* from[] = {&s.variables[0], &s.variables[1], &s.helper, &s.helper_param,
                                 &s.constant_param};
    std::string* to[] = {&c.variables[0], &c.variables[1], &c.helper, &c.helper_param,
                         &c.constant_param};
    for (int i = 0; i < 5; ++i) {
      int first = i;
      for (int j = 0; j < i; ++j) {
        if (*from[j] == *from[i]) {
          first = j;
          break;
        }
      }
      *to[i] = fmt::format("n{}", first);
    }
  }
  return c;
}

bool IdentifiersDistinct(const NameSlots& s) {
  const std::set<std::string> names = {s.variables[0], s.variables[1], s.helper, s.helper_param,
                                       s.constant_param};
  return names.size() == 5;
}

std::string Quoted(std::string_view text) { return QuotedName(text); }

struct Compiled1 {
  std::string text;
  Compiled compiled;
};

Compiled1 CompileSlots(const NameSlots& s) {
  Compiled1 c;
  c.text = Reward(s);
  c.compiled = Compile("names.py", c.text, Hovering());
  return c;
}

std::string Diagnostics(const Compiled1& c) {
  return RenderText(*c.compiled.front_end.source, c.compiled.front_end.sink.diagnostics());
}

// Builds and loads the program's kernel (once per distinct source in this
// process) and runs it beside the interpreter on a few envs.
void BuildOnce(const runtime::Program& program, const NameSafetyOptions& options,
               NameSafetyResult* out) {
  static std::set<size_t> built;
  const std::string source = runtime::NativeSource(program);
  if (!built.insert(std::hash<std::string>{}(source)).second) return;
  runtime::Program native = program;
  const runtime::NativeResult r = runtime::AttachNative(native, options.native);
  ++out->builds;
  if (!r.ok) {
    out->findings.push_back("the native source does not build or load: " + r.error);
    return;
  }
  const runtime::ObsLayout layout = MakeLayout(Hovering());
  runtime::ObsBatch obs(&layout, 5);
  for (size_t i = 0; i < obs.data().size(); ++i) obs.data()[i] = std::sin(1.0 + i);
  runtime::Program interpreted = program;
  std::vector<double> a(5), b(5);
  interpreted.Evaluate(obs, a, {});
  native.Evaluate(obs, b, {});
  if (std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) != 0)
    out->findings.push_back("the native kernel computes other totals than the interpreter");
}

}  // namespace

std::string CheckSourceIgnoresText(const runtime::Program& program) {
  runtime::Program bare = program;
  bare.total.name.clear();
  for (runtime::Output& o : bare.components) o.name.clear();
  for (runtime::Param& p : bare.params) {
    runtime::Param cleared;  // no name, role or observable names; the numbers kept
    cleared.value = p.value;
    cleared.original = p.original;
    cleared.is_int = p.is_int;
    p = cleared;
  }
  for (std::string& n : bare.obs_names) n.clear();
  for (auto* code : {&bare.uniform_code, &bare.varying_code}) {
    for (runtime::Instr& in : *code) in.begin = in.end = 0;
  }
  if (runtime::NativeSource(bare) == runtime::NativeSource(program)) return "";
  return "the native source changes when the program's names and spans are cleared: text of the "
         "reward reaches the C++";
}

std::string LiteralValue(std::string_view text) {
  std::string out;
  for (const int32_t cp : CodePoints(text)) AppendUtf8(out, cp);
  return out;
}

std::string PythonLiteral(std::string_view text, int style) {
  const std::vector<int32_t> cps = CodePoints(text);
  if (style == 2) {
    bool raw_ok = true;
    for (const int32_t cp : cps)
      raw_ok &= cp != '"' && cp != '\\' && cp != '\n' && cp != '\r' && cp != 0;
    if (raw_ok) return "r\"" + LiteralValue(text) + "\"";
    style = 0;
  }
  std::string out = "\"";
  for (const int32_t cp : cps) {
    if (cp == '"' || cp == '\\') {
      out += '\\';
      out += static_cast<char>(cp);
    } else if (cp == '\n') {
      out += "\\n";
    } else if (cp == '\r') {
      out += "\\r";
    } else if (cp >= 0x20 && cp < 0x7F) {
      out += static_cast<char>(cp);
    } else if (style == 1 && cp != 0) {
      AppendUtf8(out, cp);
    } else if (cp < 0x100) {
      out += fmt::format("\\x{:02x}", cp);
    } else if (cp < 0x10000) {
      out += fmt::format("\\u{:04x}", cp);
    } else {
      out += fmt::format("\\U{:08x}", cp);
    }
  }
  return out + "\"";
}

NameSlots SlotsFromBytes(const uint8_t* data, size_t size) {
  NameSlots s;
  size_t at = 0;
  const uint8_t flags = size > 0 ? data[at++] : 0;
  s.literal_style = flags % 3;
  const bool map_identifiers = (flags & 0x80) != 0;
  const auto next = [&]() {
    std::string text;
    if (at >= size) return text;
    const size_t wanted = data[at++] % 96;
    const size_t len = std::min<size_t>(wanted, size - at);
    text.assign(reinterpret_cast<const char*>(data + at), len);
    at += len;
    return text;
  };
  const auto identifier = [&](std::string text, const char* fallback) {
    if (!map_identifiers) return text.empty() ? std::string(fallback) : text;
    static constexpr char kChars[] =
        "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ_0123456789";
    for (size_t i = 0; i < text.size(); ++i) {
      const size_t n = i == 0 ? 53 : 63;  // no digit first
      text[i] = kChars[static_cast<unsigned char>(text[i]) % n];
    }
    return text.empty() ? std::string(fallback) : text;
  };
  for (std::string& k : s.keys) k = next();
  s.variables[0] = identifier(next(), "distance");
  s.variables[1] = identifier(next(), "height");
  s.helper = identifier(next(), "shaped");
  s.helper_param = identifier(next(), "x");
  s.constant_param = identifier(next(), "bonus");
  return s;
}

NameSafetyResult CheckNames(const NameSlots& slots, const NameSafetyOptions& options) {
  NameSafetyResult out;
  const auto finding = [&](const std::string& what, const Compiled1& c) {
    out.findings.push_back(
        fmt::format("{}\n--- reward ---\n{}--- diagnostics ---\n{}", what, c.text, Diagnostics(c)));
  };
  // the reference: every name canonical
  const Compiled1 canonical = CompileSlots(Canonical(slots, true, true));
  const bool distinct = IdentifiersDistinct(slots);
  if (!canonical.compiled.program) {
    if (distinct) finding("the reward with canonical names does not compile", canonical);
    return out;
  }
  const std::string reference = runtime::NativeSource(*canonical.compiled.program);
  const auto same_source = [&](const Compiled1& c, const char* what) {
    const std::string source = runtime::NativeSource(*c.compiled.program);
    if (source != reference) {
      finding(fmt::format("{}: the native source differs from the one with canonical names", what),
              c);
    }
    if (std::string f = CheckSourceIgnoresText(*c.compiled.program); !f.empty()) finding(f, c);
    if (options.build) BuildOnce(*c.compiled.program, options, &out);
  };
  same_source(canonical, "canonical names");

  // keys: compiled exactly when every key is a valid name; each invalid one is E0111
  const Compiled1 keyed = CompileSlots(Canonical(slots, false, true));
  out.keys_compiled = keyed.compiled.program != nullptr;
  int invalid = 0;
  std::vector<std::string> unique;
  for (const std::string& k : slots.keys) {
    const std::string value = LiteralValue(k);
    invalid += ComponentNameProblem(value).empty() ? 0 : 1;
    if (std::find(unique.begin(), unique.end(), value) == unique.end()) unique.push_back(value);
  }
  if (out.keys_compiled != (invalid == 0)) {
    finding(invalid == 0 ? "valid component names were rejected"
                         : "an invalid component name was accepted",
            keyed);
  }
  if (!out.keys_compiled) {
    int e0111 = 0;
    for (const Diagnostic& d : keyed.compiled.front_end.sink.diagnostics()) {
      if (d.severity != Severity::kError) continue;
      if (d.code == Code::E0111) {
        ++e0111;
      } else {
        finding(fmt::format("an error other than E0111 for names {}, {}, {}", Quoted(slots.keys[0]),
                            Quoted(slots.keys[1]), Quoted(slots.keys[2])),
                keyed);
      }
    }
    if (e0111 != invalid)
      finding(fmt::format("{} invalid names, but {} E0111 errors", invalid, e0111), keyed);
  } else {
    std::vector<std::string> names;
    for (const runtime::Output& o : keyed.compiled.program->components) names.push_back(o.name);
    if (names != unique) finding("the components do not carry the keys' values", keyed);
    same_source(keyed, "the given keys");
  }

  // identifiers, alone and with the keys: what compiles gives the reference source
  const Compiled1 named = CompileSlots(Canonical(slots, true, false));
  if (named.compiled.program) same_source(named, "the given identifiers");
  if (out.keys_compiled) {
    const Compiled1 all = CompileSlots(slots);
    out.all_compiled = all.compiled.program != nullptr;
    if (out.all_compiled) same_source(all, "every name given");
  }
  return out;
}

}  // namespace rewardc::compiler::testing
