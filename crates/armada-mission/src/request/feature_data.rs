//! MissionLab's `.feature.data` request format (the paper's Fig. 8): parser and writer.
//!
//! One record per line: `overlay`, `cnp`, `global-feature`, `task`, `coordinate`,
//! `geo-coordinate`, `via-point`, `feature`, `task-constraints` (with its `task-constraint`
//! lines), `robot-constraints` (with its `robot-constraint` lines); each feature line is
//! followed by as many `option K "LABEL"` lines as it says. Names and labels are in double
//! quotes. A quoted name may wrap onto the next line, as the figure prints
//! `"MISSION_` / `STEALTHINESS"`: the two parts are joined with nothing between them.
//!
//! The writer puts records in a canonical order (header, globals, then each task with its
//! constraints, then robot constraints) with numbers to two decimals, as MissionLab writes
//! them (more digits where a value needs them), so parsing what it writes gives back the same
//! request.

use super::{CnpMode, Feature, FeatureValue, Request, RobotConstraints, SliderScale, Task};
use crate::error::ParseError;
use crate::error::excerpt;
use crate::value::Point;
use crate::vocabulary::OptionType;
use std::fmt::Write as _;

/// A token of a line: a bare word or a quoted string, and where it starts.
#[derive(Debug, Clone)]
struct Tok {
    text: String,
    quoted: bool,
    line: usize,
    col: usize,
}

/// A logical line: its tokens, and where it ends (for "found end of line" messages).
#[derive(Debug)]
struct Line {
    toks: Vec<Tok>,
    end_line: usize,
    end_col: usize,
}

/// Splits the text into lines of tokens. A quoted string may continue onto one more line.
fn lex(text: &str) -> Result<Vec<Line>, ParseError> {
    let mut lines = Vec::new();
    let mut toks: Vec<Tok> = Vec::new();
    let (mut line, mut col) = (1usize, 1usize);
    let mut chars = text.chars().peekable();
    let mut bare: Option<Tok> = None;
    let flush_bare = |bare: &mut Option<Tok>, toks: &mut Vec<Tok>| {
        if let Some(t) = bare.take() {
            toks.push(t);
        }
    };
    while let Some(c) = chars.next() {
        match c {
            '\n' => {
                flush_bare(&mut bare, &mut toks);
                if !toks.is_empty() {
                    lines.push(Line { toks: std::mem::take(&mut toks), end_line: line, end_col: col });
                }
                line += 1;
                col = 1;
            }
            ' ' | '\t' | '\r' => {
                flush_bare(&mut bare, &mut toks);
                col += 1;
            }
            '"' => {
                flush_bare(&mut bare, &mut toks);
                let (start_line, start_col) = (line, col);
                col += 1;
                let mut s = String::new();
                let mut wrapped = false;
                loop {
                    match chars.next() {
                        None => {
                            return Err(ParseError::new(
                                start_line,
                                start_col,
                                "expected a closing \" for this quoted string, found end of file",
                            ));
                        }
                        Some('"') => {
                            col += 1;
                            break;
                        }
                        Some('\n') => {
                            if wrapped {
                                return Err(ParseError::new(
                                    start_line,
                                    start_col,
                                    "expected a closing \" for this quoted string on its line or the next, found none",
                                ));
                            }
                            // The figure's wrapped name: join the parts.
                            wrapped = true;
                            if s.ends_with('\r') {
                                s.pop();
                            }
                            line += 1;
                            col = 1;
                        }
                        Some(ch) => {
                            s.push(ch);
                            col += 1;
                        }
                    }
                }
                toks.push(Tok { text: s, quoted: true, line: start_line, col: start_col });
            }
            _ => {
                match &mut bare {
                    Some(t) => t.text.push(c),
                    None => bare = Some(Tok { text: c.to_string(), quoted: false, line, col }),
                }
                col += 1;
            }
        }
    }
    flush_bare(&mut bare, &mut toks);
    if !toks.is_empty() {
        lines.push(Line { toks, end_line: line, end_col: col });
    }
    Ok(lines)
}

const LINE_KINDS: &str = "overlay, cnp, global-feature, task, coordinate, geo-coordinate, \
                          via-point, feature, task-constraints, robot-constraints";

/// A value read from a token, with the token (for errors that point at it).
struct Read<'a, T> {
    value: T,
    tok: &'a Tok,
}

/// Reads the tokens of one line in order.
struct Args<'a> {
    line: &'a Line,
    next: usize,
    kind: &'a str,
}

impl<'a> Args<'a> {
    fn new(line: &'a Line) -> Self {
        Args { line, next: 1, kind: &line.toks[0].text }
    }

    fn err_at(&self, tok: Option<&Tok>, msg: String) -> ParseError {
        match tok {
            Some(t) => ParseError::new(t.line, t.col, msg),
            None => ParseError::new(self.line.end_line, self.line.end_col, msg),
        }
    }

