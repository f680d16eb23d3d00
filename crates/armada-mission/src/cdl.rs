//! Import of MissionLab CDL missions (the Configuration Description Language that MissionLab's
//! CfgEdit writes).
//!
//! The subset armada reads is what CfgEdit writes for FSA missions:
//!
//! ```text
//! bindArch AuRA.naval;
//! instBP<x,y> |label| $NAME from movement( base_vel = {2.5},
//!     bound_to = base:DRIVE_W_SPIN( v<x,y> = FSA1:FSA( entries ), max_vel = {5.0}, ... ));
//! instBP<x,y> $ROBOT from vehicle( bound_to = NAME:DEFAULT_ROBOT( NAME:[ $NAME ] )<x,y>|label| );
//! [ [ $ROBOT, ... ]<x,y>|Group of Robots| ]<x,y>
//! ```
//!
//! or a bare FSA `[ FSA1:FSA( entries )<x,y>|label| ]<x,y>` (a sub-FSA, such as the one that
//! runs a won CNP task). FSA entries are `society[$S]<x,y>|Label| = [ %p = {v}, ..., Behavior ]<x,y>`
//! and `rules[$S]<x,y>|Label| = if [ %p = {v}, ..., Trigger ]<x,y>|Label| goto $T`.
//!
//! Editor positions and labels of robots, FSAs, states and transitions are kept as [`Editor`]
//! metadata (those of the movement and drive binding points are not: armada draws no binding
//! points). A state takes its label as its
//! id where the label is unique in its FSA, and its CDL name (`AN_2959`) otherwise; the CDL
//! name is kept as the editor's `source`. Anything outside the subset is an error that names the
//! construct and its line; nothing is dropped silently. (CfgEdit also writes a position after
//! each behaviour's bracket, `[ Stop ]<100,100>`: it places nothing on the canvas and is not
//! kept.)

use crate::catalogue::{Catalogue, ParamType, PrimitiveKind, catalogue};
use crate::error::ParseError;
use crate::error::excerpt;
use crate::fsa::{Editor, Fsa, Mission, Params, RobotMission, State, Transition};
use crate::value::Value;
use std::collections::{BTreeMap, BTreeSet};

#[derive(Debug, Clone, PartialEq)]
enum TokKind {
    /// A word: `instBP`, `AuRA.naval`, `sample-type-I-bidderRobot1`, `Start`.
    Word(String),
    /// `$AN_2945`.
    Ref(String),
    /// `%param`.
    Param(String),
    /// A number (editor positions).
    Number(i64),
    /// `|label text|`.
    Label(String),
    /// `{value}`, raw inside.
    Braced(String),
    /// One of `( ) [ ] < > , = ; :`.
    Punct(char),
}

/// Where something starts in the file: line and column, both from 1, the column in characters.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pos {
    line: usize,
    col: usize,
}

impl Pos {
    /// An error placed at this line and column.
    fn error(self, message: impl Into<String>) -> ParseError {
        ParseError::new(self.line, self.col, message)
    }
}

#[derive(Debug, Clone)]
struct Tok {
    kind: TokKind,
    at: Pos,
}

/// A word or `$name` as written (without its `$`), with where it starts.
#[derive(Debug, Clone)]
struct Name {
    text: String,
    at: Pos,
}

/// `%name = {value}`: a parameter of a state or rule, its value still the raw text in braces.
struct RawParam {
    name: String,
    value: String,
    at: Pos,
}

/// `name<x,y> = value`: an argument of a blueprint or binding.
struct Arg {
    name: String,
    value: ArgValue,
    at: Pos,
}

fn describe(k: &TokKind) -> String {
    match k {
        TokKind::Word(w) => format!("`{w}`"),
        TokKind::Ref(r) => format!("`${r}`"),
        TokKind::Param(p) => format!("`%{p}`"),
        TokKind::Number(n) => format!("`{n}`"),
        TokKind::Label(l) => format!("the label `|{l}|`"),
        TokKind::Braced(b) => format!("the value `{{{b}}}`"),
        TokKind::Punct(c) => format!("`{c}`"),
    }
}

fn is_word(c: char) -> bool {
    c.is_alphanumeric() || matches!(c, '_' | '-' | '.')
}

/// The lexer's place in the file's characters.
struct Lexer {
    chars: Vec<char>,
    i: usize,
    at: Pos,
}

fn lex(text: &str) -> Result<Vec<Tok>, ParseError> {
    let mut lx = Lexer { chars: text.chars().collect(), i: 0, at: Pos { line: 1, col: 1 } };
    let mut toks = Vec::new();
    while let Some(c) = lx.peek() {
        let start = lx.at;
        if c.is_whitespace() {
            lx.bump();
        } else if c == '/' && lx.peek_second() == Some('*') {
            lx.comment(start)?;
        } else {
            let kind = lx.token(c, start)?;
            toks.push(Tok { kind, at: start });
        }
    }
    Ok(toks)
}

impl Lexer {
    fn peek(&self) -> Option<char> {
        self.chars.get(self.i).copied()
    }

    fn peek_second(&self) -> Option<char> {
        self.chars.get(self.i + 1).copied()
    }

    /// Steps past the current character, counting lines and columns.
    fn bump(&mut self) {
        if self.chars.get(self.i) == Some(&'\n') {
            self.at.line += 1;
            self.at.col = 1;
        } else {
            self.at.col += 1;
        }
        self.i += 1;
    }

