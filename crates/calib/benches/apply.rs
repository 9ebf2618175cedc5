//! Placeholder until the stream assembly lands.
fn main() {}