    fn take(&mut self, what: &str) -> Result<&'a Tok, ParseError> {
        match self.line.toks.get(self.next) {
            Some(t) => {
                self.next += 1;
                Ok(t)
            }
            None => {
                Err(self
                    .err_at(None, format!("expected {what} in this `{}` line, found end of line", self.kind)))
            }
        }
    }

    fn word(&mut self, what: &str) -> Result<&'a Tok, ParseError> {
        let t = self.take(what)?;
        if t.quoted {
            return Err(
                self.err_at(Some(t), format!("expected {what}, found the quoted string \"{}\"", t.text))
            );
        }
        Ok(t)
    }

    fn quoted(&mut self, what: &str) -> Result<&'a Tok, ParseError> {
        let t = self.take(what)?;
        if !t.quoted {
            return Err(self
                .err_at(Some(t), format!("expected {what} in double quotes, found `{}`", excerpt(&t.text))));
        }
        Ok(t)
    }

    fn text(&mut self, what: &str) -> Result<&'a Tok, ParseError> {
        self.take(what)
    }

    fn number(&mut self, what: &str) -> Result<Read<'a, f64>, ParseError> {
        let tok = self.word(what)?;
        match tok.text.parse::<f64>() {
            Ok(value) if value.is_finite() => Ok(Read { value, tok }),
            _ => {
                Err(self
                    .err_at(Some(tok), format!("expected {what} (a number), found `{}`", excerpt(&tok.text))))
            }
        }
    }

    fn whole(&mut self, what: &str) -> Result<Read<'a, u32>, ParseError> {
        let tok = self.word(what)?;
        match tok.text.parse::<u32>() {
            Ok(value) => Ok(Read { value, tok }),
            Err(_) => Err(self.err_at(
                Some(tok),
                format!("expected {what} (a whole number), found `{}`", excerpt(&tok.text)),
            )),
        }
    }

    fn end(&self) -> Result<(), ParseError> {
        match self.line.toks.get(self.next) {
            None => Ok(()),
            Some(t) => Err(self.err_at(
                Some(t),
                format!("expected the end of this `{}` line, found `{}`", self.kind, excerpt(&t.text)),
            )),
        }
    }
}

/// Parses a request from `.feature.data` text.
pub fn parse(text: &str) -> Result<Request, ParseError> {
    let lines = lex(text)?;
    let mut reader =
        Reader { lines: &lines, i: 0, req: Request::default(), overlay_seen: false, current: None };
    while let Some(line) = reader.lines.get(reader.i) {
        reader.i += 1;
        reader.record(line)?;
    }
    Ok(reader.req)
}

/// The request as it is read, line by line.
struct Reader<'a> {
    lines: &'a [Line],
    /// The next line to read.
    i: usize,
    req: Request,
    overlay_seen: bool,
    /// Index into req.tasks of the task the following lines belong to.
    current: Option<usize>,
}

impl<'a> Reader<'a> {
    /// One record: its first line (already counted as read), and the lines it says follow.
    fn record(&mut self, line: &'a Line) -> Result<(), ParseError> {
        let head = &line.toks[0];
        if head.quoted {
            return Err(ParseError::new(
                head.line,
                head.col,
                format!(
                    "expected a line kind ({LINE_KINDS}), found the quoted string \"{}\"",
                    excerpt(&head.text)
                ),
            ));
        }
        let mut args = Args::new(line);
        match head.text.as_str() {
            "overlay" => self.overlay(head, &mut args),
            "cnp" => self.cnp(head, &mut args),
            "global-feature" => {
                let f = self.feature(&mut args)?;
                if self.req.globals.iter().any(|g| g.id == f.id) {
                    return Err(ParseError::new(
                        head.line,
                        head.col,
                        format!("expected a new global feature id, found id {} again", f.id),
                    ));
                }
                self.req.globals.push(f);
                Ok(())
            }
            "task" => self.task(&mut args),
            kind @ ("coordinate" | "geo-coordinate" | "via-point") => self.point(kind, head, &mut args),
            "feature" => {
                self.current_task(head)?;
                let f = self.feature(&mut args)?;
                let task = self.current_task(head)?;
                if task.features.iter().any(|g| g.id == f.id) {
                    return Err(ParseError::new(
                        head.line,
                        head.col,
                        format!("expected a new feature id in task {}, found id {} again", task.id, f.id),
                    ));
                }
                task.features.push(f);
                Ok(())
            }
            "task-constraints" => self.task_constraints(head, &mut args, line),
            "robot-constraints" => self.robot_constraints(&mut args, line),
            "option" => Err(ParseError::new(
                head.line,
                head.col,
                "expected a feature line before this `option` line (a feature line says how many options follow), found none",
            )),
            kind @ ("task-constraint" | "robot-constraint") => Err(ParseError::new(
                head.line,
                head.col,
                format!(
                    "expected a `{kind}s` line before this `{kind}` line (it says how many follow), found none"
                ),
            )),
            other => Err(ParseError::new(
                head.line,
                head.col,
                format!("expected a line kind ({LINE_KINDS}), found `{}`", excerpt(other)),
            )),
        }
    }