    /// The word characters from here on.
    fn word_chars(&mut self, s: &mut String) {
        while let Some(ch) = self.peek().filter(|ch| is_word(*ch)) {
            s.push(ch);
            self.bump();
        }
    }

    /// `/* ... */`, which began at `start`.
    fn comment(&mut self, start: Pos) -> Result<(), ParseError> {
        self.bump();
        self.bump();
        loop {
            match self.peek() {
                None => return Err(start.error("expected `*/` to close this comment, found end of file")),
                Some('*') if self.peek_second() == Some('/') => {
                    self.bump();
                    self.bump();
                    return Ok(());
                }
                Some(_) => self.bump(),
            }
        }
    }

    /// The token that starts with `c`, here at `start`.
    fn token(&mut self, c: char, start: Pos) -> Result<TokKind, ParseError> {
        Ok(match c {
            '(' | ')' | '[' | ']' | '<' | '>' | ',' | '=' | ';' | ':' => {
                self.bump();
                TokKind::Punct(c)
            }
            '|' => TokKind::Label(self.label(start)?),
            '{' => TokKind::Braced(self.braced(start)?),
            '$' | '%' => {
                self.bump();
                let mut s = String::new();
                self.word_chars(&mut s);
                if s.is_empty() {
                    return Err(start.error(format!("expected a name after `{c}`, found none")));
                }
                if c == '$' { TokKind::Ref(s) } else { TokKind::Param(s) }
            }
            _ if c.is_ascii_digit()
                || (c == '-' && self.peek_second().is_some_and(|d| d.is_ascii_digit())) =>
            {
                let mut s = String::new();
                s.push(c);
                self.bump();
                self.word_chars(&mut s);
                match s.parse::<i64>() {
                    Ok(n) => TokKind::Number(n),
                    Err(_) => TokKind::Word(s),
                }
            }
            _ if is_word(c) => {
                let mut s = String::new();
                self.word_chars(&mut s);
                TokKind::Word(s)
            }
            other => {
                return Err(start.error(format!(
                    "expected CDL (a name, `$ref`, `%param`, `{{value}}` or punctuation), found `{other}`"
                )));
            }
        })
    }

    /// `|label text|`, on one line; gives the text.
    fn label(&mut self, start: Pos) -> Result<String, ParseError> {
        self.bump();
        let mut s = String::new();
        loop {
            match self.peek() {
                None | Some('\n') => {
                    return Err(start.error("expected `|` to close this label on its line, found none"));
                }
                Some('|') => {
                    self.bump();
                    return Ok(s);
                }
                Some(ch) => {
                    s.push(ch);
                    self.bump();
                }
            }
        }
    }

    /// `{value}`, where a `}` inside double quotes does not close it; gives the raw inside.
    fn braced(&mut self, start: Pos) -> Result<String, ParseError> {
        self.bump();
        let mut s = String::new();
        let mut in_quote = false;
        loop {
            match self.peek() {
                None => return Err(start.error("expected `}` to close this value, found end of file")),
                Some('}') if !in_quote => {
                    self.bump();
                    return Ok(s);
                }
                Some(ch) => {
                    if ch == '"' {
                        in_quote = !in_quote;
                    }
                    s.push(ch);
                    self.bump();
                }
            }
        }
    }
}

struct Parser {
    toks: Vec<Tok>,
    pos: usize,
    /// Where "found end of file" points: just past the last token.
    end: Pos,
    /// How many bindings the one being read is inside.
    depth: usize,
}

/// The deepest bindings may nest (`NAME:TYPE(arg = NAME:TYPE(...))`). CfgEdit's missions nest
/// a few deep; the bound keeps a hostile file from exhausting the stack of the recursive
/// reader (and of everything that walks what it read).
pub const MAX_NESTING: usize = 64;

/// An `instBP` of the file.
enum Blueprint {
    /// `from movement(...)`: a drive bound to an FSA.
    Movement { fsa: Fsa, actuator: Params, line: usize },
    /// `from vehicle(...)`: a robot and the blueprints it runs.
    Vehicle(Vehicle),
}

/// `instBP ... $NAME from vehicle( bound_to = ROBOT:DEFAULT_ROBOT( ROBOT:[ $PART, ... ] ) )`.
struct Vehicle {
    robot: String,
    /// The `$blueprints` it runs, as written.
    parts: Vec<Name>,
    editor: Editor,
}

/// An argument of a binding: `name<x,y> = value`, where the value may be empty.
enum ArgValue {
    Empty,
    Braced(String),
    Binding(Binding),
}

/// `NAME:TYPE( ... )<x,y>|label|`.
struct Binding {
    name: String,
    kind: String,
    body: BindingBody,
    editor: Editor,
    at: Pos,
}

enum BindingBody {
    Fsa(RawFsa),
    Args(Vec<Arg>),
    Robot(Vec<Name>),
}

struct RawState {
    name: String,
    behavior: String,
    params: Vec<RawParam>,
    editor: Editor,
}

struct RawRule {
    from: String,
    to: String,
    trigger: String,
    params: Vec<RawParam>,
    editor: Editor,
}

struct RawFsa {
    name: String,
    states: Vec<RawState>,
    rules: Vec<RawRule>,
}

impl Parser {
    fn peek(&self) -> Option<&TokKind> {
        self.toks.get(self.pos).map(|t| &t.kind)
    }

    fn here(&self) -> Pos {
        self.toks.get(self.pos).map_or(self.end, |t| t.at)
    }

    fn err(&self, expected: &str) -> ParseError {
        let found = self.peek().map_or("end of file".to_string(), describe);
        self.here().error(format!("expected {expected}, found {found}"))
    }

