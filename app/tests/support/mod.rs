//! Helpers shared by the app's test binaries.
pub mod chromium;
