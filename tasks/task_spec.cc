// Task file loader: TOML text -> TaskSpec, or a list of located errors.
//
// Consumes: the text of a task file (docs/task-format.md) and its name.
// Produces: a LoadResult. toml++ is used only in this file; its exceptions are
// caught here and turned into TaskErrors, so nothing escapes the public
// functions. Every check that can go on after a problem does, so one pass
// reports as many problems as it can.
#include "tasks/task_spec.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <span>
#include <sstream>
#include <system_error>
#include <utility>

#include <toml++/toml.h>

namespace rewardc::tasks {
namespace {

namespace fs = std::filesystem;

// Keys each table may hold; anything else is reported as a typo.
constexpr std::array<std::string_view, 14> kTopLevelKeys = {"id",
                                                            "robot",
                                                            "title",
                                                            "manual_reward",
                                                            "quaternion_order",
                                                            "prompt",
                                                            "observables",
                                                            "eval_signals",
                                                            "constants",
                                                            "rules",
                                                            "env",
                                                            "success",
                                                            "metrics",
                                                            "ppo"};
constexpr std::array<std::string_view, 3> kPromptKeys = {"environment", "goals", "rules"};
constexpr std::array<std::string_view, 6> kObservableKeys = {"name",    "type",      "unit",
                                                             "meaning", "invariant", "group"};
constexpr std::array<std::string_view, 1> kRulesKeys = {"positive_components"};
constexpr std::array<std::string_view, 1> kSuccessKeys = {"goals"};
constexpr std::array<std::string_view, 3> kGoalKeys = {"name", "text", "formula"};
constexpr std::array<std::string_view, 4> kMetricKeys = {"name", "text", "expr", "aggregate"};

// What a quaternion observable promises when the file does not say it.
std::string DefaultQuatInvariant(QuatOrder order) {
  return "unit quaternion, component order " + QuatOrderName(order);
}

// Collects errors for one file.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  const std::string& file() const { return file_; }
  std::vector<TaskError>& errors() { return errors_; }

  void Error(const toml::source_region& at, std::string message) {
    Error(static_cast<int>(at.begin.line), static_cast<int>(at.begin.column), std::move(message));
  }
  void Error(int line, int column, std::string message) {
    errors_.push_back(TaskError{file_, line, column, std::move(message)});
  }

 private:
  std::string file_;
  std::vector<TaskError> errors_;
};

// --- small helpers ---------------------------------------------------------

// "a string", "an integer", ... for type errors.
std::string_view Describe(toml::node_type type) {
  switch (type) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a float";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    case toml::node_type::none: break;
  }
  return "nothing";
}

// " in [prompt]" or "" for the top level.
std::string In(std::string_view where) {
  return where.empty() ? std::string() : fmt::format(" in {}", where);
}

// Edit distance, for "did you mean" hints on unknown keys.
int EditDistance(std::string_view a, std::string_view b) {
  std::vector<int> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = static_cast<int>(j);
  for (size_t i = 1; i <= a.size(); ++i) {
    int diagonal = row[0];
    row[0] = static_cast<int>(i);
    for (size_t j = 1; j <= b.size(); ++j) {
      const int above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1] ? 1 : 0)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

bool IsIdentifier(std::string_view s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  });
}

// Lowercase snake_case word, as used for robot and task names.
bool IsSnakeWord(std::string_view s) {
  if (s.empty()) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::islower(static_cast<unsigned char>(c)) ||
           std::isdigit(static_cast<unsigned char>(c)) || c == '_';
  });
}

std::string Trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r\n");
  return std::string(s.substr(first, last - first + 1));
}

bool EndsWith(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

// toml++ messages start with a capital and end with a period; ours do not.
std::string Lowercase(std::string message) {
  while (!message.empty() && (message.back() == '.' || message.back() == '\n')) message.pop_back();
  if (!message.empty() && std::isupper(static_cast<unsigned char>(message[0])) &&
      !(message.size() > 1 && std::isupper(static_cast<unsigned char>(message[1])))) {
    message[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(message[0])));
  }
  return message;
}

// --- typed access to table entries ----------------------------------------

// Reports every key of `table` not in `allowed`, with a hint when a known key
// is one or two edits away.
void CheckKeys(Reader& r, const toml::table& table, std::span<const std::string_view> allowed,
               std::string_view where) {
  for (auto&& [key, node] : table) {
    const std::string_view name = key.str();
    if (std::find(allowed.begin(), allowed.end(), name) != allowed.end()) continue;
    std::string_view best;
    int best_distance = 3;
    for (std::string_view candidate : allowed) {
      const int d = EditDistance(name, candidate);
      if (d < best_distance) {
        best_distance = d;
        best = candidate;
      }
    }
    std::string message = fmt::format("unknown key `{}`{}", name, In(where));
    if (!best.empty()) message += fmt::format("; did you mean `{}`?", best);
    r.Error(key.source(), std::move(message));
  }
}

// The location to blame for a key missing from `table`: its header, or the
// first line of the file for the root table.
std::pair<int, int> MissingKeyLocation(const toml::table& table) {
  const auto& begin = table.source().begin;
  if (begin.line == 0) return {1, 1};
  return {static_cast<int>(begin.line), static_cast<int>(begin.column)};
}

