#include "compiler/parse.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <mutex>
#include <set>
#include <shared_mutex>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "RewardLexer.h"
#include "RewardParser.h"
#include "antlr4-runtime.h"
#include "grammar/limits.h"
#include "grammar/token_source.h"

namespace rewardc::compiler {
namespace {

using grammar::LayoutIssue;
using grammar::LayoutIssueKind;
using grammar::gen::RewardLexer;
using grammar::gen::RewardParser;
using P = RewardParser;

// --- syntax errors ---------------------------------------------------------

// How a token type reads in a message: `:`, a name, end of line.
std::string Describe(const antlr4::dfa::Vocabulary& vocab, size_t type) {
  switch (type) {
    case antlr4::Token::EOF: return "end of input";
    case RewardLexer::NEWLINE: return "end of line";
    case RewardLexer::INDENT: return "an indented block";
    case RewardLexer::DEDENT: return "end of block";
    case RewardLexer::NAME: return "a name";
    case RewardLexer::NUMBER: return "a number";
    case RewardLexer::STRING: return "a string";
    default: break;
  }
  std::string lit = vocab.getLiteralName(type);
  if (lit.size() >= 2 && lit.front() == '\'') lit = lit.substr(1, lit.size() - 2);
  if (lit.empty()) lit = vocab.getSymbolicName(type);
  return "`" + lit + "`";
}

std::string DescribeFound(const antlr4::Token* tok, const antlr4::dfa::Vocabulary& vocab) {
  const size_t type = tok->getType();
  if (type == RewardLexer::NAME || type == RewardLexer::NUMBER) return "`" + tok->getText() + "`";
  return Describe(vocab, type);
}

class SyntaxErrorListener : public antlr4::BaseErrorListener {
 public:
  SyntaxErrorListener(DiagnosticSink& sink, const grammar::LayoutTokenSource& layout)
      : sink_(sink), layout_(layout) {}

  void syntaxError(antlr4::Recognizer* recognizer, antlr4::Token* tok, size_t line, size_t,
                   const std::string&, std::exception_ptr) override {
    if (tok == nullptr) return;
    if (tok->getType() == antlr4::Token::EOF && layout_.input_truncated()) return;
    if (count_ >= kMaxSyntaxErrors || !lines_.insert(line).second) return;  // one per line
    ++count_;
    auto* parser = dynamic_cast<antlr4::Parser*>(recognizer);
    const antlr4::dfa::Vocabulary& vocab = recognizer->getVocabulary();
    const Span span = TokenSpan(tok);
    if (tok->getType() == RewardLexer::INDENT) {
      Diagnostic& d = sink_.Emit(Code::E0008, span, "unexpected indent");
      d.notes.push_back("the line before it does not open a block with `:`");
      return;
    }
    std::string expected;
    if (parser != nullptr) {
      const antlr4::misc::IntervalSet set = parser->getExpectedTokens();
      std::vector<std::string> names;
      for (size_t t : set.toList()) {
        if (t == RewardLexer::INDENT || t == RewardLexer::DEDENT) continue;
        names.push_back(Describe(vocab, t));
      }
      if (!names.empty() && names.size() <= 4) {
        for (size_t i = 0; i < names.size(); ++i) {
          expected += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
        }
      }
    }
    std::string msg = expected.empty()
                          ? "unexpected " + DescribeFound(tok, vocab)
                          : "expected " + expected + ", found " + DescribeFound(tok, vocab);
    sink_.Emit(Code::E0013, span, msg);
  }

  static Span TokenSpan(const antlr4::Token* tok) {
    const size_t b = tok->getStartIndex();
    const size_t e = tok->getStopIndex() + 1;
    if (tok->getType() == antlr4::Token::EOF || b == static_cast<size_t>(-1)) {
      return Span{static_cast<uint32_t>(b == static_cast<size_t>(-1) ? 0 : b),
                  static_cast<uint32_t>(b == static_cast<size_t>(-1) ? 0 : b)};
    }
    return Span{static_cast<uint32_t>(b), static_cast<uint32_t>(e < b ? b : e)};
  }

 private:
  DiagnosticSink& sink_;
  const grammar::LayoutTokenSource& layout_;
  std::set<size_t> lines_;
  int count_ = 0;
};

void ReportLayout(const SourceFile& src, const LayoutIssue& issue, DiagnosticSink& sink) {
  Span span{static_cast<uint32_t>(issue.start), static_cast<uint32_t>(issue.stop)};
  if (span.end < span.begin) span.end = span.begin;
  switch (issue.kind) {
    case LayoutIssueKind::kUnknownChar:
      if (issue.text == "\x1A") return;  // replaced invalid UTF-8 / NUL: reported as E0001
      sink.Emit(Code::E0003, span, "unexpected character `" + issue.text + "`");
      return;
    case LayoutIssueKind::kUnterminatedString:
      sink.Emit(Code::E0004, span, "unterminated string literal");
      return;
    case LayoutIssueKind::kUnclosedBracket: {
      Diagnostic& d = sink.Emit(Code::E0005, span, "`" + issue.text + "` is never closed");
      d.notes.push_back("every line after it was read as part of the same statement");
      return;
    }
    case LayoutIssueKind::kUnmatchedClose:
      sink.Emit(Code::E0006, span, "unmatched `" + issue.text + "`");
      return;
    case LayoutIssueKind::kMismatchedClose: {
      Diagnostic& d = sink.Emit(
          Code::E0007, span,
          "expected `" + issue.text.substr(0, 1) + "`, found `" + issue.text.substr(1) + "`");
      const uint32_t open = src.LineStart(static_cast<int>(issue.other_line)) +
                            static_cast<uint32_t>(issue.other_column);
      d.labels.push_back(Label{Span{open, open + 1}, "the bracket opened here"});
      return;
    }
    case LayoutIssueKind::kBadDedent:
      sink.Emit(Code::E0009, span, "unindent does not match any outer indentation level");
      return;
    case LayoutIssueKind::kUnexpectedIndent: {
      Diagnostic& d = sink.Emit(Code::E0008, span, "unexpected indent");
      d.notes.push_back(
          "the line before it does not open a block with `:`; it was read at the outer level");
      return;
    }
    case LayoutIssueKind::kTabsSpaces:
      sink.Emit(Code::E0010, span, "inconsistent use of tabs and spaces in indentation");
      return;
    case LayoutIssueKind::kMissingColon: {
      Span at{span.end, span.end};
      Diagnostic& d =
          sink.Emit(Code::E0011, at, "expected `:` at the end of the `" + issue.text + "` line");
      d.helps.push_back("add `:` here; checking went on as if it were present");
      return;
    }
    case LayoutIssueKind::kMissingDef: {
      Diagnostic& d =
          sink.Emit(Code::E0012, span, "this line looks like a function definition without `def`");
      d.notes.push_back("it is followed by an indented block, as a function body would be");
      d.helps.push_back("write `def " + issue.text + "(...):`; checking went on as if it were");
      return;
    }
    case LayoutIssueKind::kTooDeep:
      sink.Emit(Code::E0002, span,
                "nesting is too deep (limits: " + std::to_string(grammar::kMaxBracketDepth) +
                    " brackets, " + std::to_string(grammar::kMaxIndentDepth) +
                    " indentation levels); the rest of the input was not read");
      return;
    case LayoutIssueKind::kTooManyTokens:
      sink.Emit(Code::E0002, span,
                "too many tokens (limits: " + std::to_string(grammar::kMaxLineTokens) +
                    " on one line, " + std::to_string(grammar::kMaxFileTokens) +
                    " in a file); the rest of the input was not read");
      return;
  }
}

// --- parse tree to AST -----------------------------------------------------

class Builder {
 public:
  Builder(const SourceFile& src, DiagnosticSink& sink) : src_(src), sink_(sink) {}

