//! Parameter values: what a state's behaviour, a transition's trigger or a global is given.
//!
//! A value is untyped data (as TOML and JSON hold it); the catalogue gives each parameter its
//! type, and validation checks the value against it.

use serde::{Deserialize, Serialize};
use std::fmt;

/// A point on the map, in the request's frame (map units).
pub type Point = [f64; 2];

/// One parameter value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Value {
    /// `true` or `false`.
    Bool(bool),
    /// A whole number (one written without a fraction; a number parameter takes it too).
    Int(i64),
    /// A number with a fraction.
    Float(f64),
    /// Text: free text, a symbol (an option or object class), or a structured string.
    Text(String),
    /// A list: a point is a list of two numbers, a path a list of points.
    List(Vec<Value>),
}

impl Value {
    /// The value as a number, if it is one (whole or not).
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Int(i) => Some(*i as f64),
            Value::Float(f) => Some(*f),
            _ => None,
        }
    }

    /// The value as text, if it is text.
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::Text(s) => Some(s),
            _ => None,
        }
    }

    /// The value as a map point, if it is a list of two numbers.
    pub fn as_point(&self) -> Option<Point> {
        match self {
            Value::List(items) if items.len() == 2 => Some([items[0].as_f64()?, items[1].as_f64()?]),
            _ => None,
        }
    }

    /// A point as a value.
    pub fn point(p: Point) -> Value {
        Value::List(vec![Value::Float(p[0]), Value::Float(p[1])])
    }

    /// What kind of value this is, for messages ("a number", "text" ...).
    pub fn kind(&self) -> &'static str {
        match self {
            Value::Bool(_) => "a boolean",
            Value::Int(_) => "a whole number",
            Value::Float(_) => "a number",
            Value::Text(_) => "text",
            Value::List(_) => "a list",
        }
    }

    /// Whether every number in the value is finite (TOML allows nan and inf; JSON cannot hold them).
    pub fn is_finite(&self) -> bool {
        match self {
            Value::Float(f) => f.is_finite(),
            Value::List(items) => items.iter().all(Value::is_finite),
            _ => true,
        }
    }
}

/// Formats a number the way people write it: `5` for 5.0, `0.25`, never `5.0000001` noise
/// beyond what the value holds (Rust's shortest round-trip form).
pub fn fmt_number(x: f64) -> String {
    if x.fract() == 0.0 && x.abs() < 1e15 {
        format!("{}", x as i64)
    } else if x.is_finite() && (x.abs() >= 1e15 || x.abs() < 1e-6) {
        // Rust writes every digit of 1e300 (and every zero of 1e-300); the exponent says it in
        // a few characters.
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Bool(b) => write!(f, "{b}"),
            Value::Int(i) => write!(f, "{i}"),
            Value::Float(x) => write!(f, "{}", fmt_number(*x)),
            Value::Text(s) => write!(f, "{s:?}"),
            Value::List(items) => {
                write!(f, "[")?;
                for (i, item) in items.iter().enumerate() {
                    if i > 0 {
                        write!(f, ", ")?;
                    }
                    write!(f, "{item}")?;
                }
                write!(f, "]")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_as_people_write_them() {
        assert_eq!(Value::Float(5.0).to_string(), "5");
        assert_eq!(Value::Float(0.25).to_string(), "0.25");
        assert_eq!(Value::Int(41).to_string(), "41");
        assert_eq!(Value::point([410.88, 254.08]).to_string(), "[410.88, 254.08]");
        assert_eq!(Value::Text("Enemies".into()).to_string(), "\"Enemies\"");
    }

    #[test]
    fn numbers_far_from_one_are_written_with_an_exponent() {
        assert_eq!(fmt_number(1e300), "1e300");
        assert_eq!(fmt_number(-1e-300), "-1e-300");
        assert_eq!(fmt_number(1.5e15), "1.5e15");
        assert_eq!(fmt_number(999_999_999_999_999.0), "999999999999999");
        assert_eq!(fmt_number(0.000_001), "0.000001");
        assert_eq!(fmt_number(0.0), "0");
    }

    #[test]
    fn points_are_lists_of_two_numbers() {
        assert_eq!(Value::point([1.0, 2.0]).as_point(), Some([1.0, 2.0]));
        let mixed = Value::List(vec![Value::Int(1), Value::Float(2.5)]);
        assert_eq!(mixed.as_point(), Some([1.0, 2.5]));
        assert_eq!(Value::List(vec![Value::Int(1)]).as_point(), None);
        assert_eq!(Value::Text("1,2".into()).as_point(), None);
    }

    #[test]
    fn untagged_json_keeps_whole_and_fractional_numbers_apart() {
        let v: Vec<Value> = serde_json::from_str(r#"[1, 1.5, true, "x", [1, 2]]"#).unwrap();
        assert_eq!(
            v,
            vec![
                Value::Int(1),
                Value::Float(1.5),
                Value::Bool(true),
                Value::Text("x".into()),
                Value::List(vec![Value::Int(1), Value::Int(2)])
            ]
        );
    }
}
