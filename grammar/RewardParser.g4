// Syntax of the reward language: a Python 3 subset (docs/language.md).
//
// Consumes: tokens from grammar/token_source.cc (with INDENT/DEDENT).
// Produces: an ANTLR parse tree; compiler/parse.cc turns it into the AST.
// The grammar accepts more than the language (while, lambda, comprehensions,
// nested def, ...) so that the checker can reject those with a message that
// names the construct instead of a bare syntax error.
parser grammar RewardParser;

options { tokenVocab = RewardLexer; }

// module: statements up to end of input
file_input : ( NEWLINE | stmt )* EOF ;

// Task-file texts: an STL success formula, a metric expression (docs/task-format.md).
// STL temporal operators are written like calls, `always[0, 7](...)`, so a
// formula is an expression; `->` (implies) binds loosest of all (see `test`).
stl_file : NEWLINE* test NEWLINE* EOF ;
expr_file : NEWLINE* test NEWLINE* EOF ;

stmt : simple_stmts | compound_stmt ;

// simple_stmt (';' simple_stmt)* NEWLINE
simple_stmts : simple_stmt ( SEMI simple_stmt )* SEMI? NEWLINE ;

simple_stmt
  : RETURN testlist?                                          # returnStmt
  | PASS                                                      # passStmt
  | IMPORT dotted_as_name ( COMMA dotted_as_name )*           # importStmt
  | FROM dotted_name IMPORT import_targets                    # fromImportStmt
  | ( GLOBAL | NONLOCAL ) NAME ( COMMA NAME )*                # globalStmt
  | ( BREAK | CONTINUE | RAISE test? | YIELD testlist? | DEL testlist | ASSERT test ( COMMA test )? )  # unsupportedStmt
  // assignments of every kind and bare expressions share one alternative, so
  // that choosing among them takes one token after the first testlist
  // instead of a lookahead over the whole expression (which made prediction
  // the parser's main cost)
  | testlist ( augassign testlist | COLON test ( ASSIGN testlist )? | ( ASSIGN testlist )+ )?  # exprStmt
  ;

augassign
  : ADD_ASSIGN | SUB_ASSIGN | MUL_ASSIGN | DIV_ASSIGN | IDIV_ASSIGN | MOD_ASSIGN | POWER_ASSIGN
  | AT_ASSIGN | AND_ASSIGN | OR_ASSIGN | XOR_ASSIGN | LSHIFT_ASSIGN | RSHIFT_ASSIGN
  ;

dotted_name : NAME ( DOT NAME )* ;
dotted_as_name : dotted_name ( AS NAME )? ;
import_targets
  : MUL
  | LPAREN import_as_name ( COMMA import_as_name )* COMMA? RPAREN
  | import_as_name ( COMMA import_as_name )*
  ;
import_as_name : NAME ( AS NAME )? ;

compound_stmt
  : decorator* DEF NAME LPAREN parameters? RPAREN ( ARROW test )? COLON suite  # funcDef
  | IF test COLON suite elif_clause* else_clause?                       # ifStmt
  | FOR targetlist IN testlist COLON suite else_clause?                 # forStmt
  | WHILE test COLON suite else_clause?                                 # whileStmt
  // a class is outside the language; its body is read, so that the checker
  // can name the reward method inside it instead of finding no function
  | decorator* CLASS NAME ( LPAREN arglist? RPAREN )? COLON suite       # classDef
  | ( WITH | TRY | ASYNC ) ~COLON* COLON suite
    ( ( EXCEPT | FINALLY | ELSE ) ~COLON* COLON suite )*                 # unsupportedBlock
  ;
// `@torch.jit.script` above a definition; which decorators are accepted is
// decided in compiler/parse.cc
decorator : AT expr NEWLINE ;
elif_clause : ELIF test COLON suite ;
else_clause : ELSE COLON suite ;

// a block: either on the same line, or indented on the lines that follow
suite : simple_stmts | NEWLINE INDENT stmt+ DEDENT ;

parameters : parameter ( COMMA parameter )* COMMA? ;
parameter
  : NAME ( COLON test )? ( ASSIGN test )?     # plainParam
  | ( MUL | POWER ) NAME? ( COLON test )?     # starParam
  | DIV                                       # slashParam
  ;