    /// `overlay NAME`, once.
    fn overlay(&mut self, head: &Tok, args: &mut Args<'_>) -> Result<(), ParseError> {
        let t = args.text("the overlay's name")?;
        args.end()?;
        if self.overlay_seen {
            return Err(ParseError::new(head.line, head.col, "expected one `overlay` line, found a second"));
        }
        self.overlay_seen = true;
        self.req.overlay = Some(t.text.clone());
        Ok(())
    }

    /// `cnp MODE`, once.
    fn cnp(&mut self, head: &Tok, args: &mut Args<'_>) -> Result<(), ParseError> {
        let t = args.word("the CNP mode")?;
        args.end()?;
        if self.req.cnp.is_some() {
            return Err(ParseError::new(head.line, head.col, "expected one `cnp` line, found a second"));
        }
        self.req.cnp = Some(CnpMode::from_feature_data_name(&t.text).ok_or_else(|| {
            ParseError::new(
                t.line,
                t.col,
                format!(
                    "expected a CNP mode (CNP_MODE_DISABLED, CNP_MODE_PREMISSION, CNP_MODE_RUNTIME, \
                     CNP_MODE_PREMISSION_AND_RUNTIME), found `{}`",
                    excerpt(&t.text)
                ),
            )
        })?);
        Ok(())
    }

    /// `task ID "NAME"`: a new task, which the lines after it describe.
    fn task(&mut self, args: &mut Args<'_>) -> Result<(), ParseError> {
        let id = args.whole("the task id")?;
        let name = args.quoted("the task's name")?;
        args.end()?;
        if self.req.tasks.iter().any(|t| t.id == id.value) {
            return Err(ParseError::new(
                id.tok.line,
                id.tok.col,
                format!("expected a new task id, found task id {} again", id.value),
            ));
        }
        self.req.tasks.push(Task {
            id: id.value,
            name: name.text.clone(),
            location: None,
            geo: None,
            via: Vec::new(),
            features: Vec::new(),
            constraints: None,
        });
        self.current = Some(self.req.tasks.len() - 1);
        Ok(())
    }

    /// `coordinate X Y`, `geo-coordinate LAT LON` (each once per task) or `via-point X Y`.
    fn point(&mut self, kind: &str, head: &Tok, args: &mut Args<'_>) -> Result<(), ParseError> {
        let task = self.current_task(head)?;
        let what = if kind == "geo-coordinate" { ["the latitude", "the longitude"] } else { ["x", "y"] };
        let a = args.number(what[0])?;
        let b = args.number(what[1])?;
        args.end()?;
        let p: Point = [a.value, b.value];
        match kind {
            "coordinate" => {
                if task.location.replace(p).is_some() {
                    return Err(ParseError::new(
                        a.tok.line,
                        head.col,
                        "expected one `coordinate` per task, found a second",
                    ));
                }
            }
            "geo-coordinate" => {
                if task.geo.replace(p).is_some() {
                    return Err(ParseError::new(
                        a.tok.line,
                        head.col,
                        "expected one `geo-coordinate` per task, found a second",
                    ));
                }
            }
            _ => task.via.push(p),
        }
        Ok(())
    }

    /// `task-constraints ID COUNT "NAME"` and its block, once per task given above.
    fn task_constraints(&mut self, head: &Tok, args: &mut Args<'_>, line: &Line) -> Result<(), ParseError> {
        let id = args.whole("the task id")?;
        let count = args.whole("the number of constraints")?;
        let name = args.quoted("the task's name")?;
        args.end()?;
        let id_value = id.value;
        let Some(ti) = self.req.tasks.iter().position(|t| t.id == id_value) else {
            return Err(ParseError::new(
                id.tok.line,
                id.tok.col,
                format!(
                    "expected the id of a task given above, found task id {id_value}, which no `task` line before it has"
                ),
            ));
        };
        if self.req.tasks[ti].name != name.text {
            return Err(ParseError::new(
                name.line,
                name.col,
                format!(
                    "expected task {id_value}'s name \"{}\", found \"{}\"",
                    self.req.tasks[ti].name, name.text
                ),
            ));
        }
        if self.req.tasks[ti].constraints.is_some() {
            return Err(ParseError::new(
                head.line,
                head.col,
                format!("expected one `task-constraints` block for task {id_value}, found a second"),
            ));
        }
        let cs = self.block(count.value, "task-constraint", line)?;
        self.req.tasks[ti].constraints = Some(cs);
        self.current = Some(ti);
        Ok(())
    }

