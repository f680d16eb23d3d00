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
use crate::fsa::{Editor, Fsa, Mission, Params, RobotMission, State, Transition};
use crate::value::Value;
use std::collections::BTreeMap;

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

#[derive(Debug, Clone)]
struct Tok {
    kind: TokKind,
    line: usize,
    col: usize,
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

fn lex(text: &str) -> Result<Vec<Tok>, ParseError> {
    let chars: Vec<char> = text.chars().collect();
    let mut toks = Vec::new();
    let (mut i, mut line, mut col) = (0usize, 1usize, 1usize);
    let advance = |i: &mut usize, line: &mut usize, col: &mut usize, c: char| {
        *i += 1;
        if c == '\n' {
            *line += 1;
            *col = 1;
        } else {
            *col += 1;
        }
    };
    let is_word = |c: char| c.is_alphanumeric() || matches!(c, '_' | '-' | '.');
    while i < chars.len() {
        let c = chars[i];
        let (tl, tc) = (line, col);
        if c.is_whitespace() {
            advance(&mut i, &mut line, &mut col, c);
            continue;
        }
        if c == '/' && chars.get(i + 1) == Some(&'*') {
            advance(&mut i, &mut line, &mut col, '/');
            advance(&mut i, &mut line, &mut col, '*');
            loop {
                if i >= chars.len() {
                    return Err(ParseError::new(
                        tl,
                        tc,
                        "expected `*/` to close this comment, found end of file",
                    ));
                }
                if chars[i] == '*' && chars.get(i + 1) == Some(&'/') {
                    advance(&mut i, &mut line, &mut col, '*');
                    advance(&mut i, &mut line, &mut col, '/');
                    break;
                }
                let ch = chars[i];
                advance(&mut i, &mut line, &mut col, ch);
            }
            continue;
        }
        let kind = match c {
            '(' | ')' | '[' | ']' | '<' | '>' | ',' | '=' | ';' | ':' => {
                advance(&mut i, &mut line, &mut col, c);
                TokKind::Punct(c)
            }
            '|' => {
                advance(&mut i, &mut line, &mut col, c);
                let mut s = String::new();
                loop {
                    match chars.get(i) {
                        None | Some('\n') => {
                            return Err(ParseError::new(
                                tl,
                                tc,
                                "expected `|` to close this label on its line, found none",
                            ));
                        }
                        Some('|') => {
                            advance(&mut i, &mut line, &mut col, '|');
                            break;
                        }
                        Some(&ch) => {
                            s.push(ch);
                            advance(&mut i, &mut line, &mut col, ch);
                        }
                    }
                }
                TokKind::Label(s)
            }
            '{' => {
                advance(&mut i, &mut line, &mut col, c);
                let mut s = String::new();
                let mut in_quote = false;
                loop {
                    match chars.get(i) {
                        None => {
                            return Err(ParseError::new(
                                tl,
                                tc,
                                "expected `}` to close this value, found end of file",
                            ));
                        }
                        Some('}') if !in_quote => {
                            advance(&mut i, &mut line, &mut col, '}');
                            break;
                        }
                        Some(&ch) => {
                            if ch == '"' {
                                in_quote = !in_quote;
                            }
                            s.push(ch);
                            advance(&mut i, &mut line, &mut col, ch);
                        }
                    }
                }
                TokKind::Braced(s)
            }
            '$' | '%' => {
                advance(&mut i, &mut line, &mut col, c);
                let mut s = String::new();
                while let Some(&ch) = chars.get(i).filter(|ch| is_word(**ch)) {
                    s.push(ch);
                    advance(&mut i, &mut line, &mut col, ch);
                }
                if s.is_empty() {
                    return Err(ParseError::new(tl, tc, format!("expected a name after `{c}`, found none")));
                }
                if c == '$' { TokKind::Ref(s) } else { TokKind::Param(s) }
            }
            _ if c.is_ascii_digit() || (c == '-' && chars.get(i + 1).is_some_and(|d| d.is_ascii_digit())) => {
                let mut s = String::new();
                s.push(c);
                advance(&mut i, &mut line, &mut col, c);
                while let Some(&ch) = chars.get(i).filter(|ch| is_word(**ch)) {
                    s.push(ch);
                    advance(&mut i, &mut line, &mut col, ch);
                }
                match s.parse::<i64>() {
                    Ok(n) => TokKind::Number(n),
                    Err(_) => TokKind::Word(s),
                }
            }
            _ if is_word(c) => {
                let mut s = String::new();
                while let Some(&ch) = chars.get(i).filter(|ch| is_word(**ch)) {
                    s.push(ch);
                    advance(&mut i, &mut line, &mut col, ch);
                }
                TokKind::Word(s)
            }
            other => {
                return Err(ParseError::new(
                    tl,
                    tc,
                    format!(
                        "expected CDL (a name, `$ref`, `%param`, `{{value}}` or punctuation), found `{other}`"
                    ),
                ));
            }
        };
        toks.push(Tok { kind, line: tl, col: tc });
    }
    Ok(toks)
}

struct Parser {
    toks: Vec<Tok>,
    pos: usize,
    end: (usize, usize),
}

/// An `instBP` of the file.
enum Blueprint {
    /// `from movement(...)`: a drive bound to an FSA.
    Movement { fsa: Fsa, actuator: Params, line: usize },
    /// `from vehicle(...)`: a robot and the blueprints it runs.
    Vehicle { robot: String, parts: Vec<(String, usize)>, editor: Editor },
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
    line: usize,
    col: usize,
}

enum BindingBody {
    Fsa(RawFsa),
    Args(Vec<(String, ArgValue, usize, usize)>),
    Robot(Vec<(String, usize)>),
}

struct RawState {
    name: String,
    behavior: String,
    params: Vec<(String, String, usize, usize)>,
    editor: Editor,
}

struct RawRule {
    from: String,
    to: String,
    trigger: String,
    params: Vec<(String, String, usize, usize)>,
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

