//! BT.CPP's scripting language: `a := 1; b = a + 2 * 3; ok := (b > 5) && name == 'bob'`.
//!
//! Statements are separated by `;`. Operators, lowest precedence first: assignment
//! (`:=` creates, `=` `+=` `-=` `*=` `/=` need an existing entry), ternary `?:`, logic
//! `&&` `||`, comparison (chains: `a < b < c`), bitwise `|` `^`, `&`, string concatenation `..`,
//! `+` `-`, `*` `/`, unary `-` `!` `~`. Literals: integers (also hex), reals, `'strings'`,
//! `true`/`false`. Names resolve first to registered enums, then to blackboard entries.

use crate::{Blackboard, ScriptEnums, Value};

#[derive(Clone, Debug, PartialEq)]
enum Token {
    Int(i64),
    Real(f64),
    Str(String),
    Name(String),
    Op(&'static str),
}

const OPERATORS: [&str; 29] = [
    ":=", "+=", "-=", "*=", "/=", "==", "!=", "<=", ">=", "&&", "||", "..", "=", "<", ">", "+", "-", "*", "/", "!",
    "~", "&", "|", "^", "?", ":", "(", ")", ";",
];

fn lex(source: &str) -> Result<Vec<(Token, usize)>, String> {
    let bytes = source.as_bytes();
    let mut tokens = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        if c.is_ascii_digit() {
            if c == b'0' && matches!(bytes.get(i + 1), Some(b'x' | b'X')) {
                i += 2;
                while i < bytes.len() && bytes[i].is_ascii_hexdigit() {
                    i += 1;
                }
                let value = i64::from_str_radix(&source[start + 2..i], 16)
                    .map_err(|_| format!("column {}: bad hex literal", start + 1))?;
                tokens.push((Token::Int(value), start));
                continue;
            }
            while i < bytes.len() && bytes[i].is_ascii_digit() {
                i += 1;
            }
            let mut real = false;
            // `1..2` is concatenation, not a real: a '.' only continues a number before a digit.
            if i + 1 < bytes.len() && bytes[i] == b'.' && bytes[i + 1].is_ascii_digit() {
                real = true;
                i += 1;
                while i < bytes.len() && bytes[i].is_ascii_digit() {
                    i += 1;
                }
            }
            if i < bytes.len() && matches!(bytes[i], b'e' | b'E') {
                let mut j = i + 1;
                if j < bytes.len() && matches!(bytes[j], b'+' | b'-') {
                    j += 1;
                }
                if j < bytes.len() && bytes[j].is_ascii_digit() {
                    real = true;
                    i = j;
                    while i < bytes.len() && bytes[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            let text = &source[start..i];
            let token = if real {
                Token::Real(text.parse().map_err(|_| format!("column {}: bad number", start + 1))?)
            } else {
                match text.parse::<i64>() {
                    Ok(v) => Token::Int(v),
                    Err(_) => Token::Real(text.parse().map_err(|_| format!("column {}: bad number", start + 1))?),
                }
            };
            tokens.push((token, start));
            continue;
        }
        if c.is_ascii_alphabetic() || c == b'_' || c == b'@' {
            i += 1;
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            tokens.push((Token::Name(source[start..i].to_string()), start));
            continue;
        }
        if c == b'\'' || c == b'"' {
            i += 1;
            while i < bytes.len() && bytes[i] != c {
                i += 1;
            }
            if i >= bytes.len() {
                return Err(format!("column {}: unterminated string", start + 1));
            }
            tokens.push((Token::Str(source[start + 1..i].to_string()), start));
            i += 1;
            continue;
        }
        match OPERATORS.iter().find(|op| source[i..].starts_with(**op)) {
            Some(op) => {
                tokens.push((Token::Op(op), start));
                i += op.len();
            }
            None => {
                let ch = source[i..].chars().next().unwrap_or('?');
                return Err(format!("column {}: unexpected character `{ch}`", start + 1));
            }
        }
    }
    Ok(tokens)
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum BinaryOp {
    Add,
    Sub,
    Mul,
    Div,
    Concat,
    BitAnd,
    BitOr,
    BitXor,
    And,
    Or,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum CompareOp {
    Eq,
    Ne,
    Lt,
    Gt,
    Le,
    Ge,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum AssignOp {
    Create,
    Set,
    Add,
    Sub,
    Mul,
    Div,
}

#[derive(Clone, Debug, PartialEq)]
enum Expr {
    Literal(Value),
    Name(String),
    Negate(Box<Expr>),
    Not(Box<Expr>),
    Complement(Box<Expr>),
    Binary(BinaryOp, Box<Expr>, Box<Expr>),
    Compare(Box<Expr>, Vec<(CompareOp, Expr)>),
    Ternary(Box<Expr>, Box<Expr>, Box<Expr>),
    Assign(AssignOp, String, Box<Expr>),
}

/// A parsed script, ready to run many times.
///
/// ```
/// use ferrobot_bt::{Blackboard, Script, ScriptEnums};
/// let script = Script::parse("a := 6; b := a * 7; ok := b == 42 ? 'yes' : 'no'")?;
/// let bb = Blackboard::new();
/// script.run(&bb, &ScriptEnums::new())?;
/// assert_eq!(bb.get_as::<String>("ok").as_deref(), Some("yes"));
/// # Ok::<(), String>(())
/// ```
#[derive(Clone, Debug)]
pub struct Script {
    source: String,
    statements: Vec<Expr>,
}

struct Parser {
    tokens: Vec<(Token, usize)>,
    pos: usize,
    len: usize,
}

impl Parser {
    fn peek_op(&self) -> Option<&'static str> {
        match self.tokens.get(self.pos) {
            Some((Token::Op(op), _)) => Some(op),
            _ => None,
        }
    }

    fn column(&self) -> usize {
        self.tokens.get(self.pos).map_or(self.len, |t| t.1) + 1
    }

    fn eat(&mut self, op: &str) -> bool {
        if self.peek_op() == Some(op) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    fn expect(&mut self, op: &str) -> Result<(), String> {
        if self.eat(op) { Ok(()) } else { Err(format!("column {}: expected `{op}`", self.column())) }
    }

    fn assignment(&mut self) -> Result<Expr, String> {
        if let (Some((Token::Name(name), _)), Some((Token::Op(op), _))) =
            (self.tokens.get(self.pos), self.tokens.get(self.pos + 1))
        {
            let kind = match *op {
                ":=" => Some(AssignOp::Create),
                "=" => Some(AssignOp::Set),
                "+=" => Some(AssignOp::Add),
                "-=" => Some(AssignOp::Sub),
                "*=" => Some(AssignOp::Mul),
                "/=" => Some(AssignOp::Div),
                _ => None,
            };
            if let Some(kind) = kind {
                let name = name.clone();
                self.pos += 2;
                let value = self.assignment()?;
                return Ok(Expr::Assign(kind, name, Box::new(value)));
            }
        }
        self.ternary()
    }

    fn ternary(&mut self) -> Result<Expr, String> {
        let condition = self.logical()?;
        if self.eat("?") {
            let then = self.assignment()?;
            self.expect(":")?;
            let otherwise = self.assignment()?;
            return Ok(Expr::Ternary(Box::new(condition), Box::new(then), Box::new(otherwise)));
        }
        Ok(condition)
    }

    fn logical(&mut self) -> Result<Expr, String> {
        let mut lhs = self.comparison()?;
        loop {
            let op = match self.peek_op() {
                Some("&&") => BinaryOp::And,
                Some("||") => BinaryOp::Or,
                _ => return Ok(lhs),
            };
            self.pos += 1;
            let rhs = self.comparison()?;
            lhs = Expr::Binary(op, Box::new(lhs), Box::new(rhs));
        }
    }

    fn comparison(&mut self) -> Result<Expr, String> {
        let first = self.bit_or()?;
        let mut rest = Vec::new();
        loop {
            let op = match self.peek_op() {
                Some("==") => CompareOp::Eq,
                Some("!=") => CompareOp::Ne,
                Some("<") => CompareOp::Lt,
                Some(">") => CompareOp::Gt,
                Some("<=") => CompareOp::Le,
                Some(">=") => CompareOp::Ge,
                _ => break,
            };
            self.pos += 1;
            rest.push((op, self.bit_or()?));
        }
        Ok(if rest.is_empty() { first } else { Expr::Compare(Box::new(first), rest) })
    }

    fn binary_level(
        &mut self,
        ops: &[(&str, BinaryOp)],
        next: fn(&mut Parser) -> Result<Expr, String>,
    ) -> Result<Expr, String> {
        let mut lhs = next(self)?;
        'outer: loop {
            for (text, op) in ops {
                if self.peek_op() == Some(*text) {
                    self.pos += 1;
                    let rhs = next(self)?;
                    lhs = Expr::Binary(*op, Box::new(lhs), Box::new(rhs));
                    continue 'outer;
                }
            }
            return Ok(lhs);
        }
    }

    fn bit_or(&mut self) -> Result<Expr, String> {
        self.binary_level(&[("|", BinaryOp::BitOr), ("^", BinaryOp::BitXor)], Parser::bit_and)
    }

    fn bit_and(&mut self) -> Result<Expr, String> {
        self.binary_level(&[("&", BinaryOp::BitAnd)], Parser::concat)
    }

    fn concat(&mut self) -> Result<Expr, String> {
        self.binary_level(&[("..", BinaryOp::Concat)], Parser::sum)
    }

    fn sum(&mut self) -> Result<Expr, String> {
        self.binary_level(&[("+", BinaryOp::Add), ("-", BinaryOp::Sub)], Parser::product)
    }

    fn product(&mut self) -> Result<Expr, String> {
        self.binary_level(&[("*", BinaryOp::Mul), ("/", BinaryOp::Div)], Parser::unary)
    }

    fn unary(&mut self) -> Result<Expr, String> {
        if self.eat("-") {
            return Ok(Expr::Negate(Box::new(self.unary()?)));
        }
        if self.eat("!") {
            return Ok(Expr::Not(Box::new(self.unary()?)));
        }
        if self.eat("~") {
            return Ok(Expr::Complement(Box::new(self.unary()?)));
        }
        self.primary()
    }

    fn primary(&mut self) -> Result<Expr, String> {
        let column = self.column();
        let Some((token, _)) = self.tokens.get(self.pos).cloned() else {
            return Err(format!("column {column}: expression expected, found end of script"));
        };
        self.pos += 1;
        match token {
            Token::Int(i) => Ok(Expr::Literal(Value::Int(i))),
            Token::Real(r) => Ok(Expr::Literal(Value::Double(r))),
            Token::Str(s) => Ok(Expr::Literal(Value::Str(s))),
            Token::Name(n) if n == "true" => Ok(Expr::Literal(Value::Bool(true))),
            Token::Name(n) if n == "false" => Ok(Expr::Literal(Value::Bool(false))),
            Token::Name(n) => Ok(Expr::Name(n)),
            Token::Op("(") => {
                let inner = self.assignment()?;
                self.expect(")")?;
                Ok(inner)
            }
            Token::Op(op) => Err(format!("column {column}: unexpected `{op}`")),
        }
    }
}

impl Script {
    /// Parses a script; the error names the column.
    pub fn parse(source: &str) -> Result<Script, String> {
        let mut parser = Parser { tokens: lex(source)?, pos: 0, len: source.len() };
        let mut statements = Vec::new();
        while parser.pos < parser.tokens.len() {
            if parser.eat(";") {
                continue;
            }
            statements.push(parser.assignment()?);
            if parser.pos < parser.tokens.len() && !parser.eat(";") {
                return Err(format!("column {}: expected `;` or end of script", parser.column()));
            }
        }
        Ok(Script { source: source.to_string(), statements })
    }

    /// The text this script was parsed from.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// `true` when the script has no statement.
    pub fn is_empty(&self) -> bool {
        self.statements.is_empty()
    }

    /// Runs every statement; returns the value of the last one (`Empty` for an empty script).
    pub fn run(&self, blackboard: &Blackboard, enums: &ScriptEnums) -> Result<Value, String> {
        let env = Env { blackboard, enums };
        let mut last = Value::Empty;
        for statement in &self.statements {
            last = env.eval(statement)?;
        }
        Ok(last)
    }

    /// Runs the script and casts the result to bool (what `_skipIf`, `ScriptCondition` do).
    pub fn run_bool(&self, blackboard: &Blackboard, enums: &ScriptEnums) -> Result<bool, String> {
        self.run(blackboard, enums)?.truthy()
    }
}

struct Env<'a> {
    blackboard: &'a Blackboard,
    enums: &'a ScriptEnums,
}

fn number_or_err(value: &Value, what: &str) -> Result<f64, String> {
    match value {
        Value::Str(s) => s.trim().parse::<f64>().map_err(|_| format!("`{s}` is not a number in `{what}`")),
        other => other.as_f64().ok_or_else(|| format!("{other:?} is not a number in `{what}`")),
    }
}

fn int_of(value: &Value, what: &str) -> Result<i64, String> {
    match value {
        Value::Int(i) => Ok(*i),
        other => {
            let f = number_or_err(other, what)?;
            if f.fract() == 0.0 { Ok(f as i64) } else { Err(format!("{f} is not an integer in `{what}`")) }
        }
    }
}

/// Numbers stay integers through `+ - *` when both sides are integers (no overflow).
fn arithmetic(op: BinaryOp, a: &Value, b: &Value) -> Result<Value, String> {
    let symbol = match op {
        BinaryOp::Add => "+",
        BinaryOp::Sub => "-",
        BinaryOp::Mul => "*",
        _ => "/",
    };
    if let (Value::Int(x), Value::Int(y)) = (a, b) {
        let exact = match op {
            BinaryOp::Add => x.checked_add(*y),
            BinaryOp::Sub => x.checked_sub(*y),
            BinaryOp::Mul => x.checked_mul(*y),
            _ => None,
        };
        if let Some(v) = exact {
            return Ok(Value::Int(v));
        }
    }
    if let (Value::Str(x), Value::Str(y), BinaryOp::Add) = (a, b, op) {
        // BT.CPP concatenates strings with `+` as well as `..`.
        return Ok(Value::Str(format!("{x}{y}")));
    }
    let x = number_or_err(a, symbol)?;
    let y = number_or_err(b, symbol)?;
    Ok(Value::Double(match op {
        BinaryOp::Add => x + y,
        BinaryOp::Sub => x - y,
        BinaryOp::Mul => x * y,
        _ => {
            if y == 0.0 {
                return Err("division by zero".into());
            }
            x / y
        }
    }))
}

/// Equality/ordering the way BT.CPP compares script operands: numbers numerically, strings
/// as strings, a string against a number by converting the string (or an enum name).
fn compare(op: CompareOp, a: &Value, b: &Value, enums: &ScriptEnums) -> Result<bool, String> {
    use std::cmp::Ordering;
    let as_number = |v: &Value| -> Option<f64> {
        match v {
            Value::Str(s) => s.trim().parse::<f64>().ok().or_else(|| enums.get(s.trim()).map(|&e| e as f64)),
            other => other.as_f64(),
        }
    };
    let ordering = match (a, b) {
        (Value::Str(x), Value::Str(y)) => Some(x.cmp(y)),
        (Value::Empty, _) | (_, Value::Empty) => return Err("comparison with an empty value".into()),
        _ => match (as_number(a), as_number(b)) {
            (Some(x), Some(y)) => x.partial_cmp(&y),
            _ => {
                return Err(format!("cannot compare {a:?} with {b:?}"));
            }
        },
    };
    Ok(match (op, ordering) {
        (CompareOp::Eq, o) => o == Some(Ordering::Equal),
        (CompareOp::Ne, o) => o != Some(Ordering::Equal),
        (_, None) => false,
        (CompareOp::Lt, Some(o)) => o == Ordering::Less,
        (CompareOp::Gt, Some(o)) => o == Ordering::Greater,
        (CompareOp::Le, Some(o)) => o != Ordering::Greater,
        (CompareOp::Ge, Some(o)) => o != Ordering::Less,
    })
}

impl Env<'_> {
    fn lookup(&self, name: &str) -> Result<Value, String> {
        if let Some(v) = self.enums.get(name) {
            return Ok(Value::Int(*v));
        }
        match self.blackboard.get(name) {
            Some(Value::Empty) => Err(format!("variable `{name}` has no value yet")),
            Some(v) => Ok(v),
            None => Err(format!("variable not found: `{name}`")),
        }
    }

    fn eval(&self, expr: &Expr) -> Result<Value, String> {
        match expr {
            Expr::Literal(v) => Ok(v.clone()),
            Expr::Name(n) => self.lookup(n),
            Expr::Negate(e) => match self.eval(e)? {
                Value::Int(i) => Ok(Value::Int(-i)),
                other => Ok(Value::Double(-number_or_err(&other, "-")?)),
            },
            Expr::Not(e) => Ok(Value::Bool(!self.eval(e)?.truthy()?)),
            Expr::Complement(e) => Ok(Value::Int(!int_of(&self.eval(e)?, "~")?)),
            Expr::Binary(op, a, b) => {
                let lhs = self.eval(a)?;
                match op {
                    BinaryOp::And => {
                        if !lhs.truthy()? {
                            return Ok(Value::Bool(false));
                        }
                        Ok(Value::Bool(self.eval(b)?.truthy()?))
                    }
                    BinaryOp::Or => {
                        if lhs.truthy()? {
                            return Ok(Value::Bool(true));
                        }
                        Ok(Value::Bool(self.eval(b)?.truthy()?))
                    }
                    BinaryOp::Concat => Ok(Value::Str(format!("{}{}", lhs.to_text(), self.eval(b)?.to_text()))),
                    BinaryOp::BitAnd | BinaryOp::BitOr | BinaryOp::BitXor => {
                        let x = int_of(&lhs, "bitwise")?;
                        let y = int_of(&self.eval(b)?, "bitwise")?;
                        Ok(Value::Int(match op {
                            BinaryOp::BitAnd => x & y,
                            BinaryOp::BitOr => x | y,
                            _ => x ^ y,
                        }))
                    }
                    _ => arithmetic(*op, &lhs, &self.eval(b)?),
                }
            }
            Expr::Compare(first, rest) => {
                let mut lhs = self.eval(first)?;
                for (op, e) in rest {
                    let rhs = self.eval(e)?;
                    if !compare(*op, &lhs, &rhs, self.enums)? {
                        return Ok(Value::Bool(false));
                    }
                    lhs = rhs;
                }
                Ok(Value::Bool(true))
            }
            Expr::Ternary(c, t, f) => {
                if self.eval(c)?.truthy()? {
                    self.eval(t)
                } else {
                    self.eval(f)
                }
            }
            Expr::Assign(op, name, e) => {
                let rhs = self.eval(e)?;
                if self.enums.contains_key(name) {
                    return Err(format!("`{name}` is an enum and cannot be assigned"));
                }
                let exists = self.blackboard.contains(name);
                let value = match op {
                    AssignOp::Create => rhs,
                    AssignOp::Set if !exists => {
                        return Err(format!("entry `{name}` doesn't exist: use `:=` to create it, `=` only assigns"));
                    }
                    AssignOp::Set => rhs,
                    compound => {
                        let current = self.lookup(name)?;
                        let bin = match compound {
                            AssignOp::Add => BinaryOp::Add,
                            AssignOp::Sub => BinaryOp::Sub,
                            AssignOp::Mul => BinaryOp::Mul,
                            _ => BinaryOp::Div,
                        };
                        arithmetic(bin, &current, &rhs)?
                    }
                };
                self.blackboard.set_with_enums(name, value.clone(), self.enums).map_err(|e| e.to_string())?;
                Ok(value)
            }
        }
    }
}