void ReportMissing(Reader& r, const toml::table& table, std::string_view key,
                   std::string_view where) {
  const auto [line, column] = MissingKeyLocation(table);
  r.Error(line, column, fmt::format("missing required key `{}`{}", key, In(where)));
}

void ReportType(Reader& r, const toml::node& node, std::string_view key, std::string_view where,
                std::string_view expected) {
  r.Error(node.source(), fmt::format("`{}`{} must be {}, not {}", key, In(where), expected,
                                     Describe(node.type())));
}

// A string entry; nullopt when it is absent (reported if required) or of the
// wrong type (always reported).
std::optional<std::string> GetString(Reader& r, const toml::table& table, std::string_view key,
                                     std::string_view where, bool required) {
  const toml::node* node = table.get(key);
  if (node == nullptr) {
    if (required) ReportMissing(r, table, key, where);
    return std::nullopt;
  }
  if (const auto* s = node->as_string()) return s->get();
  ReportType(r, *node, key, where, "a string");
  return std::nullopt;
}

// An array of strings (may be empty).
std::optional<std::vector<std::string>> GetStringArray(Reader& r, const toml::table& table,
                                                       std::string_view key, std::string_view where,
                                                       bool required) {
  const toml::node* node = table.get(key);
  if (node == nullptr) {
    if (required) ReportMissing(r, table, key, where);
    return std::nullopt;
  }
  const toml::array* array = node->as_array();
  if (array == nullptr) {
    ReportType(r, *node, key, where, "an array of strings");
    return std::nullopt;
  }
  std::vector<std::string> out;
  bool ok = true;
  for (const toml::node& element : *array) {
    if (const auto* s = element.as_string()) {
      out.push_back(Trim(s->get()));
    } else {
      r.Error(element.source(), fmt::format("elements of `{}`{} must be strings, not {}", key,
                                            In(where), Describe(element.type())));
      ok = false;
    }
  }
  if (!ok) return std::nullopt;
  return out;
}

// A table entry, or nullptr (type errors reported).
const toml::table* GetTable(Reader& r, const toml::table& table, std::string_view key,
                            std::string_view where, bool required) {
  const toml::node* node = table.get(key);
  if (node == nullptr) {
    if (required) ReportMissing(r, table, key, where);
    return nullptr;
  }
  if (const auto* t = node->as_table()) return t;
  ReportType(r, *node, key, where, "a table");
  return nullptr;
}

// The tables of an array of tables ([[name]] sections), in file order.
std::vector<const toml::table*> GetTableArray(Reader& r, const toml::table& table,
                                              std::string_view key, std::string_view where,
                                              bool required) {
  std::vector<const toml::table*> out;
  const toml::node* node = table.get(key);
  if (node == nullptr) {
    if (required) ReportMissing(r, table, key, where);
    return out;
  }
  const toml::array* array = node->as_array();
  if (array == nullptr) {
    ReportType(r, *node, key, where, fmt::format("an array of tables ([[{}]])", key));
    return out;
  }
  for (const toml::node& element : *array) {
    if (const auto* t = element.as_table()) {
      out.push_back(t);
    } else {
      r.Error(element.source(), fmt::format("entries of `{}`{} must be tables, not {}", key,
                                            In(where), Describe(element.type())));
    }
  }
  return out;
}

// --- sections ---------------------------------------------------------------

// A positive decimal number without a leading zero, or nullopt.
std::optional<int> ParseCount(std::string_view digits) {
  if (digits.empty() || digits.size() > 6 || digits[0] == '0' ||
      !std::all_of(digits.begin(), digits.end(),
                   [](char c) { return std::isdigit(static_cast<unsigned char>(c)); })) {
    return std::nullopt;
  }
  return std::stoi(std::string(digits));
}

// Observable `type`: "float", "int", "bool", "quat", "vec<N>" or "mat<R>x<C>".
// Fills kind, elem, dim, rows and cols; nullopt when the spelling is unknown.
// The component limit is checked by the caller, so that it gets its own message.
bool ParseObsType(std::string_view type, Observable& obs) {
  obs.elem = ObsElem::kFloat;
  obs.rows = obs.cols = 0;
  if (type == "float" || type == "int" || type == "bool") {
    obs.kind = ObsKind::kScalar;
    obs.dim = 1;
    if (type == "int") obs.elem = ObsElem::kInt;
    if (type == "bool") obs.elem = ObsElem::kBool;
    return true;
  }
  if (type == "quat") {
    obs.kind = ObsKind::kQuaternion;
    obs.dim = 4;
    return true;
  }
  if (type.substr(0, 3) == "vec") {
    const std::optional<int> n = ParseCount(type.substr(3));
    if (!n) return false;
    obs.kind = ObsKind::kVector;
    obs.dim = *n;
    return true;
  }
  if (type.substr(0, 3) == "mat") {
    const std::string_view shape = type.substr(3);
    const auto x = shape.find('x');
    if (x == std::string_view::npos) return false;
    const std::optional<int> rows = ParseCount(shape.substr(0, x));
    const std::optional<int> cols = ParseCount(shape.substr(x + 1));
    if (!rows || !cols) return false;
    obs.kind = ObsKind::kMatrix;
    obs.rows = *rows;
    obs.cols = *cols;
    obs.dim = *rows * *cols;
    return true;
  }
  return false;
}