    fn next(&mut self) -> Option<Tok> {
        let t = self.toks.get(self.pos).cloned();
        self.pos += 1;
        t
    }

    fn punct(&mut self, c: char) -> Result<(), ParseError> {
        if self.peek() == Some(&TokKind::Punct(c)) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.err(&format!("`{c}`")))
        }
    }

    fn is_punct(&self, c: char) -> bool {
        self.peek() == Some(&TokKind::Punct(c))
    }

    /// One or more of what `item` reads, separated by commas.
    fn comma_list<T>(
        &mut self,
        mut item: impl FnMut(&mut Self) -> Result<T, ParseError>,
    ) -> Result<Vec<T>, ParseError> {
        let mut out = Vec::new();
        loop {
            out.push(item(self)?);
            if self.is_punct(',') {
                self.pos += 1;
            } else {
                return Ok(out);
            }
        }
    }

    /// The name of the next token, if `name_of` gives one for its kind.
    fn name(&mut self, expected: &str, name_of: fn(&TokKind) -> Option<&String>) -> Result<Name, ParseError> {
        let at = self.here();
        match self.peek().and_then(name_of) {
            Some(text) => {
                let text = text.clone();
                self.pos += 1;
                Ok(Name { text, at })
            }
            None => Err(self.err(expected)),
        }
    }

    fn word(&mut self, expected: &str) -> Result<Name, ParseError> {
        self.name(expected, |k| match k {
            TokKind::Word(w) => Some(w),
            _ => None,
        })
    }

    fn keyword(&mut self, kw: &str) -> Result<(), ParseError> {
        match self.peek() {
            Some(TokKind::Word(w)) if w == kw => {
                self.pos += 1;
                Ok(())
            }
            _ => Err(self.err(&format!("`{kw}`"))),
        }
    }

    /// A `$name`, given without its `$`.
    fn reference(&mut self, expected: &str) -> Result<Name, ParseError> {
        self.name(expected, |k| match k {
            TokKind::Ref(r) => Some(r),
            _ => None,
        })
    }

    /// A state name: `$AN_2959` or a word such as `Start`.
    fn state_name(&mut self) -> Result<String, ParseError> {
        match self.peek() {
            Some(TokKind::Ref(r)) => {
                let r = r.clone();
                self.pos += 1;
                Ok(format!("${r}"))
            }
            Some(TokKind::Word(w)) => {
                let w = w.clone();
                self.pos += 1;
                Ok(w)
            }
            _ => Err(self.err("a state name (`$AN_...` or `Start`)")),
        }
    }

    /// An optional editor position `<x,y>`.
    fn pos_opt(&mut self) -> Result<Option<[i64; 2]>, ParseError> {
        if !self.is_punct('<') {
            return Ok(None);
        }
        self.pos += 1;
        let x = self.number()?;
        self.punct(',')?;
        let y = self.number()?;
        self.punct('>')?;
        Ok(Some([x, y]))
    }

    fn number(&mut self) -> Result<i64, ParseError> {
        match self.peek() {
            Some(TokKind::Number(n)) => {
                let n = *n;
                self.pos += 1;
                Ok(n)
            }
            _ => Err(self.err("a whole number (an editor position)")),
        }
    }

    fn label_opt(&mut self) -> Option<String> {
        if let Some(TokKind::Label(l)) = self.peek() {
            let l = l.clone();
            self.pos += 1;
            Some(l)
        } else {
            None
        }
    }

    fn editor(&mut self) -> Result<Editor, ParseError> {
        let pos = self.pos_opt()?;
        let label = self.label_opt();
        Ok(Editor { label, pos, source: None })
    }

    /// `%a = {v}, %b = {w},` before a behaviour or trigger name.
    fn params(&mut self) -> Result<Vec<RawParam>, ParseError> {
        let mut out = Vec::new();
        while let Some(TokKind::Param(p)) = self.peek() {
            let name = p.clone();
            let at = self.here();
            self.pos += 1;
            self.punct('=')?;
            let value = match self.next() {
                Some(Tok { kind: TokKind::Braced(v), .. }) => v,
                _ => {
                    self.pos -= 1;
                    return Err(self.err(&format!("a value in braces for %{name}, such as {{1.0}}")));
                }
            };
            self.punct(',')?;
            out.push(RawParam { name, value, at });
        }
        Ok(out)
    }

    /// The entries of `NAME:FSA( ... )`, up to and including the `)`.
    fn fsa_body(&mut self, name: String) -> Result<RawFsa, ParseError> {
        let mut fsa = RawFsa { name, states: Vec::new(), rules: Vec::new() };
        self.comma_list(|p| {
            let kw = p.word("an FSA entry (`society[...]` or `rules[...]`)")?;
            match kw.text.as_str() {
                "society" => fsa.states.push(p.society()?),
                "rules" => fsa.rules.push(p.rule()?),
                other => {
                    p.pos -= 1;
                    return Err(p.here().error(format!(
                        "expected an FSA entry (`society[...]` or `rules[...]`), found `{}`, which armada's CDL import does not read", excerpt(other)
                    )));
                }
            }
            Ok(())
        })?;
        self.punct(')')?;
        Ok(fsa)
    }

    /// `[$S]<x,y>|Label| = [ %p = {v}, ..., Behavior ]<x,y>`, after `society`.
    fn society(&mut self) -> Result<RawState, ParseError> {
        self.punct('[')?;
        let name = self.state_name()?;
        self.punct(']')?;
        let editor = self.editor()?;
        self.punct('=')?;
        self.punct('[')?;
        let params = self.params()?;
        let behavior = self.word("a behaviour name")?.text;
        if !self.is_punct(']') {
            return Err(self
                .err(&format!("`]` after the behaviour {behavior} (armada reads one behaviour per state)")));
        }
        self.punct(']')?;
        // The behaviour block's own position places nothing; see the module doc.
        self.pos_opt()?;
        Ok(RawState { name, behavior, params, editor })
    }

    /// `[$S]<x,y>|Label| = if [ %p = {v}, ..., Trigger ]<x,y>|Label| goto $T`, after `rules`.
    fn rule(&mut self) -> Result<RawRule, ParseError> {
        self.punct('[')?;
        let from = self.state_name()?;
        self.punct(']')?;
        // The rule repeats its state's position and label.
        self.editor()?;
        self.punct('=')?;
        self.keyword("if")?;
        self.punct('[')?;
        let params = self.params()?;
        let trigger = self.word("a trigger name")?.text;
        if !self.is_punct(']') {
            return Err(
                self.err(&format!("`]` after the trigger {trigger} (armada reads one trigger per rule)"))
            );
        }
        self.punct(']')?;
        let editor = self.editor()?;
        self.keyword("goto")?;
        let to = self.state_name()?;
        Ok(RawRule { from, to, trigger, params, editor })
    }

    /// `NAME:TYPE( ... )<x,y>|label|`, having read nothing yet, at most [`MAX_NESTING`] deep.
    fn binding(&mut self) -> Result<Binding, ParseError> {
        if self.depth >= MAX_NESTING {
            return Err(self.here().error(format!(
                "expected bindings nested at most {MAX_NESTING} deep, found one nested deeper"
            )));
        }
        self.depth += 1;
        let binding = self.binding_within();
        self.depth -= 1;
        binding
    }

    fn binding_within(&mut self) -> Result<Binding, ParseError> {
        let Name { text: name, at } = self.word("a binding `NAME:TYPE(...)`")?;
        self.punct(':')?;
        if self.is_punct('[') {
            return Err(self.err("a binding type after `:`"));
        }
        let kind = self.word("a binding type (FSA, DRIVE_W_SPIN, DEFAULT_ROBOT)")?.text;
        self.punct('(')?;
        let body = match kind.as_str() {
            "FSA" => BindingBody::Fsa(self.fsa_body(name.clone())?),
            "DEFAULT_ROBOT" => BindingBody::Robot(self.default_robot(&name, at)?),
            _ => BindingBody::Args(self.args()?),
        };
        let editor = self.editor()?;
        Ok(Binding { name, kind, body, editor, at })
    }

    /// `NAME:[ $PART, ... ] )` inside `NAME:DEFAULT_ROBOT(`, the robot `name` written at `at`.
    fn default_robot(&mut self, name: &str, at: Pos) -> Result<Vec<Name>, ParseError> {
        let inner = self.word("the robot's name")?.text;
        if inner != name {
            return Err(at.error(format!(
                "expected the robot's name `{name}` again inside DEFAULT_ROBOT(...), found `{}`",
                excerpt(&inner)
            )));
        }
        self.punct(':')?;
        self.punct('[')?;
        let parts = self.comma_list(|p| p.reference("a `$blueprint` the robot runs"))?;
        self.punct(']')?;
        self.punct(')')?;
        Ok(parts)
    }

    /// `name<x,y> = value, ...)` of a blueprint or binding, up to and including the `)`.
    fn args(&mut self) -> Result<Vec<Arg>, ParseError> {
        if self.is_punct(')') {
            self.pos += 1;
            return Ok(Vec::new());
        }
        let out = self.comma_list(|p| {
            let Name { text: name, at } = p.word("an argument name")?;
            p.pos_opt()?;
            p.punct('=')?;
            let value = match p.peek() {
                Some(TokKind::Punct(',' | ')')) => ArgValue::Empty,
                Some(TokKind::Braced(v)) => {
                    let v = v.clone();
                    p.pos += 1;
                    ArgValue::Braced(v)
                }
                Some(TokKind::Word(_)) => ArgValue::Binding(p.binding()?),
                _ => return Err(p.err(&format!("a value for `{name}` (`{{...}}` or a binding)"))),
            };
            Ok(Arg { name, value, at })
        })?;
        self.punct(')')?;
        Ok(out)
    }
}

