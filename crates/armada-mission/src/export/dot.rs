//! Graphviz DOT: each robot's FSA (and each sub-FSA) as a cluster; states as circles labelled
//! with their behaviour, transitions as arrows labelled with their trigger, as the paper's
//! figures draw them. The start state is drawn bold. `dot -Tsvg` renders it.

use super::params_line;
use crate::fsa::{Fsa, Mission};
use std::fmt::Write as _;

/// A DOT double-quoted string.
fn quoted(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// Text for a DOT HTML-like label.
fn html(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// A two-line HTML label: the name, and smaller detail under it.
fn label(name: &str, detail: &str) -> String {
    if detail.is_empty() {
        format!("<{}>", html(name))
    } else {
        format!("<{}<BR/><FONT POINT-SIZE=\"8\">{}</FONT>>", html(name), html(detail))
    }
}

fn cluster(out: &mut String, key: &str, title: &str, prefix: &str, fsa: &Fsa) {
    let node = |id: &str| quoted(&format!("{prefix}/{id}"));
    let _ = writeln!(out, "  subgraph {} {{", quoted(&format!("cluster_{key}")));
    let _ = writeln!(out, "    label={};", quoted(title));
    for s in &fsa.states {
        let mut detail = s.id.clone();
        if let Some(sub) = &s.run {
            let _ = write!(detail, " (runs {sub})");
        }
        let mut attrs = vec![format!("label={}", label(&s.behavior, &detail))];
        if !s.params.is_empty() {
            attrs.push(format!("tooltip={}", quoted(&params_line(&s.params))));
        }
        if s.id == fsa.start {
            attrs.push("style=bold".into());
        }
        let _ = writeln!(out, "    {} [{}];", node(&s.id), attrs.join(", "));
    }
    for t in &fsa.transitions {
        let _ = writeln!(
            out,
            "    {} -> {} [label={}];",
            node(&t.from),
            node(&t.to),
            label(&t.trigger, &params_line(&t.params))
        );
    }
    let _ = writeln!(out, "  }}");
}

/// The mission as a DOT digraph.
pub fn to_dot(mission: &Mission) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "digraph {} {{", quoted(&mission.name));
    let _ = writeln!(out, "  graph [rankdir=LR, fontname=\"Helvetica\", labelloc=t];");
    let _ = writeln!(out, "  node [shape=circle, fontname=\"Helvetica\", fontsize=10];");
    let _ = writeln!(out, "  edge [fontname=\"Helvetica\", fontsize=9];");
    for (i, r) in mission.robots.iter().enumerate() {
        cluster(&mut out, &format!("robot_{i}"), &format!("robot {}", r.id), &r.id, &r.fsa);
    }
    for (i, (name, fsa)) in mission.sub_fsas.iter().enumerate() {
        cluster(&mut out, &format!("sub_{i}"), &format!("sub-FSA {name}"), &format!("sub-FSA {name}"), fsa);
    }
    out.push_str("}\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting_and_html_escaping_keep_dot_well_formed() {
        assert_eq!(quoted("a\"b\\c"), "\"a\\\"b\\\\c\"");
        assert_eq!(
            label("Near", "Objects=\"A&B\""),
            "<Near<BR/><FONT POINT-SIZE=\"8\">Objects=&quot;A&amp;B&quot;</FONT>>"
        );
    }
}
