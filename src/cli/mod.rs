//! Parts of the command-line tool that sit above the engine (not part of the library).

pub mod study;