/// Turns a CDL value (the text inside braces) into a value, typed as the catalogue types the
/// parameter where it knows it.
fn cdl_value(raw: &str, ty: Option<&ParamType>) -> Value {
    let raw = raw.trim();
    if raw.len() >= 2 && raw.starts_with('"') && raw.ends_with('"') {
        return Value::Text(raw[1..raw.len() - 1].to_string());
    }
    match ty {
        Some(ParamType::Text | ParamType::Choice { .. } | ParamType::Objects | ParamType::Constraints) => {
            return Value::Text(raw.to_string());
        }
        Some(ParamType::Number { .. }) => {
            if let Ok(x) = raw.parse::<f64>() {
                return Value::Float(x);
            }
        }
        _ => {}
    }
    if raw == "true" || raw == "false" {
        return Value::Bool(raw == "true");
    }
    if let Ok(i) = raw.parse::<i64>() {
        return Value::Int(i);
    }
    if let Ok(x) = raw.parse::<f64>() {
        return Value::Float(x);
    }
    Value::Text(raw.to_string())
}

/// A state's or rule's parameters, typed as the catalogue types the primitive's.
fn params_of(
    cat: &Catalogue,
    kind: PrimitiveKind,
    prim: &str,
    raw: &[RawParam],
) -> Result<Params, ParseError> {
    let mut out = Params::new();
    let spec = cat.primitive(kind, prim);
    for RawParam { name, value, at } in raw {
        let ty = spec.and_then(|p| p.param(name)).map(|p| &p.ty);
        if out.insert(name.clone(), cdl_value(value, ty)).is_some() {
            return Err(at.error(format!("expected each parameter once, found %{name} again")));
        }
    }
    Ok(out)
}