    /// `robot-constraints ID COUNT "NAME"` and its block, once per robot.
    fn robot_constraints(&mut self, args: &mut Args<'_>, line: &Line) -> Result<(), ParseError> {
        let id = args.whole("the robot id")?;
        let count = args.whole("the number of constraints")?;
        let name = args.quoted("the robot's name")?;
        args.end()?;
        if self.req.robot_constraints.iter().any(|r| r.id == id.value) {
            return Err(ParseError::new(
                id.tok.line,
                id.tok.col,
                format!("expected one `robot-constraints` block for robot {}, found a second", id.value),
            ));
        }
        let cs = self.block(count.value, "robot-constraint", line)?;
        self.req.robot_constraints.push(RobotConstraints {
            id: id.value,
            name: name.text.clone(),
            constraints: cs,
        });
        self.current = None;
        Ok(())
    }

    /// The task the lines since the last `task` (or `task-constraints`) line belong to.
    fn current_task(&mut self, head: &Tok) -> Result<&mut Task, ParseError> {
        match self.current {
            Some(i) => Ok(&mut self.req.tasks[i]),
            None => Err(ParseError::new(
                head.line,
                head.col,
                format!("expected a `task` line before this `{}` line, found none", head.text),
            )),
        }
    }

    /// Reads `count` constraint records of a `task-constraints` or `robot-constraints` block.
    fn block(&mut self, count: u32, kind: &str, opener: &Line) -> Result<Vec<Feature>, ParseError> {
        let mut out: Vec<Feature> = Vec::new();
        for n in 0..count {
            let line = self.expect_line(
                kind,
                opener,
                || format!("expected {count} `{kind}` lines in this block, found {n} before the end of file"),
                |head| {
                    format!(
                        "expected `{kind}` ({} of {count} in the block), found `{}`",
                        n + 1,
                        excerpt(&head.text)
                    )
                },
            )?;
            let head = &line.toks[0];
            let mut args = Args::new(line);
            let f = self.feature(&mut args)?;
            if out.iter().any(|g| g.id == f.id) {
                return Err(ParseError::new(
                    head.line,
                    head.col,
                    format!("expected a new constraint id, found id {} again", f.id),
                ));
            }
            out.push(f);
        }
        Ok(out)
    }

    /// The next line, which must be a `kind` line of the record `opener` began: `at_end` says
    /// what was expected if the file ends first (placed at the end of `opener`), `other` if
    /// another line comes (placed at its head).
    fn expect_line(
        &mut self,
        kind: &str,
        opener: &Line,
        at_end: impl FnOnce() -> String,
        other: impl FnOnce(&Tok) -> String,
    ) -> Result<&'a Line, ParseError> {
        let Some(line) = self.lines.get(self.i) else {
            return Err(ParseError::new(opener.end_line, opener.end_col, at_end()));
        };
        let head = &line.toks[0];
        if head.quoted || head.text != kind {
            return Err(ParseError::new(head.line, head.col, other(head)));
        }
        self.i += 1;
        Ok(line)
    }

    /// Reads the rest of a feature line (`ID SELECTED NOPTIONS OPTIONTYPE "NAME"`) and its
    /// options, and makes the value its option type says.
    fn feature(&mut self, args: &mut Args<'_>) -> Result<Feature, ParseError> {
        let id = args.whole("the feature id")?.value;
        let selected = args.number("the selected option or value")?;
        let noptions = args.whole("the number of options")?;
        let code = args.whole("the option type")?;
        let name = args.quoted("the feature's name")?;
        args.end()?;
        let option_type = OptionType::from_code(code.value).ok_or_else(|| {
            ParseError::new(
                code.tok.line,
                code.tok.col,
                format!(
                    "expected an option type (0 toggle, 1 slider 0.1-1, 2 slider 1-10, 3 slider 1-100, 4 polygons, 5 strings), found {}",
                    code.value
                ),
            )
        })?;
        if noptions.value == 0 {
            return Err(ParseError::new(
                noptions.tok.line,
                noptions.tok.col,
                "expected at least one option, found 0",
            ));
        }
        let options = self.options(noptions.value, &name.text, args.line)?;
        let value = feature_value(option_type, &selected, options)?;
        Ok(Feature { id, name: name.text.clone(), value })
    }

    /// The `count` lines `option K "LABEL"` after the feature line `opener` of feature `name`:
    /// each label's token.
    fn options(&mut self, count: u32, name: &str, opener: &Line) -> Result<Vec<&'a Tok>, ParseError> {
        let mut options = Vec::new();
        for k in 0..count {
            let line = self.expect_line(
                "option",
                opener,
                || {
                    format!(
                        "expected {count} `option` lines after feature \"{name}\", found {k} before the end of file"
                    )
                },
                |head| {
                    format!(
                        "expected `option {k} \"...\"` ({} of {count} for feature \"{name}\"), found `{}`",
                        k + 1,
                        excerpt(&head.text)
                    )
                },
            )?;
            let mut oargs = Args::new(line);
            let index = oargs.whole("the option's index")?;
            if index.value != k {
                return Err(ParseError::new(
                    index.tok.line,
                    index.tok.col,
                    format!("expected option {k}, found option {}", index.value),
                ));
            }
            let label = oargs.quoted("the option's label")?;
            oargs.end()?;
            options.push(label);
        }
        Ok(options)
    }
}