// `quaternion_order`: "w, x, y, z" / "wxyz" or "x, y, z, w" / "xyzw".
std::optional<QuatOrder> ParseQuatOrder(std::string_view text) {
  std::string letters;
  for (char c : text) {
    if (c == ',' || c == ' ') continue;
    letters += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  if (letters == "wxyz") return QuatOrder::kWxyz;
  if (letters == "xyzw") return QuatOrder::kXyzw;
  return std::nullopt;
}

void ReadPrompt(Reader& r, const toml::table& root, PromptParts& prompt) {
  const toml::table* table = GetTable(r, root, "prompt", "", /*required=*/true);
  if (table == nullptr) return;
  CheckKeys(r, *table, kPromptKeys, "[prompt]");
  if (auto s = GetString(r, *table, "environment", "[prompt]", true)) {
    prompt.environment = Trim(*s);
    if (prompt.environment.empty()) {
      r.Error(table->get("environment")->source(), "`environment` in [prompt] is empty");
    }
  }
  if (auto goals = GetStringArray(r, *table, "goals", "[prompt]", true)) {
    prompt.goals = std::move(*goals);
    if (prompt.goals.empty()) {
      r.Error(table->get("goals")->source(), "`goals` in [prompt] needs at least one goal");
    }
  }
  if (auto rules = GetStringArray(r, *table, "rules", "[prompt]", false)) {
    prompt.rules = std::move(*rules);
  }
}

// Every name a reward can read (observables, their groups, constants) and every
// eval signal, with what it is and the line it was declared on; names must be
// unique across all.
using NameTable = std::map<std::string, std::pair<std::string, int>, std::less<>>;

// [[observables]] (section "observables", required) or [[eval_signals]].
void ReadObservables(Reader& r, const toml::table& root, const char* section, QuatOrder order,
                     NameTable& names, std::vector<Observable>& out) {
  const bool observables = std::string_view(section) == "observables";
  const std::vector<const toml::table*> tables =
      GetTableArray(r, root, section, "", /*required=*/observables);
  if (const toml::node* node = root.get(section);
      observables && node != nullptr && node->is_array() && node->as_array()->empty()) {
    r.Error(node->source(), "the task declares no observables");
  }
  // Groups are checked after the names, so that a group may come before the
  // observable whose name it would shadow.
  std::vector<std::pair<std::string, const toml::node*>> groups;
  for (size_t i = 0; i < tables.size(); ++i) {
    const toml::table& t = *tables[i];
    const std::string where =
        fmt::format("{} {}", observables ? "observable" : "eval signal", i + 1);
    CheckKeys(r, t, kObservableKeys, where);
    Observable obs;
    bool ok = true;
    if (auto name = GetString(r, t, "name", where, true)) {
      const toml::node& node = *t.get("name");
      if (!IsIdentifier(*name)) {
        r.Error(node.source(), fmt::format("observable name `{}` is not an identifier", *name));
        ok = false;
      } else if (auto it = names.find(*name); it != names.end()) {
        r.Error(node.source(),
                fmt::format("duplicate observable name `{}` (first declared on line {})", *name,
                            it->second.second));
        ok = false;
      } else {
        names.emplace(*name, std::pair{std::string("an observable"),
                                       static_cast<int>(node.source().begin.line)});
      }
      obs.name = std::move(*name);
    } else {
      ok = false;
    }
    if (auto type = GetString(r, t, "type", where, true)) {
      const toml::node& node = *t.get("type");
      if (!ParseObsType(*type, obs)) {
        r.Error(node.source(),
                fmt::format("unknown observable type `{}`; expected `float`, `int`, `bool`, "
                            "`quat`, `vec<N>` or `mat<R>x<C>` (e.g. `vec12`, `mat17x3`)",
                            *type));
        ok = false;
      } else if (obs.dim > kMaxComponents) {
        r.Error(node.source(),
                fmt::format("observable type `{}` has {} components; at most {} are supported",
                            *type, obs.dim, kMaxComponents));
        ok = false;
      }
    } else {
      ok = false;
    }
    if (auto meaning = GetString(r, t, "meaning", where, true)) obs.meaning = Trim(*meaning);
    if (auto unit = GetString(r, t, "unit", where, false)) obs.unit = *unit;
    if (auto invariant = GetString(r, t, "invariant", where, false)) obs.invariant = *invariant;
    if (auto group = GetString(r, t, "group", where, false)) {
      const toml::node* node = t.get("group");
      if (!IsIdentifier(*group)) {
        r.Error(node->source(), fmt::format("group name `{}` is not an identifier", *group));
        ok = false;
      } else {
        groups.emplace_back(*group, node);
        obs.group = *group;
      }
    }
    if (obs.kind == ObsKind::kQuaternion && obs.invariant.empty()) {
      obs.invariant = DefaultQuatInvariant(order);
    }
    if (ok) out.push_back(std::move(obs));
  }
  for (const auto& [group, node] : groups) {
    const auto it = names.find(group);
    if (it == names.end()) {
      names.emplace(group,
                    std::pair{std::string("a group"), static_cast<int>(node->source().begin.line)});
    } else if (it->second.first != "a group") {
      r.Error(node->source(), fmt::format("group `{}` has the name of {} (line {})", group,
                                          it->second.first, it->second.second));
    }
  }
}

// The numbers of a TOML array, or nullopt (reported) when an element is not a
// number. `integer` is cleared when one of them is a float.
std::optional<std::vector<double>> Numbers(Reader& r, const toml::array& array,
                                           std::string_view what, bool* integer) {
  std::vector<double> out;
  for (const toml::node& element : array) {
    if (const auto* i = element.as_integer()) {
      out.push_back(static_cast<double>(i->get()));
    } else if (const auto* f = element.as_floating_point()) {
      out.push_back(f->get());
      *integer = false;
    } else {
      r.Error(element.source(), fmt::format("elements of {} must be numbers, not {}", what,
                                            Describe(element.type())));
      return std::nullopt;
    }
  }
  return out;
}

// One entry of [constants]; nullopt (reported) when its value has no meaning there.
std::optional<Constant> ToConstant(Reader& r, std::string_view name, const toml::node& node) {
  Constant c;
  c.name = std::string(name);
  c.line = static_cast<int>(node.source().begin.line);
  c.column = static_cast<int>(node.source().begin.column);
  const std::string what = fmt::format("`{}` in [constants]", name);
  c.integer = true;
  if (const auto* b = node.as_boolean()) {
    c.kind = Constant::Kind::kBool;
    c.values = {b->get() ? 1.0 : 0.0};
    c.integer = false;
    return c;
  }
  if (const auto* i = node.as_integer()) {
    c.values = {static_cast<double>(i->get())};
    return c;
  }
  if (const auto* f = node.as_floating_point()) {
    c.values = {f->get()};
    c.integer = false;
    return c;
  }
  if (const auto* array = node.as_array()) {
    if (array->empty()) {
      r.Error(node.source(), fmt::format("{} is an empty array", what));
      return std::nullopt;
    }
    if (array->front().is_array()) {
      // An array of rows: a matrix, every row as long as the first.
      c.kind = Constant::Kind::kMatrix;
      for (const toml::node& row : *array) {
        const toml::array* numbers = row.as_array();
        if (numbers == nullptr) {
          r.Error(row.source(), fmt::format("rows of {} must be arrays of numbers, not {}", what,
                                            Describe(row.type())));
          return std::nullopt;
        }
        std::optional<std::vector<double>> values = Numbers(r, *numbers, what, &c.integer);
        if (!values) return std::nullopt;
        if (c.rows > 0 && static_cast<int>(values->size()) != c.cols) {
          r.Error(row.source(),
                  fmt::format("row {} of {} has {} number{}, row 1 has {}; every row of a matrix "
                              "must have the same length",
                              c.rows + 1, what, values->size(), values->size() == 1 ? "" : "s",
                              c.cols));
          return std::nullopt;
        }
        if (values->empty()) {
          r.Error(row.source(), fmt::format("row {} of {} is empty", c.rows + 1, what));
          return std::nullopt;
        }
        c.cols = static_cast<int>(values->size());
        ++c.rows;
        c.values.insert(c.values.end(), values->begin(), values->end());
      }
    } else {
      c.kind = Constant::Kind::kVector;
      std::optional<std::vector<double>> values = Numbers(r, *array, what, &c.integer);
      if (!values) return std::nullopt;
      c.values = std::move(*values);
    }
    if (static_cast<int>(c.values.size()) > kMaxComponents) {
      r.Error(node.source(), fmt::format("{} has {} numbers; at most {} are supported", what,
                                         c.values.size(), kMaxComponents));
      return std::nullopt;
    }
    return c;
  }
  if (const auto* table = node.as_table()) {
    c.kind = Constant::Kind::kDict;
    if (table->empty()) {
      r.Error(node.source(), fmt::format("{} is an empty table", what));
      return std::nullopt;
    }
    for (auto&& [key, value] : *table) {
      if (const auto* i = value.as_integer()) {
        c.values.push_back(static_cast<double>(i->get()));
      } else if (const auto* f = value.as_floating_point()) {
        c.values.push_back(f->get());
        c.integer = false;
      } else {
        r.Error(value.source(), fmt::format("`{}` in {} must be a number, not {}", key.str(), what,
                                            Describe(value.type())));
        return std::nullopt;
      }
      c.keys.emplace_back(key.str());
      c.entry_positions.emplace_back(static_cast<int>(value.source().begin.line),
                                     static_cast<int>(value.source().begin.column));
    }
    return c;
  }
  ReportType(r, node, name, "[constants]",
             "a number, a boolean, an array of numbers, an array of rows (a matrix) or a table of "
             "numbers (a dict)");
  return std::nullopt;
}

void ReadConstants(Reader& r, const toml::table& root, NameTable& names,
                   std::vector<Constant>& out) {
  const toml::table* table = GetTable(r, root, "constants", "", /*required=*/false);
  if (table == nullptr) return;
  for (auto&& [key, node] : *table) {
    const std::string_view name = key.str();
    if (!IsIdentifier(name)) {
      r.Error(key.source(), fmt::format("constant name `{}` is not an identifier", name));
      continue;
    }
    if (auto it = names.find(name); it != names.end()) {
      r.Error(key.source(), fmt::format("constant `{}` has the name of {} (line {})", name,
                                        it->second.first, it->second.second));
      continue;
    }
    if (std::optional<Constant> c = ToConstant(r, name, node)) out.push_back(std::move(*c));
  }
}

void ReadRules(Reader& r, const toml::table& root, TaskRules& rules) {
  const toml::table* table = GetTable(r, root, "rules", "", /*required=*/false);
  if (table == nullptr) return;
  CheckKeys(r, *table, kRulesKeys, "[rules]");
  if (const toml::node* node = table->get("positive_components")) {
    if (const auto* b = node->as_boolean()) {
      rules.positive_components = b->get();
    } else {
      ReportType(r, *node, "positive_components", "[rules]", "a boolean");
    }
  }
}

// One entry of a free-form section: bool, number, string or array of numbers.
std::optional<Value> ToValue(Reader& r, const toml::node& node, std::string_view key,
                             std::string_view where) {
  if (const auto* b = node.as_boolean()) return Value{b->get()};
  if (const auto* i = node.as_integer()) return Value{static_cast<double>(i->get())};
  if (const auto* f = node.as_floating_point()) return Value{f->get()};
  if (const auto* s = node.as_string()) return Value{s->get()};
  if (const auto* array = node.as_array()) {
    std::vector<double> numbers;
    for (const toml::node& element : *array) {
      if (const auto* i = element.as_integer()) {
        numbers.push_back(static_cast<double>(i->get()));
      } else if (const auto* f = element.as_floating_point()) {
        numbers.push_back(f->get());
      } else {
        r.Error(element.source(), fmt::format("elements of `{}`{} must be numbers, not {}", key,
                                              In(where), Describe(element.type())));
        return std::nullopt;
      }
    }
    return Value{std::move(numbers)};
  }
  ReportType(r, node, key, where, "a boolean, a number, a string or an array of numbers");
  return std::nullopt;
}

void ReadValueMap(Reader& r, const toml::table& root, std::string_view section, ValueMap& out) {
  const toml::table* table = GetTable(r, root, section, "", /*required=*/false);
  if (table == nullptr) return;
  const std::string where = fmt::format("[{}]", section);
  for (auto&& [key, node] : *table) {
    if (auto value = ToValue(r, node, key.str(), where)) {
      out.emplace(std::string(key.str()), std::move(*value));
    }
  }
}

void ReadGoals(Reader& r, const toml::table& root, std::vector<Goal>& out) {
  const toml::table* success = GetTable(r, root, "success", "", /*required=*/false);
  if (success == nullptr) return;
  CheckKeys(r, *success, kSuccessKeys, "[success]");
  const std::vector<const toml::table*> tables =
      GetTableArray(r, *success, "goals", "[success]", /*required=*/false);
  std::map<std::string, int, std::less<>> first_line;
  for (size_t i = 0; i < tables.size(); ++i) {
    const toml::table& t = *tables[i];
    const std::string where = fmt::format("success goal {}", i + 1);
    CheckKeys(r, t, kGoalKeys, where);
    auto name = GetString(r, t, "name", where, true);
    auto text = GetString(r, t, "text", where, true);
    auto formula = GetString(r, t, "formula", where, true);
    if (!name || !text || !formula) continue;
    const auto& at = t.get("name")->source();
    if (auto it = first_line.find(*name); it != first_line.end()) {
      r.Error(at, fmt::format("duplicate goal name `{}` (first declared on line {})", *name,
                              it->second));
      continue;
    }
    first_line.emplace(*name, static_cast<int>(at.begin.line));
    const int line = static_cast<int>(t.get("formula")->source().begin.line);
    out.push_back(Goal{*name, Trim(*text), Trim(*formula), line});
  }
}

void ReadMetrics(Reader& r, const toml::table& root, std::vector<Metric>& out) {
  const std::vector<const toml::table*> tables =
      GetTableArray(r, root, "metrics", "", /*required=*/false);
  std::map<std::string, int, std::less<>> first_line;
  for (size_t i = 0; i < tables.size(); ++i) {
    const toml::table& t = *tables[i];
    const std::string where = fmt::format("metric {}", i + 1);
    CheckKeys(r, t, kMetricKeys, where);
    auto name = GetString(r, t, "name", where, true);
    auto text = GetString(r, t, "text", where, true);
    auto expr = GetString(r, t, "expr", where, true);
    MetricAggregate aggregate = MetricAggregate::kMean;
    bool ok = name && text && expr;
    if (auto agg = GetString(r, t, "aggregate", where, false)) {
      if (*agg == "mean") {
        aggregate = MetricAggregate::kMean;
      } else if (*agg == "max") {
        aggregate = MetricAggregate::kMax;
      } else if (*agg == "min") {
        aggregate = MetricAggregate::kMin;
      } else {
        r.Error(t.get("aggregate")->source(),
                fmt::format("unknown aggregate `{}`; expected `mean`, `max` or `min`", *agg));
        ok = false;
      }
    }
    if (!ok) continue;
    const auto& at = t.get("name")->source();
    if (auto it = first_line.find(*name); it != first_line.end()) {
      r.Error(at, fmt::format("duplicate metric name `{}` (first declared on line {})", *name,
                              it->second));
      continue;
    }
    first_line.emplace(*name, static_cast<int>(at.begin.line));
    const int line = static_cast<int>(t.get("expr")->source().begin.line);
    out.push_back(Metric{*name, Trim(*text), Trim(*expr), line, aggregate});
  }
}

// id = "<robot>/<task>", robot equal to its first part, and, when the file is
// a .toml in a folder, equal to "<folder>/<file stem>".
void CheckIdentity(Reader& r, const toml::table& root, const TaskSpec& spec) {
  const toml::node* id_node = root.get("id");
  if (id_node == nullptr || !id_node->is_string()) return;
  const auto slash = spec.id.find('/');
  if (slash == std::string::npos || !IsSnakeWord(spec.id.substr(0, slash)) ||
      !IsSnakeWord(spec.id.substr(slash + 1))) {
    r.Error(id_node->source(),
            fmt::format("task id `{}` must have the form `<robot>/<task>` in lowercase snake_case",
                        spec.id));
    return;
  }
  const fs::path file(r.file());
  if (file.extension() == ".toml" && file.has_parent_path() &&
      !file.parent_path().filename().empty()) {
    const std::string expected =
        file.parent_path().filename().string() + "/" + file.stem().string();
    if (spec.id != expected) {
      r.Error(id_node->source(),
              fmt::format("task id `{}` does not match the file's location (expected `{}`)",
                          spec.id, expected));
    }
  }
  const toml::node* robot_node = root.get("robot");
  if (robot_node != nullptr && robot_node->is_string() && spec.robot != spec.id.substr(0, slash)) {
    r.Error(robot_node->source(),
            fmt::format("robot `{}` does not match the task id `{}`", spec.robot, spec.id));
  }
}

// manual_reward is relative to the task file's folder; it must exist.
void ResolveManualReward(Reader& r, const toml::table& root, std::string_view manual,
                         TaskSpec& spec) {
  std::error_code ec;
  fs::path base = fs::path(r.file()).parent_path();
  fs::path resolved = fs::path(manual);
  if (resolved.is_relative()) resolved = base / resolved;
  fs::path absolute = fs::absolute(resolved, ec);
  if (!ec) resolved = absolute;
  resolved = resolved.lexically_normal();
  if (!fs::is_regular_file(resolved, ec)) {
    r.Error(root.get("manual_reward")->source(),
            fmt::format("manual reward file `{}` does not exist", resolved.string()));
    return;
  }
  spec.manual_reward = resolved;
}

LoadResult Load(std::string_view text, std::string file) {
  Reader r(file);
  LoadResult result;

  // Parse the TOML; syntax errors end the load (there is no tree to check).
  toml::table root;
  try {
    root = toml::parse(text, std::string_view(file));
  } catch (const toml::parse_error& e) {
    r.Error(e.source(), "invalid toml: " + Lowercase(std::string(e.description())));
    result.errors = std::move(r.errors());
    return result;
  } catch (const std::exception& e) {
    r.Error(0, 0, "invalid toml: " + Lowercase(e.what()));
    result.errors = std::move(r.errors());
    return result;
  }

  // Identity and top-level strings.
  TaskSpec spec;
  spec.path = fs::path(file);
  CheckKeys(r, root, kTopLevelKeys, "");
  if (auto id = GetString(r, root, "id", "", true)) spec.id = *id;
  if (auto robot = GetString(r, root, "robot", "", true)) spec.robot = *robot;
  if (auto title = GetString(r, root, "title", "", true)) spec.title = *title;
  CheckIdentity(r, root, spec);
  if (auto manual = GetString(r, root, "manual_reward", "", false)) {
    ResolveManualReward(r, root, *manual, spec);
  }

  if (auto order = GetString(r, root, "quaternion_order", "", false)) {
    if (std::optional<QuatOrder> parsed = ParseQuatOrder(*order)) {
      spec.quaternion_order = *parsed;
    } else {
      r.Error(root.get("quaternion_order")->source(),
              fmt::format("unknown quaternion order `{}`; expected `w, x, y, z` (the default) or "
                          "`x, y, z, w` (Isaac Gym)",
                          *order));
    }
  }

  // Sections, each read by a different stage.
  ReadPrompt(r, root, spec.prompt);
  NameTable names;
  ReadObservables(r, root, "observables", spec.quaternion_order, names, spec.observables);
  ReadObservables(r, root, "eval_signals", spec.quaternion_order, names, spec.eval_signals);
  ReadConstants(r, root, names, spec.constants);
  ReadRules(r, root, spec.rules);
  ReadValueMap(r, root, "env", spec.env);
  ReadGoals(r, root, spec.goals);
  ReadMetrics(r, root, spec.metrics);
  ReadValueMap(r, root, "ppo", spec.ppo);

  result.errors = std::move(r.errors());
  std::stable_sort(result.errors.begin(), result.errors.end(),
                   [](const TaskError& a, const TaskError& b) {
                     return std::pair(a.line, a.column) < std::pair(b.line, b.column);
                   });
  if (result.errors.empty()) result.spec = std::move(spec);
  return result;
}

LoadResult FileError(std::string file, std::string message) {
  LoadResult result;
  result.errors.push_back(TaskError{std::move(file), 0, 0, std::move(message)});
  return result;
}

}  // namespace

