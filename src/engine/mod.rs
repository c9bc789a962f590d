//! The continuation engine's pieces, shared by every curve the library follows (the paper's
//! continued branch, the flanged branch, the fold-of-cycles and Hopf curves): for now the one
//! root finder, [`roots`], the one tangent, [`tangent`], and the one step-length rule,
//! [`step`]. It uses no other module of the crate.
//!
//! Issue 20 moves the tangent, the predictor, step control, detection and the end reasons
//! here one at a time (`docs/decisions/engine.md`).

pub mod accuracy;
pub mod roots;
pub mod step;
pub mod tangent;
