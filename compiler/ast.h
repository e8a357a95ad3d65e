// The reward language's abstract syntax tree.
//
// Produced by compiler/parse.cc from the ANTLR parse tree; annotated in place
// by compiler/check.cc (each Expr gets a Type); read by the printer and, in
// later stages, by lowering. Nodes own their children.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "compiler/source.h"
#include "compiler/types.h"

namespace rewardc::compiler {

enum class ExprKind {
  kNumber,      // number, is_int; text = the literal as written
  kBool,        // number = 0 or 1
  kNone,        //
  kString,      // text = the decoded value (prefix and quotes removed)
  kEllipsis,    // `...` (in subscripts)
  kName,        // text
  kAttribute,   // args[0].text
  kCall,        // args[0](args[1..]); keywords[i] names kwargs[i]
  kSubscript,   // args[0][args[1..]] (one entry per comma-separated index)
  kSlice,       // args = {lo, hi, step}, each may be null
  kUnary,       // op args[0]
  kBinary,      // args[0] op args[1]
  kCompare,     // args[0] ops[0] args[1] ops[1] args[2] ... (a chain)
  kAnd,         // args[0] and args[1] and ...
  kOr,          // args[0] or args[1] or ...
  kNot,         // not args[0]
  kIfExp,       // args[1] if args[0] else args[2]
  kTuple,       // (args...)
  kList,        // [args...]
  kDict,        // {args[2i]: args[2i+1]}
  kLambda,      // rejected by the checker
  kComprehension,  // rejected by the checker
  kUnsupported,    // any other construct the checker rejects (text says which)
  kError,       // a subtree the parser could not read (already diagnosed)
};

enum class Op {
  kAdd, kSub, kMul, kDiv, kFloorDiv, kMod, kPow, kMatMul,
  kNeg, kPos, kInvert,                 // unary
  kBitAnd, kBitOr, kBitXor, kLShift, kRShift,
  kLt, kLe, kGt, kGe, kEq, kNe, kIn, kNotIn, kIs, kIsNot,  // comparisons
};
const char* OpText(Op op);

struct Expr {
  ExprKind kind = ExprKind::kError;
  Span span;
  double number = 0;   // kNumber, kBool
  bool is_int = false; // kNumber: written without '.', 'e' or a fraction
  std::string text;    // kNumber (as written), kName, kAttribute, kString, kUnsupported
  Op op = Op::kAdd;    // kUnary, kBinary
  bool parenthesized = false;  // written inside (...) (ends comparison chains)
  std::vector<std::unique_ptr<Expr>> args;
  std::vector<Op> ops;                       // kCompare
  std::vector<std::string> keywords;         // kCall: keyword names, parallel to kwargs
  std::vector<Span> keyword_spans;           // kCall
  std::vector<std::unique_ptr<Expr>> kwargs; // kCall
  Type type;           // set by the checker
  // set by the checker for a subscript that picks components (a matrix's rows
  // or columns, an index list) and for a reduction along one axis of a matrix
  // or a stack: the flat indices of its operand's components, in the order
  // the result takes them (a reduction: one group of equal size per result
  // component)
  std::vector<int> gather;
};
using ExprPtr = std::unique_ptr<Expr>;

struct Stmt;
using StmtPtr = std::unique_ptr<Stmt>;
using Block = std::vector<StmtPtr>;

enum class StmtKind {
  kExpr,        // value
  kAssign,      // targets = value (targets: one Expr per `=`, each a name or tuple)
  kAugAssign,   // targets[0] op= value
  kAnnAssign,   // targets[0]: annotation [= value]
  kIf,          // if value: body [else: orelse]; elif becomes a nested kIf in orelse
  kFor,         // for targets[0] in value: body
  kWhile,       // rejected
  kReturn,      // return [value]
  kPass,
  kImport,      // import names[i] as aliases[i]
  kFromImport,  // from module import names[i] as aliases[i]
  kFunctionDef, // nested definition (rejected); function holds it
  kUnsupported, // text names the keyword (rejected)
  kError,       // already diagnosed
};

struct Param {
  std::string name;
  Span span;
  ExprPtr annotation;     // may be null
  ExprPtr default_value;  // may be null
  bool star = false;      // *args / **kwargs (rejected)
};

struct Function;

struct Stmt {
  StmtKind kind = StmtKind::kError;
  Span span;      // the whole statement
  Span keyword;   // the leading keyword (if, for, return, ...)
  std::vector<ExprPtr> targets;
  ExprPtr value;
  ExprPtr annotation;
  Op op = Op::kAdd;  // kAugAssign
  Block body;
  Block orelse;
  bool is_elif = false;  // a kIf that came from `elif`
  std::string text;      // kUnsupported: the keyword; kFromImport: the module
  std::vector<std::string> names;    // imports: dotted module names
  std::vector<std::string> aliases;  // imports: bound names
  std::vector<Span> name_spans;
  Span module_span;                    // kFromImport: the module's dotted name
  std::unique_ptr<Function> function;  // kFunctionDef
  // a `class` (kUnsupported, text "class"): its name in names[0], its `def`s here
  std::vector<std::unique_ptr<Function>> methods;
};

// `@expr` above a definition.
struct Decorator {
  ExprPtr expr;
  Span span;              // from the `@` to the end of the expression
  bool accepted = false;  // one that leaves the function's meaning unchanged
};

struct Function {
  std::string name;
  Span span;  // the whole definition, from `def` (decorators not included)
  Span name_span;
  Span header;     // `def name(...)` up to the colon
  std::vector<Param> params;
  ExprPtr returns;  // return annotation, may be null
  Block body;
  std::string docstring;
  std::vector<Decorator> decorators;  // `@...` lines above the `def`, in order
};

struct Module {
  Block imports;  // module-level import statements, in order
  std::vector<std::unique_ptr<Function>> functions;
  Block other;    // any other module-level statement (rejected by the checker)
};

// Prints the AST in an indented debug form (one node per line).
std::string DumpAst(const Module& module);

}  // namespace rewardc::compiler