  ExprPtr Test(P::TestContext* ctx) { return BuildTest(ctx); }
  Module BuildModule(P::File_inputContext* ctx) {
    Module module;
    if (ctx == nullptr) return module;
    for (P::StmtContext* s : ctx->stmt()) {
      if (auto* c = s->compound_stmt()) {
        if (auto* f = dynamic_cast<P::FuncDefContext*>(c)) {
          module.functions.push_back(BuildFunction(f));
          continue;
        }
      }
      Block block;
      BuildStmt(s, block);
      for (StmtPtr& st : block) {
        if (st->kind == StmtKind::kImport || st->kind == StmtKind::kFromImport) {
          module.imports.push_back(std::move(st));
        } else {
          module.other.push_back(std::move(st));
        }
      }
    }
    return module;
  }

 private:
  Span SpanOf(antlr4::ParserRuleContext* ctx) const {
    if (ctx == nullptr || ctx->getStart() == nullptr) return {};
    const size_t b = ctx->getStart()->getStartIndex();
    size_t e = b;
    if (ctx->getStop() != nullptr && ctx->getStop()->getStopIndex() != static_cast<size_t>(-1)) {
      e = ctx->getStop()->getStopIndex() + 1;
    }
    if (b == static_cast<size_t>(-1)) return {};
    return Span{static_cast<uint32_t>(b), static_cast<uint32_t>(e < b ? b : e)};
  }
  static Span SpanOf(antlr4::tree::TerminalNode* node) {
    if (node == nullptr) return {};
    const antlr4::Token* t = node->getSymbol();
    const size_t b = t->getStartIndex();
    const size_t e = t->getStopIndex() + 1;
    return Span{static_cast<uint32_t>(b), static_cast<uint32_t>(e < b ? b : e)};
  }
  static std::string TextOf(antlr4::tree::TerminalNode* node) {
    return node == nullptr ? std::string() : node->getText();
  }

  ExprPtr Make(ExprKind kind, Span span) {
    auto e = std::make_unique<Expr>();
    e->kind = kind;
    e->span = span;
    return e;
  }
  ExprPtr ErrorExpr(Span span) { return Make(ExprKind::kError, span); }

  // --- functions and statements ---

  // The decorators that leave a function's meaning as written: TorchScript
  // compiles it, no_grad / inference_mode switch off gradient tracking,
  // staticmethod drops the instance argument (of a method, rejected anyway).
  static bool KeepsMeaning(std::string text) {
    text.erase(std::remove_if(text.begin(), text.end(),
                              [](char c) { return std::isspace(static_cast<unsigned char>(c)); }),
               text.end());
    if (text.size() > 2 && text.substr(text.size() - 2) == "()") text.resize(text.size() - 2);
    static const std::set<std::string> kKept = {"torch.jit.script", "torch.no_grad",
                                                "torch.inference_mode", "staticmethod"};
    return kKept.count(text) > 0;
  }

  void BuildDecorators(const std::vector<P::DecoratorContext*>& list, Function& fn) {
    for (P::DecoratorContext* d : list) {
      Decorator dec;
      dec.expr = d->expr() ? BuildExpr(d->expr()) : ErrorExpr(SpanOf(d));
      dec.span = Join(SpanOf(d->AT()), dec.expr->span);
      const std::string text(src_.Text(dec.expr->span));
      dec.accepted = dec.expr->kind != ExprKind::kError && KeepsMeaning(text);
      if (!dec.accepted && dec.expr->kind != ExprKind::kError) {
        Diagnostic& diag =
            sink_.Emit(Code::E0307, dec.span,
                       "the decorator `@" + text + "` is not supported: it may change what `" +
                           fn.name + "` computes");
        diag.notes.push_back(
            "a decorator replaces the function by what it returns; rewardc accepts "
            "`@torch.jit.script`, `@torch.no_grad()` and `@staticmethod`, which leave the "
            "function as written");
        diag.helps.push_back("remove the decorator");
      }
      fn.decorators.push_back(std::move(dec));
    }
  }

  std::unique_ptr<Function> BuildFunction(P::FuncDefContext* ctx) {
    auto fn = std::make_unique<Function>();
    fn->name = TextOf(ctx->NAME());
    fn->span = SpanOf(ctx);
    if (!ctx->decorator().empty()) {  // the definition proper starts at `def`
      fn->span.begin = SpanOf(ctx->DEF()).begin;
      BuildDecorators(ctx->decorator(), *fn);
    }
    fn->name_span = SpanOf(ctx->NAME());
    fn->header = Join(SpanOf(ctx->DEF()), SpanOf(ctx->RPAREN() ? ctx->RPAREN() : ctx->NAME()));
    if (auto* params = ctx->parameters()) {
      for (P::ParameterContext* p : params->parameter()) {
        Param param;
        param.span = SpanOf(p);
        if (auto* plain = dynamic_cast<P::PlainParamContext*>(p)) {
          param.name = TextOf(plain->NAME());
          param.span = SpanOf(plain->NAME());
          if (plain->COLON() && !plain->test().empty())
            param.annotation = BuildTest(plain->test(0));
          if (plain->ASSIGN() && !plain->test().empty()) {
            param.default_value = BuildTest(plain->test().back());
          }
        } else if (auto* star = dynamic_cast<P::StarParamContext*>(p)) {
          param.star = true;
          param.name = (star->POWER() ? "**" : "*") + TextOf(star->NAME());
        } else {
          param.star = true;
          param.name = "/";
        }
        fn->params.push_back(std::move(param));
      }
    }
    if (ctx->ARROW() && ctx->test()) fn->returns = BuildTest(ctx->test());
    BuildSuite(ctx->suite(), fn->body);
    // a leading string is the docstring, not a statement
    if (!fn->body.empty() && fn->body.front()->kind == StmtKind::kExpr && fn->body.front()->value &&
        fn->body.front()->value->kind == ExprKind::kString) {
      fn->docstring = fn->body.front()->value->text;
      fn->body.erase(fn->body.begin());
    }
    return fn;
  }