const Observable* TaskSpec::FindObservable(std::string_view name) const {
  for (const Observable& obs : observables) {
    if (obs.name == name) return &obs;
  }
  return nullptr;
}

const Observable* TaskSpec::FindEvalSignal(std::string_view name) const {
  for (const Observable& obs : eval_signals) {
    if (obs.name == name) return &obs;
  }
  return nullptr;
}

const Constant* TaskSpec::FindConstant(std::string_view name) const {
  for (const Constant& c : constants) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

TaskSpec EvalView(const TaskSpec& task) {
  TaskSpec view = task;
  view.observables.insert(view.observables.end(), task.eval_signals.begin(),
                          task.eval_signals.end());
  view.eval_signals.clear();
  return view;
}

bool TaskSpec::IsObservableGroup(std::string_view name) const {
  return std::any_of(observables.begin(), observables.end(),
                     [&](const Observable& o) { return !o.group.empty() && o.group == name; });
}

std::filesystem::path TasksDir() {
  if (const char* dir = std::getenv("REWARDC_TASKS_DIR"); dir != nullptr && *dir != '\0') {
    return fs::path(dir);
  }
  return fs::path(REWARDC_SOURCE_TASKS_DIR);
}

LoadResult LoadTask(std::string_view id_or_path) {
  // Decide whether the argument names a file or a task id.
  const std::string arg(id_or_path);
  std::error_code ec;
  const bool has_separator =
      arg.find('/') != std::string::npos || arg.find('\\') != std::string::npos;
  fs::path path;
  if (EndsWith(arg, ".toml") || (has_separator && fs::is_regular_file(arg, ec))) {
    path = fs::path(arg);
  } else {
    path = TasksDir() / (arg + ".toml");
    if (!fs::is_regular_file(path, ec)) {
      std::string known;
      for (const std::string& id : ListTaskIds()) known += (known.empty() ? "" : ", ") + id;
      return FileError(path.string(), fmt::format("unknown task `{}` (known tasks: {})", arg,
                                                  known.empty() ? "none" : known));
    }
  }
  fs::path absolute = fs::absolute(path, ec);
  if (!ec) path = absolute.lexically_normal();

  // Read the whole file, then parse it.
  std::ifstream in(path, std::ios::binary);
  if (!in) return FileError(path.string(), "cannot open task file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return FileError(path.string(), "cannot read task file");
  return Load(text.str(), path.string());
}

LoadResult LoadTaskFromString(std::string_view text, std::string file) {
  return Load(text, std::move(file));
}

bool IsTunableConstant(const Constant& c) {
  return (c.kind == Constant::Kind::kNumber && !c.integer) || c.kind == Constant::Kind::kDict;
}

std::string ConstantParamName(const Constant& c, size_t entry) {
  if (c.kind != Constant::Kind::kDict) return c.name;
  const std::string& key = c.keys.at(entry);
  const bool bare = !key.empty() && std::all_of(key.begin(), key.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-';
  });
  if (bare) return c.name + "." + key;
  // a TOML basic string: quotes, backslashes and control characters escaped
  std::string quoted = "\"";
  for (const char ch : key) {
    if (ch == '"' || ch == '\\') {
      quoted += '\\';
      quoted += ch;
    } else if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) {
      quoted += fmt::format("\\u{:04x}", static_cast<unsigned char>(ch));
    } else {
      quoted += ch;
    }
  }
  return c.name + "." + quoted + "\"";
}

