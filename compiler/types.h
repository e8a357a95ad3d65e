// Types of the reward language, and the facts the checker knows about a value.
//
// Per-env semantics: every value is one environment's value; the batch is
// implicit. A vec<n> is a fixed-length vector (n >= 1), a quaternion is a
// vec<4> with a unit-norm invariant, a mat<r>x<c> is r rows of c numbers
// (row-major: a task's matrix observable, or `torch.stack` of vectors). Ints exist only as
// compile-time constants (indices, range bounds, len()).
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace rewardc::compiler {

struct Builtin;
struct Function;

enum class TypeKind {
  kError,     // after an error: absorbs every later use silently
  kBool,      // one truth value
  kInt,       // an integer constant
  kFloat,     // a float64 scalar
  kVec,       // vec<dim> of floats (elem_bool: of truth values)
  kMat,       // mat<rows>x<dim>: rows of dim floats, row-major (elem_bool: of truth values)
  kString,    // only as dict keys, docstrings and keyword values
  kNone,      // None
  kModule,    // an imported module or submodule: name = "numpy", "numpy.linalg"
  kBuiltin,   // a builtin function: builtin; bound receiver for methods
  kFunction,  // a user function defined in the file
  kTuple,     // elems
  kDict,      // {string: scalar}: the components of `return total, {...}`
  kSlice,     // the `a:b` inside a subscript
  kEllipsis,  // `...` inside a subscript
};

// A closed interval of possible values (for scalars: the value; for vectors:
// every component). Used for warnings only, never for code generation.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool Contains(double x) const { return lo <= x && x <= hi; }
  bool IsPoint() const { return lo == hi; }
};

struct Type {
  TypeKind kind = TypeKind::kError;
  int dim = 0;               // kVec: number of components; kMat: number of columns
  int rows = 0;              // kMat: number of rows
  bool elem_bool = false;    // kVec: components are truth values
  bool unit_norm = false;    // kVec: a unit quaternion (norm is always 1)
  std::string name;          // kModule: module path; kFunction: function name
  const Builtin* builtin = nullptr;   // kBuiltin
  const Function* function = nullptr; // kFunction
  std::vector<Type> elems;   // kTuple
  // kVec of whole numbers known when the reward is compiled (a task's index
  // list, `feet_indices = [4, 8, 12, 16]`): usable as an index
  std::vector<double> indices;
  // facts
  std::optional<double> constant;  // a scalar known at compile time
  Range range;                     // possible values
  bool from_observable = false;    // depends on at least one observable

  static Type Error() { return Type{}; }
  static Type Bool() { return Make(TypeKind::kBool, 0); }
  static Type Float() { return Make(TypeKind::kFloat, 0); }
  static Type Int(double v);
  static Type Constant(double v);  // a float constant
  static Type Vec(int dim) { return Make(TypeKind::kVec, dim); }
  static Type Mat(int rows, int cols) {
    Type t = Make(TypeKind::kMat, cols);
    t.rows = rows;
    return t;
  }
  static Type Make(TypeKind kind, int dim) {
    Type t;
    t.kind = kind;
    t.dim = dim;
    if (kind == TypeKind::kBool) t.range = Range{0, 1};
    return t;
  }

  bool is_error() const { return kind == TypeKind::kError; }
  // bool, int or float: one number per env
  bool is_scalar() const {
    return kind == TypeKind::kBool || kind == TypeKind::kInt || kind == TypeKind::kFloat;
  }
  bool is_numeric() const { return is_scalar() || kind == TypeKind::kVec; }
  // numbers of any shape: scalars, vectors, matrices (the operations that take matrices
  // ask for this; the others keep asking is_numeric)
  bool is_array() const { return is_numeric() || kind == TypeKind::kMat; }
  // components: 1 for scalars, dim for vectors, rows * dim for matrices
  int width() const {
    return kind == TypeKind::kVec ? dim : kind == TypeKind::kMat ? rows * dim : 1;
  }
};

// "float", "vec3", "quat", "bool", "int", "tuple(float, dict)" ...
std::string TypeName(const Type& t);

}  // namespace rewardc::compiler