fn state_id_ok(label: &str) -> bool {
    !label.is_empty() && label.chars().all(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | '.'))
}

/// Builds an armada FSA from CDL entries: ids from labels where unique, typed parameters.
fn build_fsa(cat: &Catalogue, raw: RawFsa) -> Result<Fsa, ParseError> {
    let mut label_count: BTreeMap<&str, usize> = BTreeMap::new();
    for s in &raw.states {
        if let Some(l) = &s.editor.label {
            *label_count.entry(l.as_str()).or_default() += 1;
        }
    }
    let mut ids: BTreeMap<String, String> = BTreeMap::new();
    let mut taken: BTreeSet<String> = BTreeSet::new();
    for s in &raw.states {
        let fallback = s.name.trim_start_matches('$').to_string();
        let id = match &s.editor.label {
            Some(l)
                if label_count[l.as_str()] == 1
                    && state_id_ok(l)
                    && (l == &s.name || !l.starts_with("AN_")) =>
            {
                l.clone()
            }
            _ => fallback.clone(),
        };
        let id = if taken.contains(&id) { fallback } else { id };
        taken.insert(id.clone());
        ids.insert(s.name.clone(), id);
    }
    let id_of =
        |name: &str| ids.get(name).cloned().unwrap_or_else(|| name.trim_start_matches('$').to_string());
    let mut states = Vec::new();
    for s in &raw.states {
        let params = params_of(cat, PrimitiveKind::Behavior, &s.behavior, &s.params)?;
        let mut editor = s.editor.clone();
        editor.source = Some(s.name.clone());
        states.push(State { id: id_of(&s.name), behavior: s.behavior.clone(), params, run: None, editor });
    }
    let mut transitions = Vec::new();
    for r in &raw.rules {
        let params = params_of(cat, PrimitiveKind::Trigger, &r.trigger, &r.params)?;
        transitions.push(Transition {
            from: id_of(&r.from),
            to: id_of(&r.to),
            trigger: r.trigger.clone(),
            params,
            editor: r.editor.clone(),
        });
    }
    Ok(Fsa {
        name: Some(raw.name),
        start: id_of("Start"),
        editor: Editor::default(),
        anchor: None,
        states,
        transitions,
    })
}

/// Imports a CDL file as a mission named `name`.
pub fn import(name: &str, text: &str) -> Result<Mission, ParseError> {
    import_with(catalogue(), name, text)
}

/// Imports a CDL file, typing values with a given catalogue.
pub fn import_with(cat: &Catalogue, name: &str, text: &str) -> Result<Mission, ParseError> {
    let toks = lex(text)?;
    // "found end of file" points just past the last token, not at trailing blank lines.
    let (line, col) = crate::error::line_col(text, text.trim_end().len());
    let mut p = Parser { toks, pos: 0, end: Pos { line, col }, depth: 0 };
    let mut file =
        CdlFile { mission: Mission::new(name), blueprints: BTreeMap::new(), order: Vec::new(), group: None };
    while p.peek().is_some() {
        file.statement(cat, &mut p)?;
    }
    let used = file.robots()?;
    file.check_every_movement_is_run(&used)?;
    Ok(file.mission)
}

/// What the file's top-level statements gave so far.
struct CdlFile {
    /// The mission, with its architecture and sub-FSAs; its robots come last.
    mission: Mission,
    /// The `instBP`s, by name (without the `$`).
    blueprints: BTreeMap<String, Blueprint>,
    /// The blueprints' names in the file's order.
    order: Vec<String>,
    /// The top-level group `[ [ $ROBOT, ... ] ]`, if the file has one.
    group: Option<Vec<Name>>,
}

impl CdlFile {
    /// One top-level statement: `bindArch`, `instBP`, or a bracketed group or FSA.
    fn statement(&mut self, cat: &Catalogue, p: &mut Parser) -> Result<(), ParseError> {
        let at = p.here();
        match p.peek().cloned() {
            Some(TokKind::Word(w)) if w == "bindArch" => {
                p.pos += 1;
                let arch = p.word("an architecture name such as AuRA.naval")?.text;
                p.punct(';')?;
                if self.mission.architecture.replace(arch).is_some() {
                    return Err(at.error("expected one `bindArch`, found a second"));
                }
                Ok(())
            }
            Some(TokKind::Word(w)) if w == "instBP" => {
                p.pos += 1;
                self.blueprint(cat, p, at)
            }
            Some(TokKind::Punct('[')) => {
                p.pos += 1;
                self.bracketed(cat, p, at)?;
                p.punct(']')?;
                p.pos_opt()?;
                Ok(())
            }
            _ => Err(p.err("`bindArch`, `instBP` or a top-level group `[ ... ]`")),
        }
    }