  void BuildSuite(P::SuiteContext* ctx, Block& out) {
    if (ctx == nullptr) return;
    if (auto* simple = ctx->simple_stmts()) {
      BuildSimpleStmts(simple, out);
      return;
    }
    for (P::StmtContext* s : ctx->stmt()) BuildStmt(s, out);
  }

  void BuildStmt(P::StmtContext* ctx, Block& out) {
    if (ctx == nullptr) return;
    if (auto* simple = ctx->simple_stmts()) {
      BuildSimpleStmts(simple, out);
    } else if (auto* compound = ctx->compound_stmt()) {
      out.push_back(BuildCompound(compound));
    }
  }

  void BuildSimpleStmts(P::Simple_stmtsContext* ctx, Block& out) {
    for (P::Simple_stmtContext* s : ctx->simple_stmt()) out.push_back(BuildSimple(s));
  }

  StmtPtr MakeStmt(StmtKind kind, antlr4::ParserRuleContext* ctx) {
    auto s = std::make_unique<Stmt>();
    s->kind = kind;
    s->span = SpanOf(ctx);
    if (ctx != nullptr && ctx->getStart() != nullptr) {
      const antlr4::Token* t = ctx->getStart();
      s->keyword = Span{static_cast<uint32_t>(t->getStartIndex()),
                        static_cast<uint32_t>(t->getStopIndex() + 1)};
    }
    return s;
  }

  StmtPtr BuildSimple(P::Simple_stmtContext* ctx) {
    if (auto* c = dynamic_cast<P::ReturnStmtContext*>(ctx)) {
      StmtPtr s = MakeStmt(StmtKind::kReturn, c);
      if (c->testlist()) s->value = BuildTestlist(c->testlist());
      return s;
    }
    if (dynamic_cast<P::PassStmtContext*>(ctx)) return MakeStmt(StmtKind::kPass, ctx);
    if (auto* c = dynamic_cast<P::ImportStmtContext*>(ctx)) {
      StmtPtr s = MakeStmt(StmtKind::kImport, c);
      for (P::Dotted_as_nameContext* d : c->dotted_as_name()) {
        const std::string module = d->dotted_name() ? d->dotted_name()->getText() : "";
        s->names.push_back(module);
        s->aliases.push_back(d->NAME() ? TextOf(d->NAME()) : module.substr(0, module.find('.')));
        s->name_spans.push_back(SpanOf(d));
      }
      return s;
    }
    if (auto* c = dynamic_cast<P::FromImportStmtContext*>(ctx)) {
      StmtPtr s = MakeStmt(StmtKind::kFromImport, c);
      s->text = c->dotted_name() ? c->dotted_name()->getText() : "";
      s->module_span = SpanOf(c->dotted_name());
      if (auto* targets = c->import_targets()) {
        if (targets->MUL()) {
          s->names.push_back("*");
          s->aliases.push_back("*");
          s->name_spans.push_back(SpanOf(targets->MUL()));
        }
        for (P::Import_as_nameContext* n : targets->import_as_name()) {
          const auto names = n->NAME();
          if (names.empty()) continue;
          s->names.push_back(TextOf(names[0]));
          s->aliases.push_back(TextOf(names.back()));
          s->name_spans.push_back(SpanOf(n));
        }
      }
      return s;
    }
    if (auto* c = dynamic_cast<P::GlobalStmtContext*>(ctx)) {
      StmtPtr s = MakeStmt(StmtKind::kUnsupported, c);
      s->text = c->GLOBAL() ? "global" : "nonlocal";
      return s;
    }
    if (auto* c = dynamic_cast<P::UnsupportedStmtContext*>(ctx)) {
      StmtPtr s = MakeStmt(StmtKind::kUnsupported, c);
      s->text = c->getStart() ? c->getStart()->getText() : "?";
      return s;
    }
    if (auto* c = dynamic_cast<P::ExprStmtContext*>(ctx)) {
      auto lists = c->testlist();
      if (auto* a = c->augassign()) {
        StmtPtr s = MakeStmt(StmtKind::kAugAssign, c);
        if (lists.size() == 2) {
          s->targets.push_back(BuildTestlist(lists[0]));
          s->value = BuildTestlist(lists[1]);
        } else {
          s->kind = StmtKind::kError;
        }
        s->op = AugOp(a->getStart()->getType());
        return s;
      }
      if (c->COLON()) {
        StmtPtr s = MakeStmt(StmtKind::kAnnAssign, c);
        if (!lists.empty()) s->targets.push_back(BuildTestlist(lists[0]));
        if (c->test()) s->annotation = BuildTest(c->test());
        if (lists.size() == 2) s->value = BuildTestlist(lists[1]);
        if (lists.empty()) s->kind = StmtKind::kError;
        return s;
      }
      if (!c->ASSIGN().empty()) {
        StmtPtr s = MakeStmt(StmtKind::kAssign, c);
        for (size_t i = 0; i + 1 < lists.size(); ++i) s->targets.push_back(BuildTestlist(lists[i]));
        if (!lists.empty()) s->value = BuildTestlist(lists.back());
        if (lists.size() < 2) s->kind = StmtKind::kError;
        return s;
      }
      StmtPtr s = MakeStmt(StmtKind::kExpr, c);
      s->value = !lists.empty() ? BuildTestlist(lists[0]) : ErrorExpr(SpanOf(c));
      return s;
    }
    return MakeStmt(StmtKind::kError, ctx);
  }

  static Op AugOp(size_t type) {
    switch (type) {
      case RewardLexer::ADD_ASSIGN: return Op::kAdd;
      case RewardLexer::SUB_ASSIGN: return Op::kSub;
      case RewardLexer::MUL_ASSIGN: return Op::kMul;
      case RewardLexer::DIV_ASSIGN: return Op::kDiv;
      case RewardLexer::IDIV_ASSIGN: return Op::kFloorDiv;
      case RewardLexer::MOD_ASSIGN: return Op::kMod;
      case RewardLexer::POWER_ASSIGN: return Op::kPow;
      case RewardLexer::AT_ASSIGN: return Op::kMatMul;
      case RewardLexer::AND_ASSIGN: return Op::kBitAnd;
      case RewardLexer::OR_ASSIGN: return Op::kBitOr;
      case RewardLexer::XOR_ASSIGN: return Op::kBitXor;
      case RewardLexer::LSHIFT_ASSIGN: return Op::kLShift;
      default: return Op::kRShift;
    }
  }

