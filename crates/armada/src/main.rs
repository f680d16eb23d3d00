//! The armada command line.
fn main() {}