    /// `<x,y>|label| $NAME from TYPE( ... );` after `instBP`, which is at `at`.
    fn blueprint(&mut self, cat: &Catalogue, p: &mut Parser, at: Pos) -> Result<(), ParseError> {
        let mut editor = Editor { pos: p.pos_opt()?, label: p.label_opt(), source: None };
        let bp_name = p.reference("the blueprint's `$name`")?.text;
        p.keyword("from")?;
        let from = p.word("a blueprint type (movement or vehicle)")?;
        p.punct('(')?;
        let args = p.args()?;
        p.punct(';')?;
        editor.source = Some(format!("${bp_name}"));
        let bp = match from.text.as_str() {
            "movement" => movement(cat, args, at.line)?,
            "vehicle" => vehicle(args, editor, at.line)?,
            other => {
                return Err(from.at.error(format!(
                    "expected a blueprint of type movement or vehicle, found `{}`, which armada's CDL import does not read", excerpt(other)
                )));
            }
        };
        if self.blueprints.insert(bp_name.clone(), bp).is_some() {
            return Err(at.error(format!("expected a new blueprint name, found ${bp_name} again")));
        }
        self.order.push(bp_name);
        Ok(())
    }

    /// After a top-level `[` (at `at`): the group of robots `[ $ROBOT, ... ]<x,y>|label|` or a
    /// bare FSA (a sub-FSA), up to the closing `]`.
    fn bracketed(&mut self, cat: &Catalogue, p: &mut Parser, at: Pos) -> Result<(), ParseError> {
        match p.peek().cloned() {
            Some(TokKind::Punct('[')) => {
                p.pos += 1;
                let refs = p.comma_list(|p| p.reference("a `$robot` of the group"))?;
                p.punct(']')?;
                p.editor()?;
                if self.group.replace(refs).is_some() {
                    return Err(at.error("expected one group of robots, found a second"));
                }
                Ok(())
            }
            Some(TokKind::Word(_)) => {
                let b = p.binding()?;
                let BindingBody::Fsa(raw) = b.body else {
                    return Err(b.at.error(format!(
                        "expected an FSA or a group of robots at the top level, found a {} binding",
                        b.kind
                    )));
                };
                let mut fsa = build_fsa(cat, raw)?;
                fsa.editor = b.editor;
                if self.mission.sub_fsas.insert(b.name.clone(), fsa).is_some() {
                    return Err(b.at.error(format!("expected a new FSA name, found {} again", b.name)));
                }
                Ok(())
            }
            _ => Err(p.err("a group of robots `[ $robot, ... ]` or an FSA `NAME:FSA(...)`")),
        }
    }

    /// Adds the robots: the vehicles, in the group's order where there is a group, each with
    /// the FSA of the one movement it runs. Gives the movements run.
    fn robots(&mut self) -> Result<BTreeSet<String>, ParseError> {
        // Without a group, a vehicle has no line of its own to name: line 0.
        let vehicle_names: Vec<Name> = match &self.group {
            Some(g) => g.clone(),
            None => self
                .order
                .iter()
                .filter(|n| matches!(self.blueprints.get(*n), Some(Blueprint::Vehicle(_))))
                .map(|n| Name { text: n.clone(), at: Pos { line: 0, col: 1 } })
                .collect(),
        };
        let mut used = BTreeSet::new();
        for vname in &vehicle_names {
            let vline = vname.at.line;
            let Some(Blueprint::Vehicle(Vehicle { robot, parts, editor })) = self.blueprints.get(&vname.text)
            else {
                return Err(ParseError::new(
                    vline,
                    1,
                    format!(
                        "expected the group to list vehicles, found ${}, which no `instBP ... from vehicle` defines",
                        vname.text
                    ),
                ));
            };
            let mut movement_run = None;
            for part in parts {
                let Some(Blueprint::Movement { fsa, actuator, .. }) = self.blueprints.get(&part.text) else {
                    return Err(ParseError::new(
                        part.at.line,
                        1,
                        format!(
                            "expected robot {robot} to run a movement blueprint, found ${}, which no `instBP ... from movement` defines",
                            part.text
                        ),
                    ));
                };
                if movement_run.is_some() {
                    return Err(ParseError::new(
                        part.at.line,
                        1,
                        format!(
                            "expected one FSA per robot, found a second for {robot} (${}); armada runs one FSA per robot",
                            part.text
                        ),
                    ));
                }
                movement_run = Some(RobotMission {
                    id: robot.clone(),
                    actuator: actuator.clone(),
                    editor: editor.clone(),
                    fsa: fsa.clone(),
                });
                used.insert(part.text.clone());
            }
            let Some(robot_mission) = movement_run else {
                return Err(ParseError::new(
                    vline,
                    1,
                    format!("expected robot {robot} to run an FSA, found none"),
                ));
            };
            if self.mission.robots.iter().any(|r| &r.id == robot) {
                return Err(ParseError::new(
                    vline,
                    1,
                    format!("expected each robot once, found {robot} again"),
                ));
            }
            self.mission.robots.push(robot_mission);
        }
        Ok(used)
    }

