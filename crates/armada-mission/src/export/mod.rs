//! Exports of a mission for other tools: Graphviz DOT (to draw it as the paper's figures do)
//! and W3C SCXML (to run or check it in a statechart tool).

pub mod dot;
pub mod scxml;

use crate::fsa::Params;

/// A parameter map as one line of `name=value` pairs, in name order.
pub(crate) fn params_line(params: &Params) -> String {
    params.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(", ")
}
