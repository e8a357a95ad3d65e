// Tokens of the reward language: a Python 3 subset.
//
// Consumes: source text (code points). Produces: tokens, including NEWLINE
// tokens that carry the next line's leading whitespace. Indentation
// (INDENT/DEDENT) is computed from those by grammar/token_source.cc, which
// also drops newlines inside brackets, as Python does.
lexer grammar RewardLexer;

tokens { INDENT, DEDENT }

// keywords of the language
DEF      : 'def';
RETURN   : 'return';
IF       : 'if';
ELIF     : 'elif';
ELSE     : 'else';
FOR      : 'for';
IN       : 'in';
PASS     : 'pass';
IMPORT   : 'import';
FROM     : 'from';
AS       : 'as';
AND      : 'and';
OR       : 'or';
NOT      : 'not';
IS       : 'is';
TRUE     : 'True';
FALSE    : 'False';
NONE     : 'None';
// Python keywords the language rejects; lexed so that errors can name them
WHILE    : 'while';
LAMBDA   : 'lambda';
GLOBAL   : 'global';
NONLOCAL : 'nonlocal';
BREAK    : 'break';
CONTINUE : 'continue';
CLASS    : 'class';
WITH     : 'with';
TRY      : 'try';
EXCEPT   : 'except';
FINALLY  : 'finally';
RAISE    : 'raise';
YIELD    : 'yield';
DEL      : 'del';
ASSERT   : 'assert';
ASYNC    : 'async';
AWAIT    : 'await';

NAME : [a-zA-Z_] [a-zA-Z_0-9]*;

// numbers in every Python spelling; validity of digits is checked later
NUMBER
  : DEC_INT IMAG?
  | FLOAT IMAG?
  | '0' [xX] [0-9a-fA-F_]+
  | '0' [oO] [0-7_]+
  | '0' [bB] [01_]+
  ;
fragment DEC_INT : [0-9] [0-9_]*;
fragment FLOAT
  : DEC_INT '.' DEC_INT? EXPONENT?
  | '.' DEC_INT EXPONENT?
  | DEC_INT EXPONENT
  ;
fragment EXPONENT : [eE] [+-]? DEC_INT;
fragment IMAG : [jJ];

STRING
  : STRING_PREFIX? ( LONG_STRING_SQ | LONG_STRING_DQ | SHORT_STRING_SQ | SHORT_STRING_DQ )
  ;
// an opening quote with no closing quote on its line
UNTERMINATED_STRING
  : STRING_PREFIX? ( '\'' ( '\\' . | ~[\\\r\n'] )* | '"' ( '\\' . | ~[\\\r\n"] )* )
  ;
fragment STRING_PREFIX : [rRbBuUfF] | [rR][bBfF] | [bBfF][rR];
fragment SHORT_STRING_SQ : '\'' ( '\\' . | ~[\\\r\n'] )* '\'';
fragment SHORT_STRING_DQ : '"' ( '\\' . | ~[\\\r\n"] )* '"';
fragment LONG_STRING_SQ : '\'\'\'' ( '\\' . | . )*? '\'\'\'';
fragment LONG_STRING_DQ : '"""' ( '\\' . | . )*? '"""';

// A line break plus the next line's indentation. Blank and comment-only
// lines are filtered by the token source.
NEWLINE : ( '\r'? '\n' | '\r' | '\f' ) [ \t\f]*;

// operators and delimiters
LPAREN : '(';  RPAREN : ')';
LBRACK : '[';  RBRACK : ']';
LBRACE : '{';  RBRACE : '}';
COMMA : ',';  COLON : ':';  SEMI : ';';  ELLIPSIS : '...';  DOT : '.';
ARROW : '->';  WALRUS : ':=';
POWER_ASSIGN : '**=';  IDIV_ASSIGN : '//=';  ADD_ASSIGN : '+=';  SUB_ASSIGN : '-=';
MUL_ASSIGN : '*=';  DIV_ASSIGN : '/=';  MOD_ASSIGN : '%=';  AT_ASSIGN : '@=';
AND_ASSIGN : '&=';  OR_ASSIGN : '|=';  XOR_ASSIGN : '^=';
LSHIFT_ASSIGN : '<<=';  RSHIFT_ASSIGN : '>>=';
POWER : '**';  IDIV : '//';  LSHIFT : '<<';  RSHIFT : '>>';
EQ : '==';  NE : '!=';  LE : '<=';  GE : '>=';  LT : '<';  GT : '>';
ASSIGN : '=';
ADD : '+';  SUB : '-';  MUL : '*';  DIV : '/';  MOD : '%';  AT : '@';
AMP : '&';  PIPE : '|';  CARET : '^';  TILDE : '~';

// whitespace and comments never reach the parser
LINE_JOIN : '\\' [ \t]* ( '\r'? '\n' | '\r' ) -> channel(HIDDEN);
WS : [ \t]+ -> channel(HIDDEN);
COMMENT : '#' ~[\r\n]* -> channel(HIDDEN);

// anything else: reported by the token source, never seen by the parser
UNKNOWN_CHAR : . ;
