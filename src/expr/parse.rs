//! Lexer and recursive-descent parser of the expression language.
//!
//! Grammar, loosest binding first (all binary operators associate to the left except `^`):
//! ```text
//! expr    = and { "||" and }
//! and     = not { "&&" not }
//! not     = "!" not | compare
//! compare = sum [ ("<" | "<=" | ">" | ">=" | "==" | "!=") sum ]
//! sum     = product { ("+" | "-") product }
//! product = unary { ("*" | "/") unary }
//! unary   = "-" unary | power
//! power   = atom [ "^" unary ]            (so -x^2 = -(x^2) and 2^-1 = 0.5)
//! atom    = number | name | name "(" expr { "," expr } ")" | "(" expr ")"
//! ```

use super::ast::{Ast, BinOp, Func, Kind, Span};
use std::fmt;

/// A syntax error: what is wrong, the offending symbol and where it is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExprError {
    /// Byte range of the offending symbol in the expression text.
    pub span: Span,
    /// The offending symbol as written (empty at the end of the text).
    pub symbol: String,
    /// What is wrong, as a sentence fragment ("unknown function 'sinh'").
    pub message: String,
}

impl ExprError {
    /// An error at `span` of `text`.
    pub fn at(text: &str, span: Span, message: impl Into<String>) -> ExprError {
        ExprError {
            symbol: text.get(span.clone()).unwrap_or("").to_string(),
            span,
            message: message.into(),
        }
    }
}

impl fmt::Display for ExprError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for ExprError {}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Name,
    Op(&'static str),
    Open,
    Close,
    Comma,
    End,
}

const OPS: [&str; 15] = [
    "||", "&&", "<=", ">=", "==", "!=", "<", ">", "!", "+", "-", "*", "/", "^", "=",
];

fn lex(text: &str) -> Result<Vec<(Tok, Span)>, ExprError> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let start = i;
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let tok = if c.is_ascii_digit()
            || (c == b'.' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            while i < bytes.len() && (bytes[i].is_ascii_digit() || bytes[i] == b'.') {
                i += 1;
            }
            if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
                let mut j = i + 1;
                if j < bytes.len() && (bytes[j] == b'+' || bytes[j] == b'-') {
                    j += 1;
                }
                if j < bytes.len() && bytes[j].is_ascii_digit() {
                    i = j;
                    while i < bytes.len() && bytes[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            let s = &text[start..i];
            match s.parse::<f64>() {
                Ok(x) => Tok::Num(x),
                Err(_) => {
                    return Err(ExprError::at(
                        text,
                        start..i,
                        format!("malformed number '{s}'"),
                    ))
                }
            }
        } else if c.is_ascii_alphabetic() || c == b'_' {
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            Tok::Name
        } else if c == b'(' {
            i += 1;
            Tok::Open
        } else if c == b')' {
            i += 1;
            Tok::Close
        } else if c == b',' {
            i += 1;
            Tok::Comma
        } else if let Some(op) = OPS.iter().find(|op| text[i..].starts_with(**op)) {
            i += op.len();
            if *op == "=" {
                return Err(ExprError::at(
                    text,
                    start..i,
                    "'=' is not an operator here; write '==' to compare",
                ));
            }
            Tok::Op(op)
        } else {
            let ch = text[i..].chars().next().expect("inside the text");
            return Err(ExprError::at(
                text,
                start..start + ch.len_utf8(),
                format!("unexpected character '{ch}'"),
            ));
        };
        out.push((tok, start..i));
    }
    out.push((Tok::End, text.len()..text.len()));
    Ok(out)
}

struct Parser<'a> {
    text: &'a str,
    toks: Vec<(Tok, Span)>,
    pos: usize,
    /// Spans of the parentheses still open, innermost last.
    open: Vec<Span>,
}

/// Parses `text` into a tree, checking function names and arities.
///
/// # Errors
/// [`ExprError`] with the span and symbol of the first problem: an unexpected or missing
/// symbol, an unbalanced parenthesis, an unknown function or a wrong number of arguments.
pub fn parse(text: &str) -> Result<Ast, ExprError> {
    let toks = lex(text)?;
    let mut p = Parser {
        text,
        toks,
        pos: 0,
        open: Vec::new(),
    };
    let ast = p.expr()?;
    match p.peek() {
        Tok::End => Ok(ast),
        Tok::Close => Err(p.error("unbalanced parenthesis: ')' without a matching '('")),
        _ => Err(p.error(format!(
            "unexpected '{}' after a complete expression",
            p.symbol()
        ))),
    }
}