  StmtPtr BuildCompound(P::Compound_stmtContext* ctx) {
    if (auto* c = dynamic_cast<P::FuncDefContext*>(ctx)) {
      StmtPtr s = MakeStmt(StmtKind::kFunctionDef, c);
      s->function = BuildFunction(c);
      return s;
    }
    if (auto* c = dynamic_cast<P::IfStmtContext*>(ctx)) {
      StmtPtr s = MakeStmt(StmtKind::kIf, c);
      s->value = c->test() ? BuildTest(c->test()) : ErrorExpr(SpanOf(c));
      BuildSuite(c->suite(), s->body);
      // elif chains become nested ifs in the else branch
      Block* tail = &s->orelse;
      for (P::Elif_clauseContext* e : c->elif_clause()) {
        StmtPtr nested = MakeStmt(StmtKind::kIf, e);
        nested->is_elif = true;
        nested->value = e->test() ? BuildTest(e->test()) : ErrorExpr(SpanOf(e));
        BuildSuite(e->suite(), nested->body);
        tail->push_back(std::move(nested));
        tail = &tail->back()->orelse;
      }
      if (auto* e = c->else_clause()) BuildSuite(e->suite(), *tail);
      return s;
    }
    if (auto* c = dynamic_cast<P::ForStmtContext*>(ctx)) {
      StmtPtr s = MakeStmt(StmtKind::kFor, c);
      s->targets.push_back(BuildTargetlist(c->targetlist()));
      s->value = c->testlist() ? BuildTestlist(c->testlist()) : ErrorExpr(SpanOf(c));
      BuildSuite(c->suite(), s->body);
      if (auto* e = c->else_clause()) BuildSuite(e->suite(), s->orelse);
      return s;
    }
    if (auto* c = dynamic_cast<P::WhileStmtContext*>(ctx)) {
      StmtPtr s = MakeStmt(StmtKind::kWhile, c);
      s->text = "while";
      if (c->test()) s->value = BuildTest(c->test());
      BuildSuite(c->suite(), s->body);
      return s;
    }
    if (auto* c = dynamic_cast<P::ClassDefContext*>(ctx)) {
      // outside the language; its methods are kept for the checker to name
      StmtPtr s = MakeStmt(StmtKind::kUnsupported, c);
      s->text = "class";
      s->keyword = SpanOf(c->CLASS());
      s->names.push_back(TextOf(c->NAME()));
      s->name_spans.push_back(SpanOf(c->NAME()));
      Block body;
      BuildSuite(c->suite(), body);
      for (StmtPtr& member : body) {
        if (member->kind == StmtKind::kFunctionDef)
          s->methods.push_back(std::move(member->function));
      }
      return s;
    }
    StmtPtr s = MakeStmt(StmtKind::kUnsupported, ctx);
    s->text = ctx != nullptr && ctx->getStart() ? ctx->getStart()->getText() : "?";
    // `try:` and `with ...:` keep their first block, read as straight-line code by the checker
    if (auto* c = dynamic_cast<P::UnsupportedBlockContext*>(ctx)) {
      if ((c->TRY() || c->WITH()) && !c->suite().empty()) BuildSuite(c->suite(0), s->body);
    }
    return s;
  }

  ExprPtr BuildTargetlist(P::TargetlistContext* ctx) {
    if (ctx == nullptr) return ErrorExpr({});
    auto targets = ctx->target();
    if (targets.size() == 1 && ctx->COMMA().empty()) return BuildTarget(targets[0]);
    ExprPtr tuple = Make(ExprKind::kTuple, SpanOf(ctx));
    for (P::TargetContext* t : targets) tuple->args.push_back(BuildTarget(t));
    return tuple;
  }
  ExprPtr BuildTarget(P::TargetContext* ctx) {
    if (ctx->NAME()) {
      ExprPtr e = Make(ExprKind::kName, SpanOf(ctx));
      e->text = TextOf(ctx->NAME());
      return e;
    }
    return BuildTargetlist(ctx->targetlist());
  }

  // --- expressions ---

  ExprPtr BuildTestlist(P::TestlistContext* ctx) {
    if (ctx == nullptr) return ErrorExpr({});
    auto tests = ctx->test();
    if (tests.size() == 1 && ctx->COMMA().empty()) return BuildTest(tests[0]);
    ExprPtr tuple = Make(ExprKind::kTuple, SpanOf(ctx));
    for (P::TestContext* t : tests) tuple->args.push_back(BuildTest(t));
    return tuple;
  }

  ExprPtr BuildTest(P::TestContext* ctx) {
    if (auto* c = dynamic_cast<P::CondTestContext*>(ctx)) {
      if (c->ARROW()) {
        // `a -> b` (STL's implies): an unsupported operator in rewards, read by compiler/spec.cc
        ExprPtr e = Make(ExprKind::kUnsupported, SpanOf(c));
        e->text = "->";
        auto tests = c->test();
        const bool cond = c->IF() != nullptr;
        ExprPtr lhs;
        if (cond) {
          auto exprs = c->expr();
          if (exprs.size() != 2 || tests.size() != 2) return ErrorExpr(SpanOf(c));
          lhs = Make(ExprKind::kIfExp, Join(SpanOf(exprs[0]), SpanOf(tests[0])));
          lhs->args.push_back(BuildExpr(exprs[1]));
          lhs->args.push_back(BuildExpr(exprs[0]));
          lhs->args.push_back(BuildTest(tests[0]));
        } else {
          if (c->expr().empty() || tests.empty()) return ErrorExpr(SpanOf(c));
          lhs = BuildExpr(c->expr(0));
        }
        e->args.push_back(std::move(lhs));
        e->args.push_back(BuildTest(tests.back()));
        return e;
      }
      auto exprs = c->expr();
      if (c->IF() == nullptr) return exprs.empty() ? ErrorExpr(SpanOf(c)) : BuildExpr(exprs[0]);
      ExprPtr e = Make(ExprKind::kIfExp, SpanOf(c));
      if (exprs.size() != 2 || c->test().empty()) return ErrorExpr(SpanOf(c));
      e->args.push_back(BuildExpr(exprs[1]));    // condition
      e->args.push_back(BuildExpr(exprs[0]));    // value when true
      e->args.push_back(BuildTest(c->test(0)));  // value when false
      return e;
    }
    if (auto* c = dynamic_cast<P::LambdaTestContext*>(ctx))
      return Make(ExprKind::kLambda, SpanOf(c));
    return ErrorExpr(SpanOf(ctx));
  }

  ExprPtr Binary(Op op, P::ExprContext* lhs, P::ExprContext* rhs, Span span) {
    if (lhs == nullptr || rhs == nullptr) return ErrorExpr(span);
    ExprPtr e = Make(ExprKind::kBinary, span);
    e->op = op;
    e->args.push_back(BuildExpr(lhs));
    e->args.push_back(BuildExpr(rhs));
    return e;
  }

  // `a and b and c` is one node with three operands (likewise `or`).
  ExprPtr Flat(ExprKind kind, P::ExprContext* lhs, P::ExprContext* rhs, Span span) {
    if (lhs == nullptr || rhs == nullptr) return ErrorExpr(span);
    ExprPtr left = BuildExpr(lhs);
    ExprPtr e;
    if (left->kind == kind && !left->parenthesized) {
      e = std::move(left);
      e->span = span;
    } else {
      e = Make(kind, span);
      e->args.push_back(std::move(left));
    }
    e->args.push_back(BuildExpr(rhs));
    return e;
  }

