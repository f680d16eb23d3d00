//! W3C SCXML: the mission as one statechart.
//!
//! The robots run side by side, so the chart's root is a `<parallel>` with one compound
//! `<state>` per robot. Each FSA state is a `<state>` that `<invoke>`s its behaviour (an
//! invoked service runs while the state is active and is cancelled when it is left, which is
//! what a behaviour does) with the behaviour's parameters as `<param>`s. Each transition is a
//! `<transition>` on the event `trigger.NAME`, its trigger parameters in the
//! `armada:params` attribute as JSON. A state that runs a sub-FSA becomes a compound state
//! holding a copy of the sub-FSA's states. Ids are the robot's and state's ids joined by a
//! dot, made into XML names where they are not.

use crate::fsa::{Fsa, Mission, Params};
use crate::value::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

/// XML text or attribute content.
fn xml(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// An ECMAScript literal of a value, for a `<param expr>`.
fn ecma(v: &Value) -> String {
    match v {
        Value::Text(s) => {
            let escaped = s.replace('\\', "\\\\").replace('\'', "\\'").replace('\n', "\\n");
            format!("'{escaped}'")
        }
        Value::List(items) => format!("[{}]", items.iter().map(ecma).collect::<Vec<_>>().join(", ")),
        other => other.to_string(),
    }
}

/// Makes unique XML names (NCName) out of armada ids.
#[derive(Default)]
struct Names {
    taken: BTreeSet<String>,
}

impl Names {
    fn make(&mut self, raw: &str) -> String {
        let mut s: String = raw
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') { c } else { '_' })
            .collect();
        if !s.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_') {
            s.insert(0, '_');
        }
        let mut candidate = s.clone();
        let mut n = 2;
        while self.taken.contains(&candidate) {
            candidate = format!("{s}_{n}");
            n += 1;
        }
        self.taken.insert(candidate.clone());
        candidate
    }
}

struct Writer<'m> {
    out: String,
    names: Names,
    mission: &'m Mission,
}

impl Writer<'_> {
    fn indent(&mut self, depth: usize) {
        for _ in 0..depth {
            self.out.push_str("  ");
        }
    }

    /// Writes the states of `fsa` under the id prefix; `stack` holds the sub-FSAs being
    /// expanded, so a sub-FSA that runs itself is not expanded forever.
    fn fsa(&mut self, fsa: &Fsa, prefix: &str, depth: usize, stack: &mut Vec<String>) -> String {
        let ids: BTreeMap<&str, String> = fsa
            .states
            .iter()
            .map(|s| (s.id.as_str(), self.names.make(&format!("{prefix}.{}", s.id))))
            .collect();
        let missing = |id: &str| format!("{prefix}.{id}");
        for s in &fsa.states {
            let sid = &ids[s.id.as_str()];
            let sub = s.run.as_ref().and_then(|name| {
                if stack.contains(name) {
                    None
                } else {
                    self.mission.sub_fsas.get(name).map(|f| (name.clone(), f))
                }
            });
            self.indent(depth);
            let _ = writeln!(self.out, "<state id=\"{}\">", xml(sid));
            self.invoke(&s.behavior, &s.params, sid, depth + 1);
            for t in fsa.outgoing(&s.id) {
                let target = ids.get(t.to.as_str()).cloned().unwrap_or_else(|| missing(&t.to));
                self.indent(depth + 1);
                let _ = write!(
                    self.out,
                    "<transition event=\"trigger.{}\" target=\"{}\"",
                    xml(&t.trigger),
                    xml(&target)
                );
                if !t.params.is_empty() {
                    let json = serde_json::to_string(&t.params).unwrap_or_default();
                    let _ = write!(self.out, " armada:params=\"{}\"", xml(&json));
                }
                self.out.push_str("/>\n");
            }
            if let Some((name, sub)) = sub {
                stack.push(name.clone());
                self.indent(depth + 1);
                let _ = writeln!(self.out, "<!-- runs sub-FSA {} -->", xml(&name).replace("--", "- -"));
                self.fsa(sub, sid, depth + 1, stack);
                stack.pop();
            }
            self.indent(depth);
            self.out.push_str("</state>\n");
        }
        ids.get(fsa.start.as_str()).cloned().unwrap_or_else(|| missing(&fsa.start))
    }

    fn invoke(&mut self, behavior: &str, params: &Params, sid: &str, depth: usize) {
        self.indent(depth);
        let _ = write!(
            self.out,
            "<invoke type=\"urn:armada:behavior:{}\" id=\"{}.behavior\"",
            xml(behavior),
            xml(sid)
        );
        if params.is_empty() {
            self.out.push_str("/>\n");
            return;
        }
        self.out.push_str(">\n");
        for (k, v) in params {
            self.indent(depth + 1);
            let _ = writeln!(self.out, "<param name=\"{}\" expr=\"{}\"/>", xml(k), xml(&ecma(v)));
        }
        self.indent(depth);
        self.out.push_str("</invoke>\n");
    }
}

