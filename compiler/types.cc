#include "compiler/types.h"

#include <cmath>

namespace rewardc::compiler {

Type Type::Int(double v) {
  Type t = Make(TypeKind::kInt, 0);
  t.constant = v;
  t.range = Range{v, v};
  return t;
}

Type Type::Constant(double v) {
  Type t = Make(TypeKind::kFloat, 0);
  t.constant = v;
  t.range = std::isnan(v) ? Range{} : Range{v, v};
  return t;
}

std::string TypeName(const Type& t) {
  switch (t.kind) {
    case TypeKind::kError: return "<error>";
    case TypeKind::kBool: return "bool";
    case TypeKind::kInt: return "int";
    case TypeKind::kFloat: return "float";
    case TypeKind::kVec:
      if (t.unit_norm && t.dim == 4) return "quat";
      return std::string(t.elem_bool ? "bvec" : "vec") + std::to_string(t.dim);
    case TypeKind::kMat:
      return std::string(t.elem_bool ? "bmat" : "mat") + std::to_string(t.rows) + "x" +
             std::to_string(t.dim);
    case TypeKind::kString: return "str";
    case TypeKind::kNone: return "None";
    case TypeKind::kModule: return "module `" + t.name + "`";
    case TypeKind::kBuiltin: return "function";
    case TypeKind::kFunction: return "function `" + t.name + "`";
    case TypeKind::kTuple: {
      std::string s = "tuple(";
      for (size_t i = 0; i < t.elems.size(); ++i) s += (i ? ", " : "") + TypeName(t.elems[i]);
      return s + ")";
    }
    case TypeKind::kDict: return "dict";
    case TypeKind::kSlice: return "slice";
    case TypeKind::kEllipsis: return "...";
  }
  return "?";
}

}  // namespace rewardc::compiler