  static Op CompareOp(P::Comp_opContext* c) {
    if (c->LT()) return Op::kLt;
    if (c->GT()) return Op::kGt;
    if (c->EQ()) return Op::kEq;
    if (c->GE()) return Op::kGe;
    if (c->LE()) return Op::kLe;
    if (c->NE()) return Op::kNe;
    if (c->IN()) return c->NOT() ? Op::kNotIn : Op::kIn;
    return c->NOT() ? Op::kIsNot : Op::kIs;
  }

  ExprPtr BuildExpr(P::ExprContext* ctx) {
    if (ctx == nullptr) return ErrorExpr({});
    const Span span = SpanOf(ctx);
    if (auto* c = dynamic_cast<P::AtomExprContext*>(ctx)) return BuildAtom(c->atom());
    if (auto* c = dynamic_cast<P::AttributeExprContext*>(ctx)) {
      if (c->expr() == nullptr || c->NAME() == nullptr) return ErrorExpr(span);
      ExprPtr e = Make(ExprKind::kAttribute, span);
      e->text = TextOf(c->NAME());
      e->args.push_back(BuildExpr(c->expr()));
      return e;
    }
    if (auto* c = dynamic_cast<P::CallExprContext*>(ctx)) return BuildCall(c, span);
    if (auto* c = dynamic_cast<P::SubscriptExprContext*>(ctx)) {
      if (c->expr() == nullptr || c->subscriptlist() == nullptr) return ErrorExpr(span);
      ExprPtr e = Make(ExprKind::kSubscript, span);
      e->args.push_back(BuildExpr(c->expr()));
      for (P::SubscriptContext* s : c->subscriptlist()->subscript())
        e->args.push_back(BuildSubscript(s));
      return e;
    }
    if (auto* c = dynamic_cast<P::PowerExprContext*>(ctx)) {
      return Binary(Op::kPow, c->expr(0), c->expr(1), span);
    }
    if (auto* c = dynamic_cast<P::UnaryExprContext*>(ctx)) {
      if (c->expr() == nullptr) return ErrorExpr(span);
      ExprPtr operand = BuildExpr(c->expr());
      const size_t t = c->op->getType();
      const Op op = t == RewardLexer::SUB   ? Op::kNeg
                    : t == RewardLexer::ADD ? Op::kPos
                                            : Op::kInvert;
      ExprPtr e = Make(ExprKind::kUnary, span);
      e->op = op;
      e->args.push_back(std::move(operand));
      return e;
    }
    if (auto* c = dynamic_cast<P::MulExprContext*>(ctx)) {
      const size_t t = c->op->getType();
      const Op op = t == RewardLexer::MUL    ? Op::kMul
                    : t == RewardLexer::DIV  ? Op::kDiv
                    : t == RewardLexer::IDIV ? Op::kFloorDiv
                    : t == RewardLexer::MOD  ? Op::kMod
                                             : Op::kMatMul;
      return Binary(op, c->expr(0), c->expr(1), span);
    }
    if (auto* c = dynamic_cast<P::AddExprContext*>(ctx)) {
      return Binary(c->op->getType() == RewardLexer::ADD ? Op::kAdd : Op::kSub, c->expr(0),
                    c->expr(1), span);
    }
    if (auto* c = dynamic_cast<P::ShiftExprContext*>(ctx)) {
      return Binary(c->op->getType() == RewardLexer::LSHIFT ? Op::kLShift : Op::kRShift, c->expr(0),
                    c->expr(1), span);
    }
    if (auto* c = dynamic_cast<P::BitAndExprContext*>(ctx))
      return Binary(Op::kBitAnd, c->expr(0), c->expr(1), span);
    if (auto* c = dynamic_cast<P::BitXorExprContext*>(ctx))
      return Binary(Op::kBitXor, c->expr(0), c->expr(1), span);
    if (auto* c = dynamic_cast<P::BitOrExprContext*>(ctx))
      return Binary(Op::kBitOr, c->expr(0), c->expr(1), span);
    if (auto* c = dynamic_cast<P::CompareExprContext*>(ctx)) {
      if (c->expr(0) == nullptr || c->expr(1) == nullptr || c->comp_op() == nullptr)
        return ErrorExpr(span);
      ExprPtr left = BuildExpr(c->expr(0));
      ExprPtr e;
      if (left->kind == ExprKind::kCompare && !left->parenthesized) {
        e = std::move(left);  // a < b < c: one chain
        e->span = span;
      } else {
        e = Make(ExprKind::kCompare, span);
        e->args.push_back(std::move(left));
      }
      e->ops.push_back(CompareOp(c->comp_op()));
      e->args.push_back(BuildExpr(c->expr(1)));
      return e;
    }
    if (auto* c = dynamic_cast<P::NotExprContext*>(ctx)) {
      if (c->expr() == nullptr) return ErrorExpr(span);
      ExprPtr e = Make(ExprKind::kNot, span);
      e->args.push_back(BuildExpr(c->expr()));
      return e;
    }
    if (auto* c = dynamic_cast<P::AndExprContext*>(ctx))
      return Flat(ExprKind::kAnd, c->expr(0), c->expr(1), span);
    if (auto* c = dynamic_cast<P::OrExprContext*>(ctx))
      return Flat(ExprKind::kOr, c->expr(0), c->expr(1), span);
    if (dynamic_cast<P::AwaitExprContext*>(ctx)) {
      ExprPtr e = Make(ExprKind::kUnsupported, span);
      e->text = "await";
      return e;
    }
    return ErrorExpr(span);
  }

  ExprPtr BuildCall(P::CallExprContext* c, Span span) {
    if (c->expr() == nullptr) return ErrorExpr(span);
    ExprPtr e = Make(ExprKind::kCall, span);
    e->args.push_back(BuildExpr(c->expr()));
    if (auto* list = c->arglist()) {
      for (P::ArgumentContext* a : list->argument()) {
        if (auto* k = dynamic_cast<P::KeywordArgContext*>(a)) {
          e->keywords.push_back(TextOf(k->NAME()));
          e->keyword_spans.push_back(SpanOf(k->NAME()));
          e->kwargs.push_back(k->test() ? BuildTest(k->test()) : ErrorExpr(SpanOf(k)));
        } else if (auto* p = dynamic_cast<P::PositionalArgContext*>(a)) {
          if (p->comp_for()) {
            e->args.push_back(Make(ExprKind::kComprehension, SpanOf(p)));
          } else {
            e->args.push_back(p->test() ? BuildTest(p->test()) : ErrorExpr(SpanOf(p)));
          }
        } else {
          ExprPtr star = Make(ExprKind::kUnsupported, SpanOf(a));
          star->text = "*args";
          e->args.push_back(std::move(star));
        }
      }
    }
    return e;
  }