/// A feature's value of its option type, from its selection (or slider value) and its option
/// labels' tokens; a lone `"N/A"` option means none.
fn feature_value(
    option_type: OptionType,
    selected: &Read<'_, f64>,
    options: Vec<&Tok>,
) -> Result<FeatureValue, ParseError> {
    let sel_tok = selected.tok;
    let index = |what: &str| -> Result<usize, ParseError> {
        if selected.value.fract() == 0.0 && selected.value >= 0.0 {
            Ok(selected.value as usize)
        } else {
            Err(ParseError::new(
                sel_tok.line,
                sel_tok.col,
                format!(
                    "expected {what} (a whole number) as this {} feature's selection, found {}",
                    option_type.name(),
                    sel_tok.text
                ),
            ))
        }
    };
    let none = options.len() == 1 && options[0].text == "N/A";
    let labels = |options: Vec<&Tok>| options.into_iter().map(|t| t.text.clone()).collect();
    Ok(match option_type {
        OptionType::Toggle => {
            let sel = index("an option index")?;
            if sel >= options.len() {
                return Err(ParseError::new(
                    sel_tok.line,
                    sel_tok.col,
                    format!(
                        "expected an option index from 0 to {} (the toggle has {} options), found {}",
                        options.len() - 1,
                        options.len(),
                        sel_tok.text
                    ),
                ));
            }
            FeatureValue::Toggle { options: labels(options), selected: sel }
        }
        OptionType::Slider1 | OptionType::Slider10 | OptionType::Slider100 => {
            if !none {
                let tok = options[options.len().min(2) - 1];
                let found = if options.len() > 1 {
                    format!("{} options", options.len())
                } else {
                    format!("\"{}\"", tok.text)
                };
                return Err(ParseError::new(
                    tok.line,
                    tok.col,
                    format!("expected a slider's one option `option 0 \"N/A\"`, found {found}"),
                ));
            }
            // Scale exists: the match arm holds only slider types.
            let scale = SliderScale::of(option_type).unwrap_or(SliderScale::Slider10);
            FeatureValue::Slider { scale, value: selected.value }
        }
        OptionType::Polygons => {
            let sel = index("a zone index")?;
            let mut polygons = Vec::new();
            if !none {
                for tok in &options {
                    polygons.push(polygon(&tok.text, tok)?);
                }
            }
            FeatureValue::Polygons { polygons, selected: sel }
        }
        OptionType::Strings => {
            let sel = index("a string index")?;
            let values = if none { Vec::new() } else { labels(options) };
            FeatureValue::Strings { values, selected: sel }
        }
    })
}

/// A zone's corners from an option label: `x1 y1 x2 y2 x3 y3 ...`.
fn polygon(label: &str, tok: &Tok) -> Result<Vec<Point>, ParseError> {
    let mut nums = Vec::new();
    for part in label.split(|c: char| c.is_whitespace() || c == ',').filter(|s| !s.is_empty()) {
        match part.parse::<f64>() {
            Ok(x) if x.is_finite() => nums.push(x),
            _ => {
                return Err(ParseError::new(
                    tok.line,
                    tok.col,
                    format!(
                        "expected a zone as corner coordinates \"x1 y1 x2 y2 x3 y3 ...\", found `{}` in it",
                        excerpt(part)
                    ),
                ));
            }
        }
    }
    if nums.len() < 6 || nums.len() % 2 != 0 {
        return Err(ParseError::new(
            tok.line,
            tok.col,
            format!(
                "expected a zone of at least three corners (an even count of six or more numbers), found {} numbers",
                nums.len()
            ),
        ));
    }
    Ok(nums.chunks(2).map(|c| [c[0], c[1]]).collect())
}

/// A request that `.feature.data` cannot hold, and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{place}: {message}")]
pub struct WriteError {
    /// Where in the request, in words: `overlay`, `task 3 "EODTask", feature "X"` ...
    pub place: String,
    /// What cannot be written there, and why.
    pub message: String,
}

/// A number as MissionLab writes it: two decimals, or as many as it needs to read back exactly.
pub fn number(x: f64) -> String {
    let two = format!("{x:.2}");
    if two.parse::<f64>() == Ok(x) { two } else { format!("{x}") }
}

fn check_quotable(s: &str, place: &str) -> Result<(), WriteError> {
    if s.contains('"') || s.contains('\n') || s.contains('\r') {
        return Err(WriteError {
            place: place.to_string(),
            message: format!("{s:?} holds a double quote or a line break, which .feature.data cannot write"),
        });
    }
    Ok(())
}

