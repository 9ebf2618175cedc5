//! Placeholder until the pitch generator lands.

fn main() {}
