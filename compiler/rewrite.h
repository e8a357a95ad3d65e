// Rewriting constants in the user's text.
//
// Consumes: the original SourceFile and a program's parameters (some with
// new values). Produces: the original text with exactly the changed literals
// replaced, everything else (comments, layout, the other literals) kept byte
// for byte. With no value changed, the text comes back identical.
#pragma once

#include <string>
#include <vector>

#include "compiler/source.h"
#include "runtime/program.h"

namespace rewardc::compiler {

// How a value is written back: the shortest text that reads back to the same
// double, an integer where the literal was one, parenthesised when negative.
std::string FormatLiteral(double value, bool as_int);

// Task constants (runtime::Param::task_constant) are not the source's: they
// are left to a constants overlay.
std::string RewriteParams(const SourceFile& source, const std::vector<runtime::Param>& params);

}  // namespace rewardc::compiler