  // x[i], x[lo:hi:step] (indexSubscript when the slice has a lower bound)
  ExprPtr BuildSubscript(P::SubscriptContext* ctx) {
    P::TestContext* lo = nullptr;
    P::TestContext* hi = nullptr;
    P::TestContext* step = nullptr;
    if (auto* s = dynamic_cast<P::IndexSubscriptContext*>(ctx)) {
      if (s->COLON().empty()) return s->lo ? BuildTest(s->lo) : ErrorExpr(SpanOf(s));
      lo = s->lo, hi = s->hi, step = s->step;
    } else if (auto* s = dynamic_cast<P::SliceSubscriptContext*>(ctx)) {
      hi = s->hi, step = s->step;
    } else {
      return ErrorExpr(SpanOf(ctx));
    }
    ExprPtr e = Make(ExprKind::kSlice, SpanOf(ctx));
    e->args.push_back(lo ? BuildTest(lo) : nullptr);
    e->args.push_back(hi ? BuildTest(hi) : nullptr);
    e->args.push_back(step ? BuildTest(step) : nullptr);
    return e;
  }

  // The expressions of ( ... ) or [ ... ] that is not a comprehension: one
  // expression, or a tuple when there is a comma (as BuildTestlist).
  ExprPtr BuildTestlistComp(P::Testlist_compContext* ctx) {
    if (ctx == nullptr) return ErrorExpr({});
    auto tests = ctx->test();
    if (tests.size() == 1 && ctx->COMMA().empty()) return BuildTest(tests[0]);
    ExprPtr tuple = Make(ExprKind::kTuple, SpanOf(ctx));
    for (P::TestContext* t : tests) tuple->args.push_back(BuildTest(t));
    return tuple;
  }

  ExprPtr BuildAtom(P::AtomContext* ctx) {
    if (ctx == nullptr) return ErrorExpr({});
    const Span span = SpanOf(ctx);
    if (auto* c = dynamic_cast<P::ParenAtomContext*>(ctx)) {
      if (c->testlist_comp() && c->testlist_comp()->comp_for())
        return Make(ExprKind::kComprehension, span);
      ExprPtr inner = BuildTestlistComp(c->testlist_comp());
      inner->parenthesized = true;
      if (inner->kind == ExprKind::kTuple) inner->span = span;
      return inner;
    }
    if (dynamic_cast<P::EmptyTupleAtomContext*>(ctx)) return Make(ExprKind::kTuple, span);
    if (dynamic_cast<P::EmptyListAtomContext*>(ctx)) return Make(ExprKind::kList, span);
    if (dynamic_cast<P::EmptyDictAtomContext*>(ctx)) return Make(ExprKind::kDict, span);
    if (auto* c = dynamic_cast<P::ListAtomContext*>(ctx)) {
      if (c->testlist_comp() && c->testlist_comp()->comp_for())
        return Make(ExprKind::kComprehension, span);
      ExprPtr e = Make(ExprKind::kList, span);
      if (auto* list = c->testlist_comp()) {
        for (P::TestContext* t : list->test()) e->args.push_back(BuildTest(t));
      }
      return e;
    }
    if (auto* c = dynamic_cast<P::DictAtomContext*>(ctx)) {
      ExprPtr e = Make(ExprKind::kDict, span);
      for (P::Dict_entryContext* entry : c->dict_entry()) {
        if (entry->comp_for()) return Make(ExprKind::kComprehension, span);
        auto tests = entry->test();
        if (tests.size() != 2) {
          ExprPtr u = Make(ExprKind::kUnsupported, SpanOf(entry));
          u->text = "**";
          return u;
        }
        e->args.push_back(BuildTest(tests[0]));
        e->args.push_back(BuildTest(tests[1]));
      }
      return e;
    }
    if (auto* c = dynamic_cast<P::SetAtomContext*>(ctx)) {
      if (c->comp_for()) return Make(ExprKind::kComprehension, span);
      ExprPtr e = Make(ExprKind::kUnsupported, span);
      e->text = "set";
      return e;
    }
    if (auto* c = dynamic_cast<P::NameAtomContext*>(ctx)) {
      ExprPtr e = Make(ExprKind::kName, span);
      e->text = TextOf(c->NAME());
      return e;
    }
    if (auto* c = dynamic_cast<P::NumberAtomContext*>(ctx))
      return BuildNumber(TextOf(c->NUMBER()), span);
    if (auto* c = dynamic_cast<P::StringAtomContext*>(ctx)) return BuildString(c, span);
    if (dynamic_cast<P::EllipsisAtomContext*>(ctx)) return Make(ExprKind::kEllipsis, span);
    if (dynamic_cast<P::TrueAtomContext*>(ctx) || dynamic_cast<P::FalseAtomContext*>(ctx)) {
      ExprPtr e = Make(ExprKind::kBool, span);
      e->number = dynamic_cast<P::TrueAtomContext*>(ctx) ? 1 : 0;
      e->text = ctx->getText();
      return e;
    }
    if (dynamic_cast<P::NoneAtomContext*>(ctx)) return Make(ExprKind::kNone, span);
    return ErrorExpr(span);
  }

  // Python's rules: underscores only between digits; no leading zeros on
  // nonzero decimal ints; complex numbers are outside the language.
  ExprPtr BuildNumber(const std::string& text, Span span) {
    ExprPtr e = Make(ExprKind::kNumber, span);
    e->text = text;
    auto bad = [&](const std::string& why) {
      sink_.Emit(Code::E0015, span, "invalid number literal `" + text + "`: " + why);
      e->kind = ExprKind::kError;
      return std::move(e);
    };
    if (text.empty()) return bad("empty");
    const char last = text.back();
    if (last == 'j' || last == 'J') return bad("complex numbers are not supported");
    for (size_t i = 0; i < text.size(); ++i) {
      if (text[i] != '_') continue;
      const bool ok = i > 0 && i + 1 < text.size() &&
                      std::isxdigit(static_cast<unsigned char>(text[i + 1])) &&
                      (std::isxdigit(static_cast<unsigned char>(text[i - 1])) ||
                       ((text[i - 1] == 'x' || text[i - 1] == 'X' || text[i - 1] == 'o' ||
                         text[i - 1] == 'O' || text[i - 1] == 'b' || text[i - 1] == 'B') &&
                        i == 2));
      if (!ok) return bad("`_` may only separate digits");
    }
    std::string digits;
    for (char ch : text) {
      if (ch != '_') digits += ch;
    }
    if (digits.size() > 1 && digits[0] == '0' &&
        (digits[1] == 'x' || digits[1] == 'X' || digits[1] == 'o' || digits[1] == 'O' ||
         digits[1] == 'b' || digits[1] == 'B')) {
      const int base = (digits[1] == 'x' || digits[1] == 'X')   ? 16
                       : (digits[1] == 'o' || digits[1] == 'O') ? 8
                                                                : 2;
      e->number = static_cast<double>(std::strtoull(digits.c_str() + 2, nullptr, base));
      e->is_int = true;
      return e;
    }
    const bool is_int = digits.find_first_of(".eE") == std::string::npos;
    if (is_int && digits.size() > 1 && digits[0] == '0' &&
        digits.find_first_not_of('0') != std::string::npos) {
      return bad("leading zeros are not allowed in decimal integers");
    }
    e->number = std::strtod(digits.c_str(), nullptr);
    e->is_int = is_int;
    return e;
  }