/// Reorders an FSA's states so the start state comes first (SCXML's default initial child).
fn start_first(fsa: &Fsa) -> Fsa {
    let mut f = fsa.clone();
    if let Some(i) = f.states.iter().position(|s| s.id == f.start) {
        let s = f.states.remove(i);
        f.states.insert(0, s);
    }
    f
}

/// The mission as an SCXML document.
pub fn to_scxml(mission: &Mission) -> String {
    // Sub-FSAs and robots are written start state first, so every compound state's initial
    // state is its first child, as SCXML takes it by default.
    let mut m = mission.clone();
    for r in &mut m.robots {
        r.fsa = start_first(&r.fsa);
    }
    for f in m.sub_fsas.values_mut() {
        *f = start_first(f);
    }
    let mut w = Writer { out: String::new(), names: Names::default(), mission: &m };
    w.out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(w.out, "<!-- armada mission {} -->", xml(&mission.name).replace("--", "- -"));
    let _ = writeln!(
        w.out,
        "<scxml xmlns=\"http://www.w3.org/2005/07/scxml\" xmlns:armada=\"urn:armada:mission:1\" version=\"1.0\" datamodel=\"ecmascript\" name=\"{}\">",
        xml(&mission.name)
    );
    if !m.globals.is_empty() {
        w.out.push_str("  <datamodel>\n");
        for (k, v) in &m.globals {
            let id = w.names.make(k);
            let _ = writeln!(w.out, "    <data id=\"{}\" expr=\"{}\"/>", xml(&id), xml(&ecma(v)));
        }
        w.out.push_str("  </datamodel>\n");
    }
    let root = w.names.make("mission");
    let _ = writeln!(w.out, "  <parallel id=\"{}\">", xml(&root));
    let robots = m.robots.clone();
    for r in &robots {
        let rid = w.names.make(&r.id);
        let _ = writeln!(w.out, "    <state id=\"{}\">", xml(&rid));
        let mut stack = Vec::new();
        w.fsa(&r.fsa, &rid, 3, &mut stack);
        w.out.push_str("    </state>\n");
    }
    if robots.is_empty() {
        // A sub-FSA library: each sub-FSA as a region of its own.
        let subs: Vec<(String, Fsa)> = m.sub_fsas.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
        for (name, f) in &subs {
            let id = w.names.make(name);
            let _ = writeln!(w.out, "    <state id=\"{}\">", xml(&id));
            let mut stack = vec![name.clone()];
            w.fsa(f, &id, 3, &mut stack);
            w.out.push_str("    </state>\n");
        }
    }
    w.out.push_str("  </parallel>\n</scxml>\n");
    w.out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_become_unique_xml_names() {
        let mut n = Names::default();
        assert_eq!(n.make("robot 1.State"), "robot_1.State");
        assert_eq!(n.make("robot_1.State"), "robot_1.State_2");
        assert_eq!(n.make("1st"), "_1st");
    }

    #[test]
    fn values_become_ecmascript_literals() {
        assert_eq!(ecma(&Value::Text("it's".into())), "'it\\'s'");
        assert_eq!(ecma(&Value::point([1.0, 2.5])), "[1, 2.5]");
        assert_eq!(ecma(&Value::Bool(true)), "true");
    }
}