    /// Every movement blueprint is run by a robot: nothing is dropped silently.
    fn check_every_movement_is_run(&self, used: &BTreeSet<String>) -> Result<(), ParseError> {
        for name in &self.order {
            if let Some(Blueprint::Movement { line, .. }) = self.blueprints.get(name) {
                if !used.contains(name) {
                    return Err(ParseError::new(
                        *line,
                        1,
                        format!(
                            "expected movement blueprint ${name} to be run by a robot (`instBP ... from vehicle`), found no robot that runs it"
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// `instBP ... from movement( ..., bound_to = base:DRIVE_W_SPIN( ..., v = FSA1:FSA(...) ) )`
/// at `line`: the drive's settings (the movement's own must agree) and its FSA.
fn movement(cat: &Catalogue, args: Vec<Arg>, line: usize) -> Result<Blueprint, ParseError> {
    let mut outer = Params::new();
    let mut drive = None;
    for Arg { name, value, at } in args {
        match (name.as_str(), value) {
            (_, ArgValue::Empty) => {} // an unbound input port: nothing to keep
            ("bound_to", ArgValue::Binding(b)) => drive = Some(b),
            (n, ArgValue::Braced(v)) => {
                let ty = cat.actuator_setting(n).map(|s| &s.ty);
                outer.insert(n.to_string(), cdl_value(&v, ty));
            }
            (n, ArgValue::Binding(b)) => {
                return Err(at.error(format!(
                    "expected `{n}` of a movement to be a value, found a {} binding",
                    b.kind
                )));
            }
        }
    }
    let Some(drive) = drive else {
        return Err(ParseError::new(
            line,
            1,
            "expected the movement to be `bound_to` a drive (DRIVE_W_SPIN), found none",
        ));
    };
    if drive.kind != "DRIVE_W_SPIN" {
        return Err(drive.at.error(format!(
            "expected a DRIVE_W_SPIN drive, found `{}:{}`, which armada's CDL import does not read",
            excerpt(&drive.name),
            excerpt(&drive.kind)
        )));
    }
    let BindingBody::Args(dargs) = drive.body else {
        return Err(drive.at.error("expected the drive's arguments"));
    };
    let mut actuator = Params::new();
    let mut fsa = None;
    for Arg { name, value, at } in dargs {
        match value {
            ArgValue::Empty => {}
            ArgValue::Binding(b) => match b.body {
                BindingBody::Fsa(raw) if fsa.is_none() => {
                    let mut f = build_fsa(cat, raw)?;
                    f.editor = b.editor.clone();
                    fsa = Some(f);
                }
                BindingBody::Fsa(_) => {
                    return Err(at.error("expected one FSA per drive, found a second"));
                }
                _ => {
                    return Err(b.at.error(format!(
                        "expected an FSA bound to the drive's `{name}`, found a {} binding, which armada's CDL import does not read",
                        b.kind
                    )));
                }
            },
            ArgValue::Braced(v) => {
                let ty = cat.actuator_setting(&name).map(|s| &s.ty);
                actuator.insert(name, cdl_value(&v, ty));
            }
        }
    }
    for (name, value) in outer {
        match actuator.get(&name) {
            Some(existing) if *existing != value => {
                return Err(ParseError::new(
                    line,
                    1,
                    format!(
                        "expected the movement's {name} to agree with its drive's, found {value} and {existing}"
                    ),
                ));
            }
            _ => {
                actuator.insert(name, value);
            }
        }
    }
    let Some(fsa) = fsa else {
        return Err(drive.at.error("expected an FSA bound to the drive, found none"));
    };
    Ok(Blueprint::Movement { fsa, actuator, line })
}

/// `instBP ... from vehicle( bound_to = NAME:DEFAULT_ROBOT(...) )` at `line`, the
/// blueprint's own `editor` giving the robot's `source`.
fn vehicle(args: Vec<Arg>, editor: Editor, line: usize) -> Result<Blueprint, ParseError> {
    let mut robot = None;
    for Arg { name, value, at } in args {
        match (name.as_str(), value) {
            ("bound_to", ArgValue::Binding(b)) if b.kind == "DEFAULT_ROBOT" => {
                if let BindingBody::Robot(parts) = b.body {
                    let mut ed = b.editor.clone();
                    ed.source = editor.source.clone();
                    robot = Some(Vehicle { robot: b.name, parts, editor: ed });
                }
            }
            ("bound_to", ArgValue::Binding(b)) => {
                return Err(b.at.error(format!(
                    "expected a DEFAULT_ROBOT, found `{}:{}`, which armada's CDL import does not read",
                    excerpt(&b.name),
                    excerpt(&b.kind)
                )));
            }
            (_, ArgValue::Empty) => {}
            (n, _) => {
                return Err(
                    at.error(format!("expected only `bound_to` in a vehicle, found `{}`", excerpt(n)))
                );
            }
        }
    }
    let Some(vehicle) = robot else {
        return Err(ParseError::new(
            line,
            1,
            "expected the vehicle to be `bound_to` a DEFAULT_ROBOT, found none",
        ));
    };
    Ok(Blueprint::Vehicle(vehicle))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::validate::validate_mission;

    const BIDDER: &str = include_str!("../../../../shared/missionlab/sample-type-I-bidder.cdl");

    #[test]
    fn the_bidder_imports_with_five_states_and_seven_transitions() {
        let m = import("sample-type-I-bidder", BIDDER).unwrap();
        assert_eq!(m.architecture.as_deref(), Some("AuRA.naval"));
        assert_eq!(m.robots.len(), 1);
        let r = &m.robots[0];
        assert_eq!(r.id, "sample-type-I-bidderRobot1");
        assert_eq!(r.actuator["max_vel"], Value::Float(5.0));
        assert_eq!(r.actuator["cautious_mode"], Value::Bool(false));
        let ids: Vec<&str> = r.fsa.states.iter().map(|s| s.id.as_str()).collect();
        assert_eq!(ids, ["State1", "State2", "State3", "State4", "Start"]);
        assert_eq!(r.fsa.start, "Start");
        assert_eq!(r.fsa.transitions.len(), 7);
        assert_eq!(
            r.fsa.states[0].editor,
            Editor { label: Some("State1".into()), pos: Some([212, 314]), source: Some("$AN_2959".into()) }
        );
        let t = &r.fsa.transitions[5];
        assert_eq!(
            (t.from.as_str(), t.trigger.as_str(), t.to.as_str()),
            ("State4", "CNP_TaskCompletionNotified", "State1")
        );
        assert_eq!(t.params["cnp_task"], Value::Text("CHECK_WON_CNP_TASK".into()));
        assert_eq!(t.params["task_name"], Value::Text(String::new()));
        assert_eq!(validate_mission(&m), vec![]);
    }

    fn err(text: &str) -> String {
        import("x", text).unwrap_err().to_string()
    }

    #[test]
    fn constructs_outside_the_subset_are_named_with_their_line() {
        assert_eq!(
            err("bindArch AuRA.naval;\ninstBP $A from sensor(x = {1});\n"),
            "2:16: expected a blueprint of type movement or vehicle, found `sensor`, which armada's CDL import does not read"
        );
        assert_eq!(
            err("[ F:FSA(\n society[Start] = [ Stop ],\n transitions[Start] = [ Stop ])]\n"),
            "3:2: expected an FSA entry (`society[...]` or `rules[...]`), found `transitions`, which armada's CDL import does not read"
        );
        assert_eq!(
            err("[ F:FSA( society[Start] = [ Stop Wander ] ) ]"),
            "1:34: expected `]` after the behaviour Stop (armada reads one behaviour per state), found `Wander`"
        );
        assert_eq!(err("/* never closed"), "1:1: expected `*/` to close this comment, found end of file");
        assert_eq!(err("bindArch AuRA.naval"), "1:20: expected `;`, found end of file");
        assert_eq!(
            err("[ F:FSA( society[Start] = [ %a = 1, Stop ] ) ]"),
            "1:34: expected a value in braces for %a, such as {1.0}, found `1`"
        );
    }

    #[test]
    fn bindings_nested_past_the_bound_are_refused_naming_the_place() {
        let deep = |n: usize| {
            let mut s = String::from("instBP $M from movement(\n");
            for i in 0..n {
                s.push_str(&format!("a{i} = B{i}:DRIVE_W_SPIN(\n"));
            }
            s.push_str("x = {1}");
            s.push_str(&")".repeat(n + 1));
            s.push_str(";\n");
            s
        };
        let e = err(&deep(2_000));
        assert_eq!(e, "66:7: expected bindings nested at most 64 deep, found one nested deeper");
        assert!(!err(&deep(10)).contains("nested"), "a shallow file is read past its nesting");
    }

    #[test]
    fn a_bare_fsa_becomes_a_sub_fsa() {
        let m = import("s", "[ F1:FSA( society[Start]<1,2>|Start| = [ Stop ]<0,0>, rules[Start] = if [ Immediate ]<0,0>|T| goto Start )<3,4>|SM| ]<5,6>").unwrap();
        assert!(m.robots.is_empty());
        assert_eq!(m.sub_fsas["F1"].transitions[0].to, "Start");
    }

    #[test]
    fn values_take_the_catalogue_types() {
        let ty = |t| cdl_value("15.0", Some(&t));
        assert_eq!(ty(ParamType::Number { min: 0.0, max: 1.0 }), Value::Float(15.0));
        assert_eq!(cdl_value("100", Some(&ParamType::Number { min: 0.0, max: 1.0 })), Value::Float(100.0));
        assert_eq!(cdl_value("\"0\"", None), Value::Text("0".into()));
        assert_eq!(cdl_value("Enemies", Some(&ParamType::Objects)), Value::Text("Enemies".into()));
        assert_eq!(cdl_value("false", None), Value::Bool(false));
    }
}

#[cfg(test)]
mod missionlab_files {
    use super::*;
    use crate::validate::validate_mission;

    /// Every CDL file MissionLab ships in ../shared/missionlab imports and validates clean.
    #[test]
    fn every_missionlab_cdl_imports_and_validates_clean() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/missionlab");
        let mut seen = 0;
        let mut entries: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
        entries.sort();
        for path in entries.into_iter().filter(|p| p.extension().is_some_and(|e| e == "cdl")) {
            let text = std::fs::read_to_string(&path).unwrap();
            let name = path.file_stem().unwrap().to_string_lossy().into_owned();
            let m = import(&name, &text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let d = validate_mission(&m);
            assert!(
                d.is_empty(),
                "{}: {:#?}",
                path.display(),
                d.iter().map(|d| d.to_string()).collect::<Vec<_>>()
            );
            seen += 1;
        }
        assert_eq!(seen, 4);
    }

    #[test]
    fn the_nmc_mission_has_three_robots_in_group_order() {
        let text = include_str!("../../../../shared/missionlab/sample-type-I-nmc.cdl");
        let m = import("nmc", text).unwrap();
        let ids: Vec<&str> = m.robots.iter().map(|r| r.id.as_str()).collect();
        assert_eq!(ids, ["sample-type-I-nmcRobot1", "sample-type-I-nmcRobot2", "sample-type-I-nmcRobot3"]);
        let leader = &m.robots[0].fsa;
        // Two states share the label "State11": both fall back to their CDL names.
        assert!(leader.state("AN_2936").is_some() && leader.state("AN_2965").is_some());
        let inject = leader.states.iter().find(|s| s.behavior == "CNP_InjectTask").unwrap();
        assert_eq!(inject.params["task_id"], Value::Text("0".into()));
    }
}
