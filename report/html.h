// HTML text for the report: escaping and number formatting.
//
// Consumes: untrusted text (reward source, component and parameter names,
// task text, file contents) and numbers. Produces: HTML fragments that are
// text and only text: every character with a meaning in HTML or SVG is
// written as an entity, invalid UTF-8 and control characters become U+FFFD,
// so no input can open or close an element, an attribute or a comment.
#pragma once

#include <string>
#include <string_view>

namespace rewardc::report {

// Text for element content or a quoted attribute value.
std::string Escape(std::string_view text);

// A number for a table or a label: `digits` significant digits, "–" when
// not finite (NaN: a missing value).
std::string Number(double x, int digits = 4);
// A share as a percentage ("96%", "2.5%"), "–" when not finite.
std::string Percent(double share);
// A whole count with thin grouping ("2 048 000"), for steps and tokens.
std::string Count(double x);
// Seconds as "0.8 s", "42 s", "3 min 5 s".
std::string Duration(double seconds);

}  // namespace rewardc::report
