//! Writes TOML laid out for people: the structural tables (robots, FSAs, states, transitions,
//! sub-FSAs) as `[section]` and `[[array]]` headers, and everything else (parameter maps, editor
//! metadata, points) as inline values on one line each.

use std::fmt::Write as _;

/// A key as TOML writes it: bare where it can be, quoted otherwise.
pub(crate) fn key(k: &str) -> String {
    if !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
        k.to_string()
    } else {
        toml::Value::String(k.to_string()).to_string()
    }
}

/// How a key's value is laid out.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Section {
    /// A `[table]` of its own (a table value) or `[[table]]`s (an array of tables).
    Header,
    /// A table of named tables, each a `[key.NAME]` section (sub-FSAs by name).
    Named,
}

/// Writes `table` as a TOML document. `sections` names the keys laid out as headers; every
/// other value is written inline.
pub(crate) fn write(table: &toml::Table, sections: &[(&str, Section)]) -> String {
    let mut out = String::new();
    write_table(&mut out, &[], table, sections);
    out
}

fn header(path: &[String]) -> String {
    path.iter().map(|p| key(p)).collect::<Vec<_>>().join(".")
}

fn write_table(out: &mut String, path: &[String], table: &toml::Table, sections: &[(&str, Section)]) {
    let section_of = |k: &str, v: &toml::Value| {
        let s = sections.iter().find(|(name, _)| *name == k).map(|(_, s)| *s)?;
        let shaped = match v {
            toml::Value::Table(_) => true,
            toml::Value::Array(items) => !items.is_empty() && items.iter().all(|i| i.is_table()),
            _ => false,
        };
        shaped.then_some(s)
    };
    for (k, v) in table {
        if section_of(k, v).is_none() {
            let _ = writeln!(out, "{} = {v}", key(k));
        }
    }
    for (k, v) in table {
        let Some(section) = section_of(k, v) else { continue };
        let mut sub = path.to_vec();
        sub.push(k.clone());
        match (section, v) {
            (Section::Named, toml::Value::Table(named)) => {
                for (name, inner) in named {
                    let mut p = sub.clone();
                    p.push(name.clone());
                    match inner {
                        toml::Value::Table(t) => {
                            let _ = writeln!(out, "\n[{}]", header(&p));
                            write_table(out, &p, t, sections);
                        }
                        other => {
                            let _ = writeln!(out, "\n[{}]\n{} = {other}", header(&sub), key(name));
                        }
                    }
                }
            }
            (_, toml::Value::Table(t)) => {
                let _ = writeln!(out, "\n[{}]", header(&sub));
                write_table(out, &sub, t, sections);
            }
            (_, toml::Value::Array(items)) => {
                for item in items {
                    if let toml::Value::Table(t) = item {
                        let _ = writeln!(out, "\n[[{}]]", header(&sub));
                        write_table(out, &sub, t, sections);
                    }
                }
            }
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sections_are_headers_and_the_rest_is_inline() {
        let doc: toml::Table = toml::from_str(
            "name = \"m\"\n[[robot]]\nid = \"a\"\n[robot.params]\nx = 1\n[robot.fsa]\nstart = \"S\"\n\
             [sub.\"my fsa\"]\nstart = \"T\"\n",
        )
        .unwrap();
        let text =
            write(&doc, &[("robot", Section::Header), ("fsa", Section::Header), ("sub", Section::Named)]);
        assert_eq!(
            text,
            "name = \"m\"\n\n[[robot]]\nid = \"a\"\nparams = { x = 1 }\n\n[robot.fsa]\nstart = \"S\"\n\n[sub.\"my fsa\"]\nstart = \"T\"\n"
        );
        assert_eq!(toml::from_str::<toml::Table>(&text).unwrap(), doc);
    }
}
