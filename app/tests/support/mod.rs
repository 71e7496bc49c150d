//! Helpers shared by the app's test binaries.
#![allow(dead_code)]
pub mod chromium;
pub mod processes;
