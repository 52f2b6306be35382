//! The `stcs` command-line tool.

fn main() {}