impl Parser<'_> {
    fn peek(&self) -> &Tok {
        &self.toks[self.pos].0
    }

    fn span(&self) -> Span {
        self.toks[self.pos].1.clone()
    }

    fn symbol(&self) -> &str {
        &self.text[self.span()]
    }

    fn error(&self, message: impl Into<String>) -> ExprError {
        ExprError::at(self.text, self.span(), message)
    }

    fn bump(&mut self) -> (Tok, Span) {
        let t = self.toks[self.pos].clone();
        if t.0 != Tok::End {
            self.pos += 1;
        }
        t
    }

    fn eat_op(&mut self, ops: &[&'static str]) -> Option<(BinOp, Span)> {
        if let Tok::Op(op) = self.peek() {
            if ops.contains(op) {
                let op = binop(op);
                let (_, span) = self.bump();
                return Some((op, span));
            }
        }
        None
    }

    fn binary(l: Ast, op: BinOp, r: Ast) -> Ast {
        let span = l.span.start..r.span.end;
        Ast {
            kind: Kind::Bin(op, Box::new(l), Box::new(r)),
            span,
        }
    }

    fn left_assoc(
        &mut self,
        ops: &[&'static str],
        next: fn(&mut Self) -> Result<Ast, ExprError>,
    ) -> Result<Ast, ExprError> {
        let mut l = next(self)?;
        while let Some((op, _)) = self.eat_op(ops) {
            let r = next(self)?;
            l = Self::binary(l, op, r);
        }
        Ok(l)
    }

    fn expr(&mut self) -> Result<Ast, ExprError> {
        self.left_assoc(&["||"], Self::and)
    }

    fn and(&mut self) -> Result<Ast, ExprError> {
        self.left_assoc(&["&&"], Self::not)
    }

    fn not(&mut self) -> Result<Ast, ExprError> {
        if let Tok::Op("!") = self.peek() {
            let (_, span) = self.bump();
            let a = self.not()?;
            let span = span.start..a.span.end;
            return Ok(Ast {
                kind: Kind::Not(Box::new(a)),
                span,
            });
        }
        self.compare()
    }

    fn compare(&mut self) -> Result<Ast, ExprError> {
        let l = self.sum()?;
        if let Some((op, _)) = self.eat_op(&["<", "<=", ">", ">=", "==", "!="]) {
            let r = self.sum()?;
            if let Some((_, span)) = self.eat_op(&["<", "<=", ">", ">=", "==", "!="]) {
                return Err(ExprError::at(
                    self.text,
                    span,
                    "comparisons do not chain; write (a < b) && (b < c)",
                ));
            }
            return Ok(Self::binary(l, op, r));
        }
        Ok(l)
    }

    fn sum(&mut self) -> Result<Ast, ExprError> {
        self.left_assoc(&["+", "-"], Self::product)
    }

    fn product(&mut self) -> Result<Ast, ExprError> {
        self.left_assoc(&["*", "/"], Self::unary)
    }

    fn unary(&mut self) -> Result<Ast, ExprError> {
        if let Tok::Op("-") = self.peek() {
            let (_, span) = self.bump();
            let a = self.unary()?;
            let span = span.start..a.span.end;
            return Ok(Ast {
                kind: Kind::Neg(Box::new(a)),
                span,
            });
        }
        self.power()
    }

    fn power(&mut self) -> Result<Ast, ExprError> {
        let base = self.atom()?;
        if self.eat_op(&["^"]).is_some() {
            let exp = self.unary()?;
            return Ok(Self::binary(base, BinOp::Pow, exp));
        }
        Ok(base)
    }

    fn atom(&mut self) -> Result<Ast, ExprError> {
        let span = self.span();
        match self.peek().clone() {
            Tok::Num(x) => {
                self.bump();
                Ok(Ast {
                    kind: Kind::Num(x),
                    span,
                })
            }
            Tok::Name => {
                self.bump();
                let name = &self.text[span.clone()];
                if *self.peek() != Tok::Open {
                    return Ok(Ast {
                        kind: Kind::Var(name.to_string()),
                        span,
                    });
                }
                let Some(func) = Func::from_name(name) else {
                    let known: Vec<&str> = Func::ALL.iter().map(|f| f.name()).collect();
                    return Err(ExprError::at(
                        self.text,
                        span,
                        format!(
                            "unknown function '{name}'; known functions: {}",
                            known.join(", ")
                        ),
                    ));
                };
                let (_, open) = self.bump();
                self.open.push(open);
                let mut args = vec![self.expr()?];
                while *self.peek() == Tok::Comma {
                    self.bump();
                    args.push(self.expr()?);
                }
                let end = self.close()?;
                if args.len() != func.arity() {
                    let n = func.arity();
                    return Err(ExprError::at(
                        self.text,
                        span,
                        format!(
                            "{name} takes {n} argument{}, found {}",
                            if n == 1 { "" } else { "s" },
                            args.len()
                        ),
                    ));
                }
                Ok(Ast {
                    kind: Kind::Call(func, args),
                    span: span.start..end,
                })
            }
            Tok::Open => {
                self.bump();
                self.open.push(span.clone());
                let inner = self.expr()?;
                let end = self.close()?;
                Ok(Ast {
                    kind: inner.kind,
                    span: span.start..end,
                })
            }
            Tok::End => {
                Err(self.error("the expression ends where a number, name or '(' is expected"))
            }
            Tok::Close if self.open.is_empty() => {
                Err(self.error("unbalanced parenthesis: ')' without a matching '('"))
            }
            _ => Err(self.error(format!(
                "unexpected '{}' where a number, name or '(' is expected",
                self.symbol()
            ))),
        }
    }

    /// Consumes the `)` closing the innermost open parenthesis; returns the end of its span.
    fn close(&mut self) -> Result<usize, ExprError> {
        let open = self.open.pop().expect("close follows an open");
        match self.peek() {
            Tok::Close => Ok(self.bump().1.end),
            Tok::End => Err(ExprError::at(
                self.text,
                open,
                "unbalanced parenthesis: this '(' is never closed",
            )),
            _ => Err(self.error(format!("expected ',' or ')', found '{}'", self.symbol()))),
        }
    }
}

fn binop(op: &str) -> BinOp {
    match op {
        "||" => BinOp::Or,
        "&&" => BinOp::And,
        "<" => BinOp::Lt,
        "<=" => BinOp::Le,
        ">" => BinOp::Gt,
        ">=" => BinOp::Ge,
        "==" => BinOp::Eq,
        "!=" => BinOp::Ne,
        "+" => BinOp::Add,
        "-" => BinOp::Sub,
        "*" => BinOp::Mul,
        "/" => BinOp::Div,
        _ => BinOp::Pow,
    }
}
