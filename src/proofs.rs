//! The soundness arguments and where they are implemented and tested: the
//! index `proofs/README.md`, pulled into the rustdoc. The arguments
//! themselves are included by the modules they are about (e.g.
//! `interval::proof`, `poly::proof`).
#![doc = include_str!("../proofs/README.md")]