  // Python's escapes of a (non-raw) string literal's body, decoded into out
  // as UTF-8: what the string's value is, for component names above all
  // (compiler/components.h checks that value). `\N{...}`, escapes Python
  // rejects (`\x` without two hex digits, past U+10FFFF) and surrogates
  // (which UTF-8 cannot hold) stay as written, backslash included.
  static void AppendUnescaped(const std::string& body, std::string* out) {
    const auto hex = [&](size_t from, size_t digits) -> int32_t {
      if (from + digits > body.size()) return -1;
      int32_t v = 0;
      for (size_t k = from; k < from + digits; ++k) {
        const char c = body[k];
        if (!std::isxdigit(static_cast<unsigned char>(c))) return -1;
        v = v * 16 +
            (std::isdigit(static_cast<unsigned char>(c)) ? c - '0' : (std::tolower(c) - 'a' + 10));
        if (v > 0x10FFFF) return -1;
      }
      return v;
    };
    for (size_t k = 0; k < body.size(); ++k) {
      if (body[k] != '\\' || k + 1 == body.size()) {
        *out += body[k];
        continue;
      }
      const char n = body[++k];
      switch (n) {
        case 'n': *out += '\n'; continue;
        case 't': *out += '\t'; continue;
        case 'r': *out += '\r'; continue;
        case 'a': *out += '\a'; continue;
        case 'b': *out += '\b'; continue;
        case 'f': *out += '\f'; continue;
        case 'v': *out += '\v'; continue;
        case '\\': *out += '\\'; continue;
        case '\'': *out += '\''; continue;
        case '"': *out += '"'; continue;
        case '\n': continue;  // a line continuation
        default: break;
      }
      if (n >= '0' && n <= '7') {  // up to three octal digits
        int32_t v = n - '0';
        for (int d = 0; d < 2 && k + 1 < body.size() && body[k + 1] >= '0' && body[k + 1] <= '7';
             ++d)
          v = v * 8 + (body[++k] - '0');
        AppendUtf8(*out, v);
        continue;
      }
      const size_t digits = n == 'x' ? 2 : n == 'u' ? 4 : n == 'U' ? 8 : 0;
      const int32_t v = digits > 0 ? hex(k + 1, digits) : -1;
      if (v >= 0 && !(v >= 0xD800 && v <= 0xDFFF)) {
        AppendUtf8(*out, v);
        k += digits;
        continue;
      }
      *out += '\\';
      *out += n;
    }
  }

  ExprPtr BuildString(P::StringAtomContext* c, Span span) {
    ExprPtr e = Make(ExprKind::kString, span);
    for (antlr4::tree::TerminalNode* node : c->STRING()) {
      std::string raw = node->getText();
      size_t i = 0;
      bool is_raw = false;
      while (i < raw.size() && raw[i] != '\'' && raw[i] != '"') {
        const char p = static_cast<char>(std::tolower(static_cast<unsigned char>(raw[i])));
        if (p == 'b' || p == 'f') {
          ExprPtr u = Make(ExprKind::kUnsupported, span);
          u->text = p == 'b' ? "bytes literal" : "f-string";
          return u;
        }
        is_raw |= p == 'r';
        ++i;
      }
      const bool triple = raw.compare(i, 3, "\"\"\"") == 0 || raw.compare(i, 3, "'''") == 0;
      const size_t q = triple ? 3 : 1;
      if (raw.size() < i + 2 * q) continue;  // unterminated: already reported
      const std::string body = raw.substr(i + q, raw.size() - i - 2 * q);
      if (is_raw) {
        e->text += body;
        continue;
      }
      AppendUnescaped(body, &e->text);
    }
    return e;
  }

  const SourceFile& src_;
  DiagnosticSink& sink_;
};

}  // namespace

namespace {

// ANTLR's default recovery, with the same decisions made in time that does
// not grow with the nesting depth at every error. The default computes two
// sets from the whole stack of rule invocations (about 15 frames per
// bracket level): the resynchronisation set, at every recovery, and the
// tokens that may follow a missing one (single-token insertion), through a
// full LL(1) lookahead that first copies the stack. On text with errors in
// deep brackets that was most of the front end's time. Here the first is
// memoised per invocation (a frame's set is its caller's plus the tokens
// that follow the frame), and the second is the parser's expected tokens
// there: the same LL(1) set, found by walking up only while the end of a
// rule is reachable. One strategy serves one parse.
class RecoveryStrategy : public antlr4::DefaultErrorStrategy {
 protected:
  antlr4::misc::IntervalSet getErrorRecoverySet(antlr4::Parser* recognizer) override {
    const antlr4::atn::ATN& atn = recognizer->getATN();
    // the frames up to the outermost one, or one whose set is known
    std::vector<antlr4::RuleContext*> frames;
    antlr4::RuleContext* ctx = recognizer->getContext();
    while (ctx != nullptr && ctx->invokingState != antlr4::atn::ATNState::INVALID_STATE_NUMBER &&
           recovery_sets_.find(ctx) == recovery_sets_.end()) {
      frames.push_back(ctx);
      ctx = dynamic_cast<antlr4::RuleContext*>(ctx->parent);
    }
    antlr4::misc::IntervalSet set;
    if (ctx != nullptr) {
      auto known = recovery_sets_.find(ctx);
      if (known != recovery_sets_.end()) set = known->second;
    }
    for (auto frame = frames.rbegin(); frame != frames.rend(); ++frame) {
      const antlr4::atn::ATNState* invoking = atn.states[(*frame)->invokingState];
      const auto* call = static_cast<const antlr4::atn::RuleTransition*>(invoking->transitions[0]);
      set.addAll(atn.nextTokens(call->followState));
      recovery_sets_.emplace(*frame, set);
    }
    set.remove(antlr4::Token::EPSILON);
    return set;
  }

  bool singleTokenInsertion(antlr4::Parser* recognizer) override {
    const size_t current = recognizer->getInputStream()->LA(1);
    const antlr4::atn::ATN& atn = recognizer->getATN();
    const antlr4::atn::ATNState* state = atn.states[recognizer->getState()];
    const antlr4::atn::ATNState* next = state->transitions[0]->target;
    if (!atn.getExpectedTokens(next->stateNumber, recognizer->getContext()).contains(current)) {
      return false;
    }
    reportMissingToken(recognizer);
    return true;
  }