targetlist : target ( COMMA target )* COMMA? ;
target : NAME | LPAREN targetlist RPAREN | LBRACK targetlist RBRACK ;

// conditional expressions and lambdas sit above the operator levels
test
  : expr ( IF expr ELSE test )? ( ARROW test )?   # condTest
  | LAMBDA lambda_parameters? COLON test      # lambdaTest
  ;

// A lambda's parameters take no annotations (as in Python). Were they
// `parameters`, the colon after a parameter's name could end a lambda's
// parameters or begin an annotation, and the parser would decide by reading
// on through the rest of the definition.
lambda_parameters : lambda_parameter ( COMMA lambda_parameter )* COMMA? ;
lambda_parameter : NAME ( ASSIGN test )? | ( MUL | POWER ) NAME? | DIV ;

testlist : test ( COMMA test )* COMMA? ;

// Operators, highest precedence first (ANTLR resolves left recursion).
expr
  : atom                                                    # atomExpr
  | expr DOT NAME                                           # attributeExpr
  | expr LPAREN arglist? RPAREN                             # callExpr
  | expr LBRACK subscriptlist RBRACK                        # subscriptExpr
  | AWAIT expr                                              # awaitExpr
  | <assoc=right> expr POWER expr                           # powerExpr
  | op=( ADD | SUB | TILDE ) expr                           # unaryExpr
  | expr op=( MUL | AT | DIV | IDIV | MOD ) expr            # mulExpr
  | expr op=( ADD | SUB ) expr                              # addExpr
  | expr op=( LSHIFT | RSHIFT ) expr                        # shiftExpr
  | expr AMP expr                                           # bitAndExpr
  | expr CARET expr                                         # bitXorExpr
  | expr PIPE expr                                          # bitOrExpr
  | expr comp_op expr                                       # compareExpr
  | NOT expr                                                # notExpr
  | expr AND expr                                           # andExpr
  | expr OR expr                                            # orExpr
  ;

comp_op : LT | GT | EQ | GE | LE | NE | IN | NOT IN | IS | IS NOT ;

// Inside ( ) and [ ], a comprehension and a plain list of expressions begin
// alike; testlist_comp tells them apart at the token after the first test
// (as Python's grammar does), not by a lookahead over the whole bracket.
atom
  : LPAREN RPAREN                                           # emptyTupleAtom
  | LPAREN testlist_comp RPAREN                             # parenAtom
  | LBRACK RBRACK                                           # emptyListAtom
  | LBRACK testlist_comp RBRACK                             # listAtom
  | LBRACE RBRACE                                           # emptyDictAtom
  | LBRACE dict_entry ( COMMA dict_entry )* COMMA? RBRACE   # dictAtom
  | LBRACE test ( comp_for | ( COMMA test )* COMMA? ) RBRACE  # setAtom
  | NAME                                                    # nameAtom
  | NUMBER                                                  # numberAtom
  | STRING+                                                 # stringAtom
  | ELLIPSIS                                                # ellipsisAtom
  | TRUE                                                    # trueAtom
  | FALSE                                                   # falseAtom
  | NONE                                                    # noneAtom
  ;

testlist_comp : test ( comp_for | ( COMMA test )* COMMA? ) ;

dict_entry : test COLON test ( comp_for )? | POWER expr ;

// comprehension clauses are parsed only to be rejected with a clear message
comp_for : FOR targetlist IN expr ( IF expr )* comp_for? ;

subscriptlist : subscript ( COMMA subscript )* COMMA? ;
// an index, or a slice (the first colon decides, one token after the test)
subscript
  : lo=test ( COLON hi=test? ( COLON step=test? )? )?       # indexSubscript
  | COLON hi=test? ( COLON step=test? )?                    # sliceSubscript
  ;

arglist : argument ( COMMA argument )* COMMA? ;
argument
  : NAME ASSIGN test                                        # keywordArg
  | test comp_for?                                          # positionalArg
  | ( MUL | POWER ) test                                    # starArg
  ;
