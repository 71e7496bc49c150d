//! The `.nbh` programs of nbh, compiled to Rust by `build.rs`: one module per directory of
//! `programs/`, plus the code generator's test cases in [`codegen_cases`].
#![deny(clippy::unwrap_used)] // library code: an error names its cause (tests may unwrap, clippy.toml)

include!(concat!(env!("OUT_DIR"), "/units.rs"));