fn write_feature(out: &mut String, kind: &str, f: &Feature, place: &str) -> Result<(), WriteError> {
    let place = format!("{place}, feature \"{}\"", f.name);
    check_quotable(&f.name, &place)?;
    let na = || vec!["N/A".to_string()];
    let (selected, options): (f64, Vec<String>) = match &f.value {
        FeatureValue::Toggle { options, selected } => {
            if *selected >= options.len() {
                return Err(WriteError {
                    place,
                    message: format!("selects option {selected} of {}", options.len()),
                });
            }
            (*selected as f64, options.clone())
        }
        FeatureValue::Slider { value, .. } => (*value, na()),
        FeatureValue::Polygons { polygons, selected } => {
            let opts = if polygons.is_empty() {
                na()
            } else {
                polygons
                    .iter()
                    .map(|p| {
                        p.iter()
                            .map(|[x, y]| format!("{} {}", number(*x), number(*y)))
                            .collect::<Vec<_>>()
                            .join(" ")
                    })
                    .collect()
            };
            (*selected as f64, opts)
        }
        FeatureValue::Strings { values, selected } => {
            if values.len() == 1 && values[0] == "N/A" {
                return Err(WriteError {
                    place,
                    message: "a single string \"N/A\" would read back as no strings".to_string(),
                });
            }
            (*selected as f64, if values.is_empty() { na() } else { values.clone() })
        }
    };
    let _ = writeln!(
        out,
        "{kind} {} {} {} {} \"{}\"",
        f.id,
        number(selected),
        options.len(),
        f.value.option_type().code(),
        f.name
    );
    for (k, o) in options.iter().enumerate() {
        check_quotable(o, &place)?;
        let _ = writeln!(out, "option {k} \"{o}\"");
    }
    Ok(())
}