std::vector<TaskError> ApplyConstantOverlay(std::string_view text, const std::string& file,
                                            TaskSpec* task) {
  Reader r(file);
  toml::table root;
  try {
    root = toml::parse(text, std::string_view(file));
  } catch (const toml::parse_error& e) {
    r.Error(e.source(), "invalid toml: " + Lowercase(std::string(e.description())));
    return std::move(r.errors());
  } catch (const std::exception& e) {
    r.Error(0, 0, "invalid toml: " + Lowercase(e.what()));
    return std::move(r.errors());
  }
  constexpr std::array<std::string_view, 2> kOverlayKeys = {"task", "constants"};
  CheckKeys(r, root, kOverlayKeys, "a constants overlay");
  if (auto id = GetString(r, root, "task", "", false); id && *id != task->id) {
    r.Error(root.get("task")->source(),
            fmt::format("the overlay is for task `{}`, not `{}`", *id, task->id));
  }
  std::vector<Constant> updated = task->constants;
  auto number = [&](const toml::node& node, std::string_view what) -> std::optional<double> {
    if (const auto* i = node.as_integer()) return static_cast<double>(i->get());
    if (const auto* f = node.as_floating_point()) return f->get();
    r.Error(node.source(), fmt::format("{} must be a number, not {}", what, Describe(node.type())));
    return std::nullopt;
  };
  if (const toml::table* table = GetTable(r, root, "constants", "", /*required=*/false)) {
    for (auto&& [key, node] : *table) {
      const std::string_view name = key.str();
      auto it = std::find_if(updated.begin(), updated.end(),
                             [&](const Constant& c) { return c.name == name; });
      if (it == updated.end()) {
        std::string names;
        for (const Constant& c : updated) {
          if (IsTunableConstant(c))
            names += (names.empty() ? "" : ", ") + fmt::format("`{}`", c.name);
        }
        r.Error(key.source(),
                fmt::format("`{}` is not a constant of {} (its tunable constants: {})", name,
                            task->id, names.empty() ? "none" : names));
        continue;
      }
      if (!IsTunableConstant(*it)) {
        r.Error(key.source(),
                fmt::format("`{}` cannot be overlaid: only float numbers and the entries of a dict "
                            "are tunable (an integer, truth value, vector or matrix is a "
                            "compile-time value)",
                            name));
        continue;
      }
      const std::string what = fmt::format("`{}` in [constants]", name);
      if (it->kind == Constant::Kind::kNumber) {
        if (std::optional<double> v = number(node, what)) it->values[0] = *v;
        continue;
      }
      const toml::table* entries = node.as_table();
      if (entries == nullptr) {
        r.Error(node.source(), fmt::format("{} is a dict; give its entries (`{}.{} = ...`)", what,
                                           name, it->keys.empty() ? "key" : it->keys[0]));
        continue;
      }
      for (auto&& [entry, value] : *entries) {
        const auto k = std::find(it->keys.begin(), it->keys.end(), entry.str());
        if (k == it->keys.end()) {
          std::string keys;
          for (const std::string& s : it->keys) keys += (keys.empty() ? "" : ", ") + s;
          r.Error(entry.source(),
                  fmt::format("`{}` has no entry `{}` (its entries: {})", name, entry.str(), keys));
          continue;
        }
        if (std::optional<double> v =
                number(value, fmt::format("`{}.{}` in [constants]", name, entry.str())))
          it->values[static_cast<size_t>(k - it->keys.begin())] = *v;
      }
    }
  }
  if (r.errors().empty()) task->constants = std::move(updated);
  return std::move(r.errors());
}

