//! An interpreter of checked nbh programs: `.nbh` files are checked and run at once, with no
//! cargo build, with the semantics of the generated code bit for bit (the same `f64` operations
//! in the same order, the same runtime functions, the same trace rows).
//!
//! The pipeline, one module per step:
//!
//! 1. [`load`]: the files of a path (a directory's `.nbh` files, or files) through the compiler's
//!    checks; errors come back as the compiler's diagnostics, rendered;
//! 2. [`layout`]: how values are laid out as words, and how they meet Rust types ([`reflect`]);
//! 3. [`compile`]: each layer definition → a frame layout and instructions ([`code`]), once;
//! 4. [`program`]: the whole program as a [`Plan`] (frames in one memory image, the schedule as
//!    copy lists) and a [`Machine`] per robot that steps it ([`machine`] runs the instructions);
//! 5. [`interface`]: a program written against the robot interface as a `DynProgram`;
//!    [`inputs`]: the inputs of `nbh run` from a CSV or MCAP file, per port;
//! 6. [`natives`]: the hal functions and components `extern` declarations name; [`trace`]: the
//!    one module that calls the trace recorder;
//! 7. [`test_runner`]: the `test` blocks of `.nbh` files run on the interpreter (`nbhc test`).
//!
//! Guarantees: a program that checks without errors either builds (and then runs without
//! allocating, without panicking, and gives the generated program's outputs and traces bit for
//! bit) or is refused with a message that says why the interpreter cannot run it (an unknown
//! native, an `extern` type that does not match its Rust type).
#![deny(clippy::unwrap_used)] // library code: an error names its cause (tests may unwrap, clippy.toml)

pub mod code;
pub mod compile;
pub mod inputs;
pub mod interface;
pub mod layout;
pub mod load;
pub mod machine;
pub mod natives;
pub mod program;
pub mod reflect;
pub mod test_runner;
pub mod trace;

pub use interface::InterfaceProgram;
pub use load::{LoadFailure, Loaded, Source, load};
pub use program::{Item, Machine, Plan, Port};
pub use reflect::Word;