    fn here(&self) -> (usize, usize) {
        self.toks.get(self.pos).map_or(self.end, |t| (t.line, t.col))
    }

    fn err(&self, expected: &str) -> ParseError {
        let (line, col) = self.here();
        let found = self.peek().map_or("end of file".to_string(), describe);
        ParseError::new(line, col, format!("expected {expected}, found {found}"))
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

    fn word(&mut self, expected: &str) -> Result<(String, usize, usize), ParseError> {
        match self.peek() {
            Some(TokKind::Word(w)) => {
                let w = w.clone();
                let (l, c) = self.here();
                self.pos += 1;
                Ok((w, l, c))
            }
            _ => Err(self.err(expected)),
        }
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

    fn reference(&mut self, expected: &str) -> Result<(String, usize), ParseError> {
        match self.peek() {
            Some(TokKind::Ref(r)) => {
                let r = r.clone();
                let l = self.here().0;
                self.pos += 1;
                Ok((r, l))
            }
            _ => Err(self.err(expected)),
        }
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
    fn params(&mut self) -> Result<Vec<(String, String, usize, usize)>, ParseError> {
        let mut out = Vec::new();
        while let Some(TokKind::Param(p)) = self.peek() {
            let p = p.clone();
            let (l, c) = self.here();
            self.pos += 1;
            self.punct('=')?;
            let v = match self.next() {
                Some(Tok { kind: TokKind::Braced(v), .. }) => v,
                _ => {
                    self.pos -= 1;
                    return Err(self.err(&format!("a value in braces for %{p}, such as {{1.0}}")));
                }
            };
            self.punct(',')?;
            out.push((p, v, l, c));
        }
        Ok(out)
    }

    fn fsa_body(&mut self, name: String) -> Result<RawFsa, ParseError> {
        let mut fsa = RawFsa { name, states: Vec::new(), rules: Vec::new() };
        loop {
            let (kw, _, _) = self.word("an FSA entry (`society[...]` or `rules[...]`)")?;
            match kw.as_str() {
                "society" => {
                    self.punct('[')?;
                    let name = self.state_name()?;
                    self.punct(']')?;
                    let editor = self.editor()?;
                    self.punct('=')?;
                    self.punct('[')?;
                    let params = self.params()?;
                    let (behavior, _, _) = self.word("a behaviour name")?;
                    if !self.is_punct(']') {
                        return Err(self.err(&format!(
                            "`]` after the behaviour {behavior} (armada reads one behaviour per state)"
                        )));
                    }
                    self.punct(']')?;
                    // The behaviour block's own position places nothing; see the module doc.
                    self.pos_opt()?;
                    fsa.states.push(RawState { name, behavior, params, editor });
                }
                "rules" => {
                    self.punct('[')?;
                    let from = self.state_name()?;
                    self.punct(']')?;
                    // The rule repeats its state's position and label.
                    self.editor()?;
                    self.punct('=')?;
                    self.keyword("if")?;
                    self.punct('[')?;
                    let params = self.params()?;
                    let (trigger, _, _) = self.word("a trigger name")?;
                    if !self.is_punct(']') {
                        return Err(self.err(&format!(
                            "`]` after the trigger {trigger} (armada reads one trigger per rule)"
                        )));
                    }
                    self.punct(']')?;
                    let editor = self.editor()?;
                    self.keyword("goto")?;
                    let to = self.state_name()?;
                    fsa.rules.push(RawRule { from, to, trigger, params, editor });
                }
                other => {
                    self.pos -= 1;
                    return Err(ParseError::new(
                        self.here().0,
                        self.here().1,
                        format!(
                            "expected an FSA entry (`society[...]` or `rules[...]`), found `{other}`, which armada's CDL import does not read"
                        ),
                    ));
                }
            }
            if self.is_punct(',') {
                self.pos += 1;
            } else {
                break;
            }
        }
        self.punct(')')?;
        Ok(fsa)
    }

    /// `NAME:TYPE( ... )<x,y>|label|`, having read nothing yet.
    fn binding(&mut self) -> Result<Binding, ParseError> {
        let (name, line, col) = self.word("a binding `NAME:TYPE(...)`")?;
        self.punct(':')?;
        if self.is_punct('[') {
            return Err(self.err("a binding type after `:`"));
        }
        let (kind, _, _) = self.word("a binding type (FSA, DRIVE_W_SPIN, DEFAULT_ROBOT)")?;
        self.punct('(')?;
        let body = match kind.as_str() {
            "FSA" => BindingBody::Fsa(self.fsa_body(name.clone())?),
            "DEFAULT_ROBOT" => {
                let (inner, _, _) = self.word("the robot's name")?;
                if inner != name {
                    return Err(ParseError::new(
                        line,
                        col,
                        format!(
                            "expected the robot's name `{name}` again inside DEFAULT_ROBOT(...), found `{inner}`"
                        ),
                    ));
                }
                self.punct(':')?;
                self.punct('[')?;
                let mut parts = Vec::new();
                loop {
                    parts.push(self.reference("a `$blueprint` the robot runs")?);
                    if self.is_punct(',') {
                        self.pos += 1;
                    } else {
                        break;
                    }
                }
                self.punct(']')?;
                self.punct(')')?;
                BindingBody::Robot(parts)
            }
            _ => BindingBody::Args(self.args()?),
        };
        let editor = self.editor()?;
        Ok(Binding { name, kind, body, editor, line, col })
    }

    /// `name<x,y> = value, ...)` of a blueprint or binding, up to and including the `)`.
    fn args(&mut self) -> Result<Vec<(String, ArgValue, usize, usize)>, ParseError> {
        let mut out = Vec::new();
        if self.is_punct(')') {
            self.pos += 1;
            return Ok(out);
        }
        loop {
            let (name, l, c) = self.word("an argument name")?;
            self.pos_opt()?;
            self.punct('=')?;
            let value = match self.peek() {
                Some(TokKind::Punct(',' | ')')) => ArgValue::Empty,
                Some(TokKind::Braced(v)) => {
                    let v = v.clone();
                    self.pos += 1;
                    ArgValue::Braced(v)
                }
                Some(TokKind::Word(_)) => ArgValue::Binding(self.binding()?),
                _ => return Err(self.err(&format!("a value for `{name}` (`{{...}}` or a binding)"))),
            };
            out.push((name, value, l, c));
            if self.is_punct(',') {
                self.pos += 1;
            } else {
                self.punct(')')?;
                return Ok(out);
            }
        }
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

fn params_of(
    cat: &Catalogue,
    kind: PrimitiveKind,
    prim: &str,
    raw: &[(String, String, usize, usize)],
) -> Result<Params, ParseError> {
    let mut out = Params::new();
    let spec = cat.primitive(kind, prim);
    for (name, value, line, col) in raw {
        let ty = spec.and_then(|p| p.param(name)).map(|p| &p.ty);
        if out.insert(name.clone(), cdl_value(value, ty)).is_some() {
            return Err(ParseError::new(
                *line,
                *col,
                format!("expected each parameter once, found %{name} again"),
            ));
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
    let mut taken: std::collections::BTreeSet<String> = std::collections::BTreeSet::new();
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
    let end = crate::error::line_col(text, text.trim_end().len());
    let mut p = Parser { toks, pos: 0, end };
    let mut mission = Mission::new(name);
    let mut blueprints: BTreeMap<String, Blueprint> = BTreeMap::new();
    let mut order: Vec<String> = Vec::new();
    let mut group: Option<Vec<(String, usize)>> = None;
    while p.peek().is_some() {
        let (line, col) = p.here();
        match p.peek().cloned() {
            Some(TokKind::Word(w)) if w == "bindArch" => {
                p.pos += 1;
                let (arch, _, _) = p.word("an architecture name such as AuRA.naval")?;
                p.punct(';')?;
                if mission.architecture.replace(arch).is_some() {
                    return Err(ParseError::new(line, col, "expected one `bindArch`, found a second"));
                }
            }
            Some(TokKind::Word(w)) if w == "instBP" => {
                p.pos += 1;
                let mut editor = Editor { pos: p.pos_opt()?, label: p.label_opt(), source: None };
                let (bp_name, _) = p.reference("the blueprint's `$name`")?;
                p.keyword("from")?;
                let (from, fl, fc) = p.word("a blueprint type (movement or vehicle)")?;
                p.punct('(')?;
                let args = p.args()?;
                p.punct(';')?;
                editor.source = Some(format!("${bp_name}"));
                let bp = match from.as_str() {
                    "movement" => movement(cat, args, line)?,
                    "vehicle" => vehicle(args, editor, line)?,
                    other => {
                        return Err(ParseError::new(
                            fl,
                            fc,
                            format!(
                                "expected a blueprint of type movement or vehicle, found `{other}`, which armada's CDL import does not read"
                            ),
                        ));
                    }
                };
                if blueprints.insert(bp_name.clone(), bp).is_some() {
                    return Err(ParseError::new(
                        line,
                        col,
                        format!("expected a new blueprint name, found ${bp_name} again"),
                    ));
                }
                order.push(bp_name);
            }
            Some(TokKind::Punct('[')) => {
                p.pos += 1;
                match p.peek().cloned() {
                    Some(TokKind::Punct('[')) => {
                        p.pos += 1;
                        let mut refs = Vec::new();
                        loop {
                            refs.push(p.reference("a `$robot` of the group")?);
                            if p.is_punct(',') {
                                p.pos += 1;
                            } else {
                                break;
                            }
                        }
                        p.punct(']')?;
                        p.editor()?;
                        if group.replace(refs).is_some() {
                            return Err(ParseError::new(
                                line,
                                col,
                                "expected one group of robots, found a second",
                            ));
                        }
                    }
                    Some(TokKind::Word(_)) => {
                        let b = p.binding()?;
                        match b.body {
                            BindingBody::Fsa(raw) => {
                                let mut fsa = build_fsa(cat, raw)?;
                                fsa.editor = b.editor.clone();
                                if mission.sub_fsas.insert(b.name.clone(), fsa).is_some() {
                                    return Err(ParseError::new(
                                        b.line,
                                        b.col,
                                        format!("expected a new FSA name, found {} again", b.name),
                                    ));
                                }
                            }
                            _ => {
                                return Err(ParseError::new(
                                    b.line,
                                    b.col,
                                    format!(
                                        "expected an FSA or a group of robots at the top level, found a {} binding",
                                        b.kind
                                    ),
                                ));
                            }
                        }
                    }
                    _ => return Err(p.err("a group of robots `[ $robot, ... ]` or an FSA `NAME:FSA(...)`")),
                }
                p.punct(']')?;
                p.pos_opt()?;
            }
            _ => return Err(p.err("`bindArch`, `instBP` or a top-level group `[ ... ]`")),
        }
    }
    // Robots: the vehicles, in the group's order where there is a group.
    let vehicle_names: Vec<(String, usize)> = match &group {
        Some(g) => g.clone(),
        None => order
            .iter()
            .filter(|n| matches!(blueprints.get(*n), Some(Blueprint::Vehicle { .. })))
            .map(|n| (n.clone(), 0))
            .collect(),
    };
    let mut used: std::collections::BTreeSet<String> = std::collections::BTreeSet::new();
    for (vname, vline) in &vehicle_names {
        let Some(Blueprint::Vehicle { robot, parts, editor }) = blueprints.get(vname) else {
            return Err(ParseError::new(
                *vline,
                1,
                format!(
                    "expected the group to list vehicles, found ${vname}, which no `instBP ... from vehicle` defines"
                ),
            ));
        };
        let mut fsa_part = None;
        for (part, pline) in parts {
            match blueprints.get(part) {
                Some(Blueprint::Movement { fsa, actuator, .. }) => {
                    if fsa_part.is_some() {
                        return Err(ParseError::new(
                            *pline,
                            1,
                            format!(
                                "expected one FSA per robot, found a second for {robot} (${part}); armada runs one FSA per robot"
                            ),
                        ));
                    }
                    fsa_part = Some((fsa.clone(), actuator.clone()));
                    used.insert(part.clone());
                }
                _ => {
                    return Err(ParseError::new(
                        *pline,
                        1,
                        format!(
                            "expected robot {robot} to run a movement blueprint, found ${part}, which no `instBP ... from movement` defines"
                        ),
                    ));
                }
            }
        }
        let Some((fsa, actuator)) = fsa_part else {
            return Err(ParseError::new(
                *vline,
                1,
                format!("expected robot {robot} to run an FSA, found none"),
            ));
        };
        if mission.robots.iter().any(|r| &r.id == robot) {
            return Err(ParseError::new(*vline, 1, format!("expected each robot once, found {robot} again")));
        }
        mission.robots.push(RobotMission { id: robot.clone(), actuator, editor: editor.clone(), fsa });
    }
    for name in &order {
        if let Some(Blueprint::Movement { line, .. }) = blueprints.get(name) {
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
    Ok(mission)
}

fn movement(
    cat: &Catalogue,
    args: Vec<(String, ArgValue, usize, usize)>,
    line: usize,
) -> Result<Blueprint, ParseError> {
    let mut outer = Params::new();
    let mut drive = None;
    for (name, value, l, c) in args {
        match (name.as_str(), value) {
            (_, ArgValue::Empty) => {} // an unbound input port: nothing to keep
            ("bound_to", ArgValue::Binding(b)) => drive = Some(b),
            (n, ArgValue::Braced(v)) => {
                let ty = cat.actuator_setting(n).map(|s| &s.ty);
                outer.insert(n.to_string(), cdl_value(&v, ty));
            }
            (n, ArgValue::Binding(b)) => {
                return Err(ParseError::new(
                    l,
                    c,
                    format!("expected `{n}` of a movement to be a value, found a {} binding", b.kind),
                ));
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
        return Err(ParseError::new(
            drive.line,
            drive.col,
            format!(
                "expected a DRIVE_W_SPIN drive, found `{}:{}`, which armada's CDL import does not read",
                drive.name, drive.kind
            ),
        ));
    }
    let BindingBody::Args(dargs) = drive.body else {
        return Err(ParseError::new(drive.line, drive.col, "expected the drive's arguments"));
    };
    let mut actuator = Params::new();
    let mut fsa = None;
    for (name, value, l, c) in dargs {
        match value {
            ArgValue::Empty => {}
            ArgValue::Binding(b) => match b.body {
                BindingBody::Fsa(raw) if fsa.is_none() => {
                    let mut f = build_fsa(cat, raw)?;
                    f.editor = b.editor.clone();
                    fsa = Some(f);
                }
                BindingBody::Fsa(_) => {
                    return Err(ParseError::new(l, c, "expected one FSA per drive, found a second"));
                }
                _ => {
                    return Err(ParseError::new(
                        b.line,
                        b.col,
                        format!(
                            "expected an FSA bound to the drive's `{name}`, found a {} binding, which armada's CDL import does not read",
                            b.kind
                        ),
                    ));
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
        return Err(ParseError::new(drive.line, drive.col, "expected an FSA bound to the drive, found none"));
    };
    Ok(Blueprint::Movement { fsa, actuator, line })
}

fn vehicle(
    args: Vec<(String, ArgValue, usize, usize)>,
    editor: Editor,
    line: usize,
) -> Result<Blueprint, ParseError> {
    let mut robot = None;
    for (name, value, l, c) in args {
        match (name.as_str(), value) {
            ("bound_to", ArgValue::Binding(b)) if b.kind == "DEFAULT_ROBOT" => {
                if let BindingBody::Robot(parts) = b.body {
                    let mut ed = b.editor.clone();
                    ed.source = editor.source.clone();
                    robot = Some((b.name, parts, ed));
                }
            }
            ("bound_to", ArgValue::Binding(b)) => {
                return Err(ParseError::new(
                    b.line,
                    b.col,
                    format!(
                        "expected a DEFAULT_ROBOT, found `{}:{}`, which armada's CDL import does not read",
                        b.name, b.kind
                    ),
                ));
            }
            (_, ArgValue::Empty) => {}
            (n, _) => {
                return Err(ParseError::new(
                    l,
                    c,
                    format!("expected only `bound_to` in a vehicle, found `{n}`"),
                ));
            }
        }
    }
    let Some((robot, parts, editor)) = robot else {
        return Err(ParseError::new(
            line,
            1,
            "expected the vehicle to be `bound_to` a DEFAULT_ROBOT, found none",
        ));
    };
    Ok(Blueprint::Vehicle { robot, parts, editor })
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