std::vector<TaskError> LoadConstantOverlay(const std::string& path, TaskSpec* task) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return FileError(path, "cannot open constants overlay").errors;
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return FileError(path, "cannot read constants overlay").errors;
  return ApplyConstantOverlay(text.str(), path, task);
}

std::string FormatConstantOverlay(const TaskSpec& task,
                                  const std::vector<std::pair<std::string, double>>& values,
                                  std::string_view comment) {
  std::string out;
  std::istringstream lines{std::string(comment)};
  for (std::string line; std::getline(lines, line);) out += "# " + line + "\n";
  // the id as a TOML basic string (ids are paths of identifiers; escape anyway)
  std::string id;
  for (const char ch : task.id) {
    if (ch == '"' || ch == '\\') id += '\\';
    id += ch;
  }
  out += fmt::format("task = \"{}\"\n\n[constants]\n", id);
  for (const auto& [name, value] : values) {
    std::string v = fmt::format("{}", value);  // shortest round-trip form
    if (std::isnan(value))
      v = "nan";
    else if (std::isinf(value))
      v = value > 0 ? "inf" : "-inf";
    else if (v.find_first_of(".eE") == std::string::npos)
      v += ".0";
    out += fmt::format("{} = {}\n", name, v);
  }
  return out;
}

std::vector<std::string> ListTaskIds() {
  std::vector<std::string> ids;
  std::error_code ec;
  const fs::path dir = TasksDir();
  for (auto robot = fs::directory_iterator(dir, ec); !ec && robot != fs::directory_iterator();
       robot.increment(ec)) {
    if (!robot->is_directory(ec)) continue;
    std::error_code inner;
    for (auto task = fs::directory_iterator(robot->path(), inner);
         !inner && task != fs::directory_iterator(); task.increment(inner)) {
      const fs::path& p = task->path();
      if (p.extension() != ".toml" || !task->is_regular_file(inner)) continue;
      ids.push_back(robot->path().filename().string() + "/" + p.stem().string());
    }
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

std::string ObsTypeName(const Observable& obs) {
  switch (obs.kind) {
    case ObsKind::kScalar:
      return obs.elem == ObsElem::kInt ? "int" : obs.elem == ObsElem::kBool ? "bool" : "float";
    case ObsKind::kQuaternion: return "quat";
    case ObsKind::kMatrix: return fmt::format("mat{}x{}", obs.rows, obs.cols);
    case ObsKind::kVector: break;
  }
  return fmt::format("vec{}", obs.dim);
}

std::string QuatOrderName(QuatOrder order) {
  return order == QuatOrder::kXyzw ? "x, y, z, w" : "w, x, y, z";
}

std::string ToString(const TaskError& error) {
  if (error.line <= 0) return fmt::format("{}: error: {}", error.file, error.message);
  return fmt::format("{}:{}:{}: error: {}", error.file, error.line, error.column, error.message);
}

}  // namespace rewardc::tasks