 private:
  std::unordered_map<const antlr4::RuleContext*, antlr4::misc::IntervalSet> recovery_sets_;
};

// The ANTLR pipeline over one source: lexer -> layout -> tokens -> parser.
struct Pipeline {
  explicit Pipeline(const SourceFile& source)
      : input(source.code()), lexer(&input), layout(&lexer), tokens(&layout), parser(&tokens) {
    lexer.removeErrorListeners();
    parser.removeErrorListeners();
  }
  antlr4::ANTLRInputStream input;
  RewardLexer lexer;
  grammar::LayoutTokenSource layout;
  antlr4::CommonTokenStream tokens;
  RewardParser parser;
};

// Parses with one start rule: first fast SLL prediction that gives up at the
// first error; only for text with errors, again with full LL, recovery and
// messages. Layout issues are reported afterwards.
template <class Tree>
Tree* ParseRule(Pipeline& p, const SourceFile& source, DiagnosticSink& sink,
                Tree* (RewardParser::*rule)()) {
  p.parser.getInterpreter<antlr4::atn::ParserATNSimulator>()->setPredictionMode(
      antlr4::atn::PredictionMode::SLL);
  p.parser.setErrorHandler(std::make_shared<antlr4::BailErrorStrategy>());
  Tree* tree = nullptr;
  try {
    tree = (p.parser.*rule)();
  } catch (const antlr4::ParseCancellationException&) {
    tree = nullptr;
  }
  if (tree == nullptr) {
    p.tokens.seek(0);
    p.parser.reset();
    p.parser.getInterpreter<antlr4::atn::ParserATNSimulator>()->setPredictionMode(
        antlr4::atn::PredictionMode::LL);
    p.parser.setErrorHandler(std::make_shared<RecoveryStrategy>());
    SyntaxErrorListener listener(sink, p.layout);
    p.parser.addErrorListener(&listener);
    tree = (p.parser.*rule)();
    p.parser.removeErrorListeners();
  }
  for (const LayoutIssue& issue : p.layout.issues()) ReportLayout(source, issue, sink);
  return tree;
}

// --- ANTLR's prediction caches (see kMaxPredictionStates) ------------------

// Every parse holds it shared; emptying the tables holds it alone.
std::shared_mutex& CacheLock() {
  static std::shared_mutex lock;
  return lock;
}
std::atomic<size_t> g_state_limit{kMaxPredictionStates};
std::atomic<uint64_t> g_check_every{kPredictionCheckInterval};
std::atomic<uint64_t> g_parses{0};
std::atomic<int> g_cache_resets{0};

size_t CountStates(const std::vector<antlr4::dfa::DFA>& dfas) {
  size_t n = 0;
  for (const antlr4::dfa::DFA& dfa : dfas) n += dfa.states.size();
  return n;
}

// The tables are static members of the generated classes, shared by every
// instance: a throwaway pipeline reaches them.
struct CacheAccess {
  CacheAccess() : input(""), lexer(&input), tokens(&lexer), parser(&tokens) {}
  antlr4::atn::ParserATNSimulator* Parser() {
    return parser.getInterpreter<antlr4::atn::ParserATNSimulator>();
  }
  antlr4::atn::LexerATNSimulator* Lexer() {
    return lexer.getInterpreter<antlr4::atn::LexerATNSimulator>();
  }
  antlr4::ANTLRInputStream input;
  RewardLexer lexer;
  antlr4::CommonTokenStream tokens;
  RewardParser parser;
};

// After a parse, its pipeline gone and its shared hold released. Every
// kPredictionCheckInterval parses, alone (a parse on another thread may be
// adding states), counts the parser's states and empties the tables when
// they passed the bound.
void BoundPredictionCaches() {
  if (++g_parses % g_check_every.load() != 0) return;
  std::unique_lock<std::shared_mutex> alone(CacheLock());
  CacheAccess access;
  if (CountStates(access.Parser()->decisionToDFA) <= g_state_limit.load()) return;
  access.Parser()->clearDFA();
  access.Parser()->getSharedContextCache().clear();
  access.Lexer()->clearDFA();
  access.Lexer()->getSharedContextCache().clear();
  ++g_cache_resets;
}

bool TooLarge(const SourceFile& source, DiagnosticSink& sink) {
  const size_t code = CodeBytes(source.code());
  if (code <= kMaxSourceBytes && source.text().size() <= kMaxInputBytes) return false;
  sink.Emit(Code::E0002, Span{0, 0},
            "the code is " + std::to_string(code) + " bytes; the limit is " +
                std::to_string(kMaxSourceBytes) + " bytes");
  return true;
}

}  // namespace

size_t CodeBytes(const std::string& code) {
  size_t n = 0;
  for (char c : code) n += c != ' ' && c != '\n' && c != '\r' && c != '\t';
  return n;
}

Module Parse(const SourceFile& source, DiagnosticSink& sink) {
  if (TooLarge(source, sink)) return Module{};
  Module module;
  {
    std::shared_lock<std::shared_mutex> shared(CacheLock());
    Pipeline p(source);
    P::File_inputContext* tree = ParseRule(p, source, sink, &RewardParser::file_input);
    Builder builder(source, sink);
    module = builder.BuildModule(tree);
  }
  BoundPredictionCaches();
  return module;
}

ExprPtr ParseExpression(const SourceFile& source, ExprText what, DiagnosticSink& sink) {
  if (TooLarge(source, sink)) return nullptr;
  ExprPtr expr;
  {
    std::shared_lock<std::shared_mutex> shared(CacheLock());
    Pipeline p(source);
    Builder builder(source, sink);
    const int before = sink.error_count();
    antlr4::ParserRuleContext* tree = nullptr;
    P::TestContext* test = nullptr;
    if (what == ExprText::kMetric) {
      P::Expr_fileContext* t = ParseRule(p, source, sink, &RewardParser::expr_file);
      tree = t;
      test = t ? t->test() : nullptr;
    } else {
      P::Stl_fileContext* t = ParseRule(p, source, sink, &RewardParser::stl_file);
      tree = t;
      test = t ? t->test() : nullptr;
    }
    if (tree != nullptr && test != nullptr && sink.error_count() == before)
      expr = builder.Test(test);
  }
  BoundPredictionCaches();
  return expr;
}

size_t PredictionStates() {
  std::unique_lock<std::shared_mutex> alone(CacheLock());
  CacheAccess access;
  return CountStates(access.Parser()->decisionToDFA);
}

int PredictionCacheResets() { return g_cache_resets.load(); }

void SetPredictionStateLimitForTesting(size_t limit) {
  g_state_limit = limit == 0 ? kMaxPredictionStates : limit;
  g_check_every = limit == 0 ? kPredictionCheckInterval : 1;
}

std::string AntlrRuntimeVersion() { return "ANTLR runtime " + antlr4::RuntimeMetaData::VERSION; }

}  // namespace rewardc::compiler