/// Writes a request as `.feature.data`.
pub fn write(req: &Request) -> Result<String, WriteError> {
    let mut sections: Vec<String> = Vec::new();
    let mut header = String::new();
    if let Some(o) = &req.overlay {
        check_quotable(o, "overlay")?;
        if o.is_empty() || o.contains(char::is_whitespace) {
            let _ = writeln!(header, "overlay \"{o}\"");
        } else {
            let _ = writeln!(header, "overlay {o}");
        }
    }
    if let Some(m) = req.cnp {
        let _ = writeln!(header, "cnp {}", m.feature_data_name());
    }
    sections.push(header);
    let mut globals = String::new();
    for g in &req.globals {
        write_feature(&mut globals, "global-feature", g, "globals")?;
    }
    sections.push(globals);
    for t in &req.tasks {
        let place = format!("task {} \"{}\"", t.id, t.name);
        check_quotable(&t.name, &place)?;
        let mut s = String::new();
        let _ = writeln!(s, "task {} \"{}\"", t.id, t.name);
        if let Some([x, y]) = t.location {
            let _ = writeln!(s, "coordinate {} {}", number(x), number(y));
        }
        if let Some([lat, lon]) = t.geo {
            let _ = writeln!(s, "geo-coordinate {} {}", number(lat), number(lon));
        }
        for [x, y] in &t.via {
            let _ = writeln!(s, "via-point {} {}", number(*x), number(*y));
        }
        for f in &t.features {
            write_feature(&mut s, "feature", f, &place)?;
        }
        sections.push(s);
        if let Some(cs) = &t.constraints {
            let mut s = String::new();
            let _ = writeln!(s, "task-constraints {} {} \"{}\"", t.id, cs.len(), t.name);
            for c in cs {
                write_feature(&mut s, "task-constraint", c, &place)?;
            }
            sections.push(s);
        }
    }
    for rc in &req.robot_constraints {
        let place = format!("robot-constraints {} \"{}\"", rc.id, rc.name);
        check_quotable(&rc.name, &place)?;
        let mut s = String::new();
        let _ = writeln!(s, "robot-constraints {} {} \"{}\"", rc.id, rc.constraints.len(), rc.name);
        for c in &rc.constraints {
            write_feature(&mut s, "robot-constraint", c, &place)?;
        }
        sections.push(s);
    }
    Ok(sections.into_iter().filter(|s| !s.is_empty()).collect::<Vec<_>>().join("\n"))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The paper's Fig. 8, as printed (its wrapped name and `PERMISSION` spelling included).
    pub(crate) const FIG8: &str = r#"overlay shore_ovl
cnp CNP_MODE_PERMISSION

global-feature 0 41.00 1 3 "NumberOfRobots"
option 0 "N/A"
global-feature 1 5.00 1 2 "MaxVelocity"
option 0 "N/A"
global-feature 2 0.25 1 1 "Aggressiveness"
option 0 "N/A"

task 2 "InterceptTask"
coordinate 410.88 254.08
feature 0 0.00 4 0 "ENVIRONMENT"
option 0 "AIR"
option 1 "SURFACE"
option 2 "UNDERWATER"
option 3 "GROUND"
feature 1 1.00 2 0 "MISSION_STEALTHINESS"
option 0 "STEALTHY"
option 1 "NOT_STEALTHY"

task-constraints 2 2 "InterceptTask"
task-constraint 0 0.00 4 0 "ENVIRONMENT"
option 0 "AIR"
option 1 "SURFACE"
option 2 "UNDERWATER"
option 3 "GROUND"
task-constraint 1 1.00 2 0 "MISSION_
STEALTHINESS"
option 0 "STEALTHY"
option 1 "NOT_STEALTHY"
"#;

    #[test]
    fn fig8_as_printed_parses() {
        let r = parse(FIG8).unwrap();
        assert_eq!(r.overlay.as_deref(), Some("shore_ovl"));
        assert_eq!(r.cnp, Some(CnpMode::Premission));
        let g: Vec<(String, String)> =
            r.globals.iter().map(|g| (g.name.clone(), g.value.to_string())).collect();
        assert_eq!(
            g,
            [
                ("NumberOfRobots".into(), "41".into()),
                ("MaxVelocity".into(), "5".into()),
                ("Aggressiveness".into(), "0.25".into())
            ]
        );
        let t = &r.tasks[0];
        assert_eq!((t.id, t.name.as_str(), t.location), (2, "InterceptTask", Some([410.88, 254.08])));
        assert_eq!(t.feature("ENVIRONMENT").unwrap().value.chosen(), Some("AIR"));
        assert_eq!(t.feature("MISSION_STEALTHINESS").unwrap().value.chosen(), Some("NOT_STEALTHY"));
        assert_eq!(t.constraint("MISSION_STEALTHINESS").unwrap().value.chosen(), Some("NOT_STEALTHY"));
        assert_eq!(t.constraint("ENVIRONMENT").unwrap().value.chosen(), Some("AIR"));
    }

    #[test]
    fn writing_fig8_gives_the_figure_in_canonical_form() {
        let r = parse(FIG8).unwrap();
        let expected = FIG8
            .replace("PERMISSION", "PREMISSION")
            .replace("\"MISSION_\nSTEALTHINESS\"", "\"MISSION_STEALTHINESS\"");
        assert_eq!(write(&r).unwrap(), expected);
        assert_eq!(parse(&write(&r).unwrap()).unwrap(), r);
    }

    #[test]
    fn every_line_kind_round_trips() {
        let text = "overlay \"my map.ovl\"\ncnp CNP_MODE_PREMISSION_AND_RUNTIME\n\n\
            global-feature 3 0.00 2 4 \"NoFlyZone\"\noption 0 \"0.00 0.00 10.00 0.00 10.00 10.00\"\noption 1 \"1.50 1.00 2.00 2.00 3.00 1.00 4.00 4.00\"\n\
            global-feature 7 0.00 1 5 \"MissionTime\"\noption 0 \"N/A\"\n\n\
            task 1 \"TrackTask\"\ncoordinate 1.00 2.00\ngeo-coordinate 36.80 -121.79\nvia-point 5.00 6.00\nvia-point 7.12345 8.00\n\
            feature 2 0.00 1 5 \"MISSION_OCCURANCE_TIME\"\noption 0 \"0-3600\"\n\n\
            task-constraints 1 0 \"TrackTask\"\n\n\
            robot-constraints 4 2 \"uuv1\"\nrobot-constraint 0 2.00 4 0 \"VEHICLE_TYPES\"\noption 0 \"UAV\"\noption 1 \"USV\"\noption 2 \"UUV\"\noption 3 \"UGV\"\n\
            robot-constraint 1 1.00 2 0 \"EO_IR\"\noption 0 \"True\"\noption 1 \"False\"\n";
        let r = parse(text).unwrap();
        assert_eq!(r.cnp, Some(CnpMode::Hybrid));
        assert_eq!(r.overlay.as_deref(), Some("my map.ovl"));
        match &r.globals[0].value {
            FeatureValue::Polygons { polygons, .. } => {
                assert_eq!(polygons[1], [[1.5, 1.0], [2.0, 2.0], [3.0, 1.0], [4.0, 4.0]])
            }
            v => panic!("{v:?}"),
        }
        assert_eq!(r.tasks[0].via, [[5.0, 6.0], [7.12345, 8.0]]);
        assert_eq!(r.tasks[0].constraints, Some(vec![]));
        assert_eq!(r.robot_constraints[0].constraints[0].value.chosen(), Some("UUV"));
        assert_eq!(write(&r).unwrap(), text);
    }

    fn err(text: &str) -> String {
        parse(text).unwrap_err().to_string()
    }

    #[test]
    fn malformed_lines_say_where_and_what() {
        assert_eq!(
            err("overlay a\nfoo 1\n"),
            "2:1: expected a line kind (overlay, cnp, global-feature, task, coordinate, geo-coordinate, via-point, feature, task-constraints, robot-constraints), found `foo`"
        );
        assert_eq!(err("task 2 \"X\"\ncoordinate 1.0 abc\n"), "2:16: expected y (a number), found `abc`");
        assert_eq!(
            err("coordinate 1 2\n"),
            "1:1: expected a `task` line before this `coordinate` line, found none"
        );
        assert_eq!(
            err("global-feature 0 41.00 1 3 \"NumberOfRobots\"\n"),
            "1:44: expected 1 `option` lines after feature \"NumberOfRobots\", found 0 before the end of file"
        );
        assert_eq!(
            err("task 2 \"X\nY\nZ\"\n"),
            "1:8: expected a closing \" for this quoted string on its line or the next, found none"
        );
        assert_eq!(
            err("task 2 \"X\n"),
            "1:8: expected a closing \" for this quoted string, found end of file"
        );
        assert_eq!(
            err("task 2 \"X\"\nfeature 0 4.00 2 0 \"E\"\noption 0 \"A\"\noption 1 \"B\"\n"),
            "2:11: expected an option index from 0 to 1 (the toggle has 2 options), found 4.00"
        );
        assert_eq!(
            err("cnp CNP_MODE_SOMETIMES\n"),
            "1:5: expected a CNP mode (CNP_MODE_DISABLED, CNP_MODE_PREMISSION, CNP_MODE_RUNTIME, CNP_MODE_PREMISSION_AND_RUNTIME), found `CNP_MODE_SOMETIMES`"
        );
        assert_eq!(
            err("task-constraints 3 1 \"X\"\n"),
            "1:18: expected the id of a task given above, found task id 3, which no `task` line before it has"
        );
        assert_eq!(
            err("global-feature 0 1.00 1 7 \"X\"\noption 0 \"N/A\"\n"),
            "1:25: expected an option type (0 toggle, 1 slider 0.1-1, 2 slider 1-10, 3 slider 1-100, 4 polygons, 5 strings), found 7"
        );
        assert_eq!(
            err("global-feature 0 1.00 1 2 \"X\"\noption 1 \"N/A\"\n"),
            "2:8: expected option 0, found option 1"
        );
        assert_eq!(
            err("global-feature 0 1.00 1 2 \"X\"\noption 0 \"fast\"\n"),
            "2:10: expected a slider's one option `option 0 \"N/A\"`, found \"fast\""
        );
        assert_eq!(err("task 1 \"A\"\ntask 1 \"B\"\n"), "2:6: expected a new task id, found task id 1 again");
        assert_eq!(err("overlay a b\n"), "1:11: expected the end of this `overlay` line, found `b`");
        assert_eq!(err("task x \"A\"\n"), "1:6: expected the task id (a whole number), found `x`");
        assert_eq!(err("task 1 A\n"), "1:8: expected the task's name in double quotes, found `A`");
        assert_eq!(
            err("option 0 \"A\"\n"),
            "1:1: expected a feature line before this `option` line (a feature line says how many options follow), found none"
        );
    }

    #[test]
    fn zones_may_be_written_loosely() {
        let text = "global-feature 3 0.00 1 4 \"NoFlyZone\"\noption 0 \"0 0, 10 0, 10 10\"\n";
        match &parse(text).unwrap().globals[0].value {
            FeatureValue::Polygons { polygons, .. } => {
                assert_eq!(polygons[0], [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])
            }
            v => panic!("{v:?}"),
        }
        assert_eq!(
            err("global-feature 3 0.00 1 4 \"NoFlyZone\"\noption 0 \"0 0 10 0\"\n"),
            "2:10: expected a zone of at least three corners (an even count of six or more numbers), found 4 numbers"
        );
    }

    #[test]
    fn crlf_files_read_like_lf_files() {
        let crlf = FIG8.replace('\n', "\r\n");
        assert_eq!(parse(&crlf).unwrap(), parse(FIG8).unwrap());
    }

    #[test]
    fn names_with_quotes_cannot_be_written() {
        let mut r = parse(FIG8).unwrap();
        r.tasks[0].name = "Say \"hi\"".into();
        assert_eq!(
            write(&r).unwrap_err().to_string(),
            "task 2 \"Say \"hi\"\": \"Say \\\"hi\\\"\" holds a double quote or a line break, which .feature.data cannot write"
        );
    }

    #[test]
    fn numbers_keep_every_digit_they_need() {
        assert_eq!(number(41.0), "41.00");
        assert_eq!(number(0.25), "0.25");
        assert_eq!(number(0.125), "0.125");
        assert_eq!(number(1.0 / 3.0), "0.3333333333333333");
    }
}
